"""Write the migration oracle of the one-driver rewrite (issue #21): the metrics and series of
the test cases of both of the solvers before it, as computed by the code this script runs.

    .venv/bin/python -m tests.oracle.generate [--commit SHA]

``tests/oracle/solver_oracle.npz`` records the commit its numbers came from (``git rev-parse
HEAD`` unless ``--commit`` names it: the oracle of issue #21 was computed by the solvers of
commit c0af609, the last with two drivers, from an export of that commit's tree). It is a
regression guard only; ``tests/shipmodel/test_migration.py`` holds the new solver to it, and
the accuracy of the solvers is held by the independent oracles of the other tests (exact
solutions, DOP853 at tight rtol).

The runs (the first part of every key, ``{run}/{rtol}/{kind}/{name}``):

- ``single``: the paper's model (one load at constant speed from ``t = 0``) through the
  one-load entry point, ``solve_batch``;
- ``general``: the same cases through the several-loads entry point with ``general=True``
  (the several-loads calibration and pieces);
- ``loads0``, ``loads1``: the kinds of case of ``tests/shipmodel/test_loads_batch.py``, its
  random mixtures and issue #13's braking loads, without and with eq. (16)'s term;
- ``maps``, ``rk``: the calibration paths of the several-loads solver with every moving piece
  forced through the step maps, or the DOP853 loop (``kernel=``), at one rtol.
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

import numpy as np

from shipmodel import CaseArrays, MovingLoad, SolverSettings, paper_ship, solve_batch
from shipmodel.loads import DeckLoad
from shipmodel.loads_batch import LoadCases, solve_loads_batch
from tests.oracle.store import write_oracle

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


def _store(out: dict, tag: str, res, kinds: tuple[str, ...]) -> None:
    for kind in kinds:
        for k, v in getattr(res, kind).items():
            out[f"{tag}/{kind}/{k}"] = np.asarray(v)


def compute() -> dict[str, np.ndarray]:
    """Every array of the oracle, keyed ``{run}/{rtol}/{kind}/{name}``."""
    from tests.shipmodel.test_loads_batch import PATHS

    out: dict[str, np.ndarray] = {}
    singles = CaseArrays.from_cases(SHIP, [MovingLoad(*c) for c in SINGLES])
    single_loads = LoadCases.from_cases(SHIP, [[DeckLoad(*c[:3], v0=c[3])] for c in SINGLES])
    several = LoadCases.from_cases(SHIP, several_cases())
    paths = LoadCases.from_cases(SHIP, list(PATHS.values()))
    every = ("metrics", "load_metrics", "series", "load_series")
    with warnings.catch_warnings():  # the entry points of before may be deprecated aliases
        warnings.simplefilter("ignore", DeprecationWarning)
        for rtol in RTOLS:
            settings = SolverSettings(rtol=rtol)
            _store(out, f"single/{rtol:g}", solve_batch(singles, settings, TAU), every[::2])
            for theta_term in (False, True):
                res = solve_loads_batch(several, settings, TAU, theta_term=theta_term)
                _store(out, f"loads{int(theta_term)}/{rtol:g}", res, every)
        settings = SolverSettings(rtol=1e-8)
        res = solve_loads_batch(single_loads, settings, TAU, general=True)
        _store(out, "general/1e-08", res, every)
        for kernel in ("maps", "rk"):
            res = solve_loads_batch(paths, settings, TAU, kernel=kernel)
            _store(out, f"{kernel}/1e-08", res, every)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--commit", help="the commit whose code computes the oracle")
    args = ap.parse_args()
    write_oracle(OUT, compute(), args.commit)


if __name__ == "__main__":
    main()
