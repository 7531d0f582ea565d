"""The table of piece kernels (docs/model.md, "Numerical methods"), in the manner of
``scipy.integrate.solve_ivp``'s methods: each a :class:`PieceKernel` that gives the largest
``rho h`` [rad] of its steps (``spacing``, from the integrator's and the interpolation's) and
solves the groups ``(n, g)`` of a :class:`Round` to their samples (``solve``): ``exact``
(constant coefficients: the matrix exponential and the polynomial particular solution),
``maps`` (linear, time-dependent: the vectorised DOP853 step maps and a scan), ``states``
(the same DOP853 steps on the state, for a state with blocks) and ``rk`` (the DOP853 loop
with its dense output, for eq. 16's term). A kernel with ``hermite`` leaves the
refinement to the driver (derivatives from the equations at its samples).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ... import hermite
from ..arith import weighted_sum
from ..blocks import Terms
from ..equations import Mode, derivatives, take

__all__ = ["KERNELS", "OPTIONS", "PieceKernel", "Round", "Samples"]

Array = NDArray[np.float64]


@dataclass
class Round:
    """The pieces of one round: their cases ``lc`` and ``mode``, ends ``t0``, ``t1`` [s] and
    initial states ``y0 (d, R)``, the blocks' ``terms`` (None without blocks), eq. (16)'s
    ``theta_term``, ``dense`` (every kernel returns a dense output: with eq. 16's term, whose
    refinement evaluates the pieces between samples) and ``particular`` (per piece, the
    constant pieces' :func:`shipmodel.solver.equations.first_order` when the step rule formed
    it, with ``at`` the position of each piece in it, -1 for none)."""

    lc: object
    mode: Mode
    t0: Array
    t1: Array
    y0: Array
    terms: Terms | None
    theta_term: bool
    dense: bool = False
    particular: tuple | None = None
    at: NDArray[np.int64] | None = None
    active: NDArray[np.int64] | None = None  # the driver's: the pieces' cases
    leave: Array | None = None  # the driver's: the loads' departures [s]

    def group(self, g: NDArray[np.int64]):
        """The cases, mode and terms of the pieces ``g``."""
        terms = None if self.terms is None else self.terms.take(g)
        return take(self.lc, g), take(self.mode, g), terms


@dataclass
class Samples:
    """A group's solution: sample times ``ts (n + 1, G)`` [s] and states ``Y (n + 1, d, G)``;
    with a dense output, the accelerations ``acc (n + 1, 2, G)`` and its coefficients
    ``dense (n, 7, d, G)`` (scipy's ``Dop853DenseOutput`` form)."""

    ts: Array
    Y: Array
    acc: Array | None = None
    dense: Array | None = None


class PieceKernel:
    """A kernel of the table (this base class: the interface)."""

    name: str = ""
    hermite: bool = True

    def spacing(self, x_rk: Array, x_int: Array) -> Array:
        """The largest ``rho h`` [rad] of its steps, from the integrator's spacing ``x_rk``
        and the interpolation's ``x_int`` (:mod:`shipmodel.solver.steps`)."""
        raise NotImplementedError

    def solve(self, rd: Round, plan: list[tuple[int, NDArray[np.int64]]]) -> list[Samples]:
        """The samples of every group ``(n, g)`` of ``plan``."""
        raise NotImplementedError


def sample_times(t0: Array, t1: Array, n: int) -> tuple[Array, Array]:
    """``n + 1`` equal steps from ``t0`` to ``t1`` [s] per piece: the times ``(n + 1, G)``
    (the last exactly ``t1``) and the steps ``h (G,)``."""
    h = (t1 - t0) / n
    ts = t0[None, :] + h[None, :] * np.arange(n + 1)[:, None]
    ts[n] = t1
    return ts, h


class Run:
    """The groups ``(n, g)`` of a plan side by side, longest first, so that the pieces still
    stepping at step ``k`` are a leading run of them: ``g`` the pieces in that order, ``n``
    each one's steps, ``active[k]`` how many step at ``k``, ``ts (n_max + 1, W)`` their
    sample times (a shorter piece's last repeated) and ``h (W,)`` their steps. A recurrence
    over the steps then advances every group together, ``max(n)`` vectorised operations in
    all instead of ``sum(n)``, each piece's arithmetic its own."""

    def __init__(self, rd: Round, plan) -> None:
        by_n = sorted(range(len(plan)), key=lambda p: -plan[p][0])
        self.plan, self.by_n = plan, by_n
        self.g = np.concatenate([plan[p][1] for p in by_n])
        self.n = np.concatenate([np.full(plan[p][1].size, plan[p][0]) for p in by_n])
        sizes = np.cumsum([0] + [plan[p][1].size for p in by_n[:-1]])
        self.start = dict(zip(by_n, sizes, strict=True))
        n_max = int(self.n[0])
        self.active = self.n.size - np.searchsorted(self.n[::-1], np.arange(n_max), "right")
        self.ts = np.empty((n_max + 1, self.g.size))
        self.h = np.empty(self.g.size)
        for p in by_n:
            n, g = plan[p]
            cols = slice(self.start[p], self.start[p] + g.size)
            ts, self.h[cols] = sample_times(rd.t0[g], rd.t1[g], n)
            self.ts[: n + 1, cols], self.ts[n + 1 :, cols] = ts, ts[-1]

    def split(self, Y: Array) -> list[tuple[Array, Array]]:
        """Per group of the plan (in its order): its sample times and states ``(n + 1, d,
        G)`` from the states ``Y (n_max + 1, d, W)`` of the run."""
        out = []
        for p, (n, g) in enumerate(self.plan):
            cols = slice(self.start[p], self.start[p] + g.size)
            out.append((self.ts[: n + 1, cols], Y[: n + 1, :, cols]))
        return out


def _dense_basis_inverse() -> Array:
    """The map from the monomial coefficients ``p_1 .. p_7`` of a septic ``p(x) - p(0)`` on a
    step (``x`` in [0, 1]) to the seven coefficients of the dense output's nested form."""
    x, one = np.polynomial.Polynomial([0.0, 1.0]), np.polynomial.Polynomial([1.0])
    cols = []
    for i in range(7):
        y = 0.0 * one
        for j, c in enumerate(np.eye(7)[i][::-1]):
            y = (y + c) * (x if j % 2 == 0 else one - x)
        cols.append(np.pad(y.coef, (0, 8 - y.coef.size))[1:8])
    return np.linalg.inv(np.array(cols).T)


_DENSE_FROM_MONOMIAL = _dense_basis_inverse()


def hermite_dense(rd: Round, g: NDArray[np.int64], smp: Samples, h: Array) -> Samples:
    """``smp`` with the accelerations at its samples and, on each step, the septic Hermite
    interpolant of the state (derivatives from the equations) in the dense-output form of
    the ``rk`` kernel: the refinement of eq. (16)'s term evaluates every piece alike."""
    lc, mode, terms = rd.group(g)
    ts, Y = smp.ts, smp.Y
    n, d, nb = Y.shape
    q, _, xs = derivatives(lc, mode, ts, Y.transpose(1, 0, 2), terms, rd.t0[g])
    out = np.empty((n - 1, 7, d, nb))
    powers = hermite.hermite_powers(h, 4)
    for row in range(d):
        if row < 4:
            order, comp = divmod(row, 2)
            dv = [q[order + j][comp] for j in range(4)]
        else:
            dv = [xs[j][row - 4] for j in range(4)]
        c = hermite.hermite_coefficients(h, [x[:-1] for x in dv], [x[1:] for x in dv], powers)
        mono = np.stack(c[1:])  # (7, n, Nb)
        for i in range(7):  # term by term: a case's result does not depend on its batch
            out[:, i, row] = weighted_sum(_DENSE_FROM_MONOMIAL[i], mono)
    return Samples(ts, Y, np.stack([q[2][0], q[2][1]], axis=1), out)


from .exact import ExactKernel  # noqa: E402
from .maps import MapsKernel  # noqa: E402
from .rk import RKKernel  # noqa: E402
from .states import StatesKernel  # noqa: E402

#: The kernels by name.
KERNELS: dict[str, PieceKernel] = {
    k.name: k for k in (ExactKernel(), MapsKernel(), RKKernel(), StatesKernel())
}
#: The choices of ``kernel`` (:func:`shipmodel.solver.solve`): ``auto`` takes ``exact`` for
#: constant coefficients, for equations linear in the state ``maps`` without blocks and
#: ``states`` with them (:func:`shipmodel.solver.pieces.kernel_codes`), and ``rk`` only for
#: eq. (16)'s term; ``maps`` (``states``) takes the step maps (the state stepping) for every
#: linear piece, constant or not; ``rk`` the DOP853 loop for every piece with moving masses
#: (the last three for tests and convergence studies).
OPTIONS: tuple[str, ...] = ("auto", "maps", "rk", "states")
