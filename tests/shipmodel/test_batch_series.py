"""The one-load solver's time series (``solve_batch(..., tau=...)``) against two independent
routes: the DOP853 reference at tight tolerance, and ``scipy.linalg.expm`` applied at every
sample of the phases with constant coefficients (the free vibration, the moving force).

The batch evaluates those phases in the modal form of the bare hull; ``expm`` (Pade with
scaling and squaring) shares nothing with it but the hull's matrices, which the tests build
here from the coefficients of eqs. (1)-(2).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from shipmodel import (
    DEFAULT_TAU,
    CaseArrays,
    MovingLoad,
    SolverSettings,
    paper_ship,
    solve_batch,
    solve_reference,
    static_equilibrium,
)
from shipmodel.model import natural_frequencies

SHIP = paper_ship()
V_REF = float(np.sqrt(SHIP.L * SHIP.g0))
STATE = ("z", "theta", "zdot", "thetadot")
# mass and force at slow, moderate and fast speeds; a heavy fast mass that loses contact
LOADS = [
    MovingLoad("mass", 10.0, 0.0, 0.3 * V_REF),
    MovingLoad("mass", 10.0, 4.0, 1.0 * V_REF),
    MovingLoad("mass", 0.3 * SHIP.a, 0.0, 3.0 * V_REF),
    MovingLoad("force", 10.0, 0.0, 0.3 * V_REF),
    MovingLoad("force", 10.0, 7.5, 1.0 * V_REF),
    MovingLoad("force", 25.0, 0.0, 3.0 * V_REF),
]


def _matrices():
    """``M0, C0, K`` of the bare hull (eqs. 1-2), from the ship's coefficients."""
    s = SHIP
    return (
        np.array([[s.a, -s.d], [-s.D, s.A]]),
        np.array([[s.b, -s.e], [-s.E, s.B]]),
        np.array([[s.c, -s.g], [-s.G, s.C]]),
    )


def _first_order():
    """``A0`` of ``y' = A0 y``, ``y = [z, theta, z', theta']``, and ``M0``, ``C0``, ``K``."""
    m0, c0, k = _matrices()
    a0 = np.zeros((4, 4))
    a0[:2, 2:] = np.eye(2)
    a0[2:, :2] = -np.linalg.solve(m0, k)
    a0[2:, 2:] = -np.linalg.solve(m0, c0)
    return a0, m0, c0, k


def _scales(load):
    """The states' scales: the static heave and pitch; the rates times the highest natural
    frequency."""
    z_st, th_st = static_equilibrium(SHIP, load.m, load.x0)
    w = float(natural_frequencies(SHIP)[1])
    return np.array([abs(z_st), abs(th_st), abs(z_st) * w, abs(th_st) * w])


@pytest.fixture(scope="module")
def batch():
    cases = CaseArrays.from_cases(SHIP, LOADS)
    return solve_batch(cases, SolverSettings(rtol=1e-11), tau=DEFAULT_TAU)


@pytest.mark.parametrize("i", range(len(LOADS)))
def test_the_series_match_the_reference_solver(batch, i):
    """Every state and the contact force against DOP853 at rtol 1e-13, within 1e-10 of their
    scales: the batch's own target is rtol 1e-11 (the moving mass's contact phase is septic
    Hermite between samples of that accuracy; its end state starts the free vibration) and
    the reference's error is below it (measured: 6.5e-12 at most, on the force at
    ``sqrt(L g0)``)."""
    load = LOADS[i]
    ref = solve_reference(SHIP, load, tau=DEFAULT_TAU, rtol=1e-13).series
    for name, scale in zip(STATE, _scales(load), strict=True):
        np.testing.assert_allclose(
            batch.series[name][i], ref[name], rtol=0, atol=1e-10 * scale, err_msg=name
        )
    weight = load.m * SHIP.g0
    np.testing.assert_allclose(batch.series["P"][i], ref["P"], rtol=0, atol=1e-10 * weight)
    np.testing.assert_array_equal(batch.series["phase"][i], ref["phase"])


@pytest.mark.parametrize("i", range(len(LOADS)))
def test_the_free_vibration_is_the_matrix_exponential_of_its_first_sample(batch, i):
    """After contact, every sample is ``expm(A0 (t - t_f)) y(t_f)`` from the first free
    sample ``t_f``: within 1e-13 of the scale, the rounding of either route (measured: 1.1e-14
    at most)."""
    a0 = _first_order()[0]
    s = batch.series
    free = np.nonzero(s["phase"][i] == 1)[0]
    assert free.size > 100
    y = np.array([s[k][i] for k in STATE])  # (4, Q)
    t = s["t"][i]
    f = free[0]
    want = np.stack([scipy.linalg.expm(a0 * (t[j] - t[f])) @ y[:, f] for j in free], axis=1)
    scale = _scales(LOADS[i])[:, None]
    np.testing.assert_allclose(y[:, free] / scale, want / scale, rtol=0, atol=1e-13)


@pytest.mark.parametrize("i", [i for i, ld in enumerate(LOADS) if ld.model == "force"])
def test_the_moving_force_is_the_matrix_exponential_of_the_static_state(batch, i):
    """The moving force (eqs. 1-2 with ``P = m g0`` at ``x0 + v0 t``) from the static state:
    ``y = expm(A0 t) (y(0) - y_p(0)) + y_p(t)`` with the affine particular solution
    ``q_p = alpha + beta t`` (``K beta = m g0 [0, -v0]``, ``K alpha = m g0 [1, Lg - x0] -
    C0 beta``), then the free vibration ``expm(A0 (t - t1)) y(t1)``: the whole series by an
    independent route, within 1e-13 of the scale, the rounding of either route (measured:
    1.2e-14 at most; the batch's end of contact comes from products of its step map)."""
    load = LOADS[i]
    a0, _, c0, k = _first_order()
    w = load.m * SHIP.g0
    beta = np.linalg.solve(k, [0.0, -w * load.v0])
    alpha = np.linalg.solve(k, np.array([w, w * (SHIP.Lg - load.x0)]) - c0 @ beta)
    z_st, th_st = static_equilibrium(SHIP, load.m, load.x0)
    y0 = np.array([z_st, th_st, 0.0, 0.0])
    t1 = (SHIP.L - load.x0) / load.v0

    def particular(t):
        return np.r_[alpha + beta * t, beta]

    y1 = scipy.linalg.expm(a0 * t1) @ (y0 - particular(0.0)) + particular(t1)
    t = batch.series["t"][i]
    want = np.stack(
        [
            scipy.linalg.expm(a0 * tj) @ (y0 - particular(0.0)) + particular(tj)
            if tj <= t1
            else scipy.linalg.expm(a0 * (tj - t1)) @ y1
            for tj in t
        ],
        axis=1,
    )
    got = np.array([batch.series[k][i] for k in STATE])
    scale = _scales(load)[:, None]
    np.testing.assert_allclose(got / scale, want / scale, rtol=0, atol=1e-13)
    np.testing.assert_array_equal(batch.series["P"][i], np.where(t <= t1, w, 0.0))


def test_a_case_series_does_not_depend_on_the_cases_beside_it(batch):
    """Each case alone gives its series of the batch bit for bit."""
    for i, load in enumerate(LOADS):
        one = solve_batch(
            CaseArrays.from_cases(SHIP, [load]), SolverSettings(rtol=1e-11), tau=DEFAULT_TAU
        )
        for k, v in one.series.items():
            np.testing.assert_array_equal(v[0], batch.series[k][i], err_msg=k)
