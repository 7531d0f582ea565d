"""The three references of the Cummins equation against each other, against today's constant
model in its limits, and against the energy of a free decay.

Oracles:
- a kernel chosen as an exact state-space model (three resonators, closed forms in
  ``test_radiation_closed_forms``): (a) the augmented state by ``solve_ivp``, (b) the frequency
  domain with the closed-form ``Ah(w)``, ``Bh(w)`` (no realisation) and (c) the direct
  convolution of the closed-form ``Kr(t)`` must agree on moving forces (a, b, c; one and two
  loads) and moving masses (a, c) to their tolerances;
- today's constant-coefficient references (``solve_reference``, ``solve_reference_loads``) as a
  limit: the kernel ``Kr = lambda B0 exp(-lambda t)`` with ``Mb + Ah_inf = M0 + B0 / lambda``
  is the constant model ``M0 q'' + B0 q' + K q = F`` up to ``O((w / lambda)^2)``, loss of
  contact and several loads included;
- the static equilibrium and the quasi-static response ``K^-1 F(t)`` of a very slow load;
- the energy of a free decay: with a relaxation kernel (real poles, positive semi-definite
  residues) the mechanical energy plus the water's stored energy never rises and balances the
  dissipation; with the fitted strip-theory kernel the work done on the water is never
  negative (passivity) and the energy's envelope decays.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import integrate

from shipmodel import (
    MovingLoad,
    ParameterError,
    paper_ship,
    solve_reference,
    static_equilibrium,
)
from shipmodel.loads import DeckLoad, Gear, Touchdown, solve_reference_loads
from shipmodel.radiation import (
    COLUMNS,
    RadiationModel,
    Realisation,
    radiation_data_from_table,
    radiation_model,
)
from shipmodel.reference_cummins import (
    cummins_metrics,
    moving_force_frequency_domain,
    solve_convolution_reference,
    solve_reference_cummins,
)
from shipmodel.strip import Hull, strip_coefficients

from .test_radiation_closed_forms import (
    AH_INF,
    MB,
    exact_added_mass,
    exact_damping,
    exact_kernel,
    exact_realisation,
)

SHIP = paper_ship()
EXACT = RadiationModel(Ah_inf=AH_INF, Mb=MB, realisation=exact_realisation())
STORED = Path(__file__).parents[1] / "oracle" / "radiation_table1.npz"


@pytest.fixture(scope="module")
def table1():
    """The stored strip table of the Table 1 hull, its fitted model, and the hull's constant
    model at one given frequency (3.67 rad/s, near its natural frequencies; one strip solve):
    its stiffness, L, Lg, g0 are those of the Cummins model too."""
    with np.load(STORED) as z:
        stored = {k: z[k] for k in z.files}
    data = radiation_data_from_table(
        {k: stored[k] for k in COLUMNS},
        body_mass=float(stored["body_mass"]),
        body_inertia=float(stored["body_inertia"]),
        source="table1",
    )
    return data, radiation_model(data), strip_coefficients(Hull.table1(), 3.67).ship


def rel(a, b):
    """Worst error per column relative to the column's largest magnitude of ``b``."""
    a, b = np.asarray(a), np.asarray(b)
    return np.max(np.abs(a - b), axis=0) / np.max(np.abs(b), axis=0)


def exact_inertia(w):
    return MB + exact_added_mass(np.atleast_1d(w))


def exact_bh(w):
    return exact_damping(np.atleast_1d(w))


# ------------------------------------------------------------------------------------------
# (a), (b), (c) on an exact kernel
# ------------------------------------------------------------------------------------------


def test_moving_force_a_b_c_agree_on_an_exact_kernel():
    # (a) DOP853 at rtol 1e-11; (b) quadrature to 500 rad/s (125 w_n) with the closed-form
    # leading tail (the next term is ~ (w_n / 500)^4 ~ 1e-8); (c) Newmark and trapezoid, 300
    # steps over the contact phase and 600, Richardson-extrapolated (measured ~1e-8). 1e-6 of
    # the largest excursion; (b) at every tenth step of (c).
    load = MovingLoad("force", 10.0, 0.0, 20.0)
    conv = solve_convolution_reference(SHIP, None, load, steps=300, kernel=exact_kernel,
                                       M_inf=EXACT.M_inf, free_periods=1.0)  # fmt: skip
    t = conv.t[::10]
    ra = solve_reference_cummins(SHIP, EXACT, load, times=t, t_end=conv.t[-1])
    qa = np.c_[ra.z, ra.theta]
    qb, qdb = moving_force_frequency_domain(SHIP, exact_inertia, exact_bh, EXACT.M_inf, load,
                                            t, omega_max=500.0)  # fmt: skip
    assert np.all(rel(qa, qb) < 1e-6) and np.all(rel(np.c_[ra.zdot, ra.thetadot], qdb) < 1e-6)
    assert np.all(rel(conv.q[::10], qb) < 1e-6)
    # the static start and the end of the free decay are the constant model's statics
    assert_allclose(qb[0], static_equilibrium(SHIP, 10.0, 0.0), rtol=1e-12)


def test_moving_mass_a_and_c_agree_on_an_exact_kernel():
    # as above; the contact force (eq. 17) too, relative to the weight m g0.
    load = MovingLoad("mass", 10.0, 0.0, 20.0)
    conv = solve_convolution_reference(SHIP, None, load, steps=300, kernel=exact_kernel,
                                       M_inf=EXACT.M_inf, free_periods=1.0)  # fmt: skip
    ra = solve_reference_cummins(SHIP, EXACT, load, times=conv.t, t_end=conv.t[-1])
    assert np.all(rel(np.c_[ra.z, ra.theta], conv.q) < 1e-6)
    assert np.max(np.abs(ra.P[0] - conv.P)) < 1e-6 * load.m * SHIP.g0


def test_several_moving_forces_a_and_b_agree():
    # (b) superposes the forces' ramps and steps: one from the stern forward, one from near
    # the bow aft (it leaves over the stern), at different speeds.
    loads = [DeckLoad("force", 10.0, 0.0, v0=20.0), DeckLoad("force", 6.0, 15.0, v0=-12.0)]
    t = np.linspace(0.0, 4.0, 161)
    ra = solve_reference_cummins(SHIP, EXACT, loads, times=t, t_end=4.0)
    qb, _ = moving_force_frequency_domain(SHIP, exact_inertia, exact_bh, EXACT.M_inf, loads, t,
                                          omega_max=500.0)  # fmt: skip
    assert np.all(rel(np.c_[ra.z, ra.theta], qb) < 1e-6)


@pytest.mark.parametrize("tol, bound, rtol", [(1e-6, 1e-8, 1e-10), (0.02, 1e-2, 1e-8)])
def test_round_trip_responses_of_the_fitted_kernel_are_the_chosen_model_s(tol, bound, rtol):
    # Oracle: (a) with the chosen exact realisation. Its closed-form Ah, Bh tabulated on 50
    # frequencies and fitted: at tol 1e-6 the fit is the chosen model (6 states; responses
    # measured 5e-11 apart); at the default 2 % it is another model (measured 10 states,
    # responses 6e-4 apart, force and mass alike), within 1e-2 of the excursion. A moving
    # mass (the force is the a-b-c test's), its contact force against m g0.
    from .test_radiation_closed_forms import exact_data

    w = np.geomspace(0.2, 60.0, 50)
    fit = radiation_model(exact_data(w), tol_damping=tol, tol_added_mass=tol)
    t = np.linspace(0.0, 3.0, 61)
    load = MovingLoad("mass", 10.0, 0.0, 20.0)
    a = solve_reference_cummins(SHIP, EXACT, load, times=t, t_end=3.0, rtol=rtol)
    b = solve_reference_cummins(SHIP, fit, load, times=t, t_end=3.0, rtol=rtol)
    assert np.all(rel(np.c_[b.z, b.theta], np.c_[a.z, a.theta]) < bound)
    assert np.max(np.abs(b.P - a.P)) < bound * load.m * SHIP.g0


# ------------------------------------------------------------------------------------------
# The constant model as the limit of a fast kernel
# ------------------------------------------------------------------------------------------

LAMBDA = 400.0  # [1/s], 100 times the paper ship's pitch frequency (~4 rad/s)


def fast_kernel_model(ship, lam=LAMBDA):
    """``Kr = lam B0 exp(-lam t)``, ``M_inf = M0 + B0 / lam``: the constant model to
    ``O((w / lam)^2)`` (``int_0^t Kr(t-s) q'(s) ds = B0 (q' - q''/lam + q'''/lam^2 ...)``)."""
    b0 = np.array([[ship.b, -ship.e], [-ship.E, ship.B]])
    m0 = np.array([[ship.a, -ship.d], [-ship.D, ship.A]])
    mb = np.diag([0.5 * ship.a, 0.5 * ship.A])
    real = Realisation(-lam * np.eye(2), np.eye(2), lam * b0)
    return RadiationModel(Ah_inf=m0 + b0 / lam - mb, Mb=mb, realisation=real)


@pytest.mark.parametrize(
    "load",
    [
        MovingLoad("mass", 10.0, 0.0, 20.0),  # the paper's case
        MovingLoad("mass", 0.3 * 164.4, 0.0, 3.0 * math.sqrt(19.2 * 32.2)),  # loses contact
    ],
    ids=["paper", "loses-contact"],
)
def test_a_fast_kernel_is_the_constant_model(load):
    # Oracle: solve_reference (DOP853). The neglected term is B0 q''' / lam^2, about
    # 2 zeta (w / lam)^2 ~ 2e-5 of the response; 2e-4 allowed on the peaks and on the instant
    # of separation (both solvers at rtol 1e-9, far below that).
    ref = solve_reference(SHIP, load, rtol=1e-9).metrics
    t1 = (SHIP.L - load.x0) / load.v0  # the contact phase only (the free decay is the a-b-c's)
    res = solve_reference_cummins(SHIP, fast_kernel_model(SHIP), load, samples=101, rtol=1e-9,
                                  t_end=1.05 * t1)  # fmt: skip
    met = cummins_metrics(res, SHIP, load)
    for key in ("z_max_norm", "theta_absmax_norm", "P_min_ratio", "P_max_ratio"):
        assert_allclose(met[key], ref[key], rtol=2e-4, atol=2e-4, err_msg=key)
    assert bool(met["separated"]) == bool(ref["separated"])
    if ref["separated"]:
        assert_allclose(res.t_sep[0] / t1, ref["tau_sep"], rtol=2e-4)


@pytest.mark.slow
def test_a_fast_kernel_with_several_loads_is_the_constant_model():
    # Oracle: solve_reference_loads: a catapult launch parked until 0.3 s and driven, and a
    # braking mass that parks on the deck (kinematic instants inside the run).
    loads = [
        DeckLoad("mass", 8.0, 2.0, t_start=0.3, a=40.0, h=1.0, driven=True),
        DeckLoad("mass", 5.0, 4.0, v0=14.0, a=-12.0),
    ]
    t = np.linspace(0.0, 2.0, 41)
    ref = solve_reference_loads(SHIP, loads, t_end=2.0, times=t, rtol=1e-9)
    res = solve_reference_cummins(SHIP, fast_kernel_model(SHIP), loads, t_end=2.0, times=t,
                                  rtol=1e-9)  # fmt: skip
    assert np.all(rel(np.c_[res.z, res.theta], np.c_[ref.z, ref.theta]) < 2e-4)
    assert np.max(np.abs(res.P - ref.P)) < 2e-4 * 8.0 * SHIP.g0
    assert res.separated == ref.separated


# ------------------------------------------------------------------------------------------
# Statics and the quasi-static limit
# ------------------------------------------------------------------------------------------


def test_static_equilibrium_is_the_constant_model_s():
    # Oracle: eqs. (20)-(21) (static_equilibrium): the same K, so the same start; at t = 0 the
    # accelerations vanish, so P(0) = m g0 (eq. 17) with the radiation states at rest.
    load = MovingLoad("mass", 10.0, 3.0, 20.0)
    res = solve_reference_cummins(SHIP, EXACT, load, samples=11)
    z_st, th_st = static_equilibrium(SHIP, 10.0, 3.0)
    assert_allclose([res.z_st, res.theta_st], [z_st, th_st], rtol=1e-14)
    assert_allclose([res.z[0], res.theta[0]], [z_st, th_st], rtol=1e-14)
    assert np.all(res.xr[:, 0] == 0.0)
    assert_allclose(res.force(0, 0.0), 10.0 * SHIP.g0, rtol=1e-12)


def test_a_very_slow_load_follows_the_quasi_static_response_with_either_model(table1):
    # Oracle: q(t) -> K^-1 F(t) as v0 -> 0 (the limit docs/model.md holds every model to), on
    # the Table 1 hull: the Cummins model with its fitted kernel and the constant model
    # (strip theory at 3.67 rad/s, the natural frequency). At v0 = 0.02 sqrt(L g0)
    # (t1 = 38 s) the lag is ~1e-3 of the static response; the transient of the abrupt start
    # (~8e-4 rad of pitch) decays with the hull's radiation damping (zeta ~ 0.1: by e^-4
    # after 30 % of the passage). From there on both models are within 5e-3 of K^-1 F(t),
    # and of each other.
    data, model, ship = table1
    v0 = 0.02 * math.sqrt(ship.L * ship.g0)
    load = MovingLoad("mass", 10.0, 0.0, v0)
    t1 = ship.L / v0
    t = np.linspace(0.3 * t1, 0.95 * t1, 14)
    res = solve_reference_cummins(ship, model, load, times=t, t_end=t1, rtol=1e-9)
    K = np.array([[ship.c, -ship.g], [-ship.G, ship.C]])
    lt = ship.Lg - v0 * t
    qs = np.linalg.solve(K, (10.0 * ship.g0 * np.stack([np.ones_like(lt), lt]))).T
    assert np.all(rel(np.c_[res.z, res.theta], qs) < 5e-3)
    const = solve_reference(ship, load, tau=t / t1, rtol=1e-9).series
    q_const = np.c_[const["z"], const["theta"]]
    assert np.all(rel(q_const, qs) < 5e-3)
    assert np.all(rel(np.c_[res.z, res.theta], q_const) < 5e-3)


# ------------------------------------------------------------------------------------------
# Free decay: energy
# ------------------------------------------------------------------------------------------


def _release(ship, model, t_end, samples):
    """A free decay from the static deflection of a 20 slug force removed at once: the force
    starts 1e-4 ft from the bow at 100 ft/s (it leaves after 1e-6 s)."""
    load = MovingLoad("force", 20.0, ship.L - 1e-4, 100.0)
    return solve_reference_cummins(ship, model, load, t_end=t_end, samples=samples)


def _mechanical_energy(res, m_inf, ship):
    q = np.stack([res.z, res.theta])
    qd = np.stack([res.zdot, res.thetadot])
    K = np.array([[ship.c, -ship.g], [-ship.G, ship.C]])
    return 0.5 * np.einsum("it,ij,jt->t", qd, m_inf, qd) + 0.5 * np.einsum("it,ij,jt->t", q, K, q)


def test_free_decay_with_a_relaxation_kernel_dissipates_monotonically():
    # Oracle: Kr = sum_k lam_k R_k exp(-lam_k t), R_k positive semi-definite: with the states
    # y_k' = -lam_k y_k + q', mu = sum lam_k R_k y_k, the water stores V = 1/2 sum lam_k
    # y_k^T R_k y_k and d(E + V)/dt = -sum lam_k^2 y_k^T R_k y_k <= 0. E + V never rises (to
    # 1e-9 of E(0), the solver's tolerance) and E + V + dissipated = E(0) to 1e-5 (the
    # trapezoid of the dissipation on 2 ms samples; measured 3e-7).
    lam = np.array([3.0, 11.0])
    r = [np.array([[60.0, 20.0], [20.0, 900.0]]), np.array([[15.0, -5.0], [-5.0, 400.0]])]
    ar = np.diag(np.repeat(-lam, 2))
    br = np.vstack([np.eye(2), np.eye(2)])
    cr = np.hstack([lam[0] * r[0], lam[1] * r[1]])
    model = RadiationModel(Ah_inf=AH_INF, Mb=MB, realisation=Realisation(ar, br, cr))
    res = _release(SHIP, model, 8.0, 4001)
    e = _mechanical_energy(res, model.M_inf, SHIP)
    y = [res.xr[0:2], res.xr[2:4]]
    v = sum(0.5 * lam[k] * np.einsum("it,ij,jt->t", y[k], r[k], y[k]) for k in range(2))
    rate = sum(lam[k] ** 2 * np.einsum("it,ij,jt->t", y[k], r[k], y[k]) for k in range(2))
    lost = integrate.cumulative_trapezoid(rate, res.t, initial=0.0)
    total = e + v
    assert np.all(np.diff(total) <= 1e-9 * total[0])
    assert total[-1] < 0.5 * total[0]  # measured 0.23 after 8 s
    assert np.max(np.abs(total + lost - total[0])) < 1e-5 * total[0]


def test_free_decay_with_the_fitted_strip_kernel_never_gives_energy_back(table1):
    # Oracle: passivity in the time domain: from rest (xr = 0) the work done on the water,
    # W(t) = int_0^t q'^T mu dt, is never negative for a passive kernel, so E(t) <= E(0); the
    # energy balance E + W = E(0) closes to 2e-5 (the trapezoid's error on 4001 samples over
    # 10 s, (w dt)^2 / 12 ~ 1e-5 at w ~ 4 rad/s); and the largest energy over each successive
    # natural period decreases.
    data, model, ship = table1
    res = _release(ship, model, 10.0, 4001)
    e = _mechanical_energy(res, model.M_inf, ship)
    power = res.zdot * res.mu[0] + res.thetadot * res.mu[1]
    work = integrate.cumulative_trapezoid(power, res.t, initial=0.0)
    assert work.min() >= -1e-9 * e[0]
    assert np.max(np.abs(e + work - e[0])) < 2e-5 * e[0]
    period = 2 * np.pi / math.sqrt(ship.c / model.M_inf[0, 0])
    n = int(res.t[-1] / period)
    peaks = [e[(res.t >= k * period) & (res.t < (k + 1) * period)].max() for k in range(n)]
    assert np.all(np.diff(peaks) < 0) and peaks[-1] < 0.1 * e[0]


# ------------------------------------------------------------------------------------------
# The strip-theory table: (a) with the fit, (b) and (c) with the table
# ------------------------------------------------------------------------------------------


@pytest.mark.slow
def test_table1_references_agree_within_the_fit_accuracy(table1):
    # (b) and (c) use the table only (no fit): they differ by the table's own consistency
    # (Ogilvie's relation, measured 4.5e-4 here: its low-frequency end); (a) uses the fitted
    # realisation, whose Bh and Ah are within 2 % (measured 4.6e-3 on the response). A moving
    # force (a, b, c) and a moving mass (a, c) at the paper's speed.
    data, model, ship = table1
    inertia, damping = data.interpolants()
    for kind in ("force", "mass"):
        load = MovingLoad(kind, 10.0, 0.0, 20.0)
        conv = solve_convolution_reference(ship, data, load, steps=200)
        t, q_c, p_c = conv.t[::8], conv.q[::8], conv.P[::8]
        ra = solve_reference_cummins(ship, model, load, times=t, t_end=conv.t[-1])
        assert np.all(rel(np.c_[ra.z, ra.theta], q_c) < 1e-2), kind
        if kind == "force":
            qb, _ = moving_force_frequency_domain(ship, inertia, damping, data.M_inf, load, t,
                                                  breaks=data.omega)  # fmt: skip
            assert np.all(rel(qb, q_c) < 1e-3)
            assert np.all(rel(np.c_[ra.z, ra.theta], qb) < 1e-2)
        else:
            assert np.max(np.abs(ra.P[0] - p_c)) < 1e-2 * load.m * ship.g0


def test_sprung_loads_are_refused_not_solved_as_rigid():
    # Oracle: the rule of the rigid-load solvers (shipmodel.loads.require_rigid): a load on a
    # gear needs its own states, which the augmented state here does not have.
    geared = [DeckLoad("mass", 10.0, 0.0, v0=20.0, gear=Gear(k=5.0e4))]
    with pytest.raises(ParameterError, match="gear"):
        solve_reference_cummins(SHIP, EXACT, geared)
    landing = [DeckLoad("force", 10.0, 0.0, v0=20.0, touchdown=Touchdown(t=0.2))]
    with pytest.raises(ParameterError, match="touchdown"):
        moving_force_frequency_domain(SHIP, exact_inertia, exact_bh, EXACT.M_inf, landing, [0.1])
