"""Hermite interpolation between samples, and extrema and roots refined with it.

A sampled solution carries at every sample the value of a quantity and its first time
derivatives, all from the equations of motion. On each interval the polynomial that matches
``k`` of them at both ends (degree ``2k - 1``: quintic for ``k = 3``, septic for ``k = 4``) is
accurate to ``O(h^(2k))``, so extrema and crossings refined on it are far more accurate than the
largest sample (docs/model.md, "Metrics and windows").

Arrays here have a leading case axis and a sample axis: ``(cases, samples)``. A quantity is
given as the list ``[f, f', f'', ...]`` of such arrays.
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction
from math import factorial

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "hermite_coefficients",
    "horner",
    "hermite_powers",
    "poly_eval",
    "error_constant",
    "refined_max",
    "refined_maxima",
    "first_crossing_below",
    "interval_maxima",
    "interval_maxima_many",
]

Array = NDArray[np.float64]

_BISECTIONS = 16  # brackets the root to 1.5e-5 of the interval, well inside Newton's basin
_NEWTON = 6  # quadratic convergence from 1.5e-5: 1e-10, then rounding, with margin
_FACT = [factorial(j) for j in range(9)]
#: A slope at an interval's end within this many ulps of the quantity over the interval's
#: length counts as zero in the candidate test of the maxima: a slope that is zero in exact
#: arithmetic (a load starting from rest, a flat static start) comes out of the equations as
#: rounding noise of either sign, and a negative one must not hide the peak inside that
#: interval.
_FLAT_SLOPE_ULPS = 64.0


def _end_inverse(k: int) -> np.ndarray:
    """Inverse of the matrix mapping the top ``k`` coefficients to the ``k`` end conditions
    ``p^(i)(1)``, in exact rational arithmetic."""
    rows = [
        [
            Fraction(factorial(j), factorial(j - i)) if j >= i else Fraction(0)
            for j in range(k, 2 * k)
        ]
        for i in range(k)
    ]
    n = len(rows)
    aug = [row + [Fraction(int(i == r)) for i in range(n)] for r, row in enumerate(rows)]
    for col in range(n):
        piv = next(r for r in range(col, n) if aug[r][col] != 0)
        aug[col], aug[piv] = aug[piv], aug[col]
        p = aug[col][col]
        aug[col] = [x / p for x in aug[col]]
        for r in range(n):
            if r != col and aug[r][col] != 0:
                f = aug[r][col]
                aug[r] = [a - f * b for a, b in zip(aug[r], aug[col], strict=True)]
    return np.array([[float(x) for x in row[n:]] for row in aug])


_INVERSES = {k: _end_inverse(k) for k in (3, 4)}


def error_constant(k: int) -> float:
    """``C`` of the interpolation error bound ``max|f^(2k)| h^(2k) C`` for ``k`` conditions per
    end: ``1 / ((2k)! 4^k)``."""
    return 1.0 / (factorial(2 * k) * 4.0**k)


def hermite_powers(h: Array, k: int) -> list[Array]:
    """``h^j`` for ``j < k``: :func:`hermite_coefficients`'s powers of the lengths ``h`` [s],
    formed once for several quantities on the same intervals (a power above 2 costs ten
    products)."""
    return [h**j for j in range(k)]


def hermite_coefficients(
    h: Array, start: Sequence[Array], end: Sequence[Array], powers: list[Array] | None = None
) -> list[Array]:
    """Coefficients ``c_0..c_(2k-1)`` of ``p(s) = sum c_j s^j``, ``s = (t - t0) / h`` in
    ``[0, 1]``, matching ``f, f', ...`` (derivatives in ``t``) at both ends; ``powers``:
    :func:`hermite_powers` of ``h`` when the caller has them."""
    k = len(start)
    hp = hermite_powers(h, k) if powers is None else powers
    c = [start[j] * (hp[j] / factorial(j)) for j in range(k)]
    resid = []
    for i in range(k):
        r = end[i] * hp[i]
        for j in range(i, k):
            r = r - c[j] * (factorial(j) / factorial(j - i))
        resid.append(r)
    inv = _INVERSES[k]
    for row in inv:
        total = row[0] * resid[0]
        for w, r in zip(row[1:], resid[1:], strict=True):
            total = total + w * r
        c.append(total)
    return c


def poly_eval(c: Sequence[Array], s: Array, order: int = 0) -> Array:
    """``d^order p / ds^order`` at ``s`` (Horner)."""
    d = _derivative(c, order)
    total = d[-1] * 1.0
    for j in range(len(d) - 2, -1, -1):
        total = total * s + d[j]
    return total


def _derivative(c: Sequence[Array], order: int) -> list[Array]:
    """The coefficients of ``d^order p / ds^order``: ``c_j j! / (j - order)!`` for
    ``j >= order`` (``c_j`` itself for ``order = 0``, where the factor is 1)."""
    if order == 0:
        return list(c)
    return [c[j] * (_FACT[j] / _FACT[j - order]) for j in range(order, len(c))]


def horner(d: Sequence[Array], s: Array) -> Array:
    """``sum_j d[j] s^j`` by Horner's rule, in place (the coefficients broadcast against
    ``s``: per-case coefficients of many times)."""
    if len(d) == 1:
        return np.broadcast_to(d[0], np.broadcast_shapes(np.shape(d[0]), np.shape(s))) * 1.0
    total = d[-1] * s
    total += d[-2]
    for j in range(len(d) - 3, -1, -1):
        total *= s
        total += d[j]
    return total


def _same_sign(v: Array, sign: float) -> NDArray[np.bool_]:
    """``sign(v) == sign`` (one comparison for the signs +1 and -1)."""
    if sign == 1.0:
        return v > 0
    if sign == -1.0:
        return v < 0
    return np.sign(v) == sign


def _root(c: Sequence[Array], order: int, lo: Array, hi: Array, sign_lo: float) -> Array:
    """Root of ``p^(order)`` in ``[lo, hi]`` where its sign at ``lo`` is ``sign_lo``.

    A few bisections bracket it, then safeguarded Newton steps (rtsafe: a step that leaves the
    bracket falls back to bisection) polish it to rounding. The coefficients of ``p^(order)``
    and ``p^(order + 1)`` are formed once.
    """
    lo, hi = lo.copy(), hi.copy()
    p, dp = _derivative(c, order), _derivative(c, order + 1)
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        pm = horner(p, mid)
        same, exact = _same_sign(pm, sign_lo), pm == 0.0
        np.copyto(lo, mid, where=same | exact)  # an exact root closes the bracket on itself
        np.copyto(hi, mid, where=~same | exact)
    s = 0.5 * (lo + hi)
    with np.errstate(divide="ignore", invalid="ignore"):
        for _ in range(_NEWTON):
            f, df = horner(p, s), horner(dp, s)
            same = _same_sign(f, sign_lo)
            np.copyto(lo, s, where=same)
            np.copyto(hi, s, where=~same)
            new = s - f / df
            # a step to the bracket's closed ends is taken: a converged root (p = 0, or a step
            # below its ulp) is the end it has just become, and refusing it would walk away
            # from it by halves of the bracket (the fallback's midpoints)
            s = np.where(np.isfinite(new) & (new >= lo) & (new <= hi), new, 0.5 * (lo + hi))
    return s


def _flat_slope(f0: Array, f1: Array, h: Array) -> Array:
    """The slope below which an end of an interval of length ``h`` with end values ``f0``,
    ``f1`` counts as flat (:data:`_FLAT_SLOPE_ULPS`); the candidate test of the maxima takes a
    slope from ``>= -flat`` to ``< flat`` with at least one end clearly sloped: an interval
    with one flat end holds a peak when the interpolant rises inside it, and the root search
    on ``p'`` then finds that peak (or the flat end itself, whose value the end values already
    cover); an interval flat at both ends (a static stretch) holds none of its own, and
    searching it would only move the time of a static maximum into the stretch."""
    with np.errstate(divide="ignore", invalid="ignore"):
        flat = _FLAT_SLOPE_ULPS * np.finfo(float).eps * np.maximum(np.abs(f0), np.abs(f1)) / h
    return np.where(np.isfinite(flat), flat, 0.0)


def _intervals(t: Array, derivs: Sequence[Array], rows: Array, k: Array):
    h = t[rows, k + 1] - t[rows, k]
    c = hermite_coefficients(h, [d[rows, k] for d in derivs], [d[rows, k + 1] for d in derivs])
    return h, c


def refined_max(t: Array, derivs: Sequence[Array], valid: Array) -> tuple[Array, Array]:
    """Maximum over each row's valid samples, refined between samples.

    Every interval whose end derivatives go from ``>= 0`` to ``< 0`` holds a local maximum of
    the interpolant; it is located by bisection and Newton on ``p'`` and compared with the
    largest valid sample (which covers maxima at the ends of the window). An interval whose
    higher end lies more than ``h^2 max|f''| / 4`` below the largest sample is skipped: a peak
    inside it is within ``h / 2`` of an end, so it rises at most ``h^2 max|f''| / 8`` above
    that end, and the bound doubles that for safety.

    Parameters
    ----------
    t : ``(cases, samples)`` times [s]
    derivs : ``[f, f', f'', ...]``, each ``(cases, samples)``
    valid : ``(cases, samples)`` bool; a row's valid samples are contiguous from the first

    Returns
    -------
    value : ``(cases,)`` the maximum (``-inf`` for a row with no valid sample)
    t_at : ``(cases,)`` its time [s]
    """
    return refined_maxima(t, [derivs], valid)[0]


def interval_maxima(
    case: NDArray[np.int64],
    ta: Array,
    tb: Array,
    start: Sequence[Array],
    end: Sequence[Array],
    n_cases: int,
) -> tuple[Array, Array]:
    """Maximum per case over intervals of any lengths, refined between their ends.

    The intervals need not form a grid (nor be sorted, though those of a case in a row are
    fastest): interval ``r`` belongs to case ``case[r]``, spans
    ``[ta[r], tb[r]]`` [s] and carries ``[f, f', f'', ...]`` at both ends (``start``, ``end``,
    each array ``(R,)``; the ends may be one-sided, where the derivatives jump between
    intervals). The rule is :func:`refined_max`'s: the largest end value, and the peak of the
    Hermite interpolant in every interval whose derivative goes from ``>= 0`` to ``< 0`` and
    whose reach is not below that value.

    Returns
    -------
    value : ``(n_cases,)`` the maximum, NaN for a case without interval
    t_at : ``(n_cases,)`` its time [s], NaN likewise
    """
    ends = (start, end)
    return interval_maxima_many(
        [(case, ta, tb, lambda side, k, r: ends[side][k] if r is None else ends[side][k][r])],
        n_cases,
        len(start),
    )[0]


def _best_peaks(rows, t0: Array, h: Array, start: Sequence[Array], end: Sequence[Array]):
    """The peak of the Hermite interpolant in each candidate interval (a slope from ``>= 0``
    to ``< 0``; ``rows`` of a stacked table, start times ``t0`` [s], lengths ``h`` [s],
    ``[f, f', ...]`` at both ends), and the best one of each row: ``(rows, values, times)``
    with one entry per row that has a candidate."""
    c = hermite_coefficients(h, start, end)
    zeros = np.zeros_like(h)
    # p'(0) may be exactly 0: sign 0 is not "same as +1", so s tends to 0, which is right.
    s = _root(c, 1, zeros, zeros + 1.0, 1.0)
    val = poly_eval(c, s)
    tt = t0 + s * h
    order = np.lexsort((val, rows))  # the best candidate of each row comes last
    last = np.r_[rows[order][1:] != rows[order][:-1], True]
    return rows[order][last], val[order][last], tt[order][last]


def interval_maxima_many(
    quantities: Sequence[tuple], n_cases: int, n_derivs: int = 4
) -> list[tuple[Array, Array]]:
    """:func:`interval_maxima` of several quantities in one pass: the candidate intervals of
    all of them are gathered, so that the Hermite coefficients and the root polishing are
    formed once.

    Each quantity is ``(case, ta, tb, get)``: its intervals as for :func:`interval_maxima`,
    and ``get(side, k, r)`` the ``k``-th derivative at the start (``side = 0``) or the end
    (``side = 1``) of the intervals ``r`` (an index array, or None for all of them),
    computed elementwise. A quantity
    is asked for its values and first derivatives on every interval, for its second
    derivatives only on the intervals whose slope changes sign (the reach bound), and for the
    rest only on those that pass the bound: the data of the other intervals is never formed.
    The values are those of :func:`interval_maxima` on each quantity, to the last bit.
    """
    out = []
    found = []  # per quantity: rows of the stacked table, start times, lengths, end data
    layouts: dict[tuple, tuple] = {}  # the intervals' order and runs, once per interval set
    for qi, (case, ta, tb, get) in enumerate(quantities):
        value, t_at = np.full(n_cases, np.nan), np.full(n_cases, np.nan)
        out.append((value, t_at))
        if not case.size:
            continue
        key = (id(case), id(ta), id(tb))  # quantities on the same intervals share their layout
        if key not in layouts:
            given = (case, ta, tb)  # held: their ids stay theirs while the key is in use
            pos = None  # the intervals in the order given, or sorted by case (stable)
            if case.size > 1 and np.any(case[1:] < case[:-1]):
                pos = np.argsort(case, kind="stable")
                case, ta, tb = case[pos], ta[pos], tb[pos]
            first = np.r_[0, np.nonzero(case[1:] != case[:-1])[0] + 1]
            runs = np.diff(np.r_[first, case.size])
            h = tb - ta
            layouts[key] = (given, pos, case, ta, tb, first, runs, h, h > 0)
        _, pos, case, ta, tb, first, runs, h, long = layouts[key]

        def at(r, pos=pos):
            return r if pos is None else pos if r is None else pos[r]

        f0, f1 = get(0, 0, at(None)), get(1, 0, at(None))
        # the largest end value of each case (the intervals of a case in a row)
        at_end = f1 > f0
        v = np.where(at_end, f1, f0)
        best = np.maximum.reduceat(v, first)
        top = np.nonzero(v == np.repeat(best, runs))[0]
        top = top[np.r_[True, case[top][1:] != case[top][:-1]]]  # the earliest of ties
        value[case[top]] = v[top]
        t_at[case[top]] = np.where(at_end[top], tb[top], ta[top])
        d0, d1 = get(0, 1, at(None)), get(1, 1, at(None))
        flat = _flat_slope(f0, f1, h)
        sloped = (d0 > flat) | (d1 < -flat)  # a flat stretch holds no peak of its own
        r = np.nonzero((d0 >= -flat) & (d1 < flat) & sloped & long)[0]
        if not r.size:
            continue
        dd0, dd1 = get(0, 2, at(r)), get(1, 2, at(r))
        reach = np.maximum(f0[r], f1[r]) + 0.25 * h[r] ** 2 * np.maximum(np.abs(dd0), np.abs(dd1))
        keep = np.nonzero(reach >= value[case[r]])[0]
        if not keep.size:
            continue
        r = r[keep]
        start = [f0[r], d0[r], dd0[keep]] + [get(0, k, at(r)) for k in range(3, n_derivs)]
        end = [f1[r], d1[r], dd1[keep]] + [get(1, k, at(r)) for k in range(3, n_derivs)]
        found.append((qi * n_cases + case[r], ta[r], h[r], start, end))
    if found:
        rr, vv, tt = _best_peaks(
            np.concatenate([x[0] for x in found]),
            np.concatenate([x[1] for x in found]),
            np.concatenate([x[2] for x in found]),
            [np.concatenate([x[3][j] for x in found]) for j in range(n_derivs)],
            [np.concatenate([x[4][j] for x in found]) for j in range(n_derivs)],
        )
        qi, cc = np.divmod(rr, n_cases)
        for i, (value, t_at) in enumerate(out):
            sel = qi == i
            better = sel & (vv > np.take(value, cc, mode="clip"))
            value[cc[better]], t_at[cc[better]] = vv[better], tt[better]
    return out


def refined_maxima(
    t: Array, quantities: Sequence[Sequence[Array]], valid: Array
) -> list[tuple[Array, Array]]:
    """:func:`refined_max` of several quantities sampled at the same times, in one pass: the
    candidate intervals of all of them are gathered, so that the root polishing runs once.

    Only the candidates' samples are gathered (a quantity's sign changes of ``f'``), and the
    reach test runs on them alone; the values are those of :func:`refined_max` on each
    quantity, to the last bit.
    """
    n_cases, n_samp = quantities[0][0].shape
    all_valid = bool(valid.all())
    rows = np.arange(n_cases)
    best = np.empty((len(quantities), n_cases))
    t_best = np.empty((len(quantities), n_cases))
    found = []  # per quantity: rows, samples, lengths and end conditions of its candidates
    for i, derivs in enumerate(quantities):
        f, d = derivs[0], derivs[1]
        masked = f if all_valid else np.where(valid, f, -np.inf)
        k_best = np.argmax(masked, axis=1)
        best[i], t_best[i] = masked[rows, k_best], t[rows, k_best]
        if n_samp < 2:
            continue
        flat = _flat_slope(f[:, :-1], f[:, 1:], np.diff(t, axis=1))
        d0, d1 = d[:, :-1], d[:, 1:]
        cand = (d0 >= -flat) & (d1 < flat) & ((d0 > flat) | (d1 < -flat))
        if not all_valid:
            cand &= valid[:, :-1] & valid[:, 1:]
        r, k = np.nonzero(cand)
        if not r.size:
            continue
        h = t[r, k + 1] - t[r, k]
        dd = derivs[2]
        curv = np.maximum(np.abs(dd[r, k]), np.abs(dd[r, k + 1]))
        reach = np.maximum(f[r, k], f[r, k + 1]) + 0.25 * h**2 * curv
        keep = np.nonzero(reach >= best[i, r])[0]
        r, k = r[keep], k[keep]
        found.append((i, r, k, h[keep], [x[r, k] for x in derivs], [x[r, k + 1] for x in derivs]))
    if found:
        n_d = len(found[0][4])
        rr, vv, tt = _best_peaks(
            np.concatenate([x[0] * n_cases + x[1] for x in found]),  # rows of the stacked table
            np.concatenate([t[x[1], x[2]] for x in found]),
            np.concatenate([x[3] for x in found]),
            [np.concatenate([x[4][j] for x in found]) for j in range(n_d)],
            [np.concatenate([x[5][j] for x in found]) for j in range(n_d)],
        )
        flat_best, flat_t = best.reshape(-1), t_best.reshape(-1)
        better = vv > flat_best[rr]
        flat_best[rr[better]] = vv[better]
        flat_t[rr[better]] = tt[better]
    return [(best[i], t_best[i]) for i in range(len(quantities))]


def first_crossing_below(
    t: Array, derivs: Sequence[Array], valid: Array
) -> tuple[Array, Array, Array]:
    """First time each row's quantity falls below zero, refined between samples.

    An interval crosses when its end value is negative, or when both ends are ``>= 0`` but the
    interpolant dips below zero in between (a local minimum below zero). The crossing is
    located on the interpolant between the interval's start and the first point below zero.

    Returns
    -------
    crossed : ``(cases,)`` bool
    t_cross : ``(cases,)`` [s], NaN where not crossed
    k_cross : ``(cases,)`` index of the interval's first sample, -1 where not crossed
    """
    f, d = derivs[0], derivs[1]
    n_cases, n_samp = f.shape
    crossed = np.zeros(n_cases, bool)
    t_cross = np.full(n_cases, np.nan)
    k_cross = np.full(n_cases, -1)
    if n_samp < 2:
        return crossed, t_cross, k_cross
    f0, f1 = f[:, :-1], f[:, 1:]
    start_ok = f0 >= 0
    if not valid.all():
        start_ok &= valid[:, :-1] & valid[:, 1:]
    end_below = start_ok & (f1 < 0)
    dips = start_ok & (f1 >= 0) & (d[:, :-1] < 0) & (d[:, 1:] > 0)
    r, k = np.nonzero(end_below | dips)
    if not r.size:
        return crossed, t_cross, k_cross
    h, c = _intervals(t, derivs, r, k)
    is_end = end_below[r, k]
    # a dip needs p(s) < 0 somewhere in [0, 1], impossible when c_0 > sum_j |c_j| (j >= 1):
    # those intervals are dropped before the search for the minimum (the result is the same)
    spread = np.abs(c[1])
    for x in c[2:]:
        spread = spread + np.abs(x)
    maybe = is_end | (c[0] - spread < 0)
    r, k, h, is_end = r[maybe], k[maybe], h[maybe], is_end[maybe]
    c = [x[maybe] for x in c]
    if not r.size:
        return crossed, t_cross, k_cross
    zeros = np.zeros_like(h)
    s_min = _root(c, 1, zeros, zeros + 1.0, -1.0)
    s_hi = np.where(is_end, 1.0, s_min)
    below = np.where(is_end, True, poly_eval(c, s_hi) < 0)
    r, k, h, s_hi = r[below], k[below], h[below], s_hi[below]
    c = [x[below] for x in c]
    if not r.size:
        return crossed, t_cross, k_cross
    s = _root(c, 0, np.zeros_like(h), s_hi, 1.0)
    s = np.where(c[0] == 0, 0.0, s)  # p(0) = 0 exactly: crossed at the start
    tc = t[r, k] + s * h
    first = np.r_[True, r[1:] != r[:-1]]  # nonzero is row-major: the first per row
    r, k, tc = r[first], k[first], tc[first]
    crossed[r], t_cross[r], k_cross[r] = True, tc, k
    return crossed, t_cross, k_cross
