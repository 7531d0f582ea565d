"""The ``states`` kernel: pieces linear in the state with blocks of extra states, stepped as
states (not as step maps).

The same DOP853 steps as :mod:`shipmodel.solver.kernels.maps` (the same groups side by side,
longest first, the same stage times), but each step advances the state itself,
``K_i = A(t_i) y_i + b(t_i)``, ``y_i = y + h sum_j a_ij K_j``, ``y_{k+1} = y + h sum_i b_i
K_i``, sequentially over the steps and vectorised over the pieces still stepping. For a
linear system this is the step map applied to the state, ``Phi_k [y, 1]``, equal to rounding;
its work per stage is the products of the nonzero coefficients with the state, where the map
costs ``O(d^2 (d + 1))``: for ``d = 20`` (a radiation block of order 16) some 30 times fewer
(12 stages of ~220 products a piece against ~8,400).

The acceleration rows (time-dependent: ``M`` with masses moving) are formed at every stage of
a block of steps at once, as the maps kernel forms them; the blocks' own rows ``[Xq, Xv, Ax,
fx]`` are applied per piece from their constant coefficients (a term constant in the piece:
one product per stage; ``Ax`` by its nonzero diagonals, the radiation realisation's 1 x 1 and
2 x 2 blocks) and only their time-dependent columns are formed per stage. Every sum runs in a
fixed order (:func:`shipmodel.solver.kernels.rows.sum_rows`), so a piece's numbers do
not depend on the pieces beside it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import DOP853

from ..dop853 import N_STAGES, NODES
from . import PieceKernel, Round, Run, Samples, hermite_dense
from .maps import linear_entries, stage_rows
from .rows import BlockRows, sum_rows

Array = NDArray[np.float64]

#: (step, piece) entries whose stage coefficients are formed at once.
_SPAN = 4096


def longest(d: int) -> int:
    """The most steps of a piece that ``auto`` gives this kernel, for a state of ``d``
    (:func:`shipmodel.solver.pieces.piece_steps`; a longer piece goes by its maps): the
    kernel's steps follow one another, each about a fixed cost (its ~150 numpy passes), where
    the maps of a piece's steps are built side by side at ``~d^2 (d + 1)`` products each;
    measured on the Cummins and landing sweeps (docs/model.md, "Numerical methods"). The
    choice is the piece's own, so a case's numbers do not depend on the cases beside it."""
    return int(_LONGEST * (d / 20.0) ** 3)


#: :func:`longest` at ``d = 20`` (the Table 1 hull's radiation of order 16): the best of 256,
#: 512 and 1,024 on its 2,000-speed sweep (the runner's chunks are 2,048 cases), as good as
#: 256 on 400 speeds.
_LONGEST = 512


class StatesKernel(PieceKernel):
    """DOP853 at a fixed step on the state, every group of a round together (docstring of
    :mod:`shipmodel.solver.kernels.states`); its steps meet both the integrator's and the
    interpolation's spacing, as the maps kernel's."""

    name = "states"

    def spacing(self, x_rk, x_int):
        return np.minimum(x_rk, x_int)

    def solve(self, rd: Round, plan) -> list[Samples]:
        run = Run(rd, plan)
        active, n_max = run.active, int(run.n[0])
        step_at, col, t_k, t_0, h_k, sub, terms, polys = linear_entries(rd, run)
        d, width = rd.y0.shape[0], run.g.size
        rows = BlockRows(terms, d) if d > 4 else None
        Y = np.empty((n_max + 1, d, width))
        Y[0] = rd.y0[:, run.g]
        work = _Work(d, width, rows)
        lo0 = hi0 = 0
        coef = varying = None
        for k in range(n_max):
            a, e0 = int(active[k]), int(step_at[k])
            if step_at[k + 1] > hi0:  # the stage coefficients of the next steps
                k1 = max(k + 1, int(np.searchsorted(step_at, e0 + _SPAN, "right")) - 1)
                lo0, hi0 = e0, int(step_at[min(k1, n_max)])
                c = col[lo0:hi0]
                st = t_k[None, lo0:hi0] + NODES[:, None] * h_k[None, lo0:hi0]
                s = st - t_0[lo0:hi0]
                coef = stage_rows(sub, polys, terms, c, s, d, accel_only=True)
                varying = None if rows is None else rows.varying(c, s)
            ents = slice(e0 - lo0, e0 - lo0 + a)
            vk = None if varying is None else varying[..., ents]
            _step(Y[k, :, :a], run.h[:a], coef[..., ents], vk, rows, work, a, Y[k + 1, :, :a])
        out = []
        for p, (n, g) in enumerate(plan):
            cols = slice(run.start[p], run.start[p] + g.size)
            smp = Samples(run.ts[: n + 1, cols], Y[: n + 1, :, cols].copy())
            out.append(hermite_dense(rd, g, smp, run.h[cols]) if rd.dense else smp)
        return out


class _Work:
    """The scratch arrays of the steps (sliced to the pieces stepping)."""

    def __init__(self, d: int, width: int, rows) -> None:
        self.K = np.empty((N_STAGES, d, width))
        self.T = np.empty((N_STAGES, d, width))  # the weighted stages
        self.S = np.empty((d + 1, width))  # the stage state, augmented with 1
        self.S[d] = 1.0
        self.acc = np.empty((d + 1, 2, width))  # the acceleration rows' products
        self.blk = None
        if rows is not None:  # zeros where a shifted diagonal has no entry: never written
            self.blk = np.zeros((max(rows.n_terms, 1), d - 4, width))


#: The DOP853 tableau's rows (stage i: its weights on stages 0 .. i - 1) and the solution's.
_A_ROWS = [np.asarray(DOP853.A[i, :i], float)[:, None, None] for i in range(N_STAGES)]
_B_ROW = np.asarray(DOP853.B, float)[:, None, None]


def _step(y, h, coef, varying, rows, w: _Work, a: int, out) -> None:
    """One DOP853 step of the states ``y (d, a)`` into ``out``: ``coef (N_STAGES, 2, d + 1,
    a)`` the acceleration rows at the stages, ``varying`` the blocks' time-dependent columns
    there (or None). A zero weight of the tableau adds an exact zero."""
    d = y.shape[0]
    K, T, S, acc = w.K[:, :, :a], w.T[:, :, :a], w.S[:, :a], w.acc[:, :, :a]
    acc_t = acc.transpose(1, 0, 2)
    for i in range(N_STAGES):
        if i == 0:
            S[:d] = y
        else:
            np.multiply(K[:i], _A_ROWS[i], out=T[:i])
            sum_rows(T[:i], S[:d])
            S[:d] *= h
            S[:d] += y
        Ki = K[i]
        Ki[0:2] = S[2:4]
        np.multiply(coef[i], S, out=acc_t)
        sum_rows(acc, Ki[2:4])
        if rows is not None:
            rows.apply(S, None if varying is None else varying[i], w, a, Ki[4:])
    np.multiply(K, _B_ROW, out=T)
    sum_rows(T, out)
    out *= h
    out += y
