"""The energy of hull, water and loads balances the losses and the drive's work over landings
with bounces (docs/model.md, "Sprung loads": the energy balance).

The paper's hull is symmetric (``d = D``, ``g = G``), so its energy is
``1/2 q'^T M0 q' + 1/2 q^T K q``. Each load adds its kinetic energy, the gear's
``1/2 k s^2`` and its weight's potential (``-m g0`` times its depth). The balance, derived
from the equations of motion by hand (not from the code),

    dE/dt = - q'^T Cd0 q' - sum c s'^2 - sum lift ms g0 w'
            + sum(on deck) [N u' theta - u'' theta (ms w' + mu y')]   (rigid: m y')
            + sum(driven, on deck or in the air) m h u'' theta',

is integrated here by Gauss-Legendre quadrature on the dense solution (eight nodes on every
step of the integrator, finer where a massless wheel relaxes) and compared with the change of
``E`` between events; at a re-contact of a massless wheel ``E`` is continuous, at the impact
of an unsprung mass ``mu`` it drops by ``J v_rel / 2`` and gains the drive's impulsive work
``J u' theta`` (``J = v_rel / (1/mu + b^T M0^-1 b)``, ``b = [1, Lt]``).

Tolerance: the reference runs at rtol 1e-11; the balance closed to 1e-10 of the landing's
energy ``ms Vs^2 / 2`` in every stretch when this was written; held to 1e-8.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.polynomial.legendre import leggauss
from numpy.testing import assert_allclose

from shipmodel import paper_ship
from shipmodel.loads import DeckLoad, kinematics
from shipmodel.reference_sprung import AIR, DECK, solve_reference_sprung

SHIP = paper_ship()
G0 = SHIP.g0
VS = 3.3
E_SCALE = 0.5 * 10.0 * VS**2  # the landing's kinetic energy of sinking [ft lbf]
TOL = 1e-8 * E_SCALE


def landing(mu):
    """An arrested landing that bounces: 10 slug, 25 ft/s braked at 30 ft/s^2, lightly damped,
    most of its weight lifted."""
    gear = dict(k=2.0e4, c=60.0, m_unsprung=mu, lift=0.7)
    return DeckLoad(
        "mass", 10.0, 0.5, v0=25.0, a=-30.0, h=1.0, driven=True, gear=gear,
        touchdown=dict(t=0.1, sink_rate=VS),
    )  # fmt: skip


def energy_and_power(loads, d, t):
    """``E`` [ft lbf] and ``dE/dt`` [ft lbf/s] of the balance above at the times ``t``."""
    z, th, zd, thd = d["y"][:4]
    s_ = SHIP
    E = 0.5 * (s_.a * zd**2 - (s_.d + s_.D) * zd * thd + s_.A * thd**2)
    E = E + 0.5 * (s_.c * z**2 - (s_.g + s_.G) * z * th + s_.C * th**2)
    power = -(s_.b * zd**2 - (s_.e + s_.E) * zd * thd + s_.B * thd**2)
    for i, ld in enumerate(loads):
        on, air = d["mode"][i] == DECK, d["mode"][i] == AIR
        u, ud, udd = kinematics(ld, t)
        lt = s_.Lg - u
        y, yd = z + lt * th, zd + lt * thd - ud * th
        if ld.driven:
            power = power + np.where(on | air, ld.m * ld.h * udd * thd, 0.0)
        if ld.gear is None:
            E = E + np.where(on, 0.5 * ld.m * yd**2 - ld.m * G0 * y, 0.0)
            power = power + np.where(on, d["N"][i] * ud * th - udd * th * ld.m * yd, 0.0)
            continue
        gear = ld.gear
        mu, ms = gear.m_unsprung, ld.m - gear.m_unsprung
        w, wd, s, sd = d["w"][i], d["wd"][i], d["s"][i], d["sd"][i]
        r, rd = np.where(on, y, w - s), np.where(on, yd, wd - sd)  # the wheel
        e_load = 0.5 * ms * wd**2 - ms * G0 * w + 0.5 * gear.k * s**2
        e_load = e_load + 0.5 * mu * rd**2 - mu * G0 * r
        p_load = -gear.c * sd**2 - gear.lift * ms * G0 * wd
        p_load = p_load + np.where(on, d["N"][i] * ud * th - udd * th * (ms * wd + mu * yd), 0.0)
        E = E + np.where(on | air, e_load, 0.0)
        power = power + np.where(on | air, np.nan_to_num(p_load), 0.0)
    return E, power


def stretches(res, loads):
    """Per stretch of the solution: its start, end, the change of ``E`` and the integral of
    ``dE/dt``; and per boundary, the jump of ``E``."""
    x, wq = leggauss(8)
    fine = min([ld.gear.c / ld.gear.k for ld in loads if ld.gear and ld.gear.c] + [np.inf]) / 4
    out, jumps, e_prev = [], {}, None
    for p in res.pieces:
        if p.t1 <= p.t0:
            continue
        (e0,), _ = energy_and_power(loads, res.at(p.t0), p.t0)
        (e1,), _ = energy_and_power(loads, res.at(p.t1, before=True), p.t1)
        if e_prev is not None:
            jumps[p.t0] = e0 - e_prev
        e_prev = e1
        steps = np.clip(p.sol.ts, p.t0, p.t1)
        pairs = zip(steps[:-1], steps[1:], strict=True)
        cuts = [np.linspace(a, b, 2 + int((b - a) / fine)) for a, b in pairs]
        ts = np.unique(np.concatenate(cuts))
        a, b = ts[:-1], ts[1:]
        nodes = (0.5 * (b - a)[:, None] * (x + 1) + a[:, None]).ravel()
        weights = (0.5 * (b - a)[:, None] * wq).ravel()
        _, power = energy_and_power(loads, res.at(nodes), nodes)
        out.append((p.t0, p.t1, e1 - e0, float(power @ weights)))
    return out, jumps


def test_a_bouncing_landing_among_other_loads_balances_its_energy():
    """A massless-wheel landing that bounces seven times, beside a geared vehicle rolling aft
    on a wheel of 1 slug and a parked rigid mass."""
    loads = [
        landing(0.0),
        DeckLoad("mass", 8.0, 15.0, v0=-6.0, gear=dict(k=5.0e3, c=40.0, m_unsprung=1.0)),
        DeckLoad("mass", 5.0, 12.0),
    ]
    res = solve_reference_sprung(SHIP, loads, t_end=2.4, samples=3)
    assert res.metrics["bounces"][0] >= 5
    parts, jumps = stretches(res, loads)
    for t0, t1, de, integral in parts:
        assert_allclose(de, integral, rtol=0, atol=TOL, err_msg=f"stretch {t0} to {t1} s")
    for e in res.events:
        if e.kind in ("liftoff", "recontact"):
            assert_allclose(jumps[e.t], 0.0, atol=TOL)


def test_the_unsprung_masss_impacts_lose_what_the_plastic_impact_formula_says():
    """A landing on a wheel of 1 slug, alone on the deck: its re-contacts are plastic impacts,
    and ``E`` jumps by ``- J v_rel / 2 + J u' theta`` at each."""
    loads = [landing(1.0)]
    res = solve_reference_sprung(SHIP, loads, t_end=1.5, samples=3)
    parts, jumps = stretches(res, loads)
    for t0, t1, de, integral in parts:
        assert_allclose(de, integral, rtol=0, atol=TOL, err_msg=f"stretch {t0} to {t1} s")
    M0 = np.array([[SHIP.a, -SHIP.d], [-SHIP.D, SHIP.A]])
    impacts = [e for e in res.events if e.kind == "recontact"]
    assert len(impacts) >= 4
    for e in impacts:
        u, ud, _ = kinematics(loads[0], e.t)
        b = np.array([1.0, SHIP.Lg - float(u)])
        v_rel = e.impulse * (1.0 + b @ np.linalg.solve(M0, b))
        theta = res.at(e.t)["y"][1, 0]
        expected = -0.5 * e.impulse * v_rel + e.impulse * float(ud) * theta
        assert_allclose(jumps[e.t], expected, rtol=0, atol=TOL)
        assert expected < 0


@pytest.mark.slow
def test_impacts_among_carried_masses_lose_what_the_plastic_impact_formula_says():
    """Two landings on wheels of 1 and 0.5 slug, 0.15 s apart, beside a geared vehicle (wheel
    of 1 slug) and a parked rigid mass: at a re-contact of wheel ``i`` the masses riding on
    the deck take part in the impact, ``M = M0 + sum_k m_k b_k b_k^T``, and ``E`` jumps by
    ``- J v_rel / 2 + J u_i' theta - sum_k m_k u_k' theta (b_k^T M^-1 b_i) J`` (the drive's
    impulsive work on each carried mass); the sprung masses keep their speeds."""
    second = landing(0.5)
    second = DeckLoad(
        "mass", 8.0, 1.5, v0=22.0, a=-25.0, h=1.0, driven=True, gear=second.gear,
        touchdown=dict(t=0.25, sink_rate=2.5),
    )  # fmt: skip
    vehicle = DeckLoad("mass", 8.0, 15.0, v0=-6.0, gear=dict(k=5.0e3, c=40.0, m_unsprung=1.0))
    loads = [landing(1.0), second, vehicle, DeckLoad("mass", 5.0, 12.0)]
    res = solve_reference_sprung(SHIP, loads, t_end=1.2, samples=3)
    parts, jumps = stretches(res, loads)
    for t0, t1, de, integral in parts:
        assert_allclose(de, integral, rtol=0, atol=TOL, err_msg=f"stretch {t0} to {t1} s")
    impacts = [e for e in res.events if e.kind == "recontact" and e.impulse > 0]
    assert {e.load for e in impacts} == {0, 1}
    for e in impacts:
        before = res.at(e.t, before=True)
        theta = before["y"][1, 0]
        M = np.array([[SHIP.a, -SHIP.d], [-SHIP.D, SHIP.A]])
        carried = []
        for k, ld in enumerate(loads):
            if before["mode"][k, 0] != DECK:
                continue
            m_k = ld.m if ld.gear is None else ld.gear.m_unsprung
            u, ud, _ = kinematics(ld, e.t)
            b_k = np.array([1.0, SHIP.Lg - float(u)])
            M = M + m_k * np.outer(b_k, b_k)
            carried.append((m_k, float(ud), b_k))
        u, ud, _ = kinematics(loads[e.load], e.t)
        b = np.array([1.0, SHIP.Lg - float(u)])
        mb = np.linalg.solve(M, b)
        v_rel = e.impulse * (1.0 / loads[e.load].gear.m_unsprung + b @ mb)
        expected = -0.5 * e.impulse * v_rel + e.impulse * float(ud) * theta
        expected -= sum(m_k * ud_k * theta * (b_k @ mb) * e.impulse for m_k, ud_k, b_k in carried)
        assert_allclose(jumps[e.t], expected, rtol=0, atol=TOL)
