"""The tight-tolerance references of the single-load tests, computed once by the reference
solver (:func:`shipmodel.solve_reference`: ``solve_ivp`` DOP853 at ``rtol = 1e-12``, one case
at a time) and stored in ``tests/oracle/reference.npz``:

    .venv/bin/python -m tests.oracle.reference

Each set is a sample of :func:`tests.strategies.random_cases` (its size and seed below) and
holds the cases' inputs with their reference metrics. :func:`reference_metrics` returns the
stored metrics of the cases a test draws after checking, bit for bit, that they are the stored
cases: a changed strategy, seed or ship fails there instead of being compared with another
case's reference. Run this script again when the model changes (not the batch solver: the
references do not depend on it); the file records the commit it came from.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shipmodel import COEFFICIENTS, MovingLoad, ShipParameters, solve_reference
from tests.oracle.store import write_oracle
from tests.strategies import random_cases

OUT = Path(__file__).with_name("reference.npz")
RTOL = 1e-12
#: name -> (number of cases, seed) of tests.strategies.random_cases
SETS = {
    "consistency": (200, 20261213),  # tests/shipmodel/test_consistency_with_reference_solver.py
    "one_load": (24, 20261214),  # tests/shipmodel/test_step_rule_mixtures.py
}
_SHIP_KEYS = COEFFICIENTS + ("L", "Lg", "g0")


def _inputs(cases: list[tuple[ShipParameters, MovingLoad]]) -> np.ndarray:
    """One row per case: the ship's coefficients, L, Lg, g0, then model (1 mass, 2 force), m,
    x0, v0."""
    return np.array(
        [
            [getattr(s, k) for k in _SHIP_KEYS]
            + [1.0 if ld.model == "mass" else 2.0, ld.m, ld.x0, ld.v0]
            for s, ld in cases
        ],
        dtype=float,
    )


def compute() -> dict[str, np.ndarray]:
    """Every array of the file: ``{set}/inputs`` and ``{set}/metrics/{name}``."""
    out: dict[str, np.ndarray] = {}
    for name, (n, seed) in SETS.items():
        cases = random_cases(n, seed=seed)
        refs = [solve_reference(s, ld, rtol=RTOL).metrics for s, ld in cases]
        out[f"{name}/inputs"] = _inputs(cases)
        for k in refs[0]:
            out[f"{name}/metrics/{k}"] = np.array([r[k] for r in refs])
    return out


def reference_metrics(
    name: str, cases: list[tuple[ShipParameters, MovingLoad]]
) -> list[dict[str, float]]:
    """The stored reference metrics of set ``name``, one dict per case, for ``cases`` (which
    must be the set's cases, bit for bit)."""
    with np.load(OUT) as f:
        stored = f[f"{name}/inputs"]
        prefix = f"{name}/metrics/"
        metrics = {k[len(prefix) :]: f[k] for k in f.files if k.startswith(prefix)}
    got = _inputs(cases)
    if got.shape != stored.shape or not np.array_equal(got, stored):
        raise AssertionError(
            f"the cases of {name!r} are not those stored in {OUT.name}: "
            "run python -m tests.oracle.reference"
        )
    return [{k: v[i].item() for k, v in metrics.items()} for i in range(len(cases))]


def main() -> None:
    write_oracle(OUT, {"rtol": np.array(RTOL), **compute()})


if __name__ == "__main__":
    main()
