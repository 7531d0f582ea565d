"""The one driver: the pieces of all cases (:mod:`shipmodel.solver.pieces`) advanced in
rounds, grouped by kernel and step count, each group solved by its kernel
(:mod:`shipmodel.solver.kernels`), the losses of contact located and the pieces cut there, the
records of every step stitched (:mod:`shipmodel.solver.refine`). Every operation is
elementwise over the cases, so a case's numbers are those it gets alone.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..parameters import ParameterError
from .arith import ladder
from .blocks import StateBlock
from .equations import LEFT, Mode, static_scale, static_state, take
from .kernels import KERNELS, OPTIONS, Round, Samples
from .metrics import case_metrics
from .pieces import (
    EXACT,
    KERNEL_CODES,
    Plan,
    budget_error,
    check_budget,
    decay_time,
    piece_steps,
    plan_run,
    tail_state,
)
from .refine import (
    Layout,
    Records,
    first_separation,
    first_separation_dense,
    pack,
    record_order,
    sample_data,
)
from .result import SolveResult, empty_result
from .series import series
from .settings import SolverSettings
from .steps import step_count, steps_for

Array = NDArray[np.float64]

#: The padding a batch of a round's groups may add in the per-sample pass: its table (the
#: longest group's samples times the batch's columns) at most this multiple of its own.
PAD_RATIO = 1.5


@dataclass
class RunState:
    """Per case: the current time [s] and state, the loads' status and losses of contact,
    the steps taken, when every load was gone (``t_gone``, ``y_gone``) and when the bare hull's
    free vibration began (``t_free``, ``y_free``); the records' parts and the refinement data's
    blocks (``n_flat`` columns so far)."""

    t_cur: Array
    y_cur: Array
    status: NDArray[np.int8]
    t_sep: Array
    n_steps: NDArray[np.int64]
    t_free: Array
    y_free: Array
    t_gone: Array
    y_gone: Array
    parts: list = field(default_factory=list)
    blocks: list = field(default_factory=list)
    n_flat: int = 0
    pieces: list = field(default_factory=list)
    n_pieces: int = 0

    def piece(self, t0: Array, y0: Array) -> NDArray[np.int64]:
        """New pieces starting at ``t0`` [s] in the states ``y0 (d, P)``: their ids."""
        self.pieces.append((t0, y0))
        self.n_pieces += t0.size
        return np.arange(self.n_pieces - t0.size, self.n_pieces)

    @classmethod
    def start(cls, y_st: Array, n_loads: int) -> RunState:
        d, n = y_st.shape
        return cls(
            t_cur=np.zeros(n),
            y_cur=y_st.copy(),
            status=np.zeros((n, n_loads), np.int8),
            t_sep=np.full((n, n_loads), np.nan),
            n_steps=np.zeros(n, np.int64),
            t_free=np.full(n, np.inf),
            y_free=np.full((d, n), np.nan),
            t_gone=np.full(n, np.inf),
            y_gone=np.full((d, n), np.nan),
        )


def run(lc, plan: Plan, settings, theta_term: bool, kernel: str, lay: Layout, first=None):
    """Every case integrated to the end of its run: the records and the final run state
    (``first``: the first round's pieces when the budget's check formed them)."""
    st = RunState.start(plan.y_st, lc.n_loads)
    for b in lc.blocks:  # the loads a block holds off the deck at t = 0 (a touch-down later)
        s0 = b.initial_status(lc)
        if s0 is not None and s0.any():
            st.status = np.where(s0 != 0, s0, st.status).astype(np.int8)
            first = None  # the first round's pieces were planned with every load on the deck
    while True:
        active = np.nonzero(st.t_cur < plan.t_run)[0]
        if not active.size:
            break
        if _transitions(lc, st, active):
            first = None  # a status changed: the first round's pieces are planned anew
        args = (lc, plan, st, active, settings, theta_term, kernel, first)
        rd, code, n, tail_end = _next_round(*args)
        first = None
        if rd is None:
            continue
        _solve_round(lc, rd, code, n, tail_end, st, lay)
    return _records(st, len(lc)), st


def _transitions(lc, st: RunState, active) -> bool:
    """The blocks' transitions (:meth:`shipmodel.solver.blocks.StateBlock.transition`) at the
    start of the active cases' pieces; whether any status changed."""
    changed = False
    for b in lc.blocks:
        if type(b).transition is StateBlock.transition:
            continue
        status, y = b.transition(take(lc, active), st.t_cur[active], st.status[active],
                                 st.y_cur[:, active])  # fmt: skip
        changed |= bool((status != st.status[active]).any())
        st.status[active], st.y_cur[:, active] = status, y
    return changed


def _next_round(lc, plan: Plan, st: RunState, active, settings, theta_term, kernel, first):
    """The pieces of a round: each active case's next piece, its mode, kernel and steps; the
    cases whose hull is bare for good leave the rounds (None when none is left)."""
    sub = take(lc, active)
    tc = st.t_cur[active]
    tn = np.where(plan.marks[active] > tc[:, None], plan.marks[active], np.inf).min(axis=1)
    if first is None:
        first = piece_steps(sub, plan, active, tc, tn, st.status[active], theta_term, kernel)
    mode, terms, code, n = first
    # every load gone for good: from here the hull is bare, and its free vibration is exact
    # (a block's load not landed yet or in the air, before its departure, may still come)
    later = (st.status[active] > LEFT) & sub.present & (tc[:, None] < plan.leave[active])
    off = ~mode.on.any(axis=1) & ~later.any(axis=1)
    first_off = off & ~np.isfinite(st.t_gone[active])
    st.t_gone[active[first_off]] = tc[first_off]
    st.y_gone[:, active[first_off]] = st.y_cur[:, active[first_off]]
    # the rest of the run takes no steps once every load has also passed its kinematic
    # departure (the quasi-static envelope follows the paths up to there)
    passed = np.where(sub.present, plan.leave[active] <= tc[:, None], True).all(axis=1)
    bare = off & passed
    if bare.any():
        done = active[bare]
        st.t_free[done], st.y_free[:, done] = tc[bare], st.y_cur[:, done]
        st.t_cur[done] = plan.t_run[done]
        live = np.nonzero(~bare)[0]
        if not live.size:
            return None, None, None, None
        active, sub, mode = active[live], sub.take(live), mode.take(live)
        tc, tn, n, code = tc[live], tn[live], n[live], code[live]
        terms = None if terms is None else terms.take(live)
    rd = Round(sub, mode, tc, tn, st.y_cur[:, active], terms, theta_term, dense=theta_term)
    rd.active, rd.leave = active, plan.leave[active]
    tail_end = _tails(rd, plan, code, n, settings)
    budget_error(st.n_steps[active] + n, settings.max_steps, active)
    return rd, code, n, tail_end


def _tails(rd: Round, plan: Plan, code, n, settings) -> Array:
    """A long constant piece (loads parked, forces moving; not the paper's model, no blocks):
    once its transient has decayed below a hundredth of rtol the rest is the particular
    solution, one exact step. Shortens those pieces in ``rd`` and ``n`` in place; returns the
    pieces' real ends (NaN for the others)."""
    tail_end = np.full(len(code), np.nan)
    ok = (code == EXACT) & ~plan.paper[rd.active]
    ex = np.nonzero(ok)[0] if not (rd.theta_term or rd.terms is not None) else []
    if not len(ex):
        return tail_end
    span = rd.t1[ex] - rd.t0[ex]
    y_st = plan.y_st[:, rd.active[ex]]
    t_d, pre = decay_time(
        take(rd.lc, ex), take(rd.mode, ex), rd.t0[ex], rd.y0[:, ex], (y_st[0], y_st[1]),
        0.01 * settings.rtol,
    )  # fmt: skip
    rd.particular, rd.at = pre, np.full(len(code), -1)
    rd.at[ex] = np.arange(ex.size)
    t_d = np.maximum(t_d, 8.0 * span / n[ex])  # the transient keeps a few samples
    saved = n[ex] * (1.0 - t_d / span)
    long = np.nonzero((t_d < span) & (saved > 16))[0]
    if long.size:
        sel = ex[long]
        tail_end[sel] = rd.t1[sel]
        rd.t1 = rd.t1.copy()
        rd.t1[sel] = rd.t0[sel] + t_d[long]
        n[sel] = step_count(n[sel] * t_d[long] / span[long], 1.0, settings.min_steps)
    return tail_end


def _solve_round(lc, rd: Round, code, n, tail_end, st: RunState, lay: Layout) -> None:
    """Solve the round's groups, find their losses of contact, and record them."""
    key = 3 * n + code
    keys = np.unique(key)
    groups: dict[int, tuple] = {}
    for c, name in enumerate(KERNEL_CODES):
        plan = [(int(k) // 3, np.nonzero(key == k)[0]) for k in keys if k % 3 == c]
        if plan:
            for (nk, g), smp in zip(plan, KERNELS[name].solve(rd, plan), strict=True):
                groups[int(nk) * 3 + c] = (nk, g, smp)
    ordered = [groups[int(k)] for k in keys]
    seps = _round_data(rd, ordered, st, lay) if not rd.theta_term else {}
    for gi, (nk, g, smp) in enumerate(ordered):
        if rd.theta_term:
            gl, gm, terms = rd.group(g)
            k, load, t_hit, y_hit = first_separation_dense(
                gl, gm, rd.t0[g], smp, True, terms
            )
            base, code_ev = None, np.full(g.size, LEFT, np.int8)
        else:
            start, width, k, load, t_hit, y_hit, code_ev = seps[gi]
            # the flat position of sample (step s, column c) in the block: s width + c
            base = start + width * np.arange(nk + 1)[:, None] + np.arange(g.size)
        _record_group(rd, g, nk, smp, k, t_hit, base, code, st)
        _advance(lc, rd, g, nk, smp, (k, load, t_hit, y_hit, code_ev), tail_end, st, lay)


def _sample_batches(sizes: list[tuple[int, int]]) -> list[list[int]]:
    """The groups of a round (``sizes``: each one's steps ``n`` and pieces) in batches for
    the per-sample pass, which pads a batch's groups to its longest: groups taken by
    increasing ``n``, each joining the batch before it while the padded table stays within
    :data:`PAD_RATIO` of the batch's own samples (a speed sweep's round spans 16 to 725
    steps)."""
    batches: list[list[int]] = []
    own = width = 0
    for i in sorted(range(len(sizes)), key=lambda j: sizes[j][0]):
        n, w = sizes[i]
        if batches and (n + 1) * (width + w) <= PAD_RATIO * (own + (n + 1) * w):
            batches[-1].append(i)
            own, width = own + (n + 1) * w, width + w
        else:
            batches.append([i])
            own, width = (n + 1) * w, w
    return batches


def _round_data(rd: Round, groups: list, st: RunState, lay: Layout) -> dict:
    """The refinement data at the samples of every group of the round and their losses of
    contact, batch by batch: the groups' samples side by side as the columns of one table
    ``(n + 1, width)`` (a shorter group's last sample repeated: intervals of no length, no
    candidate), its rows flat (sample ``s`` of column ``c`` at ``s width + c``) joining the
    run's data. Returns per group its columns' start in the data, the width, its losses."""
    seps = {}
    for batch in _sample_batches([(x[0], x[1].size) for x in groups]):
        part = [groups[i] for i in batch]
        g_all = np.concatenate([x[1] for x in part])
        width = g_all.size
        if len(part) == 1:  # one group: its own samples
            ts, Y = part[0][2].ts, part[0][2].Y
        else:
            n_max = max(x[0] for x in part)
            ts = np.empty((n_max + 1, width))
            Y = np.empty((n_max + 1, rd.y0.shape[0], width))
            lo = 0
            for nk, g, smp in part:
                cols = slice(lo, lo + g.size)
                ts[: nk + 1, cols], Y[: nk + 1, :, cols] = smp.ts, smp.Y
                ts[nk + 1 :, cols], Y[nk + 1 :, :, cols] = smp.ts[-1], smp.Y[-1]
                lo += g.size
        gl, gm, terms = rd.group(g_all)
        leave = rd.leave[g_all]
        on_qs = gl.present & ((0.5 * (rd.t0[g_all] + rd.t1[g_all]))[:, None] < leave)
        data = sample_data(gl, gm, ts, Y.transpose(1, 0, 2), on_qs, terms, rd.t0[g_all])
        k, load, t_hit, y_hit, code_ev = first_separation(gl, gm, ts, data)
        full = pack(data, ts.shape, lay)
        lo = 0
        for i in batch:
            cols = slice(lo, lo + groups[i][1].size)
            seps[i] = (st.n_flat + lo, width, k[cols], load[cols], t_hit[cols], y_hit[:, cols],
                       code_ev[cols])  # fmt: skip
            lo = cols.stop
        st.blocks.append(full.reshape(full.shape[0], -1))
        st.n_flat += st.blocks[-1].shape[1]
    return seps


def _record_group(rd: Round, g, nk: int, smp: Samples, k, t_hit, base, code, st) -> None:
    """The records of a group's steps: all, or those up to the one holding its loss of
    contact (its end cut there); step-major."""
    cases, gm = rd.active[g], take(rd.mode, g)
    ts, Y = smp.ts, smp.Y
    keep = np.where(k < 0, nk, np.maximum(k, 0))
    si, ci = np.nonzero(np.arange(int(nk))[:, None] < keep[None, :])
    t_end = ts[si + 1, ci]
    cut = (k[ci] > 0) & (si == k[ci] - 1)
    t_end[cut] = t_hit[ci[cut]]
    part = dict(
        piece=st.piece(rd.t0[g], rd.y0[:, g])[ci],
        case=cases[ci],
        t0=ts[si, ci],
        h=ts[si + 1, ci] - ts[si, ci],
        t_end=t_end,
        edge=(si == 0) | (si == keep[ci] - 1),
        on=gm.on[ci],
        run=gm.run[ci],
        t_frozen=gm.t_frozen[ci],
        status=gm.status[ci],
        kernel=np.full(si.size, code[g[0]], np.int8),
    )
    if base is None:  # the dense output: from the state at each step's start
        part.update(y0=Y[si, :, ci].T, coef=smp.dense[si, :, :, ci].transpose(1, 2, 0))
    else:
        part.update(src0=base[si, ci], src1=base[si + 1, ci], cut=cut)
    st.parts.append(part)
    st.n_steps[cases] += keep


def _advance(lc, rd: Round, g, nk: int, smp: Samples, sep, tail_end, st, lay) -> None:
    """Move the group's cases on: to the end of their piece (and through its decayed tail),
    or to their first event: a loss of contact, whose load leaves the deck, or a block's event
    (its load takes the event's status code, which the block's transition acts on)."""
    k, load, t_hit, y_hit, code_ev = sep
    cases = rd.active[g]
    done = k < 0
    st.t_cur[cases[done]] = rd.t1[g][done]
    st.y_cur[:, cases[done]] = smp.Y[int(nk), :, done].T
    tails = np.nonzero(done & np.isfinite(tail_end[g]))[0]
    if tails.size:
        _tail_records(lc, rd, g[tails], tail_end[g][tails], st, lay)
    sep_ = np.nonzero(~done)[0]
    if sep_.size:
        cs = cases[sep_]
        st.status[cs, load[sep_]] = code_ev[sep_]
        lost = code_ev[sep_] == LEFT
        st.t_sep[cs[lost], load[sep_][lost]] = t_hit[sep_][lost]
        st.t_cur[cs] = t_hit[sep_]
        at = k[sep_] > 0
        st.y_cur[:, cs] = np.where(at, y_hit[:, sep_], smp.Y[0, :, sep_].T)


def _tail_records(lc, rd: Round, gt, t_end, st: RunState, lay: Layout) -> None:
    """The decayed rest of constant pieces, one exact step each, and its record."""
    ct = rd.active[gt]
    sub, mt = take(rd.lc, gt), take(rd.mode, gt)
    t0 = rd.t1[gt]
    y1, yp = tail_state(sub, mt, t0, t_end, st.y_cur[:, ct])
    ts = np.stack([t0, t_end])
    on_qs = sub.present & ((0.5 * (t0 + t_end))[:, None] < rd.leave[gt])
    data = sample_data(sub, mt, ts, yp.transpose(1, 0, 2), on_qs)
    full = pack(data, ts.shape, lay)
    tail_at = st.n_flat + np.arange(gt.size)  # (W, 2, n) flat: s n + c
    st.blocks.append(full.reshape(full.shape[0], -1))
    st.n_flat += st.blocks[-1].shape[1]
    st.parts.append(
        dict(
            piece=st.piece(t0, yp[0]),
            case=ct,
            t0=t0,
            h=t_end - t0,
            t_end=t_end,
            src0=tail_at,
            src1=tail_at + gt.size,
            cut=np.zeros(gt.size, bool),
            edge=np.ones(gt.size, bool),
            on=mt.on,
            run=mt.run,
            t_frozen=mt.t_frozen,
            status=mt.status,
            kernel=np.full(gt.size, EXACT, np.int8),
        )
    )
    st.n_steps[ct] += 1
    st.t_cur[ct], st.y_cur[:, ct] = t_end, y1


def _records(st: RunState, n_cases: int) -> Records:
    """Every part's records, sorted by case and time (the parts and the data's blocks handed
    over: the run state keeps neither)."""
    parts, st.parts = st.parts, []

    def cat(k):
        return np.concatenate([p[k] for p in parts], axis=-1 if k in ("y0", "coef") else 0)

    order = record_order(cat("case"), cat("t0"), n_cases)
    # np.take: a gather along an axis, twice as fast as fancy indexing; the refinement data
    # stays where the rounds put it (the records point into it)
    srt = {k: np.take(cat(k), order, axis=-1 if k in ("y0", "coef") else 0) for k in parts[0]}
    parts.clear()
    data, blocks, st.blocks = None, st.blocks, []
    if blocks:
        data = blocks[0] if len(blocks) == 1 else np.concatenate(blocks, axis=1)
    del blocks
    first = np.searchsorted(srt["case"], np.arange(n_cases + 1))
    return Records(
        **{k: srt.pop(k) for k in ("case", "t0", "h", "t_end", "kernel", "edge", "piece")},
        y0=srt.get("y0"),
        piece_t0=np.concatenate([p[0] for p in st.pieces]),
        piece_y0=np.concatenate([p[1] for p in st.pieces], axis=1),
        mode=Mode(srt.pop("on"), srt.pop("run"), srt.pop("t_frozen"), srt.pop("status")),
        first=first,
        coef=srt.get("coef"),
        data=data,
        src0=srt.get("src0"),
        src1=srt.get("src1"),
        cut=srt.get("cut"),
    )


def is_paper(lc, theta_term: bool) -> NDArray[np.bool_]:
    """Cases that are the paper's model: one load, moving at constant speed from ``t = 0``
    (then neither the tangential push nor, with ``h = 0`` or the option off, eq. 16's term
    acts), and no blocks."""
    one = lc.present.sum(axis=1) == 1
    j = np.argmax(lc.present, axis=1)
    rows = np.arange(len(lc))
    ok = (lc.acc[rows, j] == 0) & (lc.t_start[rows, j] == 0) & (lc.v0[rows, j] > 0)
    if theta_term:
        ok &= ~lc.is_mass[rows, j] | (lc.h[rows, j] == 0)
    return one & ok & (not lc.blocks)


def paper_steps(lc, paper: NDArray[np.bool_], settings) -> NDArray[np.int64]:
    """The contact phase's steps of the paper's cases (:func:`shipmodel.solver.steps.
    steps_for`, on the ladder; ``settings.fixed_steps`` when given), 0 for the others."""
    out = np.zeros(len(lc), np.int64)
    idx = np.nonzero(paper)[0]
    if not idx.size:
        return out
    if settings.fixed_steps is not None:
        out[idx] = settings.fixed_steps
        return out
    out[idx] = ladder(steps_for(lc.take(idx), settings))
    return out


def solve(
    cases,
    settings: SolverSettings | None = None,
    tau: ArrayLike | None = None,
    *,
    kernel: str = "auto",
    general: bool = False,
) -> SolveResult:
    """Solve N cases: the contact of every load, its loss, departures, parking, the free
    vibration after the last departure, the metrics and, with ``tau``, the time series.

    Parameters
    ----------
    cases : :class:`shipmodel.cases.LoadCases` (one load or many per case, and the blocks of
        extra states of their physics)
    settings : accuracy target (``rtol``), free-vibration window, step bounds, eq. (16)'s term
    tau : normalised times ``t / t1`` [-] of the time series, or None (``t1`` is the last
        departure, or the end of the run when a load stays on the deck)
    kernel : the kernels of the pieces, one of :data:`shipmodel.solver.kernels.OPTIONS`
        (``auto``; the others for tests and convergence studies: the results agree to rtol)
    general : give the paper's model the several-loads calibration of the step rule too
        (for tests; the results agree to rtol)

    Returns
    -------
    SolveResult
        The run ends ``free_periods`` periods of the slowest mode of the bare hull after the
        last kinematic instant reached on the deck, and no earlier than twice that instant
        when every load leaves, so that ``tau`` in [0, 2] is covered.
    """
    settings = settings or SolverSettings()
    theta_term = settings.theta_term
    if kernel not in OPTIONS:
        raise ParameterError("kernel", kernel, f"expected one of {', '.join(OPTIONS)}")
    tau_grid = None if tau is None else np.asarray(tau, float).ravel()
    if tau_grid is not None and (
        tau_grid.size == 0 or not np.isfinite(tau_grid).all() or tau_grid.min() < 0
    ):
        raise ParameterError("tau", tau, "expected a non-empty grid of finite tau >= 0")
    n_cases, n_loads = len(cases), cases.n_loads
    for b in cases.blocks:
        if theta_term and not getattr(b, "takes_theta_term", True):
            raise ParameterError("theta_term", True, f"not derived for {type(b).__name__}'s loads")
    if not n_cases:
        return empty_result(0, n_loads, tau_grid)
    rec, info, lay = solve_records(cases, settings, kernel, general)
    metrics, lm, t_ref, t_contact = case_metrics(cases, rec, info, settings, theta_term, lay)
    pad = ~cases.present
    for k in ("P_min_ratio", "P_max_ratio", "tau_sep", "t_sep", "t_leave", "tau_leave"):
        lm[k][pad] = np.nan
    if tau_grid is None:
        return SolveResult(metrics, lm)
    s, ls = series(cases, rec, info, t_ref, t_contact, tau_grid, theta_term, lay)
    for b in cases.blocks:
        ls.update(b.load_series(cases, s))
    return SolveResult(metrics, lm, tau_grid, s, ls)


def solve_records(cases, settings: SolverSettings, kernel: str = "auto", general: bool = False):
    """The run of every case (:func:`solve` before its metrics and series): the records of
    every step, the run's data per case (``info``) and the refinement data's layout."""
    theta_term = settings.theta_term
    paper = np.zeros(len(cases), bool) if general else is_paper(cases, theta_term)
    y_st = static_state(cases)
    scale = static_scale(cases, y_st)
    n_paper = paper_steps(cases, paper, settings)
    plan = plan_run(cases, settings, theta_term, paper, n_paper, y_st, scale)
    first = check_budget(cases, plan, theta_term, kernel, settings.max_steps)
    names = tuple(k for b in cases.blocks for k in b.quantity_names)
    lay = Layout(cases.n_extra, cases.n_loads, names)
    rec, st = run(cases, plan, settings, theta_term, kernel, lay, first)
    info = dict(
        z_st=scale[0], theta_st=scale[1], leave=plan.leave, t_run=plan.t_run, paper=paper,
        separated=st.status == LEFT, t_sep=st.t_sep, n_steps=st.n_steps, t_free=st.t_free,
        y_free=st.y_free, t_gone=st.t_gone, y_gone=st.y_gone,
    )  # fmt: skip
    return rec, info, lay
