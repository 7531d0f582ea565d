"""The time series on the ``tau`` grid (times ``tau t1`` [s]): the state from the piece's kernel
(a constant piece exactly, in its matrix's modal form from the piece's start; a step-map piece
by the septic Hermite interpolant of its samples; with eq. (16)'s term the dense output), every
other quantity from the equations at that state (the contact forces, the blocks' quantities);
after the last load has gone the bare hull's free vibration, exactly. NaN beyond the end of
the run."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .. import hermite
from .blocks import block_terms
from .equations import Mode, accel, contact_forces, derivatives, first_order, kinematics, lsum
from .free import bare_matrix, free_response
from .pieces import EXACT
from .refine import At, Layout, Records

Array = NDArray[np.float64]


def _exact_state(lc, rec: Records, r, t: Array) -> Array:
    """The state ``(d, Q)`` at the times ``t`` in the records ``r`` of constant pieces:
    ``y_p(t) + exp(A (t - t0)) (y(t0) - y_p(t0))`` from the start ``t0`` of each one's piece,
    its times side by side (:func:`shipmodel.solver.free.free_response` per piece; the points
    come by case and time, so a piece's are a run of them)."""
    pid = rec.piece[r]
    new = np.r_[True, pid[1:] != pid[:-1]]
    run = np.cumsum(new) - 1
    first = np.nonzero(new)[0]  # a record of each piece
    slot = np.arange(r.size) - first[run]
    rf = r[first]
    sub, mode, t0 = lc.take(rec.case[rf]), rec.mode.take(rf), rec.piece_t0[pid[first]]
    (p0, p1, p2), a = first_order(sub, mode, t0, block_terms(sub, mode, t0))
    grid = np.repeat(t0[:, None], int(slot.max()) + 1, axis=1)
    grid[run, slot] = t
    y = free_response(a, rec.piece_y0[:, pid[first]] - p0, t0, grid)[:, run, slot]
    s = t - t0[run]
    return y + (p0[:, run] + p1[:, run] * s + p2[:, run] * s * s)


def _hermite_rows(rec: Records, r, t: Array, rows: list[list[int]]) -> list[Array]:
    """The septic Hermite interpolant of each quantity (its data rows: the value and three
    derivatives) at the times ``t`` in the records ``r`` (their whole steps)."""
    h = rec.h[r]
    s = (t - rec.t0[r]) / h
    powers = hermite.hermite_powers(h, 4)
    a, b = rec.src0[r], rec.src1[r]
    out = []
    for rr in rows:
        c = hermite.hermite_coefficients(
            h, [rec.data[j][a] for j in rr], [rec.data[j][b] for j in rr], powers
        )
        out.append(hermite.poly_eval(c, s))
    return out


def _record_points(lc, rec: Records, case, t: Array, tu: Array, theta_term: bool, lay: Layout):
    """The state ``(d, Q)``, whether each load is on the deck and its contact force ``(Q,
    n_loads)`` and the blocks' quantities at the records' times ``t`` [s], and the loads'
    positions ``u`` at ``tu`` [s]."""
    r = rec.locate(case, t)
    d = rec.piece_y0.shape[0]
    mode, sub, t0 = rec.mode.take(r), lc.take(case), rec.t0[r]
    if theta_term:  # the dense output
        y = At(lc, rec, r, lay).state(t)
    else:
        y = np.empty((d, t.size))
        exact = rec.kernel[r] == EXACT
        if exact.any():
            y[:, exact] = _exact_state(lc, rec, r[exact], t[exact])
        inner = np.nonzero(~exact)[0]
        vals = _hermite_rows(rec, r[inner], t[inner], [lay.state_rows(i) for i in range(d)])
        y[:, inner] = np.stack(vals)
    terms = block_terms(sub, mode, t0)
    zdd, thdd, *_, kin = accel(sub, mode, t, y, theta_term, terms, t0)
    P = contact_forces(sub, mode, y, zdd, thdd, kin, theta_term)
    quants = {}
    if lc.blocks:
        q, kin, xs = derivatives(sub, mode, t, y, terms, t0)
        for b in sub.blocks:
            quants.update({k: v[0] for k, v in b.quantities(sub, mode, q, xs, kin).items()})
    return y, kinematics(sub, mode, tu[:, None])[0], mode.on, P, quants


def series(lc, rec: Records, info: dict, t_ref, t_contact, tau: Array, theta_term, lay):
    """The per-case and per-load series on ``tau`` (docs/model.md, "Time scale, windows and
    the end of the run"); the phase is contact until the last load is gone (``t_contact``
    [s])."""
    n_cases, n_loads, q = len(lc), lc.n_loads, tau.size
    t = t_ref[:, None] * tau[None, :]
    case = np.repeat(np.arange(n_cases), q)
    tf = t.ravel()
    inside = tf <= info["t_run"][case] * (1 + 1e-14)
    is_free = tf > info["t_free"][case]
    d = info["y_free"].shape[0]
    y = np.empty((d, tf.size))
    P = np.zeros((tf.size, n_loads))
    on = np.zeros((tf.size, n_loads), bool)
    u = np.full((tf.size, n_loads), np.nan)
    quants = {k: np.full(tf.size, np.nan) for k in lay.quantities}
    pts = np.nonzero(~is_free)[0]
    if pts.size:
        c = case[pts]
        tr = np.minimum(tf[pts], info["t_run"][c])
        got = _record_points(lc, rec, c, tr, tf[pts], theta_term, lay)
        y[:, pts], u[pts], on[pts], P[pts], got = got
        for k, v in got.items():
            quants[k][pts] = v
    _free_points(lc, info, t, is_free, y)
    free = np.nonzero(is_free)[0]
    if lc.blocks and free.size:  # the blocks' quantities of the bare hull
        sub = lc.take(case[free])
        off = np.zeros(sub.m.shape, bool)
        mode = Mode(off, off, 0.0 * sub.m)
        q, kin, xs = derivatives(sub, mode, tf[free], y[:, free], block_terms(sub, mode, tf[free]),
                                 tf[free])  # fmt: skip
        for b in sub.blocks:
            for k, v in b.quantities(sub, mode, q, xs, kin).items():
                quants[k][free] = v[0]
    return _columns(lc, info, t, t_contact, inside, y, u, on, P, quants)


def _free_points(lc, info: dict, t: Array, is_free, y: Array) -> None:
    """The bare hull's free vibration, exactly, at the points ``is_free`` (per case on the
    grid's columns where some case is free), into ``y``."""
    n_cases, q = t.shape
    grid_free = is_free.reshape(n_cases, q)
    rows = np.nonzero(grid_free.any(axis=1))[0]
    if not rows.size:
        return
    cols = np.nonzero(grid_free[rows].any(axis=0))[0]
    a0 = bare_matrix(lc.take(rows))
    y_f = free_response(a0, info["y_free"][:, rows], info["t_free"][rows], t[rows][:, cols])
    at = np.full((n_cases, q), -1)
    at[rows[:, None], cols[None, :]] = np.arange(rows.size * cols.size).reshape(
        rows.size, cols.size
    )
    free = np.nonzero(is_free)[0]
    y[:, free] = y_f.reshape(y.shape[0], -1)[:, at.ravel()[free]]


def _columns(lc, info, t, t_contact, inside, y, u, on, P, quants) -> tuple[dict, dict]:
    """The series' columns from the values at the points."""
    n_cases, q = t.shape
    n_loads = lc.n_loads
    nan = np.where(inside, 1.0, np.nan)
    series = {"t": t}
    for j, k in enumerate(("z", "theta", "zdot", "thetadot")):
        series[k] = (y[j] * nan).reshape(n_cases, q)
    ptot = (lsum(P) * nan).reshape(n_cases, q)
    weights = lsum(np.where(lc.present, lc.m, 0.0)) * lc.g0
    w_load = lc.m * lc.g0[:, None]
    if lc.blocks:  # a block's load whose row carries part of its mass: its whole weight
        for b in lc.blocks:
            w_load = b.weights(lc, w_load)
        weights = lsum(np.where(lc.present, w_load, 0.0))
    series["P"] = ptot
    series["z_norm"] = series["z"] / info["z_st"][:, None]
    series["theta_norm"] = series["theta"] / info["theta_st"][:, None]
    series["P_norm"] = ptot / (lc.M_ref * lc.g0)[:, None]
    series["P_ratio"] = ptot / weights[:, None]
    series["phase"] = np.where(t <= t_contact[:, None], 0, 1).astype(np.int8)
    for k, v in quants.items():
        series[k] = (v * nan).reshape(n_cases, q)
    on = (on & inside[:, None]).reshape(n_cases, q, n_loads).transpose(0, 2, 1)
    loads = {
        "u": np.where(on, u.reshape(n_cases, q, n_loads).transpose(0, 2, 1), np.nan),
        "P": (P * nan[:, None]).reshape(n_cases, q, n_loads).transpose(0, 2, 1),
        "on_deck": on,
    }
    with np.errstate(invalid="ignore", divide="ignore"):  # padding: 0 / 0
        loads["P_ratio"] = loads["P"] / w_load[:, :, None]
    return series, loads
