"""The arithmetic of the solver, vectorised over cases (case axis last).

Every reduction here is accumulated in a fixed order, element by element, so that a case's
result never depends on the cases solved beside it (a BLAS or einsum kernel may round
differently with an array's shape).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..model import solve2

__all__ = [
    "RK_ORDER", "contact_force_gain", "damping_norm", "distinct_rows", "ladder", "matmul_cases",
    "scan", "solve2", "step_exponential", "step_exponential_distinct", "weighted_sum",
    "weighted_sum_into"
]

Array = NDArray[np.float64]

#: The order of the Dormand-Prince tableau (DOP853) of the step maps.
RK_ORDER = 8


def distinct_rows(x: Array) -> tuple[Array, NDArray[np.int64]]:
    """The distinct rows of ``x (R, W)`` and the index of each row's among them (as
    ``np.unique(x, axis=0, return_inverse=True)``, by one lexicographic sort)."""
    order = np.lexsort(x.T[::-1])
    xs = x[order]
    new = np.ones(len(x), bool)
    new[1:] = (xs[1:] != xs[:-1]).any(axis=1)
    inv = np.empty(len(x), np.int64)
    inv[order] = np.cumsum(new) - 1
    return xs[new], inv


def weighted_sum(weights: Array, stack: Array) -> Array:
    """``sum_j weights[j] * stack[j]``, accumulated in a fixed order element by element,
    skipping zero weights (the tableau's)."""
    total = stack[0] * weights[0]
    for j in range(1, len(weights)):
        if weights[j] != 0.0:
            total += stack[j] * weights[j]
    return total


def weighted_sum_into(out: Array, tmp: Array, weights: Array, stack: Array) -> Array:
    """:func:`weighted_sum` of ``stack[:len(weights)]`` written into ``out``, with ``tmp`` (the
    shape of ``out``) a scratch array for the products: the same terms in the same order, so
    the same sums bit for bit, without a temporary array per term."""
    np.multiply(stack[0], weights[0], out=out)
    for j in range(1, len(weights)):
        if weights[j] != 0.0:
            np.multiply(stack[j], weights[j], out=tmp)
            out += tmp
    return out


def ladder(n: NDArray[np.int64]) -> NDArray[np.int64]:
    """Round step counts up to a geometric ladder (ratio sqrt(2)), so that a batch holds a few
    groups of equal step count, each integrated as one rectangular array.

    The ratio trades extra steps (17 % on average) against per-group overhead
    (docs/model.md, "Numerical methods")."""
    level = np.ceil(2.0 * np.log2(np.maximum(n, 1)) - 1e-9)
    return np.maximum(n, np.ceil(2.0 ** (level / 2.0))).astype(np.int64)


def scan(step: Array, y0: Array, n: int) -> Array:
    """States ``Y[k + 1] = step_k @ Y[k]`` from ``Y[0] = y0``: ``(n + 1, d, Nb)``.

    ``step`` is ``(n, r, d, Nb)``, one map per step; rows ``r..d-1`` of the state are constants
    of the augmentation and are carried along. One vectorised product per step, over all the
    cases of the group.
    """
    r = step.shape[-3]
    d, nb = y0.shape
    Y = np.empty((n + 1, d, nb))
    Y[0] = y0
    Y[1:, r:] = y0[r:]
    for k in range(n):
        np.add.reduce(step[k] * Y[k], axis=1, out=Y[k + 1, :r])
    return Y


def matmul_cases(a: Array, b: Array) -> Array:
    """Matrix product over the case axis: ``a (i, k, ..., N) @ b (k, j, ..., N)``, term by
    term with elementwise operations."""
    out = a[:, :1] * b[:1]
    for k in range(1, a.shape[1]):
        out += a[:, k : k + 1] * b[k : k + 1]
    return out


def step_exponential(a: Array) -> Array:
    """``exp(a)`` for a stack of matrices ``a (d, d, N)`` (case axis last), vectorised: the
    exact step maps of constant-coefficient equations (``a = A dt``, dimensionless).

    Scaling and squaring with a degree-18 Taylor polynomial: each matrix is scaled by its own
    ``2^-s`` until its 1-norm is at most 1/2, where the truncation error is below 1e-22
    relative, and squared back ``s`` times. ``scipy.linalg.expm`` gives the same to rounding
    (a test checks it) but loops over a stack in Python at ~20 us a matrix; the step maps of a
    batch are thousands of small matrices of small norm.
    """
    d = a.shape[0]
    norm = np.abs(a).sum(axis=0).max(axis=0)
    s = np.maximum(0, np.ceil(np.log2(np.maximum(norm, 1e-300) / 0.5))).astype(np.int64)
    b = a / np.ldexp(1.0, s)
    eye = np.eye(d)[:, :, None]
    p = eye + b / 18.0
    for j in range(17, 0, -1):
        p = matmul_cases(b, p)
        p /= j
        p += eye
    for j in range(int(s.max(initial=0))):
        sq = np.nonzero(s > j)[0]  # the matrices still to square
        p[:, :, sq] = matmul_cases(p[:, :, sq], p[:, :, sq])
    return p


def step_exponential_distinct(a: Array) -> Array:
    """:func:`step_exponential` of a stack ``a (d, d, N)`` in which matrices repeat (the
    parked pieces of a sweep share their hull, loads and step): each distinct matrix (equal
    bytes) once, then gathered back. Each matrix's exponential depends on it alone, so the
    values are :func:`step_exponential`'s to the bit."""
    n = a.shape[2]
    if n < 8:
        return step_exponential(a)
    rows = np.ascontiguousarray(a.reshape(-1, n).T)
    _, first, inv = np.unique(
        rows.view(np.dtype((np.void, rows.shape[1] * rows.itemsize))).ravel(),
        return_index=True,
        return_inverse=True,
    )
    if 2 * first.size > n:  # mostly distinct: not worth the gathers
        return step_exponential(a)
    return step_exponential(a[:, :, first])[:, :, inv.ravel()]


def damping_norm(hull, V: tuple) -> Array:
    """The norm [1/s] of ``V = M^-1 Cd`` (entries 11, 12, 21, 22; either sign), with heave and
    pitch on one scale by the radius of gyration ``r = sqrt(A / a)``."""
    r = np.sqrt(np.asarray(hull.A) / hull.a)
    return np.maximum(np.abs(V[0]) + np.abs(V[1]) / r, np.abs(V[2]) * r + np.abs(V[3]))


def contact_force_gain(rho: Array, z_st: Array, theta_st: Array, hull) -> Array:
    """How much a mass's contact force (eq. 17) amplifies the state's error [-], at least 1:
    eq. (17) carries the accelerations, so an error of the state relative to its static scale
    reaches ``P / (m g0)`` multiplied by about ``rho^2 max(|z_st|, L |theta_st|) / g0``
    (``rho`` the fastest rate [1/s]); large for a heavy, fast load (23 on the paper's hull at
    m/a = 0.2 and four times sqrt(L g0), 1.2 for the paper's case). The step rules divide a
    mass's target by it."""
    scale = np.maximum(np.abs(z_st), np.abs(theta_st) * np.asarray(hull.L))
    return np.maximum(rho * rho * scale / np.asarray(hull.g0), 1.0)
