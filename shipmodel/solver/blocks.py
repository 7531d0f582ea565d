"""The extension seam of the state (docs/model.md, "The state and its blocks"): blocks of extra
first-order states ``x`` that a case's physics declares, the state being ``y = (q, q', x)``.
Inside a piece, with every coefficient a polynomial in ``s = t - t0``::

    M q'' + (Cd + dCd) q' + (K + dK) q + Cx x = F + dF         (the hull, eqs. 1-2 and loads)
    x' = Ax x + Xq q + Xv q' + fx                               (the blocks)

A block adds ``dCd``, ``dK``, ``dF`` (the hull's side of its coupling) and declares ``Cx``,
``Ax``, ``Xq``, ``Xv``, ``fx`` (:class:`Terms`, the powers of ``s`` first and the case axis
last); it adds no inertia. The system stays linear in the state, so every kernel takes it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["TERM_NAMES", "StateBlock", "Terms", "block_terms", "poly_at"]

Array = NDArray[np.float64]


@dataclass
class Terms:
    """The coefficients of the blocks in a piece, polynomials in ``s`` [s]: ``Cx (p, 2, nx, N)``
    [lbf/x, lbf ft/x], ``Ax (p, nx, nx, N)`` [1/s], ``Xq``, ``Xv (p, nx, 2, N)``, ``fx (p, nx,
    N)``, and the hull's side, each None when zero: ``dK``, ``dCd (p, 2, 2, N)``, ``dF (p, 2,
    N)`` (units of ``K``, ``Cd``, ``F``); ``singular (N,)``: the pieces whose first-order
    matrix is singular (a body in free flight: no particular solution of the exact kernel's
    form), which the exact kernel does not take even when their terms are constant."""

    Cx: Array
    Ax: Array
    Xq: Array
    Xv: Array
    fx: Array
    dK: Array | None = None
    dCd: Array | None = None
    dF: Array | None = None
    singular: NDArray[np.bool_] | None = None

    def take(self, idx) -> Terms:
        parts = (*self._all(), self.singular)
        return Terms(*(None if a is None else np.take(a, idx, axis=-1) for a in parts))

    def at(self, s: Array, order: int = 0) -> dict[str, Array | None]:
        """Every term's ``order``-th derivative at ``s`` (:func:`poly_at`), by name."""
        return {
            k: None if a is None else poly_at(a, s, order)
            for k, a in zip(TERM_NAMES, self._all(), strict=True)
        }

    def _all(self) -> tuple:
        return (self.Cx, self.Ax, self.Xq, self.Xv, self.fx, self.dK, self.dCd, self.dF)


#: The names of :class:`Terms`' fields, in order.
TERM_NAMES = ("Cx", "Ax", "Xq", "Xv", "fx", "dK", "dCd", "dF")


class StateBlock:
    """Extra states of a case's physics (this base class: the interface; a block subclasses
    it). ``size``: its states per case, the same for every case of a batch (the solver groups
    cases by their blocks' sizes; a block may pad its states with decoupled ones)."""

    size: int = 0
    #: the names of :meth:`quantities`, the same for every mode
    quantity_names: tuple[str, ...] = ()

    def take(self, idx) -> StateBlock:
        """The block of the cases ``idx`` (an index array)."""
        raise NotImplementedError

    def initial(self, lc, q0: Array) -> Array:
        """The block's states ``(size, N)`` at ``t = 0``, the hull at rest in ``q0 (2, N)``."""
        raise NotImplementedError

    def initial_status(self, lc) -> NDArray[np.int8] | None:
        """The loads' status codes ``(N, n_loads)`` at ``t = 0`` (a block's own code keeps a
        load off the deck until its transition), or None (every load on the deck)."""
        return None

    def scale_load(self, lc) -> Array | None:
        """The static load ``(2, N)`` [lbf, lbf ft] whose equilibrium ``K^-1 F`` gives the
        scales of the normalised metrics and series (``z_st``, ``theta_st``) in place of the
        initial state's (a load that lands later: it standing at its start), or None."""
        return None

    def static_load(self, lc) -> Array | None:
        """What the block adds to the right-hand side of the static equilibrium
        ``K q_st = F(0)``, ``(2, N)`` [lbf, lbf ft], or None (nothing)."""
        return None

    def terms(self, lc, mode, t0: Array) -> Terms:
        """Its coefficients in the pieces that start at ``t0 (N,)`` [s] in ``mode``."""
        raise NotImplementedError

    def rate(self, lc, mode, t: Array) -> Array:
        """The fastest rate of its states [1/s] at ``t`` (``(N,)`` or ``(S, N)``), for the
        step rule."""
        raise NotImplementedError

    def instants(self, lc) -> Array | None:
        """The block's own instants ``(N, k)`` [s] that cut the run into pieces (a touch-down,
        a release; inf for none), or None."""
        return None

    def transition(self, lc, t: Array, status: NDArray[np.int8], y: Array):
        """The loads' status ``(N, n_loads)`` and the state ``(d, N)`` at the start of a
        piece at ``t`` [s] (``lc``: the cases running), changed where the block's physics
        says so (a load landing at its instant with its states' initial values; the codes
        :data:`shipmodel.solver.equations.ON_DECK` and ``LEFT``, or the block's own, which
        keep a load off the deck); returns them (the same arrays when nothing changes)."""
        return status, y

    def contact(self, lc, mode, q: list, x: list, kin, P: list[Array]) -> list[Array]:
        """Each load's contact force ``P_i`` [lbf] and its derivatives ``P (..., n_loads)``
        as the block changes them (a sprung load's wheel: its gear's force on the unsprung
        mass's), from the derivatives ``q``, ``x`` (as for :meth:`quantities`; ``kin`` the
        loads' ``u'``, ``u''``, ``Lt``): the force whose root is the loss of contact and whose
        extremes are ``P_min_ratio``, ``P_max_ratio``. Unchanged by default."""
        return P

    def events(self, lc, mode, q: list, x: list, kin) -> list[tuple]:
        """The block's events at the samples (besides the losses of contact of the loads on
        the deck): a list of ``(load, code, f)``: the load ``(N,)`` each event concerns (-1:
        none), the status ``code`` the load takes at the event (which :meth:`transition`
        then acts on), and ``f``, a quantity and its first three derivatives (as for
        :meth:`quantities`): the event is the first fall of ``f`` below zero (refined between
        samples), NaN where it is not armed. None by default."""
        return []

    def weights(self, lc, w: Array) -> Array:
        """The weights ``(N, n_loads)`` [lbf] that scale each load's contact force in
        ``P_min_ratio``, ``P_max_ratio`` and ``P_ratio`` (by default ``m g0`` of the load's
        row; a block whose load's row carries only part of its mass gives the whole)."""
        return w

    def load_metrics(self, lc, rec, info: dict, maxima: dict) -> dict[str, Array]:
        """Per-load metrics ``(N, n_loads)`` the block adds to ``load_metrics``, from the
        records ``rec`` (:class:`shipmodel.solver.refine.Records`), the run's ``info`` and
        ``maxima``: per quantity name, its refined maximum and its time [s] over the contact
        phase ``((N,), (N,))``. None by default."""
        return {}

    def load_series(self, lc, series: dict) -> dict[str, Array]:
        """Per-load series ``(N, n_loads, len(tau))`` the block adds to ``load_series``, from
        the per-case series (its quantities among them). None by default."""
        return {}

    def quantities(self, lc, mode, q: list, x: list, kin) -> dict[str, list[Array]]:
        """Per-case quantities the block reports, each as ``[f, f', f'', f''']`` from the
        derivatives ``q = [(z, theta), (z', theta'), ...]`` and ``x = [x, x', ...]`` (each
        ``(size, ...)``) at the samples: the solver adds ``{name}_max``, ``{name}_min`` over
        the contact phase to the metrics (refined between samples) and ``name`` to the series.
        With eq. (16)'s term only the value is asked for (``q`` and ``x`` hold the state
        alone)."""
        return {}


def poly_at(c: Array, s: Array, order: int = 0) -> Array:
    """The ``order``-th derivative in ``s`` of ``sum_j c[j] s^j`` (Horner): ``c (p, *rows,
    N)`` and ``s (*S, N)`` give ``(*rows, *S, N)``."""
    ns = np.ndim(s)
    c = c.reshape(c.shape[:-1] + (1,) * max(ns - 1, 0) + c.shape[-1:])
    p = c.shape[0]
    shape = np.broadcast_shapes(c.shape[1:], np.shape(s))
    if order >= p:
        return np.zeros(shape)
    if order:
        k = np.arange(order, p)
        w = np.ones(p - order)
        for i in range(order):
            w *= k - i
        d = c[order:] * w.reshape((-1,) + (1,) * (c.ndim - 1))
    else:  # the weights are ones: the coefficients themselves
        d = c
    total = np.broadcast_to(d[-1], shape).copy()
    for j in range(p - order - 2, -1, -1):  # in place: the same products and sums
        total *= s
        total += d[j]
    return total


def block_terms(lc, mode, t0: Array) -> Terms | None:
    """The terms of every block of the cases, their states side by side (``Ax`` block
    diagonal), or None without blocks."""
    if not lc.blocks:
        return None
    parts = [b.terms(lc, mode, t0) for b in lc.blocks]
    if len(parts) == 1:
        return parts[0]
    n = len(t0)
    nx = sum(b.size for b in lc.blocks)
    deg = max(t.Ax.shape[0] for t in parts)
    for t in parts:
        deg = max([deg] + [a.shape[0] for a in t._all() if a is not None])
    out = Terms(
        Cx=np.zeros((deg, 2, nx, n)),
        Ax=np.zeros((deg, nx, nx, n)),
        Xq=np.zeros((deg, nx, 2, n)),
        Xv=np.zeros((deg, nx, 2, n)),
        fx=np.zeros((deg, nx, n)),
    )
    sing = [t.singular for t in parts if t.singular is not None]
    if sing:
        out.singular = np.logical_or.reduce(sing)
    lo = 0
    for b, t in zip(lc.blocks, parts, strict=True):
        hi = lo + b.size
        out.Cx[: t.Cx.shape[0], :, lo:hi] = t.Cx
        out.Ax[: t.Ax.shape[0], lo:hi, lo:hi] = t.Ax
        out.Xq[: t.Xq.shape[0], lo:hi] = t.Xq
        out.Xv[: t.Xv.shape[0], lo:hi] = t.Xv
        out.fx[: t.fx.shape[0], lo:hi] = t.fx
        for name in ("dK", "dCd", "dF"):
            a = getattr(t, name)
            if a is not None:
                if getattr(out, name) is None:
                    setattr(out, name, np.zeros((deg, *a.shape[1:])))
                getattr(out, name)[: a.shape[0]] += a
        lo = hi
    return out
