"""The ``maps`` kernel: pieces linear in the state with time-dependent coefficients."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ...hermite import horner
from ...model import stiffness_entries
from ..blocks import poly_at
from ..dop853 import N_STAGES, NODES, step_maps_into
from ..equations import coefficient_polynomials, take
from . import PieceKernel, Round, Run, Samples, hermite_dense
from .rows import BlockRows

Array = NDArray[np.float64]

#: Steps whose maps are built at once: their stages (about 2 kB a step) stay in the cache.
_BLOCK = 1024
#: Blocks whose stage coefficients are formed together (fewer, longer numpy passes).
_COEF_BLOCKS = 8


class MapsKernel(PieceKernel):
    """The DOP853 step maps (:func:`shipmodel.solver.dop853.step_maps_into`) of every step of
    every group of a round in one vectorised pass, then a scan ``Y[k + 1] = Phi_k Y[k]`` per
    group. The coefficients are polynomials in the time inside a piece
    (:func:`shipmodel.solver.equations.coefficient_polynomials`, the blocks' terms), so the
    (step, case) entries of the groups lie side by side on one flat axis, in blocks of
    :data:`_BLOCK`, each entry's arithmetic elementwise from its case's coefficients: a case's
    maps do not depend on the cases beside it, and numpy's per-pass overhead is paid once a
    round. Its steps meet both the integrator's and the interpolation's spacing."""

    name = "maps"

    def spacing(self, x_rk, x_int):
        return np.minimum(x_rk, x_int)

    def solve(self, rd: Round, plan) -> list[Samples]:
        run = Run(rd, plan)
        active = run.active
        step_at, col, t_k, t_0, h_k, sub, terms, polys = linear_entries(rd, run)
        d = rd.y0.shape[0]
        phi = build_maps(sub, polys, terms, col, (t_k, t_0, h_k), d)
        # the scan, every group at once: sample k + 1 of the active[k] leading columns
        width = run.g.size
        state_at = np.concatenate([[0], width + step_at])
        Y = np.empty((d + 1, state_at[-1]))
        Y[:d, :width], Y[d] = rd.y0[:, run.g], 1.0
        scan_maps(phi, step_at, active, Y, state_at)
        out = []
        for p, (n, g) in enumerate(plan):
            at = state_at[: n + 1][:, None] + run.start[p] + np.arange(g.size)[None, :]
            ts = run.ts[: n + 1, run.start[p] : run.start[p] + g.size]
            smp = Samples(ts, np.ascontiguousarray(Y[:d, at].transpose(1, 0, 2)))
            out.append(hermite_dense(rd, g, smp, run.h[run.start[p] : run.start[p] + g.size])
                       if rd.dense else smp)  # fmt: skip
        return out


def linear_entries(rd: Round, run: Run):
    """The (step, piece) entries of a run of linear pieces, step-major over the leading runs
    (entry ``e``: step ``k`` of the run's column ``col[e]``, the entries of step ``k`` from
    ``step_at[k]``), their steps' starts ``t_k``, pieces' starts ``t_0`` and lengths ``h_k``
    [s], and the run's cases ``sub``, block ``terms`` and coefficient polynomials ``polys``
    (M12, M21 and Cd12 negated: exactly, Horner's sums change sign), as the ``maps`` and
    ``states`` kernels take them."""
    active, n_max = run.active, int(run.n[0])
    step_at = np.concatenate([[0], np.cumsum(active)])
    col = np.arange(step_at[-1]) - np.repeat(step_at[:-1], active)
    k_of = np.repeat(np.arange(n_max), active)
    t_k, t_0, h_k = run.ts[k_of, col], run.ts[0, col], run.h[col]
    sub, sm = take(rd.lc, run.g), take(rd.mode, run.g)
    terms = None if rd.terms is None else rd.terms.take(run.g)
    polys = coefficient_polynomials(sub, sm, rd.t0[run.g])
    for j in (1, 2, 4):
        polys[j] = [-x for x in polys[j]]
    return step_at, col, t_k, t_0, h_k, sub, terms, polys


def scan_maps(phi: Array, step_at, active, Y: Array, state_at) -> None:
    """``Y[:, state_at[k + 1] + c] = Phi [y, 1]`` for the ``active[k]`` leading columns ``c``
    of every step ``k``, ``Phi = phi[:, :, step_at[k] + c]``: the products ``(d + 1, d, a)``
    summed over their leading axis, in order (the summed axis outermost in memory: numpy
    then adds its rows in order whatever the number of columns)."""
    d = phi.shape[0]
    tmp = np.empty((d + 1, d, int(active[0]) if len(active) else 0))
    for k in range(len(active)):
        a, lo, hi = int(active[k]), state_at[k], state_at[k + 1]
        step = phi[:, :, step_at[k] : step_at[k] + a].transpose(1, 0, 2)
        np.multiply(step, Y[:, None, lo : lo + a], out=tmp[:, :, :a])
        np.add.reduce(tmp[:, :, :a], axis=0, out=Y[:d, hi : hi + a])


def build_maps(sub, polys, terms, col, times, d: int) -> Array:
    """The step maps ``(d, d + 1, E)`` of the entries whose cases are ``col (E,)`` (in
    ``sub``, with its ``polys`` and ``terms``), steps from ``t_k`` of length ``h_k`` in the
    pieces starting at ``t_0`` [s] (``times``), in blocks of :data:`_BLOCK` steps."""
    t_k, t_0, h_k = times
    n_e = col.size
    phi = np.empty((d, d + 1, n_e))
    block = max(1, min(n_e, _BLOCK))
    size = d * (d + 1) * block
    scratch = (np.empty(N_STAGES * size), np.empty(size), np.empty(size))
    span = _COEF_BLOCKS * block
    sparse = terms is not None and d > 4  # the blocks' rows by their own terms
    tmp = np.empty((d - 4, d + 1, block)) if sparse else None
    piece_rows = BlockRows(terms, d) if sparse else None
    for lo0 in range(0, n_e, span):
        hi0 = min(n_e, lo0 + span)
        # the stage times as the DOP853 loop forms them, as offsets from the piece's start
        st = t_k[None, lo0:hi0] + NODES[:, None] * h_k[None, lo0:hi0]
        c, s = col[lo0:hi0], st - t_0[lo0:hi0]
        coef = stage_rows(sub, polys, terms, c, s, d, accel_only=sparse)
        rows = varying = None
        if sparse:
            rows = piece_rows.take(c)
            varying = piece_rows.varying(c, s)
        for lo in range(lo0, hi0, block):
            hi = min(hi0, lo + block)
            part = slice(lo - lo0, hi - lo0)
            fn = None
            if sparse:
                fn = _block_stage(rows, varying, tmp[..., : hi - lo], part)
            step_maps_into(coef[..., part], h_k[lo:hi], phi[:, :, lo:hi], scratch=scratch,
                           blocks=fn)  # fmt: skip
    return phi


def _block_stage(rows, varying, tmp, part):
    """:func:`step_maps_into`'s ``blocks``: the rows of the blocks' states of a stage."""

    def fn(i, rs, x, out):
        v = None if varying is None else varying[i][..., part]
        rows.apply_maps(rs, x, v, out, tmp, part)

    return fn


def stage_rows(lc, polys, terms, c, s, d: int, accel_only: bool = False):
    """The rows of ``A`` below the first two (:func:`step_maps_into`'s ``coef``) at the
    stage offsets ``s (N_STAGES, E)`` [s] of the entries whose cases are ``c``; with
    ``accel_only`` the two acceleration rows alone (the ``states`` kernel's); ``terms`` are
    the pieces' (taken at ``c`` here)."""
    m11, nm12, nm21, m22, nc12, c22, f1, f2 = (horner([x[c] for x in p], s) for p in polys)
    det = m11 * m22 - nm12 * nm21
    i11, i12, i21, i22 = m22 / det, nm12 / det, nm21 / det, m11 / det
    K = [np.asarray(x)[c] for x in stiffness_entries(lc)]
    E, b = np.asarray(lc.E)[c], np.asarray(lc.b)[c]
    coef = np.empty((N_STAGES, 2 if accel_only else d - 2, d + 1, c.size))
    for r, (ia, ib) in enumerate(((i11, i12), (i21, i22))):
        np.subtract(ia * -K[0], ib * K[2], out=coef[:, r, 0])
        np.subtract(ia * -K[1], ib * K[3], out=coef[:, r, 1])
        np.subtract(ib * E, ia * b, out=coef[:, r, 2])
        np.subtract(ia * nc12, ib * c22, out=coef[:, r, 3])
        np.add(ia * f1, ib * f2, out=coef[:, r, d])
    if terms is not None:
        _block_rows(terms, c, s, (i11, i12, i21, i22), coef, d, accel_only)
    return coef


def _terms_at(terms, c, s, names) -> dict:
    """The terms ``names`` of the entries whose pieces are ``c (E,)`` at ``s (N_STAGES, E)``
    (only these terms taken at ``c``: a realisation's ``Ax`` is ``nx^2`` a piece): a term
    constant in its piece (one power) as a broadcast view ``(*rows, 1, E)`` of its
    coefficients (the values :func:`shipmodel.solver.blocks.poly_at` gives, without their
    copy per stage)."""
    out = {}
    for name in names:
        a = getattr(terms, name)
        if a is None:
            out[name] = None
        elif a.shape[0] == 1:
            out[name] = np.take(a[0], c, axis=-1)[..., None, :]
        else:
            out[name] = poly_at(np.take(a, c, axis=-1), s)
    return out


def _block_rows(terms, c, s, inv, coef, d: int, accel_only: bool = False) -> None:
    """The blocks' part of the stage rows: ``-M^-1 (dK, dCd, Cx)`` and ``M^-1 dF`` added to
    the acceleration rows, and (unless ``accel_only``) the blocks' own rows ``[Xq, Xv, Ax,
    fx]``."""
    names = ("Cx", "dK", "dCd", "dF") + (() if accel_only else ("Xq", "Xv", "Ax", "fx"))
    at = _terms_at(terms, c, s, names)
    i11, i12, i21, i22 = inv
    for r, (ia, ib) in enumerate(((i11, i12), (i21, i22))):
        for name, lo in (("dK", 0), ("dCd", 2)):
            if at[name] is not None:
                for j in range(2):
                    coef[:, r, lo + j] -= ia * at[name][0, j] + ib * at[name][1, j]
        for j in range(d - 4):
            coef[:, r, 4 + j] = -(ia * at["Cx"][0, j] + ib * at["Cx"][1, j])
        if at["dF"] is not None:
            coef[:, r, d] += ia * at["dF"][0] + ib * at["dF"][1]
    if accel_only:
        return
    xr = slice(2, d - 2)
    coef[:, xr, 0:2] = np.moveaxis(at["Xq"], 2, 0)
    coef[:, xr, 2:4] = np.moveaxis(at["Xv"], 2, 0)
    coef[:, xr, 4:d] = np.moveaxis(at["Ax"], 2, 0)
    coef[:, xr, d] = np.moveaxis(at["fx"], 1, 0)
