"""The time derivatives of the several-loads equations that feed the Hermite refinement of
extrema (shipmodel.solver.equations): against the single-load model's own derivatives (eqs. 18-19
differentiated with ``Lt' = -v0``, an independent implementation) for one load at constant
speed, and against central differences along a solution for accelerating, driven loads."""

from __future__ import annotations

import numpy as np
import pytest

from shipmodel import LoadCases, SolverSettings, paper_ship
from shipmodel.loads import DeckLoad as DL
from shipmodel.model import contact_force_derivatives, state_derivatives
from shipmodel.solver.driver import solve_records
from shipmodel.solver.equations import Mode, derivatives, force_derivatives, mode_at
from shipmodel.solver.kernels import KERNELS, Round
from shipmodel.solver.refine import At, dense_eval

SHIP = paper_ship()


def test_one_constant_speed_load_has_the_single_load_derivatives():
    lc = LoadCases.from_cases(SHIP, [[DL("mass", 10.0, 2.0, v0=15.0)]] * 3)
    t = np.array([0.1, 0.4, 0.9])
    rng = np.random.default_rng(3)
    y = rng.normal(size=(4, 3)) * np.array([[0.05], [0.005], [0.1], [0.01]])
    mode = Mode(np.ones((3, 1), bool), np.ones((3, 1), bool), np.zeros((3, 1)))
    q, kin, _ = derivatives(lc, mode, t, y)
    Lt = SHIP.Lg - 2.0 - 15.0 * t
    ref = state_derivatives(SHIP, 10.0, 10.0, 15.0, Lt, (y[0], y[1]), (y[2], y[3]))
    for k in range(4):  # q'' .. q^(5): the same algebra in another order, to rounding
        for c in range(2):
            np.testing.assert_allclose(q[2 + k][c], ref[k][c], rtol=1e-12, atol=1e-12)
    P = force_derivatives(lc, mode, q, kin)
    dP = contact_force_derivatives(10.0, 15.0, Lt, *ref[0][1:], *ref[1], *ref[2], *ref[3])
    for k in range(3):
        np.testing.assert_allclose(P[1 + k][:, 0], dP[k], rtol=1e-11, atol=1e-9)


@pytest.mark.parametrize(
    "loads",
    [
        [DL("mass", 10.0, 2.0, a=20.0, t_start=0.5, h=1.0, driven=True)],
        [
            DL("mass", 15.0, 1.0, v0=20.0, a=-30.0, h=2.0, driven=True),
            DL("force", 8.0, 12.0, a=-5.0),
        ],
    ],
)
def test_the_derivatives_match_central_differences_along_a_solution(loads):
    """``q^(k+1)`` and ``P^(k+1)`` against the central difference of ``q^(k)``, ``P^(k)``
    along the solution (rtol 1e-12) at mid-step of moving records: step ``1e-4`` of a step,
    so the difference is good to about 1e-7 relative."""
    lc = LoadCases.from_cases(SHIP, [loads])
    rec, _, lay = solve_records(lc, SolverSettings(rtol=1e-12))
    moving = np.nonzero(rec.mode.on.any(axis=1) & rec.mode.run.any(axis=1))[0]
    r = moving[:: max(1, moving.size // 5)]
    at = At(lc, rec, r, lay)
    tm = rec.t0[r] + 0.5 * rec.h[r]
    dt = 1e-4 * rec.h[r]

    def at_t(t):
        q, kin, _ = derivatives(at.sub, at.mode, t, at.state(t))
        return q, force_derivatives(at.sub, at.mode, q, kin)

    q, P = at_t(tm)
    qp, Pp = at_t(tm + dt)
    qm, Pm = at_t(tm - dt)
    for k in range(1, 5):
        for c in range(2):
            fd = (qp[k][c] - qm[k][c]) / (2 * dt)
            scale = np.max(np.abs(q[k + 1][c]))
            np.testing.assert_allclose(q[k + 1][c], fd, rtol=0, atol=1e-6 * scale)
    for k in range(3):
        fd = (Pp[k] - Pm[k]) / (2 * dt[:, None])
        scale = max(np.max(np.abs(P[k + 1])), 1e-12)
        np.testing.assert_allclose(P[k + 1], fd, rtol=0, atol=1e-6 * scale)


def _piece(kernel: str, lc, mode, t0, t1, y0, n: int):
    """One group of pieces through a kernel of the table, with its dense output (the
    septic Hermite interpolant in the DOP853 form for ``exact`` and ``maps``)."""
    rd = Round(lc, mode, t0, t1, y0, None, False, dense=True)
    smp = KERNELS[kernel].solve(rd, [(n, np.arange(len(lc)))])[0]
    return smp.ts, smp.Y, smp.acc, smp.dense


def test_the_exact_kernel_equals_the_integrator_on_a_constant_piece():
    """A driven force accelerating along the deck beside a parked mass (constant
    coefficients, a forcing quadratic in t): the exact kernel (matrix exponential and the
    polynomial particular solution) and fixed-step DOP853 agree at the samples to 1e-12 of
    the state's scale, and their dense outputs between samples to 1e-9 (the Hermite
    interpolant at rho h = 0.1: error ~ 1e-7 (0.1)^8 ~ 1e-15, plus DOP853's)."""
    loads = [
        DL("force", 12.0, 3.0, v0=4.0, a=6.0, h=1.5, driven=True),
        DL("mass", 20.0, 9.0),
    ]
    lc = LoadCases.from_cases(SHIP, [loads])
    leave = np.full((1, 2), np.inf)
    t0, t1 = np.array([0.0]), np.array([1.2])
    mode = mode_at(lc, 0.5 * (t0 + t1), leave, np.zeros((1, 2), np.int8))
    rng = np.random.default_rng(5)
    y0 = rng.normal(size=(4, 1)) * np.array([[0.05], [0.005], [0.1], [0.01]])
    n = 128
    ts_e, Y_e, acc_e, dense_e = _piece("exact", lc, mode, t0, t1, y0, n)
    ts_r, Y_r, acc_r, dense_r = _piece("rk", lc, mode, t0, t1, y0, n)
    np.testing.assert_array_equal(ts_e, ts_r)
    scale = np.abs(Y_r).max(axis=0)
    np.testing.assert_allclose(Y_e, Y_r, rtol=0, atol=1e-12 * scale.max())
    np.testing.assert_allclose(acc_e, acc_r, rtol=0, atol=1e-11 * np.abs(acc_r).max())
    h = ts_r[1:, 0] - ts_r[:-1, 0]
    mid = ts_r[:-1, 0] + 0.37 * h
    for dense, Y in ((dense_e, Y_e), (dense_r, Y_r)):
        got = dense_eval(
            ts_r[:-1, 0], h, Y[:-1, :, 0].T, dense[:, :, :, 0].transpose(1, 2, 0), mid
        )
        if dense is dense_e:
            exact_mid = got
        else:
            np.testing.assert_allclose(exact_mid, got, rtol=0, atol=1e-9 * scale.max())


def test_the_step_maps_equal_the_integrator_on_a_moving_mass_piece():
    """Two accelerating driven masses (time-dependent coefficients, linear in the state):
    the vectorised DOP853 step maps and the DOP853 loop are the same arithmetic in another
    order, so they agree at the samples to rounding (1e-12 of the state's scale), and
    their interpolants between samples (septic Hermite with derivatives from the equations
    against DOP853's dense output, at rho h ~ 0.05) to 1e-9."""
    loads = [
        DL("mass", 12.0, 3.0, v0=4.0, a=6.0, h=1.5, driven=True),
        DL("mass", 20.0, 9.0, v0=-2.0, a=-3.0, h=0.5, driven=True),
    ]
    lc = LoadCases.from_cases(SHIP, [loads] * 2)
    leave = np.full((2, 2), np.inf)
    t0, t1 = np.array([0.0, 0.1]), np.array([0.6, 0.5])
    mode = mode_at(lc, 0.5 * (t0 + t1), leave, np.zeros((2, 2), np.int8))
    assert mode.run.all() and mode.on.all()
    rng = np.random.default_rng(6)
    y0 = rng.normal(size=(4, 2)) * np.array([[0.05], [0.005], [0.1], [0.01]])
    n = 64
    ts_m, Y_m, acc_m, dense_m = _piece("maps", lc, mode, t0, t1, y0, n)
    ts_r, Y_r, acc_r, dense_r = _piece("rk", lc, mode, t0, t1, y0, n)
    np.testing.assert_array_equal(ts_m, ts_r)
    scale = np.abs(Y_r).max()
    np.testing.assert_allclose(Y_m, Y_r, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(acc_m, acc_r, rtol=0, atol=1e-11 * np.abs(acc_r).max())
    for c in range(2):
        h = ts_r[1:, c] - ts_r[:-1, c]
        mid = ts_r[:-1, c] + 0.37 * h
        got = [
            dense_eval(ts_r[:-1, c], h, Y[:-1, :, c].T, d[:, :, :, c].transpose(1, 2, 0), mid)
            for d, Y in ((dense_m, Y_m), (dense_r, Y_r))
        ]
        np.testing.assert_allclose(got[0], got[1], rtol=0, atol=1e-9 * scale)
