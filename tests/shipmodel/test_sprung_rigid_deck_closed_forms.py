"""Sprung loads on a deck that does not move, against the closed forms of the oscillator.

A hull with every coefficient of eq. (22) multiplied by 1e12 is a rigid deck: the gear's force
moves it by ``P / (1e12 c)``, 1e-11 of the gear's own compression for the stiffest gear here
(``k / (1e12 c) = 8e-12``). On it a gear dropped at ``Vs`` is the textbook oscillator
``ms s'' + c s' + k s = W`` (``W = (1 - lift) ms g0``), ``s(0) = 0``, ``s'(0) = Vs``, until its
wheel's contact force ``k s + c s' + mu g0`` falls to zero; then the sprung mass flies under
``(1 - lift) g0`` while a massless wheel relaxes (``s = s0 exp(-k t / c)``), and it lands
again where the wheel meets the deck (docs/model.md, "Sprung loads"). Every expected value
below comes from those formulas (brentq for their roots), none from the solver.

Tolerances: the reference runs at rtol 1e-12; with the deck's compliance (1e-11) its values
are within ~1e-11 of the formulas; they are held to 1e-9 (forces and lengths relative, times
relative to the gear's period).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import brentq

from shipmodel import COEFFICIENTS, paper_ship
from shipmodel.loads import DeckLoad
from shipmodel.reference_sprung import solve_reference_sprung

SHIP = paper_ship()
RIGID = replace(
    SHIP,
    **{k: getattr(SHIP, k) * 1e12 for k in COEFFICIENTS},
    displacement=SHIP.displacement * 1e12,
)
G0 = SHIP.g0
RTOL = 1e-12
TOL = 1e-9
MS, K, VS, T_TD = 10.0, 2.0e4, 3.3, 0.05  # sprung mass [slug], gear [lbf/ft], [ft/s], [s]
WG = math.sqrt(K / MS)


def oscillator(t, s0, v0, W, k, c, ms):
    """Compression [ft] and its rate [ft/s] of ``ms s'' + c s' + k s = W`` from ``(s0, v0)``
    (underdamped)."""
    wg = math.sqrt(k / ms)
    zeta = c / (2 * math.sqrt(k * ms))
    wd = wg * math.sqrt(1 - zeta**2)
    A = s0 - W / k
    B = (v0 + zeta * wg * A) / wd
    e = np.exp(-zeta * wg * t)
    cs, sn = np.cos(wd * t), np.sin(wd * t)
    s = W / k + e * (A * cs + B * sn)
    sd = e * (-zeta * wg * (A * cs + B * sn) + wd * (B * cs - A * sn))
    return s, sd


def first_root(f, t_lo, t_hi, n=20001):
    """The first sign change of ``f`` after ``t_lo``, located by brentq."""
    ts = np.linspace(t_lo, t_hi, n)
    v = np.array([f(x) for x in ts])
    k = int(np.nonzero(np.sign(v[1:]) != np.sign(v[:-1]))[0][0])
    return brentq(f, ts[k], ts[k + 1], xtol=1e-15, rtol=1e-15)


def landing(c=0.0, lift=0.0, mu=0.0, v0=2.0):
    """A gear touching down at ``T_TD`` 5 ft from the stern, rolling forward at ``v0``."""
    gear = dict(k=K, c=c, m_unsprung=mu, lift=lift)
    return DeckLoad("mass", MS + mu, 5.0, v0=v0, gear=gear, touchdown=dict(t=T_TD, sink_rate=VS))


def times_of(res, kind):
    return [e.t for e in res.events if e.kind == kind]


def test_undamped_drop_peaks_bounces_and_flies_as_the_closed_form():
    """Undamped: ``P_max = W + sqrt(W^2 + k ms Vs^2)`` at ``t = (pi/2 + atan(W wg / (k Vs)))
    / wg`` (docs/model.md); the gear unloads at ``t_c = (pi + 2 atan(W wg / (k Vs))) / wg`` with
    ``s' = -Vs``, flies ``t_f = 2 Vs / ((1 - lift) g0)`` and lands at ``Vs`` again: two
    bounces in ``2 (t_c + t_f)``."""
    lift = 0.5
    W = (1 - lift) * MS * G0
    alpha = math.atan(W * WG / (K * VS))
    t_c, t_f = (math.pi + 2 * alpha) / WG, 2 * VS / ((1 - lift) * G0)
    t_end = T_TD + 2 * (t_c + t_f) + 0.5 * t_c
    res = solve_reference_sprung(RIGID, [landing(lift=lift)], t_end=t_end, rtol=RTOL, samples=11)
    met = res.metrics
    assert_allclose(met["gear_force_max"][0], W + math.sqrt(W**2 + K * MS * VS**2), rtol=TOL)
    assert_allclose(
        met["t_gear_force_max"][0], T_TD + (math.pi / 2 + alpha) / WG, rtol=0, atol=TOL / WG
    )
    assert_allclose(
        met["compression_max"][0], W / K + math.sqrt((W / K) ** 2 + MS * VS**2 / K), rtol=TOL
    )
    lo, rc = times_of(res, "liftoff"), times_of(res, "recontact")
    assert len(lo) == 2 and len(rc) == 2 and met["bounces"][0] == 2
    expected_lo = [T_TD + t_c, T_TD + 2 * t_c + t_f]
    expected_rc = [T_TD + t_c + t_f, T_TD + 2 * (t_c + t_f)]
    assert_allclose(lo, expected_lo, rtol=0, atol=TOL / WG)
    assert_allclose(rc, expected_rc, rtol=0, atol=TOL / WG)
    sinks = [e.sink_rate for e in res.events if e.kind == "recontact"]
    assert_allclose(sinks, [VS, VS], rtol=TOL)
    assert_allclose(met["airborne_time"][0], 2 * t_f, rtol=0, atol=TOL / WG)
    # the force through the first contact, sample by sample
    ts = T_TD + np.linspace(0.0, t_c, 201)[:-1]
    s, _ = oscillator(ts - T_TD, 0.0, VS, W, K, 0.0, MS)
    assert_allclose(res.at(ts)["P"][0], K * s, rtol=0, atol=TOL * met["gear_force_max"][0])


def test_damped_drop_and_bounce_follow_the_damped_oscillator_and_the_ballistic_flight():
    """Damped (``zeta = 0.1``, most of the weight lifted): the force jumps to ``c Vs`` at the
    touch-down and follows the damped oscillator; the wheel leaves where ``k s + c s' = 0``;
    the sprung mass flies ``h = s0 + v0 t + (1 - lift) g0 t^2 / 2`` above the deck while the
    massless wheel relaxes to ``s0 exp(-k t / c)``; they meet the deck where ``h`` equals the
    wheel's compression, at the sink rate ``h'``; the second contact starts from there."""
    lift, zeta = 0.8, 0.1
    c = 2 * zeta * math.sqrt(K * MS)
    W, g_eff = (1 - lift) * MS * G0, (1 - lift) * G0

    def contact_end(s0, v0):
        def p(t):
            s, sd = oscillator(t, s0, v0, W, K, c, MS)
            return K * s + c * sd

        t_lo = first_root(p, 1e-6 / WG, 4 * math.pi / WG)
        return t_lo, oscillator(t_lo, s0, v0, W, K, c, MS)

    t1, (s0, v0) = contact_end(0.0, VS)

    def gap(t):  # the wheel's height above the deck over the sprung mass's
        return s0 * math.exp(-K * t / c) - (s0 + v0 * t + 0.5 * g_eff * t**2)

    t_f = first_root(gap, 1e-4 * c / K, -2 * v0 / g_eff + 1.0)
    s_rc, v_rc = s0 * math.exp(-K * t_f / c), v0 + g_eff * t_f
    t2, _ = contact_end(s_rc, v_rc)
    t_end = T_TD + t1 + t_f + t2 + 0.01
    res = solve_reference_sprung(RIGID, [landing(c=c, lift=lift)], t_end=t_end, rtol=RTOL)
    assert_allclose(res.at(T_TD)["P"][0], c * VS, rtol=TOL)  # the damper's jump
    assert_allclose(times_of(res, "liftoff"), [T_TD + t1, T_TD + t1 + t_f + t2], atol=TOL / WG)
    assert_allclose(times_of(res, "recontact"), [T_TD + t1 + t_f], rtol=0, atol=TOL / WG)
    (rc,) = [e for e in res.events if e.kind == "recontact"]
    assert_allclose(rc.sink_rate, v_rc, rtol=TOL)
    ts = T_TD + np.linspace(0.0, t1, 201)[:-1]
    s, sd = oscillator(ts - T_TD, 0.0, VS, W, K, c, MS)
    scale = K * VS / WG
    assert_allclose(res.at(ts)["P"][0], K * s + c * sd, rtol=0, atol=TOL * scale)
    ts = T_TD + t1 + np.linspace(0.0, t_f, 101)[1:-1]  # in the air: the wheel's compression
    assert_allclose(res.at(ts)["s"][0], s0 * np.exp(-K * (ts - T_TD - t1) / c), atol=TOL * s0)
    assert res.metrics["bounces"][0] == 2
    assert_allclose(res.metrics["airborne_time"][0], t_f + 0.01, rtol=0, atol=TOL / WG)


def test_an_unsprung_mass_strikes_the_rigid_deck_and_leaves_when_the_gear_pulls_it_up():
    """With a wheel of mass ``mu`` the rigid deck absorbs its impact, ``J = mu Vs`` (the
    deck's apparent mass is 1e12 times larger), the sprung mass is the same oscillator, the
    wheel presses on the deck with ``N = P + mu g0`` and leaves where that reaches zero, the
    gear then in tension."""
    lift, zeta, mu = 0.8, 0.1, 0.5
    c = 2 * zeta * math.sqrt(K * MS)
    W = (1 - lift) * MS * G0

    def n(t):
        s, sd = oscillator(t, 0.0, VS, W, K, c, MS)
        return K * s + c * sd + mu * G0

    t1 = first_root(n, 1e-6 / WG, 4 * math.pi / WG)
    res = solve_reference_sprung(RIGID, [landing(c=c, lift=lift, mu=mu)], t_end=T_TD + t1 + 0.01)
    td = res.events[0]
    assert td.kind == "touchdown"
    assert_allclose(td.impulse, mu * VS, rtol=TOL)
    assert_allclose(td.sink_rate, VS, rtol=TOL)
    assert_allclose(times_of(res, "liftoff")[0], T_TD + t1, rtol=0, atol=TOL / WG)
    ts = T_TD + np.linspace(0.0, t1, 101)[:-1]
    s, sd = oscillator(ts - T_TD, 0.0, VS, W, K, c, MS)
    d = res.at(ts)
    assert_allclose(d["N"][0], K * s + c * sd + mu * G0, rtol=0, atol=TOL * K * VS / WG)


@pytest.mark.parametrize("lift", [0.0, 1.0])
def test_a_gear_touching_down_without_sink_rate_settles_to_its_static_compression(lift):
    """``Vs = 0``, damped: ``s -> W / k`` (the oscillator's rest point; with ``lift = 1``
    nothing happens at all)."""
    c = 2 * 0.5 * math.sqrt(K * MS)
    ld = DeckLoad("mass", MS, 5.0, gear=dict(k=K, c=c, lift=lift), touchdown=dict(t=T_TD))
    res = solve_reference_sprung(RIGID, [ld], t_end=T_TD + 2.0, rtol=RTOL, times=[T_TD + 2.0])
    W = (1 - lift) * MS * G0
    assert_allclose(res.s[0, -1], W / K, rtol=0, atol=TOL * MS * G0 / K)
    assert res.metrics["bounces"][0] == 0
