"""Write the panel method's 2-D heave coefficients of ``tests/shipmodel/test_strip_sections.py``
(its ``_panel_coefficients``: Frank's close-fit source panels with the deep-water Green
function, 128 and 256 panels Richardson-extrapolated; written in that file with no code
shared with ``shipmodel.strip``), computed once instead of on every run (about 4 CPU-s).

    .venv/bin/python -m tests.oracle.generate_sections

``sections_reference.npz`` holds, per case of that file (``semicircle/<kR>``,
``lewis/<B/T>-<sigma>-<kB/2>``), the section's ``inputs`` (beam, draft [m], sigma [-],
omega [rad/s]: compared bit for bit by the test) and ``m``, ``N`` (added mass [kg/m],
damping [kg/(m s)]). The test reruns the panel method on one case.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tests.oracle.store import write_oracle

OUT = Path(__file__).with_name("sections_reference.npz")
SCRIPT = "tests.oracle.generate_sections"


def compute() -> dict[str, np.ndarray]:
    from tests.shipmodel.test_strip_sections import G0, RHO, _panel_coefficients, panel_cases

    out = {}
    for name, inputs in panel_cases().items():
        m, n = _panel_coefficients(*inputs, RHO, G0)
        out.update({f"{name}/inputs": np.array(inputs), f"{name}/m": np.array(m),
                    f"{name}/N": np.array(n)})  # fmt: skip
    return out


def stored(name: str, inputs: tuple[float, float, float, float]) -> tuple[float, float]:
    """The stored ``m``, ``N`` of case ``name``, after checking its inputs bit for bit."""
    with np.load(OUT) as f:
        if f"{name}/inputs" not in f.files or not np.array_equal(f[f"{name}/inputs"], inputs):
            raise AssertionError(f"{name!r} is not the stored case: run python -m {SCRIPT}")
        return float(f[f"{name}/m"]), float(f[f"{name}/N"])


def main() -> None:
    write_oracle(OUT, compute())


if __name__ == "__main__":
    main()
