"""The metrics: per case and per load, over the windows of the run (docs/model.md, "Metrics and
windows" and "Time scale, windows and the end of the run"), refined between samples.

Every quantity of every window is refined in one pass (:func:`shipmodel.hermite.
interval_maxima_many`) from the refinement data at both ends of every record, except with
eq. (16)'s term, whose pieces are searched on their dense output (golden section). The free
vibration after the last load has gone is exact (:func:`shipmodel.solver.free.free_maxima`).
"""

from __future__ import annotations

from functools import partial

import numpy as np
from numpy.typing import NDArray

from .. import hermite
from ..model import free_duration
from .blocks import block_terms
from .equations import Mode, kinematics, lsum, quasi_static, rate
from .free import bare_matrix, free_maxima
from .refine import At, Layout, Records, extremum, pack, sample_data
from .steps import interp_spacing, step_count

Array = NDArray[np.float64]


class _Rows:
    """Rows ``j`` of the data ``(W, S)`` at the positions ``src`` (``data[j, src]``), each
    gathered once, on its first use (the metrics read only some of the rows), with ``patch``
    (positions, their rows ``(W, P)``) written over them."""

    def __init__(self, data: Array, src: NDArray[np.int64], patch: tuple | None = None):
        self._data, self._src, self._patch = data, src, patch
        self._rows: dict[int, Array] = {}

    def __getitem__(self, j: int) -> Array:
        got = self._rows.get(j)
        if got is None:
            got = self._data[j][self._src]  # a 1-d gather: fancy indexing beats np.take
            if self._patch is not None:
                got[self._patch[0]] = self._patch[1][j]
            self._rows[j] = got
        return got


def end_data(lc, rec: Records, r, t: Array, leave: Array, lay: Layout) -> Array:
    """The refinement data ``(W, R)`` at the times ``t`` [s] in the records ``r``."""
    at = At(lc, rec, r, lay)
    on_qs = at.sub.present & ((at.t0 + 0.5 * at.h)[:, None] < leave[at.case])
    terms = block_terms(at.sub, at.mode, at.t0)
    data = sample_data(at.sub, at.mode, t, at.state(t), on_qs, terms, at.t0)
    return pack(data, (r.size,), lay)


class _Ends:
    """The refinement data at both ends of every record, computed once; the windows
    ``[lo, hi]`` [s] per case reuse it, recomputing only the ends of the records that a window
    clips (those of all windows in one pass)."""

    def __init__(self, lc, rec: Records, leave: Array, lay: Layout):
        self._lc, self._rec, self._leave, self._lay = lc, rec, leave, lay
        cut = np.nonzero(rec.cut)[0]  # the ends at a loss of contact: recomputed there
        patch = (cut, self._packed(cut, rec.t_end[cut])) if cut.size else None
        self._base = [_Rows(rec.data, rec.src0), _Rows(rec.data, rec.src1, patch)]

    def _packed(self, r: NDArray[np.int64], t: Array) -> Array:
        return end_data(self._lc, self._rec, r, t, self._leave, self._lay)

    def windows(self, bounds: dict[str, tuple[Array, Array]]) -> dict[str, _Window]:
        """The windows ``name -> (lo, hi)`` (per case [s]) as :class:`_Window`."""
        rec = self._rec
        plans, moved_r, moved_t = {}, [], []
        for name, (lo, hi) in bounds.items():
            ta = np.maximum(rec.t0, lo[rec.case])
            tb = np.minimum(rec.t_end, hi[rec.case])
            idx = np.nonzero(tb >= ta)[0]
            ta, tb = ta[idx], tb[idx]
            moved = [np.nonzero(ta != rec.t0[idx])[0], np.nonzero(tb != rec.t_end[idx])[0]]
            plans[name] = (idx, ta, tb, moved)
            moved_r += [idx[moved[0]], idx[moved[1]]]
            moved_t += [ta[moved[0]], tb[moved[1]]]
        r_all, t_all = np.concatenate(moved_r), np.concatenate(moved_t)
        if r_all.size:  # each clipped end (record, time) once
            order = np.lexsort((t_all, r_all))
            new = np.r_[True, (np.diff(r_all[order]) != 0) | (np.diff(t_all[order]) != 0)]
            slot = np.empty(r_all.size, np.int64)
            slot[order] = np.cumsum(new) - 1
            data = self._packed(r_all[order][new], t_all[order][new])
        out, at = {}, 0
        for name, (idx, ta, tb, moved) in plans.items():
            patches = []
            for m in moved:
                patches.append((m, data[:, slot[at : at + m.size]] if m.size else None))
                at += m.size
            every = idx.size == len(rec.t0)
            out[name] = _Window(idx, rec.case[idx], ta, tb, self._base, patches, every)
        return out


class _Window:
    """The records ``idx`` of every case inside a window, clipped to ``[ta, tb]`` [s], with
    the refinement data at both ends: the records' own, except at the ends the window clips
    (``patches``: per end, the positions and their data)."""

    def __init__(self, idx, case, ta, tb, base: list, patches: list, every: bool) -> None:
        self.idx, self.case, self.ta, self.tb = idx, case, ta, tb
        self._base, self._patches, self._every = base, patches, every
        self._rows: list[dict[int, Array]] = [{}, {}]
        self._masks: dict[int, tuple] = {}  # id(valid) -> (valid, selection, rows, ends)
        self._scaled: dict[tuple, tuple] = {}  # (id(scale), id(valid)) -> scale, rows over it

    def row(self, side: int, j: int) -> Array:
        """Row ``j`` of the data at the start (``side = 0``) or end of every record."""
        got = self._rows[side].get(j)
        if got is None:
            pos, data = self._patches[side]
            base = self._base[side][j]
            got = base[self.idx] if not self._every else base.copy() if pos.size else base
            if pos.size:
                got[pos] = data[j]
            self._rows[side][j] = got
        return got

    def quantity(self, row0: int, step: int, sign: float, scale: Array, valid=None) -> tuple:
        """``sign`` times row ``row0 + step k`` (the ``k``-th derivative) over ``scale`` of the
        record's case, over the window's records (or those of ``valid``, a mask over all
        records), as a quantity of :func:`shipmodel.hermite.interval_maxima_many`. The rows of
        one mask are gathered once for all the quantities that share it."""
        sel, rows = None, self._rows
        case, ta, tb = self.case, self.ta, self.tb
        if valid is not None:
            key = id(valid)
            if key not in self._masks:
                sel = np.nonzero(valid[self.idx])[0]
                ends = (case[sel], ta[sel], tb[sel])
                self._masks[key] = (valid, sel, [{}, {}], ends)
            _, sel, rows, (case, ta, tb) = self._masks[key]
        # the scaled rows over every record of the quantity, once for both signs: 1.0 x is x
        # and (-x) / s is -(x / s), exactly
        key = (id(scale), id(valid))
        if key not in self._scaled:
            self._scaled[key] = (scale, valid, scale[case], [{}, {}])
        _, _, sc, scaled = self._scaled[key]

        def get(side: int, k: int, r: NDArray[np.int64] | None) -> Array:
            j = row0 + step * k
            x = rows[side].get(j) if sel is not None else self.row(side, j)
            if x is None:
                x = rows[side][j] = self.row(side, j)[sel]
            if r is not None:
                return sign * x[r] / sc[r]
            if sign not in (1.0, -1.0):
                return sign * x / sc
            y = scaled[side].get(j)
            if y is None:
                y = scaled[side][j] = x / sc
            return y if sign == 1.0 else -y

        return case, ta, tb, get


def _windows(lc, info: dict):
    """The time scale ``t_ref`` [s] of ``tau``, the end of the contact phase ``t_contact`` [s]
    and the windows of the metrics."""
    leave, separated, t_sep, t_run = info["leave"], info["separated"], info["t_sep"], info["t_run"]
    gone = np.where(separated, t_sep, leave)
    all_gone = np.where(lc.present, np.isfinite(gone), True).all(axis=1)
    # tau's scale: the last departure over the bow or stern (as t1 for one load, whether or
    # not a load lost contact before), or the end of the run when a load stays on the deck
    all_leave = np.where(lc.present, np.isfinite(leave), True).all(axis=1)
    t_ref = np.where(all_leave, np.where(lc.present, leave, 0.0).max(axis=1), t_run)
    # the contact phase lasts until the last load is gone (departure or loss of contact)
    t_contact = np.where(all_gone, np.where(lc.present, gone, 0.0).max(axis=1), t_run)
    zero = np.zeros(len(lc))
    windows = {"contact": (zero, t_contact), "run": (zero, t_run), "ref": (zero, t_ref)}
    return t_ref, t_contact, all_gone, gone, windows


def _hermite_maxima(lc, rec, info, lay: Layout, windows, weights) -> dict:
    """Every quantity's refined maximum and its time, keyed ``(kind, row, sign)``, in one
    pass: the state over the contact phase, the quasi-static response over ``t_ref``, each
    load's contact force while on the deck, the blocks' quantities over the contact phase."""
    z_st, th_st = info["z_st"], info["theta_st"]
    win = _Ends(lc, rec, info["leave"], lay).windows(windows)
    # K^-1 F is linear in t inside a piece where no load accelerates: its extremes there are
    # at the piece's ends, which its first and last records hold
    # (a mask that keeps most records costs more gathers than it saves)
    qs = rec.edge | (rec.mode.run & (np.take(lc.acc, rec.case, axis=0) != 0)).any(axis=1)
    qs = qs if 2 * np.count_nonzero(qs) < qs.size else None
    ref = win["ref"]
    spec = {
        ("state", 0, 1.0): win["contact"].quantity(0, 2, 1.0, z_st),
        ("state", 1, 1.0): win["contact"].quantity(1, 2, 1.0, th_st),
        ("state", 1, -1.0): win["contact"].quantity(1, 2, -1.0, th_st),
        ("qs", 0, 1.0): ref.quantity(lay.qs, 2, 1.0, z_st, qs),
        ("qs", 1, 1.0): ref.quantity(lay.qs + 1, 2, 1.0, th_st, qs),
        ("qs", 1, -1.0): ref.quantity(lay.qs + 1, 2, -1.0, th_st, qs),
    }
    for i in range(lc.n_loads):
        on, w_i = rec.mode.on[:, i], weights[:, i]
        for sg in (1.0, -1.0):
            spec[("force", i, sg)] = win["run"].quantity(lay.P + i, lc.n_loads, sg, w_i, on)
    one = np.ones(len(lc))
    for name, row in lay.quantities.items():
        for sg in (1.0, -1.0):
            spec[(name, 0, sg)] = win["contact"].quantity(row, 1, sg, one)
    maxima = hermite.interval_maxima_many(list(spec.values()), len(lc))
    return dict(zip(spec, maxima, strict=True))


def _dense_maxima(lc, rec, info, lay: Layout, windows, weights) -> dict:
    """:func:`_hermite_maxima` with eq. (16)'s term: golden-section search on the dense
    output (the blocks' quantities from the state's values)."""
    z_st, th_st, leave = info["z_st"], info["theta_st"], info["leave"]
    every = np.ones(len(rec.t0), bool)

    def ext(fn, window, valid=every):
        return extremum(lc, rec, lay, fn, valid, *windows[window], len(lc))

    def state(at, t, row, scale, sg):
        return sg * at.state(t, slice(row, row + 1))[0] / scale[at.case]

    def qs(at: At, t, row, scale, absolute):
        on = at.sub.present & ((at.t0 + 0.5 * at.h)[:, None] < leave[at.case])
        u, u1, u2 = kinematics(at.sub, Mode(on, at.mode.run, at.mode.t_frozen), t[:, None])
        v = quasi_static(at.sub, on, (u1, u2, at.sub.Lg[:, None] - u), 0.0 * t)[0][row]
        return np.abs(v / scale[at.case]) if absolute else v / scale[at.case]

    def quantity(at: At, t, name, sg):
        y, got = at.state(t), {}
        for b in at.sub.blocks:
            got.update(b.quantities(at.sub, at.mode, [y[0:2], y[2:4]], [y[4:]], None))
        return sg * got[name][0]

    out = {
        ("state", 0, 1.0): ext(partial(state, row=0, scale=z_st, sg=1.0), "contact"),
        ("state", 1, 1.0): ext(partial(state, row=1, scale=th_st, sg=1.0), "contact"),
        ("state", 1, -1.0): ext(partial(state, row=1, scale=th_st, sg=-1.0), "contact"),
        ("qs", 0): ext(partial(qs, row=0, scale=z_st, absolute=False), "ref"),
        ("qs", 1): ext(partial(qs, row=1, scale=th_st, absolute=True), "ref"),
    }
    for i in range(lc.n_loads):
        for sg in (1.0, -1.0):

            def force(at: At, t, i=i, sg=sg):
                return sg * at.forces(t, True)[1][:, i] / weights[at.case, i]

            out[("force", i, sg)] = ext(force, "run", rec.mode.on[:, i])
    for name in lay.quantities:
        for sg in (1.0, -1.0):
            out[(name, 0, sg)] = ext(partial(quantity, name=name, sg=sg), "contact")
    return out


def _qs_max(hm: dict, row: int, absolute: bool) -> Array:
    """The quasi-static response's maximum along the loads' paths, whether or not they are in
    contact (as the single-load envelope, over every position up to the departure); of its
    magnitude with ``absolute``."""
    if ("qs", row) in hm:  # from the dense output
        return hm[("qs", row)][0]
    signs = (1.0, -1.0) if absolute else (1.0,)
    return np.maximum.reduce([hm[("qs", row, sg)][0] for sg in signs])


def case_metrics(lc, rec: Records, info: dict, settings, theta_term: bool, lay: Layout):
    """The per-case and per-load metrics of the run (:data:`shipmodel.solver.result.METRICS`,
    ``t_end``, the blocks' ``{name}_max``, ``{name}_min``; :data:`LOAD_METRICS`), the time
    scale ``t_ref`` [s] and the end of the contact phase ``t_contact`` [s]."""
    z_st, th_st = info["z_st"], info["theta_st"]
    t_ref, t_contact, all_gone, gone, windows = _windows(lc, info)
    weights = np.where(lc.present, lc.m * lc.g0[:, None], 1.0)  # padding: never valid
    for b in lc.blocks:
        weights = b.weights(lc, weights)
    maxima = _dense_maxima if theta_term else _hermite_maxima
    hm = maxima(lc, rec, info, lay, windows, weights)
    out: dict[str, NDArray] = {}
    out["z_max_norm"], tz = hm[("state", 0, 1.0)]
    out["z_max_norm_free"], out["theta_absmax_norm_free"] = _free_metrics(
        lc, info, all_gone, settings
    )
    (th_hi, t_hi), (th_lo, t_lo) = hm[("state", 1, 1.0)], hm[("state", 1, -1.0)]
    out["theta_max_norm"], out["theta_min_norm"] = th_hi, -th_lo
    out["theta_absmax_norm"] = np.maximum(th_hi, th_lo)
    out["tau_theta_absmax"] = np.where(th_hi >= th_lo, t_hi, t_lo) / t_ref
    out["tau_z_max"] = tz / t_ref
    lm = _load_metrics(lc, info, hm, gone, t_ref, out)
    out["z_qs_max_norm"] = np.maximum(1.0, _qs_max(hm, 0, False))
    out["theta_qs_absmax_norm"] = np.maximum(1.0, _qs_max(hm, 1, True))
    for name in lay.quantities:
        out[f"{name}_max"] = hm[(name, 0, 1.0)][0]
        out[f"{name}_min"] = -hm[(name, 0, -1.0)][0]
    maxima = {name: hm[(name, 0, 1.0)] for name in lay.quantities}
    for b in lc.blocks:
        lm.update(b.load_metrics(lc, rec, info, maxima))
    paper = info["paper"]
    out.update(
        z_st=z_st,
        theta_st=th_st,
        t1=t_ref,
        v0_norm=np.where(paper, lc.v0[:, 0] / np.sqrt(lc.L * lc.g0), np.nan),
        mass_ratio=lsum(np.where(lc.present, lc.m, 0.0)) / lc.M_ref,
        n_steps=info["n_steps"],
        t_end=info["t_run"],
        general=~paper,
    )
    return out, lm, t_ref, t_contact


def _load_metrics(lc, info: dict, hm: dict, gone, t_ref, out: dict) -> dict:
    """The per-load metrics and, over the loads, the case's contact-force metrics and its
    first loss of contact (into ``out``)."""
    n_cases, n_loads = len(lc), lc.n_loads
    separated, t_sep, leave = info["separated"], info["t_sep"], info["leave"]
    p_min = np.full((n_cases, n_loads), np.nan)
    p_max = np.full((n_cases, n_loads), np.nan)
    t_pmin = np.full((n_cases, n_loads), np.nan)
    for i in range(n_loads):
        p_max[:, i] = hm[("force", i, 1.0)][0]
        neg, t_pmin[:, i] = hm[("force", i, -1.0)]
        p_min[:, i] = -neg
    # a load that loses contact has 0 as its minimum (the refined value there is ~1e-16)
    p_min = np.where(separated, 0.0, p_min)
    t_pmin = np.where(separated, t_sep, t_pmin)
    lm = {"P_min_ratio": p_min, "P_max_ratio": p_max, "separated": separated}
    lm["t_sep"] = np.where(separated, t_sep, np.nan)
    lm["tau_sep"] = lm["t_sep"] / t_ref[:, None]
    lm["t_leave"] = np.where(lc.present & np.isfinite(gone), gone, np.nan)
    lm["tau_leave"] = lm["t_leave"] / t_ref[:, None]
    heading = np.where(lc.v0 != 0, np.sign(lc.v0), np.sign(lc.acc))
    dep = np.where(np.isfinite(leave), np.where(heading > 0, 0, 1), 3)
    lm["departure"] = np.where(separated, 2, dep).astype(np.int8)
    pm = np.where(lc.present, p_min, np.inf)
    first = np.argmin(pm, axis=1)
    rows = np.arange(n_cases)
    out["P_min_ratio"] = pm[rows, first]
    out["tau_P_min"] = t_pmin[rows, first] / t_ref
    # over the loads with a contact phase (one that lifts off at t = 0 has none: NaN)
    top = np.where(lc.present & ~np.isnan(p_max), p_max, -np.inf).max(axis=1)
    out["P_max_ratio"] = np.where(top > -np.inf, top, np.nan)
    out["separated"] = separated.any(axis=1)
    first_sep = np.where(separated, t_sep, np.inf).min(axis=1)
    out["tau_sep"] = np.where(out["separated"], first_sep, np.nan) / t_ref
    return lm


def _free_metrics(lc, info: dict, all_gone, settings) -> tuple[Array, Array]:
    """The maxima of the free vibration after the last load has gone, exactly, over the free
    window (:func:`shipmodel.solver.free.free_maxima`; NaN when a load stays), at the
    calibration's sample spacing."""
    window = free_duration(lc, settings.free_periods)
    off = np.zeros(lc.m.shape, bool)
    zero = np.zeros(len(lc))
    rho = rate(lc, Mode(off, off, 0.0 * lc.m), zero)
    x = min(interp_spacing(0.1 * settings.rtol), 0.7)
    n_free = step_count(window * rho, x, 8)
    paper = info["paper"]
    if paper.any():
        n_paper = step_count(window * rho, interp_spacing(settings.rtol), 8)
        n_free = np.where(paper, n_paper, n_free)
    t_gone = np.where(all_gone, info["t_gone"], np.inf)  # = t_contact
    return free_maxima(
        bare_matrix(lc),
        info["y_gone"],
        t_gone,
        (info["z_st"], info["theta_st"]),
        window,
        n_free,
        settings.max_entries,
    )
