"""Loss of contact: a fast, heavy load lifts off the deck (P crosses zero, eq. 17)."""

from __future__ import annotations

import numpy as np

from shipmodel import CaseArrays, MovingLoad, paper_ship, solve_batch, solve_reference

SHIP = paper_ship()
V_REF = float(np.sqrt(SHIP.L * SHIP.g0))


def test_fast_heavy_load_separates_where_the_reference_event_does():
    load = MovingLoad("mass", 0.3 * SHIP.a, 0.0, 3.0 * V_REF)
    ref = solve_reference(SHIP, load, rtol=1e-13)
    res = solve_batch(CaseArrays.from_cases(SHIP, [load]), tau=np.linspace(0, 2, 201))
    met = res.metrics
    assert ref.metrics["separated"] and met["separated"][0]
    assert 0.0 < met["tau_sep"][0] < 1.0
    np.testing.assert_allclose(met["tau_sep"][0], ref.metrics["tau_sep"], rtol=0, atol=1e-8)
    assert met["P_min_ratio"][0] == 0.0
    # after the event the series is free vibration with no contact force
    series = res.series
    after = res.tau > met["tau_sep"][0]
    assert (series["phase"][0][after] == 1).all() and (series["phase"][0][~after] == 0).all()
    assert (series["P"][0][after] == 0).all()
    assert (series["P"][0][~after] >= -1e-9 * load.m * SHIP.g0).all()


def test_slow_light_load_keeps_contact():
    load = MovingLoad("mass", 10.0, 0.0, 20.0)
    met = solve_batch(CaseArrays.from_cases(SHIP, [load])).metrics
    assert not met["separated"][0] and np.isnan(met["tau_sep"][0])
    assert 0.0 < met["P_min_ratio"][0] < 1.0  # below the weight (the paper's Fig. 7)


def test_the_force_model_never_separates():
    load = MovingLoad("force", 0.3 * SHIP.a, 0.0, 3.0 * V_REF)
    met = solve_batch(CaseArrays.from_cases(SHIP, [load])).metrics
    assert not met["separated"][0]
    assert met["P_min_ratio"][0] == met["P_max_ratio"][0] == 1.0
