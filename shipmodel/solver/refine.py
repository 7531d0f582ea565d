"""The solution between samples (docs/model.md, "Refinement between samples"): the records of
every step, the refinement data at the samples (derivatives from the equations: the septic
Hermite interpolant of each quantity between them), a record's state at any time, the losses
of contact, and, for the ``rk`` kernel's dense output, bisection and golden-section search.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .. import hermite
from .blocks import block_terms
from .equations import (
    LEFT,
    Mode,
    accel,
    contact_forces,
    derivatives,
    force_derivatives,
    kinematics,
    quasi_static,
)

Array = NDArray[np.float64]

_GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0
_GOLDEN_ITERATIONS = 36  # brackets shrink to 3e-8 of a step: the value to ~1e-15 of its scale
_DENSE_BISECTIONS = 60  # a root on the dense output to rounding of its step


class Layout:
    """The rows of the refinement data at a sample: ``q .. q^(5)`` (12 rows, ``(z, theta)``
    pairs), the blocks' ``x .. x^(4)`` (``5 nx``), each load's ``P_i`` and its first three
    derivatives (``4 n_loads``, derivative-major), ``K^-1 F`` and its first three (8), then
    four rows per block quantity (``quantities``: name -> first row)."""

    def __init__(self, nx: int, n_loads: int, names: tuple[str, ...] = ()) -> None:
        self.nx, self.n_loads = nx, n_loads
        self.x = 12
        self.P = 12 + 5 * nx
        self.qs = self.P + 4 * n_loads
        self.quantities = {k: self.qs + 8 + 4 * i for i, k in enumerate(names)}
        self.width = self.qs + 8 + 4 * len(names)

    def state_rows(self, row: int) -> list[int]:
        """The rows of a state component and its first three derivatives (``row`` of
        ``[z, theta, z', theta', x]``)."""
        if row < 4:
            order, comp = divmod(row, 2)
            return [2 * (order + j) + comp for j in range(4)]
        return [self.x + k * self.nx + row - 4 for k in range(4)]


def sample_data(lc, mode: Mode, t: Array, y: Array, on_qs, terms=None, t0=None) -> list:
    """At the times ``t`` [s] (``(R,)``, or ``(S, R)`` samples of a piece) with states ``y``
    (``(d, ...)`` like ``t``): ``q .. q^(5)``, the contact forces and their derivatives, the
    quasi-static response ``K^-1 F`` with its derivatives with the loads ``on_qs`` on the
    deck, along their paths whether or not they are in contact (as the single-load envelope,
    every position up to the departure), the blocks' ``x .. x^(4)`` and their quantities."""
    q, kin, xs = derivatives(lc, mode, t, y, terms, t0)
    P = force_derivatives(lc, mode, q, kin, xs)
    qs = quasi_static(lc, on_qs, kin, 0.0 * q[0][0])
    quants, events = {}, []
    for b in lc.blocks:
        quants.update(b.quantities(lc, mode, q, xs, kin))
        events += b.events(lc, mode, q, xs, kin)
    return [q, P, qs, xs, quants, events]


def pack(data: list, shape: tuple, lay: Layout) -> Array:
    """The refinement data of :func:`sample_data` on the samples ``shape`` as one array
    ``(width, *shape)`` (:class:`Layout`); entries that do not vary are broadcast."""
    q, P, qs, xs, quants = data[:5]
    full = np.empty((lay.width, *shape))
    for j, x in enumerate(x for pair in q for x in pair):
        full[j] = x
    n_loads = lay.n_loads
    for j, x in enumerate(P):
        full[lay.P + n_loads * j : lay.P + n_loads * (j + 1)] = np.moveaxis(x, -1, 0)
    for j, x in enumerate(x for pair in qs for x in pair):
        full[lay.qs + j] = x
    if xs is not None:
        for k in range(5):
            full[lay.x + k * lay.nx : lay.x + (k + 1) * lay.nx] = xs[k]
    for name, row in lay.quantities.items():
        full[row : row + 4] = np.stack(quants[name])
    return full


@dataclass
class Records:
    """Every accepted step of every case, sorted by case and time: the solution anywhere.

    ``case``, ``t0`` [s], ``h`` [s], ``t_end`` (the end of validity: ``t0 + h``, or a loss of
    contact inside the step) [s], ``kernel`` (its code in
    :data:`shipmodel.solver.pieces.KERNEL_CODES`), ``edge`` (the first or last record of its
    piece), ``piece`` (its piece: ``piece_t0`` [s] its start, ``piece_y0 (d, P)`` the state
    there), ``mode`` ``(R, n_loads)``, ``first`` ``(N + 1,)`` (the records of case ``i`` are
    ``first[i]:first[i + 1]``); with eq. (16)'s term the dense output ``coef (7, d, R)`` from
    ``y0 (d, R)``, the state at ``t0``; else the refinement data ``data (W, S)`` at the samples
    of the pieces, the positions in it of each record's start and end (``src0``, ``src1``) and
    ``cut``: the records whose end is a loss of contact inside the step (their end data is not
    a sample's)."""

    case: NDArray[np.int64]
    t0: Array
    h: Array
    t_end: Array
    kernel: NDArray[np.int8]
    edge: NDArray[np.bool_]
    piece: NDArray[np.int64]
    piece_t0: Array
    piece_y0: Array
    mode: Mode
    first: NDArray[np.int64]
    y0: Array | None = None
    coef: Array | None = None
    data: Array | None = None
    src0: NDArray[np.int64] | None = None
    src1: NDArray[np.int64] | None = None
    cut: NDArray[np.bool_] | None = None

    def locate(self, case: NDArray[np.int64], t: Array) -> NDArray[np.int64]:
        """The record of each ``(case, t)``: the last one of the case starting before ``t``
        (the first at ``t = 0``). At a piece boundary this is the piece that ends there, so
        that a load counts as on the deck at the instant it departs. One search on the keys
        ``t0 + case T`` (``T`` beyond every time), then exact steps to the neighbour wherever
        their rounding put it one off."""
        span = 2.0 * max(float(np.max(np.abs(self.t0))), float(np.max(np.abs(t)))) + 1.0
        lo, hi = self.first[case], self.first[case + 1] - 1
        i = np.searchsorted(self.t0 + self.case * span, t + case * span, "left") - 1
        i = np.clip(i, lo, hi)
        while True:
            up = (i < hi) & (self.t0[np.minimum(i + 1, hi)] < t)
            down = (i > lo) & ~(self.t0[i] < t)
            if not (up.any() or down.any()):
                return i
            i = i + up - down


def record_order(case: NDArray[np.int64], t0: Array, n_cases: int) -> NDArray[np.int64]:
    """The order of the records by case, then by start time [s], as
    ``np.lexsort((t0, case))``. The rounds append a case's records in time order, so a
    stable sort by case alone gives it (a radix sort on 16-bit codes); the order of the times
    is checked, and the lexsort taken where it does not hold."""
    key = case.astype(np.int16) if n_cases < 2**15 else case
    order = np.argsort(key, kind="stable")
    cs, ts = case[order], t0[order]
    if bool(((cs[1:] != cs[:-1]) | (ts[1:] >= ts[:-1])).all()):
        return order
    return np.lexsort((t0, case))


def dense_eval(t0: Array, h: Array, y0: Array, coef: Array, t: Array) -> Array:
    """The DOP853 dense output ``(d, Q)`` at ``t`` in steps starting at ``t0`` of length
    ``h`` (``y0 (d, Q)``, ``coef (7, d, Q)``), as scipy's ``Dop853DenseOutput``."""
    x = (t - t0) / h
    y = np.zeros_like(y0)
    for i, c in enumerate(coef[::-1]):
        y = (y + c) * (x if i % 2 == 0 else 1.0 - x)
    return y + y0


class At:
    """The records ``r`` gathered once, to be evaluated at many times (a search): from the
    dense output, or the septic Hermite interpolant of the data at both ends."""

    def __init__(self, lc, rec: Records, r: NDArray[np.int64], lay: Layout) -> None:
        self.r, self.case = r, rec.case[r]
        self.t0, self.h = rec.t0[r], rec.h[r]
        self.mode = rec.mode.take(r)
        self._lc, self._sub = lc, None
        if rec.coef is not None:
            self.coef, self.hermite, self.y0 = rec.coef[:, :, r], None, rec.y0[:, r]
            return
        d = rec.piece_y0.shape[0]
        rows = [lay.state_rows(i) for i in range(d)]
        flat = sorted({j for rr in rows for j in rr})
        a = {j: np.take(rec.data[j], rec.src0[r]) for j in flat}
        b = {j: np.take(rec.data[j], rec.src1[r]) for j in flat}
        self.coef = None
        powers = hermite.hermite_powers(self.h, 4)
        self.hermite = [
            hermite.hermite_coefficients(self.h, [a[j] for j in rr], [b[j] for j in rr], powers)
            for rr in rows
        ]

    @property
    def sub(self):
        """The cases of the records."""
        if self._sub is None:
            self._sub = self._lc.take(self.case)
        return self._sub

    def state(self, t: Array, rows: slice = slice(None)) -> Array:
        """The state's ``rows`` at ``t``, from the dense output or the Hermite interpolant."""
        if self.coef is not None:
            return dense_eval(self.t0, self.h, self.y0[rows], self.coef[:, rows], t)
        s = (t - self.t0) / self.h
        return np.stack([hermite.poly_eval(c, s) for c in self.hermite[rows]])

    def forces(self, t: Array, theta_term: bool, y: Array | None = None) -> tuple[Array, Array]:
        """State ``(d, Q)`` (``y`` if given) and contact forces ``(Q, n_loads)`` [lbf] at
        ``t``."""
        y = self.state(t) if y is None else y
        terms = block_terms(self.sub, self.mode, self.t0)
        zdd, thdd, *_, kin = accel(self.sub, self.mode, t, y, theta_term, terms, self.t0)
        return y, contact_forces(self.sub, self.mode, y, zdd, thdd, kin, theta_term)


def first_separation(lc, mode: Mode, ts: Array, data: list):
    """First sample index ``k`` (``(Nb,)``, -1 if none) at which a mass on the deck has its
    contact force ``P_i`` below zero, the load ``i``, its refined instant [s] and the state
    there ``(d, Nb)`` (NaN where none), from the contact forces and their derivatives at the
    samples (``data`` of :func:`sample_data`): the root of each load's septic Hermite
    interpolant of ``P_i`` (:func:`shipmodel.hermite.first_crossing_below`, which also finds
    a dip below zero between two positive samples), the earliest over the loads; at the first
    sample (``k = 0``) the load with the most negative force leaves at once. The blocks'
    events (:meth:`shipmodel.solver.blocks.StateBlock.events`) are roots of the same kind,
    never at the first sample; the last return is each case's status code for its load
    (:data:`shipmodel.solver.equations.LEFT` for a loss of contact, else the event's)."""
    nb = ts.shape[1]
    P = data[1]  # 4 x (n + 1, Nb, n_loads)
    mass_on = mode.on & lc.is_mass
    k = np.full(nb, -1)
    load = np.full(nb, -1)
    t_hit = np.full(nb, np.inf)
    p0 = np.where(mass_on & (P[0][0] < 0), P[0][0], np.inf)
    at0 = np.isfinite(p0).any(axis=1)
    # every (case, load) in one search (the rows are independent), then the earliest over the
    # loads in their order, as a loop over the loads would take them
    loads, rows = np.nonzero((mass_on & ~at0[:, None]).T)  # load-major
    if rows.size:
        valid = np.ones((rows.size, ts.shape[0]), bool)
        crossed, tcr, kcr = hermite.first_crossing_below(
            ts.T[rows], [P[j][:, rows, loads].T for j in range(4)], valid
        )
        for i in range(lc.n_loads):
            of_i = loads == i
            rows_i, c_i, t_i, k_i = rows[of_i], crossed[of_i], tcr[of_i], kcr[of_i]
            better = c_i & (t_i < t_hit[rows_i])
            r = rows_i[better]
            t_hit[r], load[r], k[r] = t_i[better], i, k_i[better] + 1
    code = np.full(nb, LEFT, np.int8)
    for ev_load, ev_code, f in data[5] if len(data) > 5 else ():
        armed = (ev_load >= 0) & ~at0 & np.isfinite(f[0]).all(axis=0)
        rows = np.nonzero(armed)[0]
        if not rows.size:
            continue
        valid = np.ones((rows.size, ts.shape[0]), bool)
        crossed, tcr, kcr = hermite.first_crossing_below(
            ts.T[rows], [f[j][:, rows].T for j in range(4)], valid
        )
        better = crossed & (tcr < t_hit[rows])
        r = rows[better]
        t_hit[r], load[r], k[r], code[r] = tcr[better], ev_load[r], kcr[better] + 1, ev_code
    load[at0] = np.argmin(p0[at0], axis=1)
    k[at0], t_hit[at0] = 0, ts[0, at0]
    t_hit[k < 0] = np.nan
    return k, load, t_hit, _state_at(data, ts, k, t_hit), code


def _state_at(data: list, ts: Array, k, t_hit) -> Array:
    """The state at the refined instants, from the interpolant of the step before ``k``."""
    q, xs = data[0], data[3]
    d = 4 + (0 if xs is None else xs[0].shape[0])
    y_hit = np.full((d, ts.shape[1]), np.nan)
    inner = np.nonzero(k > 0)[0]
    if not inner.size:
        return y_hit
    ks = k[inner] - 1
    h = ts[ks + 1, inner] - ts[ks, inner]
    s = (t_hit[inner] - ts[ks, inner]) / h
    powers = hermite.hermite_powers(h, 4)
    for row in range(d):
        if row < 4:
            order, comp = divmod(row, 2)
            dv = [q[order + j][comp] for j in range(4)]
        else:
            dv = [xs[j][row - 4] for j in range(4)]
        c = hermite.hermite_coefficients(
            h, [x[ks, inner] for x in dv], [x[ks + 1, inner] for x in dv], powers
        )
        y_hit[row, inner] = hermite.poly_eval(c, s)
    return y_hit


def first_separation_dense(lc, mode: Mode, t0, smp, theta_term: bool, terms=None):
    """As :func:`first_separation`, on a dense output (``smp``: :class:`Samples` of the
    ``rk`` kernel or any with eq. 16's term): a root of ``P_i`` in the step before ``k`` by
    bisection; the state at it by the dense output."""
    ts, Y, acc, dense = smp.ts, smp.Y, smp.acc, smp.dense
    nb = Y.shape[2]
    u, ud, _ = kinematics(lc, mode, ts[..., None])
    kin = (u, ud, lc.Lg[:, None] - u)
    P = contact_forces(lc, mode, Y.transpose(1, 0, 2), acc[:, 0], acc[:, 1], kin, theta_term)
    neg = (P < 0) & (mode.on & lc.is_mass)[None]  # (n + 1, Nb, n_loads)
    any_neg = neg.any(axis=2)
    hit = any_neg.any(axis=0)
    k = np.where(hit, np.argmax(any_neg, axis=0), -1)
    rows = np.nonzero(hit)[0]
    load = np.full(nb, -1)
    t_hit = np.full(nb, np.nan)
    y_hit = np.full((Y.shape[1], nb), np.nan)
    if not rows.size:
        return k, load, t_hit, y_hit
    kr = k[rows]
    at_start = kr == 0
    p_k = np.where(neg[kr, rows], P[kr, rows], np.inf)
    load[rows] = np.argmin(p_k, axis=1)
    t_hit[rows[at_start]] = t0[rows[at_start]]
    inner = rows[~at_start]
    if inner.size:
        ki = k[inner] - 1
        sub, sm = lc.take(inner), mode.take(inner)
        tr = None if terms is None else terms.take(inner)
        h = ts[ki + 1, inner] - ts[ki, inner]
        y0, coef = Y[ki, :, inner].T, dense[ki, :, :, inner].transpose(1, 2, 0)
        cand = neg[ki + 1, inner]  # every load that goes negative in this step
        best_t = np.full(inner.size, np.inf)
        best_i = np.full(inner.size, -1)
        for i in range(lc.n_loads):
            rows_i = cand[:, i]
            if not rows_i.any():
                continue
            a_, b_ = ts[ki, inner].copy(), ts[ki + 1, inner].copy()
            for _ in range(_DENSE_BISECTIONS):
                mid = 0.5 * (a_ + b_)
                y = dense_eval(ts[ki, inner], h, y0, coef, mid)
                zdd, thdd, *_, kn = accel(sub, sm, mid, y, theta_term, tr, t0[inner])
                below = contact_forces(sub, sm, y, zdd, thdd, kn, theta_term)[:, i] < 0
                a_, b_ = np.where(below, a_, mid), np.where(below, mid, b_)
            better = rows_i & (b_ < best_t)
            best_t, best_i = np.where(better, b_, best_t), np.where(better, i, best_i)
        t_hit[inner], load[inner] = best_t, best_i
        y_hit[:, inner] = dense_eval(ts[ki, inner], h, y0, coef, best_t)
    return k, load, t_hit, y_hit


def golden_max(fn, at: At, a: Array, b: Array) -> tuple[Array, Array]:
    """Maximum of ``fn(at, t)`` over ``[a, b]`` per record (golden-section search; a step is
    short against the periods, so the quantity is unimodal on it)."""
    c, d = b - _GOLDEN * (b - a), a + _GOLDEN * (b - a)
    fc, fd = fn(at, c), fn(at, d)
    for _ in range(_GOLDEN_ITERATIONS):
        left = fc > fd
        a, b = np.where(left, a, c), np.where(left, d, b)
        c, d = np.where(left, b - _GOLDEN * (b - a), d), np.where(left, c, a + _GOLDEN * (b - a))
        new = fn(at, np.where(left, c, d))
        fc, fd = np.where(left, new, fd), np.where(left, fc, new)
    return np.where(fc >= fd, fc, fd), np.where(fc >= fd, c, d)


def extremum(lc, rec: Records, lay: Layout, fn, valid, lo: Array, hi: Array, n_cases: int):
    """Largest value of ``fn`` per case over the records ``valid`` clipped to the window
    ``[lo, hi]`` of the case [s], and its time; NaN where a case has no valid record.

    ``fn`` is sampled at both ends of every step (one-sided at a piece boundary, where the
    accelerations and the contact forces jump). Every local maximum of those samples is
    refined by golden-section search in the steps on either side of it, so a peak between
    samples is found wherever it lies, not only near the largest sample."""
    ta = np.maximum(rec.t0, lo[rec.case])
    tb = np.minimum(rec.t_end, hi[rec.case])
    idx = np.nonzero(valid & (tb >= ta))[0]
    value, t_at = np.full(n_cases, np.nan), np.full(n_cases, np.nan)
    if not idx.size:
        return value, t_at
    case = rec.case[idx]
    at = At(lc, rec, idx, lay)
    v = np.column_stack([fn(at, ta[idx]), fn(at, tb[idx])]).ravel()  # start, end, ...
    tv = np.column_stack([ta[idx], tb[idx]]).ravel()
    cv = np.repeat(case, 2)
    prev = np.r_[-np.inf, v[:-1]]
    nxt = np.r_[v[1:], -np.inf]
    prev[1:][cv[1:] != cv[:-1]] = -np.inf
    nxt[:-1][cv[1:] != cv[:-1]] = -np.inf
    peak = np.nonzero((v >= prev) & (v >= nxt))[0]
    pos = peak // 2
    side = np.where(peak % 2 == 0, -1, 1)  # the step on the other side of the sample
    other = pos + side
    ok = (other >= 0) & (other < idx.size)
    other = np.clip(other, 0, idx.size - 1)
    ok &= case[other] == case[pos]
    flagged = np.unique(np.concatenate([pos, other[ok]]))
    r = idx[flagged]
    g, gt = golden_max(fn, At(lc, rec, r, lay), ta[r], tb[r])
    vals = np.concatenate([v, g])
    times = np.concatenate([tv, gt])
    cases = np.concatenate([cv, case[flagged]])
    order = np.lexsort((-vals, cases))
    head = order[np.r_[True, cases[order][1:] != cases[order][:-1]]]
    value[cases[head]], t_at[cases[head]] = vals[head], times[head]
    return value, t_at
