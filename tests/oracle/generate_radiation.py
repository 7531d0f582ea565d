"""Write the stored strip-theory table of the radiation tests: the Table 1 hull's coefficients of
eq. (3) over :func:`shipmodel.radiation.default_frequencies` (40 frequencies and ``inf``), the
columns of ``hull_frequencies.parquet`` (omega, a, b, d, e, A, B, D, E; the paper's signs, ``a``
and ``A`` with the hull's own inertia) and the hull's mass and pitch inertia.

    .venv/bin/python -m tests.oracle.generate_radiation

Strip theory takes seconds per hull over such a grid (41 stations x 41 frequencies of the
Ursell-Tasai multipole solve), too long to repeat in every test that needs the table;
``tests/shipmodel/test_radiation_strip_table.py`` checks that the stored table is still what
strip theory gives, at one frequency and at ``inf``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shipmodel.radiation import COLUMNS, default_frequencies
from shipmodel.strip import Hull, added_mass_damping
from tests.oracle.store import write_oracle

OUT = Path(__file__).with_name("radiation_table1.npz")


def compute() -> dict[str, np.ndarray]:
    """The table's columns and ``body_mass`` [slug], ``body_inertia`` [slug ft^2]."""
    hull = Hull.table1()
    hydro = added_mass_damping(hull, default_frequencies(hull))
    out = {k: np.asarray(getattr(hydro, k), dtype=float) for k in COLUMNS}
    mass = float(hull.rho_w * hull.volume)
    out["body_mass"] = np.array(mass)
    out["body_inertia"] = np.array(float(hull.k_yy) ** 2 * mass)
    return out


def main() -> None:
    write_oracle(OUT, compute())


if __name__ == "__main__":
    main()
