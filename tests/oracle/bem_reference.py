"""Write the panel code's mesh-convergence reference: the Table 1 and Wigley hulls on meshes of
4800 hull panels (three times the default count), at the frequencies of
``tests/shipmodel/test_bem_convergence.py``.

    .venv/bin/python -m tests.oracle.bem_reference

It solves about 2 x 10 frequencies on meshes of about 5,000 hull and 2,800 lid panels: some
ten minutes on two cores. The file ``tests/oracle/bem_reference.json`` records the commit, the
capytaine version and the panel counts it came from; the test holds the default resolution to
it (the reference is a finer solution of the same method, the independent route being the
mesh's convergence itself).
"""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import numpy as np

from shipmodel.hydro import DEFAULT_PANELS, Hull, hydrodynamics
from shipmodel.hydro.bem import capytaine

OUT = Path(__file__).with_name("bem_reference.json")
#: Non-dimensional frequencies w sqrt(L / g0) of each hull's reference, and its panel count.
FREQUENCIES = {"table1": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0], "wigley": [2.0, 3.0, 5.0]}
PANELS = 4800


def hulls() -> dict[str, Hull]:
    """The two hulls (the ship configs ``table1_hull`` and ``wigley``)."""
    return {
        "table1": Hull.table1(),
        "wigley": Hull.wigley(19.2, 1.92, 1.2, k_yy=4.8, rho_w=64.0 / 32.2, g0=32.2),
    }


def compute() -> dict[str, object]:
    out: dict[str, object] = {}
    for name, hull in hulls().items():
        nd = np.asarray(FREQUENCIES[name])
        omega = nd / math.sqrt(hull.L / hull.g0)
        hd = hydrodynamics(hull, omega, method="bem", panels=PANELS, n_jobs=2)
        out[name] = {
            "w_sqrt_L_g": nd.tolist(),
            "omega": omega.tolist(),
            "panels": hd.panels,
            "lid_panels": hd.lid_panels,
            **{k: np.asarray(getattr(hd, k)).tolist() for k in "abdeABDE"},
        }
    return out


def main() -> None:
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                            check=False).stdout.strip()  # fmt: skip
    data = {"commit": commit, "capytaine": str(capytaine().__version__),
            "requested_panels": PANELS, "default_panels": DEFAULT_PANELS, **compute()}  # fmt: skip
    OUT.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
