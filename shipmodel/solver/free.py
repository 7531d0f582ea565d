"""The free vibration of the bare hull (eqs. 1-2 with ``P = 0``), exactly: the maxima of the
response over a window after the last load has gone, and the state at any time after it.

The first-order form ``y' = A0 y`` (``y = [z, theta, z', theta']``) has constant
coefficients, so the samples of the window and their derivatives are linear maps of the state
at the window's start, ``[I, A0, A0^2] exp(A0 k dt)``. The maps are built once per distinct
hull (vectorised over the hulls, from the hull alone, so that a case's result never depends
on the other cases of its batch) and applied to all its cases; the maxima between samples are
refined by septic Hermite interpolation with those derivatives.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .. import hermite
from ..model import stiffness_entries
from .kernels import HULL_FIELDS, matmul_cases, step_exponential

__all__ = [
    "HullRows",
    "bare_hull_matrix",
    "distinct_hulls",
    "free_maxima",
    "free_response",
    "free_state",
]

Array = NDArray[np.float64]

def bare_hull_matrix(hull) -> Array:
    """``A0 (4, 4, N)``: the first-order form ``y' = A0 y`` of the bare hull (``M0``, ``C0``,
    ``K`` of eqs. 1-2) [1/s, 1/s^2], state ``[z, theta, z', theta']``, for a hull with
    per-case coefficient arrays (any object with the fields of :data:`HULL_FIELDS`):
    ``W = -M0^-1 K`` and ``V = -M0^-1 C0`` from the explicit inverse of ``M0``."""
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


def _free_maps(a0: Array, n: int, dt: Array) -> Array:
    """``(n + 1, 8, 4, H)``: for H bare hulls ``a0 (4, 4, H)``, the linear maps from the state
    at the window's start to ``z, theta`` and their first three derivatives (interleaved) at
    the samples ``k dt``, ``k = 0..n``."""
    step = step_exponential(a0 * dt)
    a0_sq = matmul_cases(a0, a0)
    powers = [np.broadcast_to(np.eye(4)[:, :, None], a0.shape)]
    for _ in range(n):
        powers.append(matmul_cases(step, powers[-1]))
    out = np.empty((n + 1, 8, 4, a0.shape[2]))
    for k, pk in enumerate(powers):
        out[k, 0:4] = pk  # z, theta and their first derivatives
        out[k, 4:6] = matmul_cases(a0, pk)[2:4]  # second derivatives
        out[k, 6:8] = matmul_cases(a0_sq, pk)[2:4]  # third derivatives
    return out


def distinct_hulls(hull, rows: NDArray[np.int64]):
    """The distinct hulls among ``rows``: the index of each one's first row, and each row's
    hull (rows of coefficients compared as raw bytes, much faster than ``np.unique`` on an
    axis)."""
    cols = np.ascontiguousarray(
        np.column_stack([np.asarray(getattr(hull, k), float)[rows] for k in HULL_FIELDS])
    )
    _, first, hull_of = np.unique(
        cols.view(np.dtype((np.void, cols.shape[1] * 8))).ravel(),
        return_index=True,
        return_inverse=True,
    )
    return rows[first], hull_of.ravel()


def free_maxima(
    hull,
    y0: Array,
    t0: Array,
    scale: tuple[Array, Array],
    window: Array,
    n_samples: NDArray[np.int64],
    max_entries: int,
) -> tuple[Array, Array]:
    """Maxima of ``z / z_scale`` and ``|theta / theta_scale|`` over the free vibration of the
    bare hull in ``[t0, t0 + window]`` [s] from the state ``y0 (4, N)`` at ``t0``, sampled at
    ``n_samples + 1`` equal steps per case and refined between samples (septic Hermite with
    the derivatives of the exact solution). NaN where ``t0`` is not finite (no free phase).

    The samples and their derivatives are linear in ``y0``: for each distinct hull the maps
    ``[I, A0, A0^2] exp(A0 k dt)`` are built once (from the hull alone, so that a case's
    result never depends on the other cases of the batch; vectorised over the hulls, so that
    a sweep over ship parameters costs no Python loop per hull) and applied to all its cases;
    a chunk of one hull broadcasts them. ``hull`` holds per-case coefficient arrays
    (:data:`HULL_FIELDS`); ``max_entries`` bounds the (case, sample) pairs evaluated at once.
    """
    n_cases = y0.shape[1]
    z_free, th_free = np.full(n_cases, np.nan), np.full(n_cases, np.nan)
    rows = np.nonzero(np.isfinite(t0))[0]
    if not rows.size:
        return z_free, th_free
    first, hull_of = distinct_hulls(hull, rows)  # hull_of: per position in rows
    for n in np.unique(n_samples[first]):
        n = int(n)
        sel = np.nonzero(n_samples[first] == n)[0]  # the distinct hulls with n samples
        local = np.full(first.size, -1)
        local[sel] = np.arange(sel.size)
        a0 = bare_hull_matrix(HullRows(hull, first[sel]))
        maps = _free_maps(a0, n, window[first[sel]] / n)
        maps = np.ascontiguousarray(maps.transpose(1, 2, 3, 0))  # (8, 4, H, n + 1)
        group = np.nonzero(local[hull_of] >= 0)[0]  # positions in rows
        per = max(1, max_entries // (n + 1))
        for lo in range(0, group.size, per):
            pos = group[lo : lo + per]
            idx = rows[pos]
            h_idx = local[hull_of[pos]]
            # one hull for the whole chunk (a sweep of loads): its maps broadcast over the cases
            m = maps[:, :, h_idx[:1]] if np.all(h_idx == h_idx[0]) else maps[:, :, h_idx]
            y = y0[:, idx][:, :, None]  # (4, Nb, 1)
            vals = m[:, 0] * y[0]  # (8, Nb, n + 1): z, theta, then their derivatives
            for j in (1, 2, 3):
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


#: Largest condition number of a hull's eigenvector matrix for the modal route of
#: :func:`free_response`; above it (modes close to defective) the matrix exponential is taken.
_MODAL_COND = 1e6
#: Points of :func:`free_response` evaluated together (five scratch arrays of this size).
_BLOCK = 8192


def _modes(hull, y0: Array):
    """The modal form of every case's free vibration: ``A0 = V diag(lambda) V^-1`` per distinct
    hull (``np.linalg.eig``, one LAPACK call per hull, vectorised over them), the modal
    amplitudes ``V^-1 y0`` per case, and whether the case's hull is well conditioned
    (``cond(V) <`` :data:`_MODAL_COND`).

    Returns ``lam (N, 4)``, ``amp (N, 4, 4)`` and ``ok (N,)``: ``amp[:, i, j]`` is row ``i`` of
    mode ``j`` times its amplitude and its weight, so that
    ``y_i(t) = sum_j Re(amp[:, i, j] exp(lam[:, j] t))``. A complex pair counts once, with
    weight 2, on the member of positive imaginary part (LAPACK returns the members of a pair
    as exact conjugates); a real mode has weight 1.
    """
    n = y0.shape[1]
    first, hull_of = distinct_hulls(hull, np.arange(n))
    a0 = np.ascontiguousarray(bare_hull_matrix(HullRows(hull, first)).transpose(2, 0, 1))
    lam, vec = np.linalg.eig(a0)  # (H, 4), (H, 4, 4)
    ok = np.linalg.cond(vec) < _MODAL_COND
    lam, vec = np.asarray(lam, complex), np.asarray(vec, complex)
    vec_c = vec[hull_of]
    safe = np.where(ok[hull_of][:, None, None], vec_c, np.eye(4))  # no singular solve
    coef = np.linalg.solve(safe, y0.T[:, :, None].astype(complex))[:, :, 0]  # (N, 4)
    lam_c = lam[hull_of]
    weight = np.where(lam_c.imag > 0, 2.0, np.where(lam_c.imag == 0, 1.0, 0.0))
    amp = vec_c * (coef * weight)[:, None, :]
    return lam_c, amp, ok[hull_of]


def free_response(hull, y0: Array, t0: Array, t: Array) -> Array:
    """The state ``(4, N, Q)`` of the bare hull (eqs. 1-2 with ``P = 0``) at the times
    ``t (N, Q)`` [s] from the state ``y0 (4, N)`` at ``t0 (N,)`` [s], exactly:
    ``y(t) = exp(A0 (t - t0)) y0`` for ``t >= t0`` (earlier times are taken as ``t0``).

    ``hull`` holds per-case coefficient arrays (:data:`HULL_FIELDS`). Per distinct hull,
    ``A0 = V diag(lambda) V^-1`` (its four modes: damped oscillations, or decays), so each
    point costs one real exponential, a cosine and a sine per mode (a complex pair once), in
    real arithmetic elementwise over the grid: no matrix per point. A hull whose modes are
    close to defective takes the vectorised matrix exponential
    (:func:`shipmodel.solver.kernels.step_exponential`) at each of its points instead. Each
    case's arithmetic is elementwise and in a fixed order, so it does not depend on the cases
    beside it (a mode absent from every case of the batch adds only zeros).
    """
    n, q = t.shape
    out = np.zeros((4, n, q))
    if not n or not q:
        return out
    dt = np.maximum(t - t0[:, None], 0.0)
    lam, amp, ok = _modes(hull, y0)
    modes = [j for j in range(4) if np.any(amp[:, :, j] != 0)]  # a pair's other member: none
    # blocks of rows that stay in the cache through a mode's dozen passes
    per = max(1, _BLOCK // q)
    tmp = np.empty((5, min(per, n), q))
    for lo in range(0, n, per):
        rows = slice(lo, min(lo + per, n))
        d, o = dt[rows], out[:, rows]
        x, e, c, s, w = (a[: d.shape[0]] for a in tmp)
        for j in modes:
            lr, li = lam[rows, j, None].real, lam[rows, j, None].imag
            np.multiply(lr, d, out=x)
            np.exp(x, out=e)
            if np.any(li != 0):
                np.multiply(li, d, out=x)
                np.cos(x, out=c)
                np.sin(x, out=s)
                c *= e
                s *= e
                for i in range(4):
                    o[i] += np.multiply(amp[rows, i, j, None].real, c, out=w)
                    o[i] -= np.multiply(amp[rows, i, j, None].imag, s, out=w)
            else:  # every case's mode j real: the same values as c = e, s = 0
                for i in range(4):
                    o[i] += np.multiply(amp[rows, i, j, None].real, e, out=w)
    bad = np.nonzero(~ok)[0]
    if bad.size:
        a0 = bare_hull_matrix(HullRows(hull, bad))  # (4, 4, B)
        rows = np.repeat(np.arange(bad.size), q)
        step = step_exponential(a0[:, :, rows] * dt[bad].ravel())
        y = y0[:, bad][:, rows]
        vals = step[:, 0] * y[0] + step[:, 1] * y[1] + step[:, 2] * y[2] + step[:, 3] * y[3]
        out[:, bad] = vals.reshape(4, bad.size, q)
    return out


def free_state(hull, y0: Array, t0: Array, t: Array) -> Array:
    """The state ``(4, Q)`` of the bare hull at the times ``t (Q,)`` [s] from ``y0 (4, Q)``
    at ``t0 (Q,)`` (per point; ``hull`` per point too), exactly: ``exp(A0 (t - t0)) y0``
    (:func:`free_response` with one time per point)."""
    return free_response(hull, y0, t0, t[:, None])[:, :, 0]


class HullRows:
    """The hull fields (:data:`HULL_FIELDS`) of ``hull`` at the rows ``idx``: a light
    per-row hull for :func:`bare_hull_matrix` and :func:`free_state`."""

    def __init__(self, hull, idx) -> None:
        for k in HULL_FIELDS:
            setattr(self, k, np.asarray(getattr(hull, k))[idx])
