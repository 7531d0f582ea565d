"""The free vibration of the bare hull (eqs. 1-2 with ``P = 0``, with the blocks' states),
exactly: the maxima of the response over a window after the last load has gone, and the state
at any time of a piece with constant coefficients.

The first-order form ``y' = A0 y`` has constant coefficients, so the samples of the window and
their derivatives are linear maps of the state at the window's start, ``[I, A0, A0^2]
exp(A0 k dt)``. The maps are built once per distinct matrix and window (vectorised over them,
from the matrix alone, so that a case's result never depends on the other cases of its batch)
and applied to all its cases; the maxima between samples are refined by septic Hermite
interpolation with those derivatives.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .. import hermite
from ..model import stiffness_entries
from .arith import matmul_cases, step_exponential
from .blocks import block_terms
from .equations import Mode, first_order

__all__ = ["bare_hull_matrix", "bare_matrix", "free_maxima", "free_response"]

Array = NDArray[np.float64]


def bare_hull_matrix(hull) -> Array:
    """``A0 (4, 4, N)``: the first-order form ``y' = A0 y`` of the bare hull (``M0``, ``C0``,
    ``K`` of eqs. 1-2) [1/s, 1/s^2], state ``[z, theta, z', theta']``, for a hull with
    per-case coefficient arrays: ``W = -M0^-1 K`` and ``V = -M0^-1 C0`` from the explicit
    inverse of ``M0``."""
    M = (np.asarray(hull.a), -np.asarray(hull.d), -np.asarray(hull.D), np.asarray(hull.A))
    Cd = (np.asarray(hull.b), -np.asarray(hull.e), -np.asarray(hull.E), np.asarray(hull.B))
    K = stiffness_entries(hull)
    det = M[0] * M[3] - M[1] * M[2]
    i11, i12, i21, i22 = M[3] / det, -M[1] / det, -M[2] / det, M[0] / det
    a = np.zeros((4, 4, *det.shape))
    a[0, 2] = a[1, 3] = 1.0
    for r, (ia, ib) in enumerate(((i11, i12), (i21, i22))):
        a[2 + r, 0] = -(ia * K[0] + ib * K[2])
        a[2 + r, 1] = -(ia * K[1] + ib * K[3])
        a[2 + r, 2] = -(ia * Cd[0] + ib * Cd[2])
        a[2 + r, 3] = -(ia * Cd[1] + ib * Cd[3])
    return a


def bare_matrix(lc) -> Array:
    """``A0 (d, d, N)``: the first-order matrix of the bare hull with its blocks (no load on
    the deck)."""
    if not lc.blocks:
        return bare_hull_matrix(lc)
    off = np.zeros(lc.m.shape, bool)
    mode = Mode(off, off, np.zeros(lc.m.shape))
    zero = np.zeros(len(lc))
    return first_order(lc, mode, zero, block_terms(lc, mode, zero))[1]


def _free_maps(a0: Array, n: int, dt: Array) -> Array:
    """``(n + 1, 8, d, H)``: for H matrices ``a0 (d, d, H)``, the linear maps from the state
    at the window's start to ``z, theta`` and their first three derivatives (interleaved) at
    the samples ``k dt``, ``k = 0..n``."""
    d = a0.shape[0]
    step = step_exponential(a0 * dt)
    a0_sq = matmul_cases(a0, a0)
    powers = [np.broadcast_to(np.eye(d)[:, :, None], a0.shape)]
    for _ in range(n):
        powers.append(matmul_cases(step, powers[-1]))
    out = np.empty((n + 1, 8, d, a0.shape[2]))
    for k, pk in enumerate(powers):
        out[k, 0:4] = pk[0:4]  # z, theta and their first derivatives
        out[k, 4:6] = matmul_cases(a0, pk)[2:4]  # second derivatives
        out[k, 6:8] = matmul_cases(a0_sq, pk)[2:4]  # third derivatives
    return out


def _distinct(a: Array, *more: Array) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The distinct columns of ``a (d, d, N)`` (with the arrays ``more (N,)`` beside them,
    compared as raw bytes): the index of each one's first column, and each column's."""
    cols = np.ascontiguousarray(np.column_stack([a.reshape(-1, a.shape[-1]).T, *more]))
    _, first, of = np.unique(
        cols.view(np.dtype((np.void, cols.shape[1] * 8))).ravel(),
        return_index=True,
        return_inverse=True,
    )
    return first, of.ravel()


def free_maxima(
    a0: Array,
    y0: Array,
    t0: Array,
    scale: tuple[Array, Array],
    window: Array,
    n_samples: NDArray[np.int64],
    max_entries: int,
) -> tuple[Array, Array]:
    """Maxima of ``z / z_scale`` and ``|theta / theta_scale|`` over the free vibration
    ``y' = A0 y`` (``a0 (d, d, N)`` per case) in ``[t0, t0 + window]`` [s] from the state
    ``y0 (d, N)`` at ``t0``, sampled at ``n_samples + 1`` equal steps per case and refined
    between samples (septic Hermite with the derivatives of the exact solution). NaN where
    ``t0`` is not finite (no free phase). ``max_entries`` bounds the (case, sample) pairs
    evaluated at once."""
    n_cases, d = y0.shape[1], y0.shape[0]
    z_free, th_free = np.full(n_cases, np.nan), np.full(n_cases, np.nan)
    rows = np.nonzero(np.isfinite(t0))[0]
    if not rows.size:
        return z_free, th_free
    first, of = _distinct(a0[:, :, rows], window[rows], n_samples[rows].astype(float))
    first = rows[first]  # of: per position in rows
    for n in np.unique(n_samples[first]):
        n = int(n)
        sel = np.nonzero(n_samples[first] == n)[0]  # the distinct matrices with n samples
        local = np.full(first.size, -1)
        local[sel] = np.arange(sel.size)
        maps = _free_maps(a0[:, :, first[sel]], n, window[first[sel]] / n)
        maps = np.ascontiguousarray(maps.transpose(1, 2, 3, 0))  # (8, d, H, n + 1)
        group = np.nonzero(local[of] >= 0)[0]  # positions in rows
        per = max(1, max_entries // (n + 1))
        for lo in range(0, group.size, per):
            pos = group[lo : lo + per]
            idx = rows[pos]
            h_idx = local[of[pos]]
            # one matrix for the whole chunk (a sweep of loads): its maps broadcast
            m = maps[:, :, h_idx[:1]] if np.all(h_idx == h_idx[0]) else maps[:, :, h_idx]
            y = y0[:, idx][:, :, None]  # (d, Nb, 1)
            vals = m[:, 0] * y[0]  # (8, Nb, n + 1): z, theta, then their derivatives
            for j in range(1, d):
                vals += m[:, j] * y[j]
            dt = window[idx] / n
            tf = t0[idx, None] + dt[:, None] * np.arange(n + 1)[None, :]
            valid = np.ones(tf.shape, bool)
            zs, ths = scale[0][idx, None], scale[1][idx, None]
            zq = [vals[2 * j] / zs for j in range(4)]
            thq = [vals[2 * j + 1] / ths for j in range(4)]
            (z_free[idx], _), (hi, _), (lo_, _) = hermite.refined_maxima(
                tf, [zq, thq, [-x for x in thq]], valid
            )
            th_free[idx] = np.maximum(hi, lo_)
    return z_free, th_free


#: Largest condition number of a matrix's eigenvectors for the modal route of
#: :func:`free_response`; above it (modes close to defective) the matrix exponential is taken.
_MODAL_COND = 1e6
#: Points of :func:`free_response` evaluated together (five scratch arrays of this size).
_BLOCK = 8192


def _modes(a0: Array, y0: Array):
    """The modal form of every case's ``y' = A0 y``: ``A0 = V diag(lambda) V^-1`` per
    distinct matrix (``np.linalg.eig``, one LAPACK call per matrix), the modal amplitudes
    ``V^-1 y0`` per case, and whether the case's matrix is well conditioned.

    Returns ``lam (N, d)``, ``amp (N, d, d)`` and ``ok (N,)``: ``amp[:, i, j]`` is row ``i``
    of mode ``j`` times its amplitude and its weight, so that
    ``y_i(t) = sum_j Re(amp[:, i, j] exp(lam[:, j] t))``. A complex pair counts once, with
    weight 2, on the member of positive imaginary part (LAPACK returns the members of a pair
    as exact conjugates); a real mode has weight 1."""
    d = y0.shape[0]
    first, of = _distinct(a0)
    lam, vec = np.linalg.eig(np.ascontiguousarray(a0[:, :, first].transpose(2, 0, 1)))
    ok = np.linalg.cond(vec) < _MODAL_COND
    lam, vec = np.asarray(lam, complex), np.asarray(vec, complex)
    vec_c = vec[of]
    safe = np.where(ok[of][:, None, None], vec_c, np.eye(d))  # no singular solve
    coef = np.linalg.solve(safe, y0.T[:, :, None].astype(complex))[:, :, 0]  # (N, d)
    lam_c = lam[of]
    weight = np.where(lam_c.imag > 0, 2.0, np.where(lam_c.imag == 0, 1.0, 0.0))
    amp = vec_c * (coef * weight)[:, None, :]
    return lam_c, amp, ok[of]


def free_response(a0: Array, y0: Array, t0: Array, t: Array) -> Array:
    """The state ``(d, N, Q)`` of ``y' = A0 y`` (``a0 (d, d, N)`` per case) at the times
    ``t (N, Q)`` [s] from the state ``y0 (d, N)`` at ``t0 (N,)`` [s], exactly:
    ``y(t) = exp(A0 (t - t0)) y0`` for ``t >= t0`` (earlier times are taken as ``t0``).

    Per distinct matrix, ``A0 = V diag(lambda) V^-1``, so each point costs one real
    exponential, a cosine and a sine per mode (a complex pair once), in real arithmetic
    elementwise over the grid: no matrix per point. A matrix whose modes are close to
    defective takes the matrix exponential (:func:`shipmodel.solver.arith.step_exponential`)
    at each of its points instead. Each case's arithmetic is elementwise and in a fixed order,
    so it does not depend on the cases beside it."""
    d = y0.shape[0]
    n, q = t.shape
    out = np.zeros((d, n, q))
    if not n or not q:
        return out
    dt = np.maximum(t - t0[:, None], 0.0)
    lam, amp, ok = _modes(a0, y0)
    modes = [j for j in range(d) if np.any(amp[:, :, j] != 0)]  # a pair's other member: none
    # blocks of rows that stay in the cache through a mode's dozen passes
    per = max(1, _BLOCK // q)
    tmp = np.empty((5, min(per, n), q))
    for lo in range(0, n, per):
        rows = slice(lo, min(lo + per, n))
        dr, o = dt[rows], out[:, rows]
        x, e, c, s, w = (a[: dr.shape[0]] for a in tmp)
        for j in modes:
            lr, li = lam[rows, j, None].real, lam[rows, j, None].imag
            np.multiply(lr, dr, out=x)
            np.exp(x, out=e)
            if np.any(li != 0):
                np.multiply(li, dr, out=x)
                np.cos(x, out=c)
                np.sin(x, out=s)
                c *= e
                s *= e
                for i in range(d):
                    o[i] += np.multiply(amp[rows, i, j, None].real, c, out=w)
                    o[i] -= np.multiply(amp[rows, i, j, None].imag, s, out=w)
            else:  # every case's mode j real: the same values as c = e, s = 0
                for i in range(d):
                    o[i] += np.multiply(amp[rows, i, j, None].real, e, out=w)
    bad = np.nonzero(~ok)[0]
    if bad.size:
        rows = np.repeat(np.arange(bad.size), q)
        step = step_exponential(a0[:, :, bad][:, :, rows] * dt[bad].ravel())
        y = y0[:, bad][:, rows]
        vals = step[:, 0] * y[0]
        for j in range(1, d):
            vals = vals + step[:, j] * y[j]
        out[:, bad] = vals.reshape(d, bad.size, q)
    return out
