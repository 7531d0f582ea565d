"""Write the brute force's losses of contact of ``tests/shipmodel/test_shallow_loss_of_contact.py``
(its ``_brute_force``: DOP853 at rtol 1e-13 with steps of at most 0.5 ms and a plain terminal
event), computed once instead of on every run (about 6 CPU-s for the four cases).

    .venv/bin/python -m tests.oracle.generate_shallow

``shallow_reference.npz`` holds, per case (``one``, ``one_attached``, ``two``,
``two_attached``), its inputs (:func:`tests.oracle.store.case_rows`, compared bit for bit by
the test) and ``t_sep`` [s], the first load's loss of contact (NaN: none before the first
kinematic instant). The test reruns the brute force on ``one`` and holds it to the stored value.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tests.oracle.store import case_rows, same_case, write_oracle

OUT = Path(__file__).with_name("shallow_reference.npz")
SCRIPT = "tests.oracle.generate_shallow"


def compute() -> dict[str, np.ndarray]:
    from tests.shipmodel.test_shallow_loss_of_contact import SHIP, _brute_force, brute_cases

    out = {}
    for name, loads in brute_cases().items():
        out[f"{name}/rows"] = case_rows(SHIP, loads)
        out[f"{name}/t_sep"] = np.array(_brute_force(loads))
    return out


def stored(ship, cases: dict) -> dict[str, float]:
    """The stored ``t_sep`` of each of ``cases`` (name -> loads), after checking the inputs."""
    with np.load(OUT) as f:
        for name, loads in cases.items():
            same_case(f[f"{name}/rows"], ship, loads, name, SCRIPT)
        return {name: float(f[f"{name}/t_sep"]) for name in cases}


def main() -> None:
    write_oracle(OUT, compute())


if __name__ == "__main__":
    main()
