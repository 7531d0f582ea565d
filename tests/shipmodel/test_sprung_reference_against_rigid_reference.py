"""The sprung reference's rigid part against the rigid loads' reference and exact solutions.

:func:`shipmodel.reference_sprung.solve_reference_sprung` assembles the hull and the rigid
loads with its own code (a rigid mass is its special case of a wheel without a gear), so on
cases without gear it is held to the independent :func:`shipmodel.loads.solve_reference_loads`
(``system_matrices``): the paper's case, a catapult launch beside a moving force, an arrested
landing that parks, a heavy fast mass that loses contact. A load that arrives at ``t_td``
(a touch-down without sink rate) on a parked place is a step load on a constant-coefficient
system, solved exactly by the matrix exponential. Two geared loads at one place with half the
mass, stiffness and damping each are one geared load (the equations are linear in them).

Both references run DOP853 at rtol 1e-12; they agreed within 8e-12 of the static scale in the
states and 6e-11 of the weight in the contact force when this was written; held to 1e-9.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.linalg import expm

from shipmodel import paper_ship, static_equilibrium
from shipmodel.loads import DeckLoad, solve_reference_loads
from shipmodel.reference_sprung import solve_reference_sprung

SHIP = paper_ship()
V_REF = float(np.sqrt(SHIP.L * SHIP.g0))
TOL = 1e-9
RIGID_CASES = {
    "paper": [DeckLoad("mass", 10.0, 0.0, 20.0)],
    "launch_and_force": [
        DeckLoad("mass", 10.0, 2.0, a=20.0, t_start=0.5, h=1.0, driven=True),
        DeckLoad("force", 5.0, 12.0, v0=-6.0, a=1.0, h=1.0, driven=True),
    ],
    "arrest_parks": [DeckLoad("mass", 10.0, 0.5, v0=25.0, a=-30.0, h=1.0, driven=True)],
    "loses_contact": [DeckLoad("mass", 0.3 * SHIP.a, 0.0, 3.0 * V_REF)],
}


@pytest.mark.parametrize("case", list(RIGID_CASES))
@pytest.mark.slow
def test_rigid_loads_match_the_rigid_reference(case):
    loads = RIGID_CASES[case]
    ts = np.linspace(0.0, 2.5, 241)  # no sample on a departure (the two differ there by side)
    a = solve_reference_loads(SHIP, loads, times=ts, rtol=1e-12)
    b = solve_reference_sprung(SHIP, loads, times=ts, t_end=2.5, rtol=1e-12)
    assert_allclose(b.z, a.z, rtol=0, atol=TOL * abs(a.z_st))
    assert_allclose(b.theta, a.theta, rtol=0, atol=TOL * abs(a.theta_st))
    for i, ld in enumerate(loads):
        assert_allclose(b.P[i], a.P[i], rtol=0, atol=TOL * ld.m * SHIP.g0)
    seps = [e for e in b.events if e.kind == "separation"]
    assert [e.load for e in seps] == [i for i, s in enumerate(a.separated) if s]
    for e in seps:
        assert_allclose(e.t, a.t_sep[e.load], rtol=1e-9)


@pytest.mark.parametrize("model", ["mass", "force"])
def test_a_load_set_down_at_t_is_a_step_load_on_the_hull(model):
    """A parked 20 slug load set down 4 ft from the stern at 0.3 s, beside a parked mass of
    10 slug: before it, the equilibrium of the first; after, ``M x' = A x + f`` with constant
    coefficients, ``x(t) = x_f + exp(A (t - t_td)) (x(t_td) - x_f)``."""
    t_td = 0.3
    parked = DeckLoad("mass", 10.0, 14.0)
    arrival = DeckLoad(model, 20.0, 4.0, touchdown=dict(t=t_td))
    ts = np.linspace(0.0, 3.0, 61)
    res = solve_reference_sprung(SHIP, [parked, arrival], times=ts, t_end=3.0, rtol=1e-12)
    K = np.array([[SHIP.c, -SHIP.g], [-SHIP.G, SHIP.C]])
    M = np.array([[SHIP.a, -SHIP.d], [-SHIP.D, SHIP.A]])
    C = np.array([[SHIP.b, -SHIP.e], [-SHIP.E, SHIP.B]])
    for ld in (parked, arrival) if model == "mass" else (parked,):
        b = np.array([1.0, SHIP.Lg - ld.x0])
        M = M + ld.m * np.outer(b, b)
    q0 = np.array(static_equilibrium(SHIP, 10.0, 14.0), float)
    q_f = q0 + np.array(static_equilibrium(SHIP, 20.0, 4.0), float)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    x0 = np.r_[q0 - q_f, 0.0, 0.0]
    after = ts >= t_td
    x = np.array([expm(A * (t - t_td)) @ x0 for t in ts[after]]).T + np.r_[q_f, 0, 0][:, None]
    assert_allclose(res.z[~after], q0[0], rtol=1e-12)
    assert_allclose(res.z[after], x[0], rtol=0, atol=TOL * q_f[0])
    assert_allclose(res.theta[after], x[1], rtol=0, atol=TOL * abs(q_f[1]))
    assert [(e.kind, e.t) for e in res.events] == [("touchdown", t_td)]


def test_two_half_gears_at_one_place_are_one_gear():
    """Mass, unsprung mass, stiffness and damping halved and the load doubled: the same case
    (at rtol 1e-11 the heave agreed within 1.4e-11 of its peak, the gear force within 1.5e-9
    of its own: ``k h + c h'`` carries the compression's error times the stiffness; held to
    1e-9 and 1e-8)."""
    one = dict(k=2.0e4, c=300.0, m_unsprung=1.0, lift=0.6)
    half = {k: v / 2 if k != "lift" else v for k, v in one.items()}
    td = dict(t=0.1, sink_rate=3.3)
    kin = dict(v0=25.0, a=-30.0, h=1.0, driven=True)
    ts = np.linspace(0.0, 1.2, 121)
    a = solve_reference_sprung(
        SHIP, [DeckLoad("mass", 10.0, 0.5, gear=one, touchdown=td, **kin)], times=ts, t_end=1.2
    )
    b = solve_reference_sprung(
        SHIP, [DeckLoad("mass", 5.0, 0.5, gear=half, touchdown=td, **kin)] * 2, times=ts, t_end=1.2
    )
    scale = abs(a.z).max()
    assert_allclose(b.z, a.z, rtol=0, atol=TOL * scale)
    assert_allclose(b.theta, a.theta, rtol=0, atol=TOL * abs(a.theta).max())
    assert_allclose(b.P.sum(axis=0), a.P[0], rtol=0, atol=1e-8 * a.metrics["gear_force_max"][0])
    assert_allclose(b.s[0], a.s[0], rtol=0, atol=TOL * a.metrics["compression_max"][0])
    # each event of the one load happens to both halves, at the same time
    assert [e.kind for e in b.events] == [e.kind for e in a.events for _ in range(2)]
    t_one = [e.t for e in a.events for _ in range(2)]
    assert_allclose([e.t for e in b.events], t_one, rtol=0, atol=1e-9)
