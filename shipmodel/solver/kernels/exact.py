"""The ``exact`` kernel: pieces with constant coefficients, solved exactly."""

from __future__ import annotations

import numpy as np

from ..arith import step_exponential_distinct
from ..equations import first_order
from . import PieceKernel, Round, Run, Samples, hermite_dense


class ExactKernel(PieceKernel):
    """Constant coefficients (no mass moving on the deck, the blocks' terms constant): the
    first-order system ``y' = A y + b0 + b1 s + b2 s^2`` (``s = t - t0``; moving forces make
    the forcing polynomial) has the particular solution ``y_p = p0 + p1 s + p2 s^2``
    (:func:`shipmodel.solver.equations.first_order`); the rest is ``exp(A (t - t0))``
    applied to ``y0 - y_p(t0)``, stepped by the exact step map ``exp(A h)``. Its steps are
    spaced for the septic Hermite interpolation between samples alone."""

    name = "exact"

    def spacing(self, x_rk, x_int):
        return np.broadcast_to(x_int, np.shape(x_rk))

    def solve(self, rd: Round, plan) -> list[Samples]:
        run = Run(rd, plan)
        g = run.g
        lc, mode, terms = rd.group(g)
        if rd.particular is not None and (rd.at[g] >= 0).all():
            (p0, p1, p2), a = _tree_take(rd.particular, rd.at[g])
        else:
            (p0, p1, p2), a = first_order(lc, mode, rd.t0[g], terms)
        step = step_exponential_distinct(a * run.h)
        d = a.shape[0]
        yh = np.empty((run.ts.shape[0], d, g.size))
        yh[0] = rd.y0[:, g] - p0
        for k, act in enumerate(run.active):  # every group's recurrence at once
            c = slice(0, int(act))
            yh[k + 1, :, c] = step[:, 0, c] * yh[k, 0, c]
            for j in range(1, d):
                yh[k + 1, :, c] += step[:, j, c] * yh[k, j, c]
        out = []
        for p, (ts, yg) in enumerate(run.split(yh)):
            n, gp = plan[p]
            cols = slice(run.start[p], run.start[p] + gp.size)
            s = ts - rd.t0[gp][None, :]
            Y = yg.copy()
            for r in range(d):
                Y[:, r] += p0[r, cols] + p1[r, cols] * s + p2[r, cols] * s * s
            smp = Samples(ts, Y)
            out.append(hermite_dense(rd, gp, smp, run.h[cols]) if rd.dense else smp)
        return out


def _tree_take(x, idx):
    """``x[..., idx]`` leaf by leaf of nested tuples of arrays."""
    if isinstance(x, tuple):
        return tuple(_tree_take(v, idx) for v in x)
    return x[..., idx]
