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
from .model import stiffness_entries, undamped_frequencies
from .radiation import RadiationModel
from .solver.blocks import StateBlock, Terms

__all__ = [
    "PAD_RATE", "STABLE_FRACTION", "RadiationBlock", "modal_residues", "radiation_block",
    "step_rates", "with_radiation",
]  # fmt: skip

Array = NDArray[np.float64]

#: The rate [1/s] of the decoupled states that pad a batch's realisations to one order:
#: ``x' = -PAD_RATE x``, ``x(0) = 0``, not excited (zero ``Br``) and not seen (zero ``Cr``).
PAD_RATE = 1.0

#: The least step rate of a mode as a fraction of its pole's modulus (:func:`step_rates`):
#: at the step rule's largest ``rho h`` (0.7 rad) every pole keeps ``|lambda h| <= 2``,
#: inside DOP853's region of absolute stability (``|R(z)| <= 1`` for ``|z| <= 3.5``,
#: ``Re z <= 0``).
STABLE_FRACTION = 0.35
#: A realisation whose eigenvectors are worse conditioned than this keeps its poles' moduli
#: as its step rate (its modal residues would not be trustworthy).
_MAX_COND = 1e8


class RadiationBlock(StateBlock):
    """The radiation states ``xr`` of N cases: ``Ar (n, n, N)`` [1/s], ``Br (n, 2, N)``,
    ``Cr (2, n, N)`` (``Cr Br`` in the units of the hull's damping, ``Kr(t) = Cr exp(Ar t)
    Br``), ``n`` the largest order of the cases' models (the others padded with decoupled
    states, :data:`PAD_RATE`); ``step_rate (N,)`` [1/s] the rate the step rule takes
    (:meth:`rate`; :func:`step_rates`), by default the fastest pole's modulus ``rho``."""

    quantity_names: tuple[str, ...] = ()

    def __init__(self, Ar: Array, Br: Array, Cr: Array, step_rate: Array | None = None) -> None:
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
        #: the rate [1/s] per case that the step rule takes for the states (:meth:`rate`)
        self.step_rate = self.rho if step_rate is None else np.asarray(step_rate, dtype=float)
        if self.step_rate.shape != self.rho.shape:
            raise ValueError(
                f"RadiationBlock: step_rate {self.step_rate.shape} for {self.rho.size} cases"
            )

    def __len__(self) -> int:
        return int(self.Ar.shape[2])

    def take(self, idx) -> RadiationBlock:
        out = copy.copy(self)
        out.Ar, out.Br, out.Cr, out.rho, out.step_rate = (
            np.take(v, idx, axis=-1) for v in (self.Ar, self.Br, self.Cr, self.rho, self.step_rate)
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
        """The step rate ``step_rate`` [1/s] (by default the largest pole's modulus), at
        every ``t``."""
        return np.broadcast_to(self.step_rate, np.shape(t))


def radiation_block(
    models: Sequence[RadiationModel], step_rate: Array | None = None
) -> RadiationBlock:
    """The block of N cases, one :class:`RadiationModel` each (the same object may repeat),
    padded to the largest order with decoupled states ``x' = -PAD_RATE x``; ``step_rate``
    (N,) [1/s] as :class:`RadiationBlock` takes it."""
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
    stacked = (np.stack([p[i] for p in parts], axis=-1) for i in range(3))
    return RadiationBlock(*stacked, step_rate=step_rate)


def modal_residues(model: RadiationModel) -> tuple[Array, Array] | None:
    """The poles ``lambda_k`` [1/s] of a realisation and its modal residues ``R_k (n, 2, 2)``
    (complex: ``Kr(t) = Cr exp(Ar t) Br = sum_k R_k exp(lambda_k t)``, ``R_k = (Cr v_k) (w_k
    Br)``, ``v_k``, ``w_k`` its right and left eigenvectors), or None if the eigenvectors are
    worse conditioned than ``1e8`` (or there are no states)."""
    lam, V = np.linalg.eig(model.Ar)
    if not lam.size or np.linalg.cond(V) > _MAX_COND:
        return None
    W = np.linalg.inv(V)
    return lam, (model.Cr @ V).T[:, :, None] * (W @ model.Br)[:, None, :]


def step_rates(models: Sequence[RadiationModel], cases: LoadCases) -> Array:
    """The step rate [1/s] of each case's radiation states: the modulus of each pole
    weighted by the mode's share of the hull's response, the largest over the modes.

    A mode's state ``x_k`` is forced by the hull's velocity, ``|x_k| <= |w_k Br| |q'| /
    |Re lambda_k|``, and reaches the hull only through its force ``Cr v_k x_k``; with
    ``|q'| ~ w_h |q|`` (``w_h`` the higher undamped frequency of the hull at ``M_inf``
    [rad/s]) against the restoring force ``~ M_inf w_h^2 |q|``, an error of ``x_k`` reaches
    the hull's states scaled by the share ``s_k = max_ij |R_k[i, j]| / (|Re lambda_k| w_h
    sqrt(M_ii M_jj))`` (``M = M_inf``). The step rule's error model ``C (rho h)^8`` for the
    mode, times its share, is the model at ``rho_k = |lambda_k| s_k^(1/8)``: the step rate is
    ``max_k |lambda_k| min(1, max(s_k^(1/8), STABLE_FRACTION))`` (:data:`STABLE_FRACTION`:
    every pole inside DOP853's region of stability), and at least ``STABLE_FRACTION *
    PAD_RATE`` for the padding states. A realisation with ill-conditioned eigenvectors keeps
    its poles' moduli."""
    K = [np.asarray(k, dtype=float) for k in stiffness_entries(cases)]
    out = np.full(len(cases), STABLE_FRACTION * PAD_RATE)
    groups: dict[int, list[int]] = {}
    for i, m in enumerate(models):
        groups.setdefault(id(m), []).append(i)
    for idx in groups.values():
        m, idx = models[idx[0]], np.asarray(idx)
        modes = modal_residues(m)
        if modes is None:
            rate = np.abs(np.linalg.eigvals(m.Ar)).max(initial=0.0)
            out[idx] = np.maximum(out[idx], rate)
            continue
        lam, residue = modes
        M = m.M_inf
        ones = np.ones(idx.size)
        _, w_h = undamped_frequencies(tuple(x * ones for x in M.ravel()), [k[idx] for k in K])
        scale = np.sqrt(np.outer(np.diag(M), np.diag(M)))  # (2, 2)
        with np.errstate(divide="ignore", invalid="ignore"):
            share = (np.abs(residue) / scale).max(axis=(1, 2))[:, None] / (
                np.abs(lam.real)[:, None] * w_h[None, :]
            )  # (modes, cases)
        frac = np.clip(np.nan_to_num(share, nan=1.0, posinf=1.0) ** 0.125, STABLE_FRACTION, 1.0)
        out[idx] = np.maximum(out[idx], (np.abs(lam)[:, None] * frac).max(axis=0))
    return out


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
        blocks=tuple(cases.blocks) + (radiation_block(models, step_rates(models, cases)),),
    )  # fmt: skip
