"""A sprung load standing on the deck is in the static equilibrium of a rigid mass of the same
weight (docs/model.md, "Sprung loads"): the hull carries ``Wh = ((1 - lift) ms + mu) g0``, the
gear is compressed by ``(1 - lift) ms g0 / k``, and nothing moves until something does.

Oracles: the paper's static equilibrium (eqs. 20-21 corrected,
:func:`shipmodel.static_equilibrium`) for the rigid mass ``Wh / g0``, superposition over the
loads (the statics are linear), and zero accelerations at ``t = 0``.
"""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_allclose

from shipmodel import paper_ship, static_equilibrium
from shipmodel.loads import DeckLoad
from shipmodel.reference_sprung import solve_reference_sprung, standing_weight, static_state

SHIP = paper_ship()
G0 = SHIP.g0
GEAR = dict(k=4.0e3, c=50.0, m_unsprung=2.0, lift=0.3)


def _weight(ld):
    ms, gear = ld.m - ld.gear.m_unsprung, ld.gear
    return ((1 - gear.lift) * ms + gear.m_unsprung) * G0


def test_a_parked_geared_load_stands_still_in_the_rigid_masss_equilibrium():
    """The state stays the equilibrium for 5 s, the gear force the lifted sprung weight, the
    wheel's the whole standing weight. The integrator (rtol 1e-11) drifts from a state of zero
    derivatives by its rounding, with steps at its stability limit since nothing moves: 8e-11
    of the heave, 2.5e-9 of the compression, measured; held to 1e-9 and 1e-8. The initial
    state within 1e-13 (the same numbers through other formulas)."""
    ld = DeckLoad("mass", 12.0, 6.0, gear=GEAR)
    wh = _weight(ld)
    assert_allclose(standing_weight(ld, G0), wh, rtol=1e-15)
    z_st, th_st = static_equilibrium(SHIP, wh / G0, 6.0)
    res = solve_reference_sprung(SHIP, [ld], t_end=5.0, samples=101)
    assert_allclose([res.z_st, res.theta_st], [z_st, th_st], rtol=1e-13)
    assert_allclose(res.z, z_st, rtol=1e-9)
    assert_allclose(res.theta, th_st, rtol=1e-9)
    ms = ld.m - GEAR["m_unsprung"]
    assert_allclose(res.s[0], (1 - GEAR["lift"]) * ms * G0 / GEAR["k"], rtol=1e-8)
    assert_allclose(res.P[0], (1 - GEAR["lift"]) * ms * G0, rtol=1e-8)
    assert_allclose(res.N[0], wh, rtol=1e-8)
    assert res.events == [] and res.metrics["bounces"][0] == 0


def test_moving_geared_loads_start_in_equilibrium_with_zero_accelerations():
    """Geared and rigid loads, moving and accelerating (not driven, so that nothing pushes at
    ``t = 0``): the initial state is the sum of each load's rigid equilibrium of its standing
    weight, and the hull's and every gear's accelerations vanish there. The sprung mass moves
    with the pitched deck, ``w' = -u'(0) theta_st``."""
    loads = [
        DeckLoad("mass", 12.0, 2.0, v0=15.0, a=4.0, gear=GEAR),
        DeckLoad("mass", 8.0, 14.0, v0=-6.0, gear=dict(k=9.0e3, c=10.0)),
        DeckLoad("mass", 5.0, 10.0, v0=3.0),
    ]
    q = sum(np.array(static_equilibrium(SHIP, standing_weight(ld, G0) / G0, ld.x0)) for ld in loads)
    q_st, ww = static_state(SHIP, loads)
    assert_allclose(q_st, q, rtol=1e-13)
    assert_allclose(ww[:2, 1], [-15.0 * q[1], 6.0 * q[1]], rtol=1e-13)
    res = solve_reference_sprung(SHIP, loads, t_end=0.1, samples=3)
    d = res.at(0.0)
    assert_allclose(d["qdd"][:, 0], 0.0, atol=1e-12 * G0 / SHIP.L)
    # the layout [z, theta, z', theta'] then [h, h', s, s'] per geared load: h'' = s''
    assert_allclose(d["dY"][[5, 9], 0], 0.0, atol=1e-12 * G0)
    assert_allclose(d["P"][:2, 0], [(1 - GEAR["lift"]) * 10.0 * G0, 8.0 * G0], rtol=1e-12)
