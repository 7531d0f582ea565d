"""The several-loads reference solver (docs/model.md) against the single-load model,
and its limits: the groundwork of the batched solver for several loads."""

from __future__ import annotations

import numpy as np
import pytest

from shipmodel import (
    LoadCases,
    MovingLoad,
    ParameterError,
    SolverSettings,
    paper_ship,
    solve,
    solve_reference,
    static_equilibrium,
)
from shipmodel.loads import DeckLoad, kinematics, leave_time, solve_reference_loads, system_matrices

SHIP = paper_ship()


@pytest.mark.parametrize("model", ["mass", "force"])
def test_one_constant_speed_load_is_the_single_load_model(model):
    """The same case through both reference solvers: series within 1e-9 of the static scale."""
    load = MovingLoad(model, 10.0, 0.0, 20.0)
    t1 = (SHIP.L - load.x0) / load.v0
    many = solve_reference_loads(SHIP, [DeckLoad(model, 10.0, 0.0, 20.0)], t_end=2 * t1, samples=81)
    one = solve_reference(SHIP, load, tau=many.t / t1, rtol=1e-12).series
    z_st, th_st = static_equilibrium(SHIP, 10.0, 0.0)
    np.testing.assert_allclose(many.z, one["z"], rtol=0, atol=1e-9 * z_st)
    np.testing.assert_allclose(many.theta, one["theta"], rtol=0, atol=1e-9 * th_st)
    np.testing.assert_allclose(many.P[0], one["P"], rtol=0, atol=1e-7 * 10.0 * SHIP.g0)
    assert many.t_leave[0] == pytest.approx(t1, rel=1e-15)


def test_the_loss_of_contact_matches_the_single_load_event():
    load = MovingLoad("mass", 0.3 * SHIP.a, 0.0, 3.0 * np.sqrt(SHIP.L * SHIP.g0))
    ref = solve_reference(SHIP, load, rtol=1e-12).metrics
    many = solve_reference_loads(SHIP, [DeckLoad("mass", load.m, 0.0, load.v0)], samples=11)
    t1 = SHIP.L / load.v0
    assert many.separated[0] and ref["separated"]
    assert many.t_sep[0] / t1 == pytest.approx(ref["tau_sep"], abs=1e-8)


def test_two_half_loads_at_one_place_are_one_load():
    one = solve_reference_loads(SHIP, [DeckLoad("mass", 10.0, 2.0, 15.0)], t_end=3.0, samples=61)
    two = solve_reference_loads(SHIP, [DeckLoad("mass", 5.0, 2.0, 15.0)] * 2, t_end=3.0, samples=61)
    np.testing.assert_allclose(two.z, one.z, rtol=0, atol=1e-9 * abs(one.z_st))
    np.testing.assert_allclose(two.theta, one.theta, rtol=0, atol=1e-9 * abs(one.theta_st))
    np.testing.assert_allclose(two.P.sum(axis=0), one.P[0], rtol=1e-7, atol=1e-7)


def test_a_parked_load_is_a_static_added_mass():
    """At rest and not pushed, a load never moves and the hull stays in static equilibrium."""
    res = solve_reference_loads(SHIP, [DeckLoad("mass", 25.0, 6.0)], t_end=10.0, samples=51)
    z_st, th_st = static_equilibrium(SHIP, 25.0, 6.0)
    np.testing.assert_allclose(res.z, z_st, rtol=1e-9)
    np.testing.assert_allclose(res.theta, th_st, rtol=1e-9)
    np.testing.assert_allclose(res.P[0], 25.0 * SHIP.g0, rtol=1e-9)
    assert res.t_leave == [float("inf")]


@pytest.mark.slow
def test_a_load_that_lifts_off_at_t_0_is_off_the_deck_in_the_first_sample():
    """A driven load braking hard from t = 0 (its pitch push at height ``h``) would need a
    negative contact force at once: it loses contact at t = 0, and the sample at t = 0 is the
    motion's start, with it off the deck: its P zero (never negative), the other load's P
    the limit of the samples just after (1e-9 s: within 1e-9 of its weight), not the value
    with the lifting load still on."""
    loads = [DeckLoad("mass", 10.0, 2.0, v0=15.0),
             DeckLoad("mass", 20.0, 12.0, v0=25.0, a=-800.0, h=3.0, driven=True)]  # fmt: skip
    res = solve_reference_loads(SHIP, loads, rtol=1e-12, times=np.array([0.0, 1e-9, 0.1]))
    assert res.separated == [False, True] and res.t_sep[1] == 0.0
    assert (res.P >= 0.0).all() and (res.P[1] == 0.0).all()
    np.testing.assert_allclose(res.P[0, 0], res.P[0, 1], rtol=0, atol=1e-9 * 10.0 * SHIP.g0)
    # the batched solver: the lifting load has no contact phase (its P_max_ratio NaN), and
    # the case's P_max_ratio is the other's (it was NaN), the reference's maximum of its
    # P / (m g0) over a fine grid within 1e-6
    out = solve(LoadCases.from_cases(SHIP, [loads]), SolverSettings())
    lm = out.load_metrics
    assert lm["separated"][0].tolist() == [False, True] and np.isnan(lm["P_max_ratio"][0, 1])
    assert out.metrics["P_max_ratio"][0] == lm["P_max_ratio"][0, 0]
    fine = solve_reference_loads(SHIP, loads, rtol=1e-12, samples=4001)
    np.testing.assert_allclose(out.metrics["P_max_ratio"][0], fine.P[0].max() / (10.0 * SHIP.g0),
                               rtol=1e-6)  # fmt: skip


def test_kinematics_take_off_landing_and_parked_start():
    launch = DeckLoad("mass", 10.0, 1.0, a=8.0, t_start=2.0, driven=True, h=1.5)
    u, ud, udd = kinematics(launch, [1.0, 3.0])
    np.testing.assert_allclose(u, [1.0, 1.0 + 0.5 * 8.0 * 1.0])
    np.testing.assert_allclose(ud, [0.0, 8.0])
    np.testing.assert_allclose(udd, [0.0, 8.0])
    assert leave_time(launch, SHIP.L) == pytest.approx(2.0 + np.sqrt(2 * (SHIP.L - 1.0) / 8.0))
    landing = DeckLoad("mass", 10.0, 0.0, v0=20.0, a=-40.0)  # stops after 0.5 s, at 5 ft
    u, ud, udd = kinematics(landing, [0.25, 0.5, 2.0])
    np.testing.assert_allclose(u, [20 * 0.25 - 20 * 0.25**2, 5.0, 5.0])
    np.testing.assert_allclose(ud, [10.0, 0.0, 0.0])
    assert leave_time(landing, SHIP.L) == float("inf")


def test_the_tangential_push_adds_m_h_a_to_the_pitch_moment():
    """A driven, accelerating load on the deck: F = m g0 [1, Lt] + [0, m h u''] (a locked hull
    feels exactly this); a free-rolling one only the weight."""
    driven = DeckLoad("mass", 10.0, 4.0, a=6.0, driven=True, h=2.0)
    rolling = DeckLoad("mass", 10.0, 4.0, a=6.0)
    t = 0.5
    u = 4.0 + 0.5 * 6.0 * t * t
    _, _, f_d = system_matrices(SHIP, [driven], [True], t)
    _, _, f_r = system_matrices(SHIP, [rolling], [True], t)
    w = 10.0 * SHIP.g0
    np.testing.assert_allclose(f_r, [w, w * (SHIP.Lg - u)], rtol=1e-14)
    np.testing.assert_allclose(f_d - f_r, [0.0, 10.0 * 2.0 * 6.0], rtol=1e-14)


@pytest.mark.parametrize(
    ("key", "kw"),
    [
        ("m", dict(m=0.0)),
        ("a", dict(a=float("nan"))),
        ("x0", dict(x0=-1.0)),
        ("x0", dict(x0=0.0, v0=-2.0)),  # at the stern, heading aft: gone at t = 0
        ("v0", dict(v0=5.0, t_start=1.0)),
        ("t_start", dict(t_start=-1.0)),
        ("model", dict(model="x")),
    ],
)
def test_invalid_loads(key, kw):
    args = dict(model="mass", m=10.0, x0=0.0) | kw
    with pytest.raises(ParameterError) as err:
        DeckLoad(**args)
    assert err.value.key == key
