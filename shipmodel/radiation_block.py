"""The Cummins equation in the solver (docs/model.md, "Frequency-dependent radiation"): a
case's radiation model as a state block of :mod:`shipmodel.solver.blocks`.

With a :class:`shipmodel.radiation.RadiationModel` the equations of motion of a case become::

    (Mb + Ah_inf + loads) q'' + (loads' Cd) q' + K q + Cr xr = F,    xr' = Ar xr + Br q'

(the hull's inertia ``[[a, -d], [-D, A]]`` replaced by ``M_inf = Mb + Ah_inf``, its constant
damping ``b, e, E, B`` by the memory term ``Cr xr``; ``xr(0) = 0``; the states are the water's
memory and run on through every instant, loss of contact and departure): in the block's terms
``Cx = Cr``, ``Ax = Ar``, ``Xv = Br`` and nothing else, all constant, so a piece without a mass
moving on the deck stays exact (the matrix exponential of the enlarged system).
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from .cases import LoadCases
from .radiation import RadiationModel
from .solver.blocks import StateBlock, Terms

__all__ = ["PAD_RATE", "RadiationBlock", "radiation_block", "with_radiation"]

Array = NDArray[np.float64]

#: The rate [1/s] of the decoupled states that pad a batch's realisations to one order:
#: ``x' = -PAD_RATE x``, ``x(0) = 0``, not excited (zero ``Br``) and not seen (zero ``Cr``).
PAD_RATE = 1.0


class RadiationBlock(StateBlock):
    """The radiation states ``xr`` of N cases: ``Ar (n, n, N)`` [1/s], ``Br (n, 2, N)``,
    ``Cr (2, n, N)`` (``Cr Br`` in the units of the hull's damping, ``Kr(t) = Cr exp(Ar t)
    Br``), ``n`` the largest order of the cases' models (the others padded with decoupled
    states, :data:`PAD_RATE`)."""

    quantity_names: tuple[str, ...] = ()

    def __init__(self, Ar: Array, Br: Array, Cr: Array) -> None:
        Ar, Br, Cr = (np.asarray(v, dtype=float) for v in (Ar, Br, Cr))
        n = Ar.shape[0]
        if Ar.shape[:2] != (n, n) or Br.shape[:2] != (n, 2) or Cr.shape[:2] != (2, n):
            raise ValueError(
                f"RadiationBlock: Ar {Ar.shape}, Br {Br.shape}, Cr {Cr.shape} do not fit"
            )
        if not Ar.shape[2] == Br.shape[2] == Cr.shape[2]:
            raise ValueError("RadiationBlock: Ar, Br, Cr have different numbers of cases")
        self.Ar, self.Br, self.Cr = Ar, Br, Cr
        self.size = n
        eig = np.linalg.eigvals(np.moveaxis(Ar, -1, 0)) if n else np.zeros((Ar.shape[2], 0))
        #: the fastest rate of the states per case [1/s] (the largest pole's modulus)
        self.rho = np.abs(eig).max(axis=1, initial=0.0)

    def __len__(self) -> int:
        return int(self.Ar.shape[2])

    def take(self, idx) -> RadiationBlock:
        out = copy.copy(self)
        out.Ar, out.Br, out.Cr, out.rho = (
            np.take(v, idx, axis=-1) for v in (self.Ar, self.Br, self.Cr, self.rho)
        )
        return out

    def initial(self, lc, q0: Array) -> Array:
        """``xr(0) = 0``: the hull at rest has no memory."""
        return np.zeros((self.size, q0.shape[1]))

    def terms(self, lc, mode, t0: Array) -> Terms:
        """``Cx = Cr``, ``Ax = Ar``, ``Xv = Br`` (constant: one power of ``s``)."""
        n, nx = len(t0), self.size
        return Terms(
            Cx=self.Cr[None],
            Ax=self.Ar[None],
            Xq=np.zeros((1, nx, 2, n)),
            Xv=self.Br[None],
            fx=np.zeros((1, nx, n)),
        )

    def rate(self, lc, mode, t: Array) -> Array:
        """The largest pole's modulus [1/s], at every ``t``."""
        return np.broadcast_to(self.rho, np.shape(t))


def radiation_block(models: Sequence[RadiationModel]) -> RadiationBlock:
    """The block of N cases, one :class:`RadiationModel` each (the same object may repeat),
    padded to the largest order with decoupled states ``x' = -PAD_RATE x``."""
    if not models:
        raise ValueError("radiation_block: no models")
    nx = max(m.order for m in models)
    distinct: dict[int, tuple[Array, Array, Array]] = {}
    for m in models:
        if id(m) in distinct:
            continue
        k = m.order
        ar = -PAD_RATE * np.eye(nx)
        ar[:k, :k] = m.Ar
        br, cr = np.zeros((nx, 2)), np.zeros((2, nx))
        br[:k], cr[:, :k] = m.Br, m.Cr
        distinct[id(m)] = (ar, br, cr)
    parts = [distinct[id(m)] for m in models]
    return RadiationBlock(*(np.stack([p[i] for p in parts], axis=-1) for i in range(3)))


def with_radiation(
    cases: LoadCases, models: RadiationModel | Sequence[RadiationModel]
) -> LoadCases:
    """The cases with the Cummins equation: per case (or one for all) a radiation model,
    whose ``M_inf = Mb + Ah_inf`` replaces the hull's inertia (``a = M11``, ``d = -M12``,
    ``D = -M21``, ``A = M22``: the paper's signs) and whose memory term replaces its
    constant damping (``b = e = E = B = 0``), its states a :class:`RadiationBlock` after the
    cases' other blocks. Stiffness, ``L``, ``Lg``, ``g0``, the loads and ``M_ref`` (the
    mass ratio's reference) are the cases' own."""
    n = len(cases)
    if isinstance(models, RadiationModel):
        models = [models] * n
    models = list(models)
    if len(models) != n:
        raise ValueError(f"with_radiation: {len(models)} models for {n} cases")
    m_inf = np.stack([m.M_inf for m in models], axis=-1)  # (2, 2, N)
    zero = np.zeros(n)
    return replace(
        cases,
        a=m_inf[0, 0].copy(), d=-m_inf[0, 1], D=-m_inf[1, 0], A=m_inf[1, 1].copy(),
        b=zero, e=zero.copy(), E=zero.copy(), B=zero.copy(),
        blocks=tuple(cases.blocks) + (radiation_block(models),),
    )  # fmt: skip
