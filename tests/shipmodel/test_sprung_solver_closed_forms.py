"""The production solver's sprung loads (:mod:`shipmodel.sprung`) against closed forms: the
oscillator on a rigid deck and the rigid moving mass as the limit of a stiff gear.

A hull with every coefficient of eq. (22) multiplied by 1e12 is a rigid deck (the gear moves it
by ``P / (1e12 c)``, 1e-11 of the compression). On it an undamped gear dropped at ``Vs`` is
``ms s'' + k s = W`` (``W = ms g0``, ``wg = sqrt(k / ms)``), ``s(0) = 0``, ``s'(0) = Vs``: its
force peaks at ``P_max = W + sqrt(W^2 + k ms Vs^2)``, ``(pi/2 + atan(W wg / (k Vs))) / wg``
after the touch-down, falls to zero at ``t_c = (pi + 2 atan(W wg / (k Vs))) / wg`` with
``s' = -Vs``; the sprung mass then flies ``t_f = 2 Vs / g0`` and lands again at ``Vs``: the
bounces repeat with the period ``t_c + t_f`` until the load passes the bow (docs/model.md,
"Sprung loads"). A damped gear follows ``ms s'' + c s' + k s = W`` until ``k s + c s' = 0``.

Tolerances: the solver's rtol 1e-8 of the scales (the weight for forces; the gear's period
for times), and 1e-7 for quantities carried across several events (each root's error shifts
what follows).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from numpy.testing import assert_allclose
from scipy.optimize import brentq

from shipmodel import COEFFICIENTS, LoadCases, SolverSettings, paper_ship, solve
from shipmodel.loads import DeckLoad

SHIP = paper_ship()
RIGID = replace(SHIP, **{k: getattr(SHIP, k) * 1e12 for k in COEFFICIENTS},
                displacement=SHIP.displacement * 1e12)  # fmt: skip
G0 = SHIP.g0
MS, K, VS, T_TD = 10.0, 2.0e4, 3.3, 0.05  # [slug], [lbf/ft], [ft/s], [s]
RTOL = 1e-8


def _solve(ship, loads_per_case, tau=None):
    return solve(LoadCases.from_cases(ship, loads_per_case), SolverSettings(rtol=RTOL), tau)


def test_an_undamped_gear_bounces_as_the_oscillator_and_the_ballistic_flight_say():
    """Peak force and its time, every lift-off (the count of bounces up to the departure) and
    the total time in the air, for a load rolling at 5 ft/s from x0 = 2 ft (it passes the bow
    at 3.49 s: 12 bounces)."""
    W, wg = MS * G0, math.sqrt(K / MS)
    ld = DeckLoad("mass", MS, 2.0, v0=5.0, gear=dict(k=K),
                  touchdown=dict(t=T_TD, sink_rate=VS))  # fmt: skip
    res = _solve(RIGID, [[ld]])
    lm = res.load_metrics
    phi = math.atan(W * wg / (K * VS))
    p_max = W + math.sqrt(W * W + K * MS * VS * VS)
    assert_allclose(lm["gear_force_max"][0, 0], p_max, rtol=RTOL)
    assert_allclose(lm["t_gear_force_max"][0, 0], T_TD + (math.pi / 2 + phi) / wg, rtol=0,
                    atol=RTOL * 2 * math.pi / wg)  # fmt: skip
    t_c, t_f = (math.pi + 2 * phi) / wg, 2 * VS / G0
    t_dep = T_TD + (SHIP.L - 2.0) / 5.0
    lift_offs = T_TD + t_c + (t_c + t_f) * np.arange(100)
    lift_offs = lift_offs[lift_offs < t_dep]
    flights = np.minimum(lift_offs + t_f, t_dep) - lift_offs
    assert lift_offs.size == 12 and lm["bounces"][0, 0] == lift_offs.size
    assert_allclose(lm["airborne_time"][0, 0], flights.sum(), rtol=0, atol=1e-7)
    assert_allclose(lm["compression_max"][0, 0], (p_max) / K, rtol=RTOL)


def test_a_damped_gear_is_the_damped_oscillator_until_its_wheel_lifts():
    """``s(t)`` and ``P = k s + c s'`` on the samples before the first lift-off against the
    damped oscillator's closed form (underdamped: zeta = 0.2; lift 0.5 makes it bounce), and
    the lift-off where ``k s + c s' = 0`` (brentq on the closed form): the wheel in the air
    on the samples after it."""
    c, lift = 0.2 * 2 * math.sqrt(K * MS), 0.5
    W = (1 - lift) * MS * G0
    wn, zeta = math.sqrt(K / MS), c / (2 * math.sqrt(K * MS))
    wd = wn * math.sqrt(1 - zeta * zeta)
    ld = DeckLoad("mass", MS, 2.0, v0=5.0, gear=dict(k=K, c=c, lift=lift),
                  touchdown=dict(t=T_TD, sink_rate=VS))  # fmt: skip
    tau = np.linspace(0.0, 0.05, 201)  # to 0.17 s: the first lift-off at 0.06 s
    res = _solve(RIGID, [[ld]], tau)
    t = res.series["t"][0] - T_TD

    def s_of(t):  # the particular W / k plus the free response from s = 0, s' = Vs
        a = -W / K
        b = (VS + zeta * wn * a) / wd
        e = np.exp(-zeta * wn * t)
        s = W / K + e * (a * np.cos(wd * t) + b * np.sin(wd * t))
        sd = e * ((-zeta * wn) * (a * np.cos(wd * t) + b * np.sin(wd * t))
                  + wd * (-a * np.sin(wd * t) + b * np.cos(wd * t)))  # fmt: skip
        return s, sd

    t_lo = brentq(lambda x: K * s_of(x)[0] + c * s_of(x)[1], 0.5 * math.pi / wd, 1.5 * math.pi / wd)
    before = (t >= 0) & (t < t_lo)
    s, sd = s_of(t[before])
    ls = res.load_series
    assert_allclose(ls["compression"][0, 0][before], s, rtol=0, atol=RTOL * W / K * 10)
    assert_allclose(ls["gear_force"][0, 0][before], K * s + c * sd, rtol=0, atol=RTOL * W * 10)
    assert ls["on_deck"][0, 0][before].all() and not ls["on_deck"][0, 0][t < 0].any()
    after = (t > t_lo) & (t < t_lo + 2e-3)  # in the air just after the closed form's lift-off
    assert after.any() and not ls["on_deck"][0, 0][after].any()
    assert res.load_metrics["bounces"][0, 0] >= 1


def _deviation(k):
    """The largest heave and pitch deviations [-] over the contact phase of the paper's load
    (20 ft/s from the stern) standing on a gear of stiffness ``k`` from the rigid mass's, on
    the solver's series (their static scales)."""
    tau = np.linspace(0.0, 1.0, 201)
    rigid, sprung = (_solve(SHIP, [[DeckLoad("mass", 10.0, 0.0, v0=20.0, gear=g)]], tau)
                     for g in (None, dict(k=k)))  # fmt: skip
    z_st, th_st = rigid.metrics["z_st"][0], rigid.metrics["theta_st"][0]
    dz = np.nanmax(np.abs(sprung.series["z"][0] - rigid.series["z"][0])) / z_st
    dth = np.nanmax(np.abs(sprung.series["theta"][0] - rigid.series["theta"][0])) / th_st
    return dz, dth


def test_a_stiff_gear_tends_to_the_rigid_mass_as_one_over_k():
    """Quadrupling ``k`` divides the deviations by 4 (the quasi-static compression ``s ~ f /
    k`` makes the hull see ``ms s'' = O(1/k)``; the start's ringing is ``O(k^-1/2)`` in the
    force but ``O(1/k)`` in the motion): within 5 %, as the reference measured it (3.98 to
    4.05, tests/shipmodel/test_sprung_stiff_gear_limit.py)."""
    (z1, th1), (z4, th4) = _deviation(1e5), _deviation(4e5)
    assert 1e-7 < z4 < 1e-3 and 1e-7 < th4 < 1e-3
    assert_allclose([z1 / z4, th1 / th4], 4.0, rtol=0.05)
