"""Quintic Hermite interpolation between samples, and extrema and roots refined with it.

A sampled solution carries at every sample the value of a quantity and its first two time
derivatives, all from the equations of motion. On each interval the quintic that matches the
six of them is accurate to ``O(h^6)``, so extrema and crossings refined on it are far more
accurate than the largest sample (``physics.md``: "never just the largest grid sample").

Arrays here have a leading case axis and a sample axis: ``(cases, samples)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["quintic_coefficients", "quintic_eval", "refined_max", "first_crossing_below"]

Array = NDArray[np.float64]

_BISECTIONS = 8  # brackets the root to 1/256 of the interval, inside Newton's basin
_NEWTON = 6  # quadratic convergence from 4e-3: 1e-5, 1e-10, 1e-20 (rounding), with margin


def quintic_coefficients(h, f0, d0, dd0, f1, d1, dd1) -> tuple[Array, ...]:
    """Coefficients ``c0..c5`` of ``p(s) = sum c_j s^j``, ``s = (t - t0) / h`` in ``[0, 1]``,
    matching value, first and second derivative (with respect to ``t``) at both ends."""
    c0, c1, c2 = f0, h * d0, 0.5 * h * h * dd0
    r0 = f1 - c0 - c1 - c2
    r1 = h * d1 - c1 - 2.0 * c2
    r2 = h * h * dd1 - 2.0 * c2
    c3 = 10.0 * r0 - 4.0 * r1 + 0.5 * r2
    c4 = -15.0 * r0 + 7.0 * r1 - r2
    c5 = 6.0 * r0 - 3.0 * r1 + 0.5 * r2
    return c0, c1, c2, c3, c4, c5


def quintic_eval(c: tuple[Array, ...], s: Array, order: int = 0) -> Array:
    """``d^order p / ds^order`` at ``s`` (Horner), for ``order`` 0, 1 or 2."""
    if order == 0:
        return ((((c[5] * s + c[4]) * s + c[3]) * s + c[2]) * s + c[1]) * s + c[0]
    if order == 1:
        return (((5.0 * c[5] * s + 4.0 * c[4]) * s + 3.0 * c[3]) * s + 2.0 * c[2]) * s + c[1]
    return ((20.0 * c[5] * s + 12.0 * c[4]) * s + 6.0 * c[3]) * s + 2.0 * c[2]


def _bisect(c: tuple[Array, ...], order: int, lo: Array, hi: Array, target_sign_lo: float) -> Array:
    """Root of ``p^(order)`` in ``[lo, hi]`` where its sign at ``lo`` is ``target_sign_lo``.

    A few bisections bracket it, then safeguarded Newton steps (kept inside the bracket)
    polish it to rounding.
    """
    lo, hi = lo.copy(), hi.copy()
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        same = np.sign(quintic_eval(c, mid, order)) == target_sign_lo
        lo = np.where(same, mid, lo)
        hi = np.where(same, hi, mid)
    s = 0.5 * (lo + hi)
    for _ in range(_NEWTON):
        f, df = quintic_eval(c, s, order), quintic_eval(c, s, order + 1)
        same = np.sign(f) == target_sign_lo
        lo = np.where(same, s, lo)
        hi = np.where(same, hi, s)
        with np.errstate(divide="ignore", invalid="ignore"):
            new = s - f / df
        # a Newton step that leaves the bracket falls back to bisection (rtsafe)
        s = np.where(np.isfinite(new) & (new > lo) & (new < hi), new, 0.5 * (lo + hi))
    return s


def _interval_view(t, f, d, dd, k):
    """The six end conditions of the intervals starting at the flat sample indices ``k``."""
    return (
        t[k + 1] - t[k],
        f[k],
        d[k],
        dd[k],
        f[k + 1],
        d[k + 1],
        dd[k + 1],
    )


def refined_max(t: Array, f: Array, d: Array, dd: Array, valid: Array) -> tuple[Array, Array]:
    """Maximum over each row's valid samples, refined between samples.

    Every interval whose end derivatives go from ``>= 0`` to ``< 0`` holds a local maximum of
    the interpolating quintic; it is located by bisection on ``p'`` and compared with the
    largest valid sample (which covers maxima at the ends of the window).

    Parameters
    ----------
    t, f, d, dd : ``(cases, samples)`` times [s], values and first two derivatives
    valid : ``(cases, samples)`` bool; a row's valid samples are contiguous from the first

    Returns
    -------
    value : ``(cases,)`` the maximum (``-inf`` for a row with no valid sample)
    t_at : ``(cases,)`` its time [s]
    """
    n_cases, n_samp = f.shape
    masked = np.where(valid, f, -np.inf)
    k_best = np.argmax(masked, axis=1)
    rows = np.arange(n_cases)
    best = masked[rows, k_best]
    t_best = t[rows, k_best]
    if n_samp < 2:
        return best, t_best
    both = valid[:, :-1] & valid[:, 1:]
    cand = both & (d[:, :-1] >= 0) & (d[:, 1:] < 0)
    r, k = np.nonzero(cand)
    if r.size:
        flat = r * n_samp + k
        h, f0, d0, dd0, f1, d1, dd1 = _interval_view(
            t.ravel(), f.ravel(), d.ravel(), dd.ravel(), flat
        )
        c = quintic_coefficients(h, f0, d0, dd0, f1, d1, dd1)
        zeros = np.zeros_like(h)
        s = _bisect(c, 1, zeros, zeros + 1.0, 1.0)
        # p'(0) may be exactly 0: sign 0 is not "same as +1", so s tends to 0, which is right.
        val = quintic_eval(c, s)
        tv = t.ravel()[flat] + s * h
        # the best candidate of each row
        order = np.lexsort((val, r))
        last = np.r_[r[order][1:] != r[order][:-1], True]
        rr, vv, tt = r[order][last], val[order][last], tv[order][last]
        better = vv > best[rr]
        best[rr[better]] = vv[better]
        t_best[rr[better]] = tt[better]
    return best, t_best


def first_crossing_below(
    t: Array, f: Array, d: Array, dd: Array, valid: Array
) -> tuple[Array, Array, Array]:
    """First time each row's quantity falls below zero, refined between samples.

    An interval crosses when its end value is negative, or when both ends are ``>= 0`` but the
    quintic dips below zero in between (a local minimum below zero). The crossing is located by
    bisection on ``p`` between the interval's start and the first point found below zero.

    Returns
    -------
    crossed : ``(cases,)`` bool
    t_cross : ``(cases,)`` [s], NaN where not crossed
    k_cross : ``(cases,)`` index of the interval's first sample, -1 where not crossed
    """
    n_cases, n_samp = f.shape
    crossed = np.zeros(n_cases, bool)
    t_cross = np.full(n_cases, np.nan)
    k_cross = np.full(n_cases, -1)
    if n_samp < 2:
        return crossed, t_cross, k_cross
    both = valid[:, :-1] & valid[:, 1:]
    f0, f1 = f[:, :-1], f[:, 1:]
    # Candidate intervals: start >= 0 and either end < 0 or an interior minimum.
    end_below = both & (f0 >= 0) & (f1 < 0)
    dips = both & (f0 >= 0) & (f1 >= 0) & (d[:, :-1] < 0) & (d[:, 1:] > 0)
    r, k = np.nonzero(end_below | dips)
    if not r.size:
        return crossed, t_cross, k_cross
    flat = r * n_samp + k
    h, a0, b0, e0, a1, b1, e1 = _interval_view(t.ravel(), f.ravel(), d.ravel(), dd.ravel(), flat)
    c = quintic_coefficients(h, a0, b0, e0, a1, b1, e1)
    zeros = np.zeros_like(h)
    # where the quantity is below zero inside the interval: the end, or the quintic's minimum
    s_min = _bisect(c, 1, zeros, zeros + 1.0, -1.0)
    is_end = end_below[r, k]
    s_hi = np.where(is_end, 1.0, s_min)
    below = np.where(is_end, True, quintic_eval(c, s_hi) < 0)
    r, k, h, s_hi = r[below], k[below], h[below], s_hi[below]
    c = tuple(x[below] for x in c)
    if not r.size:
        return crossed, t_cross, k_cross
    s = _bisect(c, 0, np.zeros_like(h), s_hi, 1.0)
    # p(0) = 0 exactly has sign 0: treat as already crossed at s = 0
    s = np.where(c[0] == 0, 0.0, s)
    tc = t[r, k] + s * h
    # keep the first crossing of each row (nonzero returns row-major, so the first per row)
    first = np.r_[True, r[1:] != r[:-1]]
    r, k, tc = r[first], k[first], tc[first]
    crossed[r], t_cross[r], k_cross[r] = True, tc, k
    return crossed, t_cross, k_cross
