"""Write the migration oracle of the solver rewrite (issue #12): the metrics and series of the
test cases of both solvers, as computed by the code of the commit that runs this script.

    .venv/bin/python -m tests.oracle.generate

The file ``tests/oracle/solver_oracle.npz`` records the commit it came from. It was generated
at the commit that fixed issue #13 (main's solvers with the kinematic instants on the deck),
before any change of the solvers' arithmetic; ``tests/shipmodel/test_migration.py`` holds the
new solver to it. The oracle is a regression guard only: the accuracy of the solvers is held by
the independent oracles of the other tests (exact solutions, DOP853 at tight rtol).
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np

from shipmodel import CaseArrays, MovingLoad, SolverSettings, paper_ship, solve_batch
from shipmodel.loads import DeckLoad
from shipmodel.loads_batch import LoadCases, solve_loads_batch

SHIP = paper_ship()
OUT = Path(__file__).with_name("solver_oracle.npz")
TAU = np.linspace(0.0, 2.0, 81)
RTOLS = (1e-8, 1e-11)
SINGLES = [
    ("mass", 10.0, 0.0, 20.0),  # the paper's case
    ("force", 10.0, 0.0, 20.0),
    ("mass", 0.3 * SHIP.a, 0.0, 3.0 * np.sqrt(SHIP.L * SHIP.g0)),  # loses contact
    ("mass", 20.0, 5.0, 3.0),  # slow: a long contact phase
    ("force", 4.0, 12.0, 40.0),
    ("mass", 10.0, 0.0, 0.5 * np.sqrt(SHIP.L * SHIP.g0)),
]


def several_cases() -> list[list[DeckLoad]]:
    """The kinds of case of ``tests/shipmodel/test_loads_batch.py`` and its random mixtures,
    plus issue #13's braking loads that leave."""
    from tests.shipmodel.test_loads_batch import PATHS, _random_cases

    braking = [
        [DeckLoad("mass", 10.0, 0.8, v0=14.0, a=-4.0)],
        [DeckLoad("force", 10.0, 0.8, v0=-10.0, a=1.0, h=1.0, driven=True)],
    ]
    return list(PATHS.values()) + _random_cases(10, 1) + _random_cases(10, 2) + braking


def compute() -> dict[str, np.ndarray]:
    """Every array of the oracle, keyed ``{solver}/{rtol}/{kind}/{name}``."""
    out: dict[str, np.ndarray] = {}
    singles = CaseArrays.from_cases(SHIP, [MovingLoad(*c) for c in SINGLES])
    several = LoadCases.from_cases(SHIP, several_cases())
    for rtol in RTOLS:
        settings = SolverSettings(rtol=rtol)
        one = solve_batch(singles, settings, TAU)
        for k, v in one.metrics.items():
            out[f"single/{rtol:g}/metrics/{k}"] = np.asarray(v)
        for k, v in one.series.items():
            out[f"single/{rtol:g}/series/{k}"] = np.asarray(v)
        for theta_term in (False, True):
            res = solve_loads_batch(several, settings, TAU, theta_term=theta_term)
            tag = f"loads{int(theta_term)}/{rtol:g}"
            for kind, d in (
                ("metrics", res.metrics),
                ("load_metrics", res.load_metrics),
                ("series", res.series),
                ("load_series", res.load_series),
            ):
                for k, v in d.items():
                    out[f"{tag}/{kind}/{k}"] = np.asarray(v)
    return out


def main() -> None:
    commit = subprocess.run(
        ["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True
    ).stdout.strip()
    arrays = compute()
    tmp = OUT.with_suffix(".tmp.npz")
    np.savez_compressed(tmp, commit=np.array(commit), **arrays)
    tmp.replace(OUT)
    print(f"wrote {OUT} ({len(arrays)} arrays, commit {commit[:10]})")


if __name__ == "__main__":
    main()
