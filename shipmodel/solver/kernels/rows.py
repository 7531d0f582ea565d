"""The rows of the blocks' states in a DOP853 stage, ``x' = Xq q + Xv q' + Ax x + fx``, from
their constant and time-dependent terms (:class:`BlockRows`): for the ``states`` kernel (on a
state) and the ``maps`` kernel (on a stage matrix)."""

from __future__ import annotations

import copy

import numpy as np
from numpy.typing import NDArray

from ..blocks import poly_at

Array = NDArray[np.float64]


def sum_rows(terms: Array, out: Array) -> None:
    """``sum_j terms[j]`` into ``out`` in the order of ``j``: ``np.add.reduce`` over the
    leading axis adds its rows in order while the rest of the array holds two entries or more
    (a lone entry would make the summed axis the inner one, summed pairwise from eight terms
    on); every caller's rows are at least two, or its terms fewer than eight."""
    np.add.reduce(terms, axis=0, out=out)


class BlockRows:
    """The blocks' rows ``x' = Xq q + Xv q' + Ax x + fx`` of a run's pieces (or of the
    entries of a block of step maps), split by the terms' shapes into the terms constant in
    a piece (one power of ``s``: the columns of ``Xq``, ``Xv``, ``fx`` that are nonzero
    somewhere, and the nonzero diagonals of ``Ax``) and the time-dependent columns, formed at
    the stages (:meth:`varying`). The order of the sums (constant columns, diagonals by
    offset, time-dependent columns) follows from the shapes alone, so a piece's numbers do
    not depend on the pieces beside it; a term left out is zero for every piece here, and
    would add exact zeros."""

    def __init__(self, terms, d: int) -> None:
        nx = d - 4
        self.terms, self.nx, self.d = terms, nx, d
        # per column of [q, q', x, 1]: its coefficients (p, nx, W)
        by_col = [terms.Xq[:, :, j] for j in range(2)] + [terms.Xv[:, :, j] for j in range(2)]
        self.dense: list[tuple[int, Array]] = []  # (column, (nx, W)) constant
        self.vary: list[int] = []  # the time-dependent columns
        for j, c in enumerate(by_col + [terms.fx]):
            col = j if j < 4 else d
            if c.shape[0] > 1:  # by its shape alone: the order of the sums is the batch's
                self.vary.append(col)
            elif c[0].any():
                self.dense.append((col, c[0]))
        ax = terms.Ax
        self.diags: list[tuple[int, Array]] = []  # (offset, (nx, W)) of the constant Ax
        if ax.shape[0] > 1:
            self.vary += list(range(4, d))
        else:
            a0 = ax[0]
            r = np.arange(nx)
            for o in range(-(nx - 1), nx):
                ok = (r + o >= 0) & (r + o < nx)
                dg = np.zeros((nx, a0.shape[-1]))
                dg[ok] = a0[r[ok], r[ok] + o]
                if dg.any():
                    self.diags.append((o, dg))
        self.n_terms = len(self.dense) + len(self.diags) + len(self.vary)

    def varying(self, c, s) -> Array | None:
        """The time-dependent columns at the stage offsets ``s (N_STAGES, E)`` [s] of the
        entries whose pieces are ``c``: ``(N_STAGES, nx, n_vary, E)``, or None."""
        if not self.vary:
            return None
        t = self.terms
        parts = []
        for col in self.vary:
            if col < 2:
                a = t.Xq[:, :, col]
            elif col < 4:
                a = t.Xv[:, :, col - 2]
            elif col < self.d:
                a = t.Ax[:, :, col - 4]
            else:
                a = t.fx
            a = np.take(a, c, axis=-1)  # this column alone at the entries
            parts.append(np.moveaxis(poly_at(a, s), 1, 0))  # (N_STAGES, nx, E)
        return np.stack(parts, axis=2)

    def take(self, c) -> BlockRows:
        """The rows of the entries whose pieces are ``c (E,)`` (the maps kernel's steps): the
        same terms in the same order, their coefficients taken at ``c`` (the time-dependent
        columns: :meth:`varying` of this object, with ``c``)."""
        out = copy.copy(self)
        out.dense = [(col, v[:, c]) for col, v in self.dense]
        out.diags = [(o, v[:, c]) for o, v in self.diags]
        out.terms = None
        return out

    def apply(self, S, varying, w, a: int, out) -> None:
        """``x'`` at a stage state ``S (d + 1, a)`` into ``out (nx, a)``: every term's
        product into the scratch, then their sum in order."""
        nx, m = self.nx, 0
        blk = w.blk[:, :, :a]
        for col, c in self.dense:
            np.multiply(c[:, :a], S[col], out=blk[m])
            m += 1
        x = S[4 : self.d]
        for o, dg in self.diags:
            if o == 0:
                np.multiply(dg[:, :a], x, out=blk[m])
            elif o > 0:
                np.multiply(dg[: nx - o, :a], x[o:], out=blk[m, : nx - o])
            else:
                np.multiply(dg[-o:, :a], x[: nx + o], out=blk[m, -o:])
            m += 1
        for v, col in enumerate(self.vary):
            np.multiply(varying[:, v], S[col], out=blk[m])
            m += 1
        if m <= 1:
            out[...] = blk[0]
        else:
            sum_rows(blk[:m], out)

    def apply_maps(self, rs, x, varying, out: Array, tmp: Array, part: slice) -> None:
        """The blocks' rows of a stage of the step maps, ``out (nx, d + 1, E)`` from the rows
        ``rs`` of the stage matrix ``S_i`` (each ``(d + 1, E)``; the augmentation's row
        ``[0, ..., 0, 1]`` is the constant's; ``x (nx, d + 1, E)`` its rows of the blocks'
        states), the entries ``part`` of this block's pieces: every term in the order of
        :meth:`apply` (a zero diagonal's exact zeros left out)."""
        nx, d = self.nx, self.d
        out.fill(0.0)

        def add(c, col, rows=slice(None), src=None):
            if col == d:  # the constant: its column alone
                out[rows, d] += c
                return
            t = tmp[: out[rows].shape[0]]
            np.multiply(c[:, None, :], rs[col][None] if src is None else src, out=t)
            out[rows] += t

        for col, c in self.dense:
            add(c[:, part], col)
        for o, dg in self.diags:
            if o >= 0:
                add(dg[: nx - o, part], 4, slice(0, nx - o), x[o:])
            else:
                add(dg[-o:, part], 4, slice(-o, nx), x[: nx + o])
        for v, col in enumerate(self.vary):
            add(varying[:, v], col)
