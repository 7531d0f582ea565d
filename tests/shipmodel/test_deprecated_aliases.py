"""The entry points of before the one driver (issue #21), ``solve_batch`` and
``solve_loads_batch``, against :func:`shipmodel.solve`: each warns that it is deprecated and
gives what ``solve`` gives on the same cases, bit for bit (they forward to it; the oracle is
the one driver itself, the property checked is that the aliases add or lose nothing)."""

from __future__ import annotations

import numpy as np
import pytest

from shipmodel import (
    METRICS,
    TIMESERIES,
    CaseArrays,
    LoadCases,
    MovingLoad,
    ParameterError,
    SolverSettings,
    paper_ship,
    solve,
    solve_batch,
    solve_loads_batch,
)
from shipmodel.loads import DeckLoad

SHIP = paper_ship()
TAU = np.linspace(0.0, 2.0, 11)
V = float(np.sqrt(SHIP.L * SHIP.g0))


def _equal(a: dict, b: dict, keys) -> None:
    for k in keys:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_solve_batch_warns_and_gives_solves_metrics_and_series():
    cases = CaseArrays.from_cases(
        SHIP, [MovingLoad("mass", 0.3 * SHIP.a, 0.0, 3.0 * V), MovingLoad("force", 5.0, 1.0, V)]
    )
    with pytest.warns(DeprecationWarning, match="solve_batch is deprecated"):
        old = solve_batch(cases, SolverSettings(rtol=1e-8), TAU)
    new = solve(cases.to_load_cases(), SolverSettings(rtol=1e-8), TAU)
    assert set(old.metrics) == set(METRICS)
    assert set(old.series) == set(TIMESERIES) | {"phase"}
    _equal(old.metrics, new.metrics, METRICS)
    _equal(old.series, new.series, TIMESERIES + ("phase",))


def test_solve_batch_still_validates_its_loads():
    bad = CaseArrays.broadcast(SHIP, "mass", 10.0, 0.0, -1.0)
    with pytest.warns(DeprecationWarning), pytest.raises(ParameterError, match="v0"):
        solve_batch(bad)


@pytest.mark.parametrize("theta_term", [False, True])
@pytest.mark.slow
def test_solve_loads_batch_warns_and_forwards_theta_term_and_kernel(theta_term):
    lc = LoadCases.from_cases(
        SHIP,
        [[DeckLoad("mass", 10.0, 2.0, a=20.0, t_start=0.2, h=1.0, driven=True)],
         [DeckLoad("force", 10.0, 1.0, v0=15.0), DeckLoad("mass", 8.0, 9.0)]],
    )  # fmt: skip
    with pytest.warns(DeprecationWarning, match="solve_loads_batch is deprecated"):
        old = solve_loads_batch(lc, tau=TAU, theta_term=theta_term, kernel="maps")
    new = solve(lc, SolverSettings(theta_term=theta_term), TAU, kernel="maps")
    _equal(old.metrics, new.metrics, new.metrics)
    _equal(old.load_metrics, new.load_metrics, new.load_metrics)
    _equal(old.series, new.series, new.series)
    _equal(old.load_series, new.load_series, new.load_series)
