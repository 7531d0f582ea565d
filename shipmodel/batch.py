"""The batch solver: many cases at once, vectorised over the case axis.

The contact phase of the moving mass has time-dependent coefficients (eqs. 18-19): it is
integrated in normalised time ``tau = t / t1`` with the eighth-order Dormand-Prince tableau
(DOP853) at a fixed step chosen per case from the accuracy target. Because the equations are
linear in the state, one step of any Runge-Kutta method is an affine map
``y_{k+1} = Phi_k y_k + psi_k`` whose coefficients depend on the time only; they are computed
for every step of every case at once (in cache-sized blocks), and the states then follow from
a scan over the steps that advances every case at once (one vectorised product per step of
the longest case).

The moving force (eqs. 1-2 with ``P = m g0``) and the free vibration after the load has left
have constant coefficients and a forcing that is polynomial in ``t``: their steps are the exact
matrix exponential of the augmented first-order system (general, non-proportional damping).

At every sample the second to fourth derivatives of ``q`` follow from the equations, so that
extrema, the loss of contact and the time series are refined with Hermite
interpolation (:mod:`shipmodel.hermite`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import hermite
from .model import (
    contact_force,
    contact_force_derivatives,
    contact_time,
    damping_entries,
    free_duration,
    mass_entries,
    natural_frequencies,
    quasi_static_envelope,
    state_derivatives,
    static_equilibrium,
    stiffness_entries,
)
from .parameters import MovingLoad, ParameterError, ShipParameters
from .solver.dop853 import N_STAGES, NODES, step_maps_into
from .solver.free import bare_hull_matrix, free_maxima, free_response
from .solver.kernels import (
    HULL_FIELDS,
    contact_force_gain,
    damping_norm,
    ladder,
    matmul_cases,
    step_exponential,
)
from .solver.steps import interp_spacing, rk_spacing, step_count

__all__ = [
    "CaseArrays",
    "DEFAULT_TAU",
    "SolverError",
    "SolverSettings",
    "BatchResult",
    "METRICS",
    "TIMESERIES",
    "PHASES",
    "solve_batch",
    "step_exponential",
    "steps_for",
]

Array = NDArray[np.float64]

#: Per-case metrics, in output order (their definitions are in the README).
METRICS: tuple[str, ...] = (
    "z_st",
    "theta_st",
    "t1",
    "v0_norm",
    "mass_ratio",
    "z_max_norm",
    "z_max_norm_free",
    "theta_max_norm",
    "theta_min_norm",
    "theta_absmax_norm",
    "theta_absmax_norm_free",
    "P_min_ratio",
    "P_max_ratio",
    "separated",
    "tau_sep",
    "tau_z_max",
    "tau_theta_absmax",
    "tau_P_min",
    "z_qs_max_norm",
    "theta_qs_absmax_norm",
    "n_steps",
)
#: Time-series columns (besides ``tau`` and ``phase``).
TIMESERIES: tuple[str, ...] = (
    "t",
    "z",
    "theta",
    "zdot",
    "thetadot",
    "P",
    "z_norm",
    "theta_norm",
    "P_norm",
    "P_ratio",
)
#: The default time-series grid, ``tau = t / t1`` from 0 to 2 [-]: the contact phase, then as
#: long again of free vibration (docs/model.md: the figures' horizontal range).
DEFAULT_TAU = np.linspace(0.0, 2.0, 401)
#: Phase codes of the time series: 0 = contact, 1 = free vibration.
PHASES: tuple[str, ...] = ("contact", "free")

# Error model of the fixed-step DOP853 on these equations: global error ~ C (rho h)^8 (rho t1),
# with rho the largest rate of the first-order system. C was measured on the paper's ship
# (tests/shipmodel/test_convergence.py checks the order and that the target is met).
_RK_ERROR_CONSTANT = 3.0e-6


class SolverError(RuntimeError):
    """A case that cannot be solved numerically: valid inputs, but out of the solver's reach
    (e.g. a contact phase of eqs. 18-19 spanning millions of periods [s])."""


@dataclass(frozen=True)
class SolverSettings:
    """Settings of the batch solver of eqs. (1)-(2) and (18)-(19); all values dimensionless.

    Attributes
    ----------
    rtol : accuracy target of the solution relative to its scale (the static response)
    free_periods : length of the free-vibration window after the contact phase, in periods of
        the slowest undamped mode of the unloaded hull
    min_steps : fewest steps of the contact phase
    max_entries : largest number of (case, step) pairs integrated at once; bounds the memory
        of the step propagators (about 2 kB per pair)
    fixed_steps : contact-phase steps for every case, overriding ``rtol`` (convergence
        studies); None chooses them per case from ``rtol``
    max_steps : most steps a case may take; a slower case (``v0`` so small that its contact
        phase spans millions of periods) raises :class:`SolverError` instead of exhausting
        memory
    theta_term : include eq. (16)'s ``h theta theta''`` in the contact forces of several
        loads (:mod:`shipmodel.loads_batch`); a single load of the paper has no deck height,
        ``h = 0``, so the term vanishes there
    """

    rtol: float = 1.0e-8
    free_periods: float = 3.0
    min_steps: int = 8
    max_entries: int = 60_000
    fixed_steps: int | None = None
    max_steps: int = 2_000_000
    theta_term: bool = False

    def __post_init__(self) -> None:
        if not (0 < self.rtol < 1e-2):
            raise ParameterError("solver.rtol", self.rtol, "expected 0 < rtol < 1e-2")
        if not (self.free_periods > 0 and np.isfinite(self.free_periods)):
            raise ParameterError("solver.free_periods", self.free_periods, "expected > 0")
        if self.min_steps < 2:
            raise ParameterError("solver.min_steps", self.min_steps, "expected >= 2")
        if self.max_entries < 1000:
            raise ParameterError("solver.max_entries", self.max_entries, "expected >= 1000")
        if self.fixed_steps is not None and self.fixed_steps < 1:
            raise ParameterError("solver.fixed_steps", self.fixed_steps, "expected >= 1")
        if self.max_steps < 1:
            raise ParameterError("solver.max_steps", self.max_steps, "expected >= 1")


@dataclass(frozen=True)
class HullArrays:
    """The hull of N cases: the coefficients of eq. (22) and ``L``, ``Lg``, ``g0``, each a 1-D
    array of length N (units as in :class:`shipmodel.parameters.ShipParameters`)."""

    a: Array
    b: Array
    c: Array
    d: Array
    e: Array
    g: Array
    A: Array
    B: Array
    C: Array
    D: Array
    E: Array
    G: Array
    L: Array
    Lg: Array
    g0: Array


@dataclass(frozen=True)
class CaseArrays(HullArrays):
    """N cases as per-case arrays: the ship's coefficients (eq. 22) and the load's parameters.

    Every field is a 1-D array of length N (``is_mass`` bool, the rest float). ``M_ref`` is the
    reference mass of the mass ratio [slug]. Build it with :meth:`from_cases` or
    :meth:`broadcast`; sweeps over ship parameters simply give different coefficients per case.
    """

    m: Array
    x0: Array
    v0: Array
    is_mass: NDArray[np.bool_]
    M_ref: Array

    def __len__(self) -> int:
        return int(self.m.shape[0])

    def take(self, idx: ArrayLike) -> CaseArrays:
        """The cases at ``idx``."""
        return CaseArrays(**{f.name: getattr(self, f.name)[idx] for f in fields(self)})

    def column(self) -> CaseArrays:
        """A view with every array shaped ``(N, 1)``, to broadcast against a sample axis."""
        return CaseArrays(**{f.name: getattr(self, f.name)[:, None] for f in fields(self)})

    @classmethod
    def from_cases(
        cls,
        ships: list[ShipParameters] | ShipParameters,
        loads: list[MovingLoad],
        mass_reference: str = "virtual",
    ) -> CaseArrays:
        """Cases from validated objects; one ship for all loads, or one ship per load."""
        if isinstance(ships, ShipParameters):
            ships = [ships] * len(loads)
        if len(ships) != len(loads):
            raise ValueError(f"{len(ships)} ships for {len(loads)} loads")
        for s, ld in zip(ships, loads, strict=True):
            ld.check_on(s)
        cols = {k: np.array([getattr(s, k) for s in ships], float) for k in HULL_FIELDS}
        return cls(
            **cols,
            m=np.array([ld.m for ld in loads], float),
            x0=np.array([ld.x0 for ld in loads], float),
            v0=np.array([ld.v0 for ld in loads], float),
            is_mass=np.array([ld.model == "mass" for ld in loads], bool),
            M_ref=np.array([s.reference_mass(mass_reference) for s in ships], float),
        )

    @classmethod
    def broadcast(
        cls,
        ship: ShipParameters,
        model: ArrayLike,
        m: ArrayLike,
        x0: ArrayLike,
        v0: ArrayLike,
        mass_reference: str = "virtual",
    ) -> CaseArrays:
        """Cases of one ship with load parameters broadcast against each other (no validation
        of the loads: use :func:`validate_loads`)."""
        model_arr, m, x0, v0 = np.broadcast_arrays(np.asarray(model), m, x0, v0)
        n = m.size
        cols = {k: np.full(n, float(getattr(ship, k))) for k in HULL_FIELDS}
        return cls(
            **cols,
            m=np.asarray(m, float).ravel().copy(),
            x0=np.asarray(x0, float).ravel().copy(),
            v0=np.asarray(v0, float).ravel().copy(),
            is_mass=(model_arr.ravel() == "mass").copy(),
            M_ref=np.full(n, ship.reference_mass(mass_reference)),
        )


def validate_loads(cases: CaseArrays) -> None:
    """Raise :class:`ParameterError` for the first case whose load (eq. 23) is out of range:
    ``m > 0`` [slug], ``v0 > 0`` [ft/s], ``0 <= x0 < L`` [ft]."""
    for key, bad, allowed in (
        ("m", ~(cases.m > 0) | ~np.isfinite(cases.m), "the load mass must be finite and > 0"),
        ("v0", ~(cases.v0 > 0) | ~np.isfinite(cases.v0), "the speed must be finite and > 0"),
        (
            "x0",
            ~((cases.x0 >= 0) & (cases.x0 < cases.L)),
            "the start must be on the deck, 0 <= x0 < L",
        ),
    ):
        if bad.any():
            i = int(np.argmax(bad))
            raise ParameterError(key, float(getattr(cases, key)[i]), allowed)


@dataclass
class BatchResult:
    """Output of :func:`solve_batch`: metrics and time series of eqs. (1)-(2), (17)-(19).

    Attributes
    ----------
    metrics : per-case arrays keyed by :data:`METRICS`
    tau : the time-series grid [-], or None
    series : per-case arrays ``(N, len(tau))`` keyed by :data:`TIMESERIES`, plus ``phase``
        (int8 codes into :data:`PHASES`), or None
    """

    metrics: dict[str, NDArray]
    tau: Array | None = None
    series: dict[str, NDArray] | None = None


# --------------------------------------------------------------------------------------------
# first-order form


def _second_order_rows(cc: CaseArrays, m_eff, m_force, Lt):
    """``q'' = W q + V q' + w``: the entries of ``W = -M^-1 K``, ``V = -M^-1 Cd`` and
    ``w = M^-1 F`` (each broadcast like ``Lt``)."""
    M = mass_entries(cc, m_eff, Lt)
    Cd = damping_entries(cc, m_eff, cc.v0, Lt)
    K = stiffness_entries(cc)
    det = M[0] * M[3] - M[1] * M[2]
    i11, i12, i21, i22 = M[3] / det, -M[1] / det, -M[2] / det, M[0] / det
    W = (
        -(i11 * K[0] + i12 * K[2]),
        -(i11 * K[1] + i12 * K[3]),
        -(i21 * K[0] + i22 * K[2]),
        -(i21 * K[1] + i22 * K[3]),
    )
    V = (
        -(i11 * Cd[0] + i12 * Cd[2]),
        -(i11 * Cd[1] + i12 * Cd[3]),
        -(i21 * Cd[0] + i22 * Cd[2]),
        -(i21 * Cd[1] + i22 * Cd[3]),
    )
    wgt = m_force * cc.g0
    w = (i11 * wgt + i12 * wgt * Lt, i21 * wgt + i22 * wgt * Lt)
    return W, V, w


def _rate_bound(cc: CaseArrays, m_eff, Lt) -> Array:
    """An estimate of the largest rate [1/s] of the first-order system: the highest undamped
    frequency plus the norm of ``M^-1 Cd``.

    The norm, not the eigenvalues: a fast, heavy load's Coriolis term ``-2 m v0`` makes
    ``M^-1 Cd`` strongly non-normal, and the integrator's error follows the norm. Heave and
    pitch are put on one scale by the hull's radius of gyration ``r = sqrt(A / a)``, so the
    estimate does not depend on the unit system.
    """
    _, w_hi = natural_frequencies(cc, m_eff, Lt)
    _, V, _ = _second_order_rows(cc, m_eff, 0.0, Lt)
    return w_hi + damping_norm(cc, V)


def steps_for(cases: CaseArrays, settings: SolverSettings) -> NDArray[np.int64]:
    """Steps of the contact phase (``0 <= t <= t1`` [s]) per case, from the accuracy target.

    Moving mass: the fixed-step DOP853 error ``C (rho h)^8 rho t1`` must stay below ``rtol``,
    so a case that spans many natural periods (a slow one) takes proportionally more steps.
    Both models: the septic Hermite interpolation between samples must also meet ``rtol``.
    """
    t1 = contact_time(cases, cases.x0, cases.v0)
    m_eff = np.where(cases.is_mass, cases.m, 0.0)
    rho = np.zeros(len(cases))
    for tau in (0.0, 0.5, 1.0):
        Lt = cases.Lg - cases.x0 - cases.v0 * t1 * tau
        rho = np.maximum(rho, _rate_bound(cases, m_eff, Lt))
    span = rho * t1  # radians of the fastest rate covered by the contact phase
    # a mass's contact force amplifies the state's error: its target is tightened by that gain
    z_st, th_st = static_equilibrium(cases, cases.m, cases.x0)
    gain = contact_force_gain(rho, z_st, th_st, cases)
    rtol = settings.rtol / np.where(cases.is_mass, gain, 1.0)
    x_rk = rk_spacing(rtol, span, _RK_ERROR_CONSTANT)
    x_int = interp_spacing(rtol)
    x = np.where(cases.is_mass, np.minimum(x_rk, x_int), x_int)
    return np.maximum(settings.min_steps, np.ceil(span / x)).astype(np.int64)


# --------------------------------------------------------------------------------------------
# step propagators and the scan


#: Step-map entries ``(case, step)`` built per pass of the stage loop: the pass's 13 stage maps
#: (about 2 kB an entry) stay in the processor's cache, which the whole batch's would not.
_RK_BLOCK = 1024
#: Blocks whose stage coefficients are computed together.
_RK_COEF_BLOCKS = 8


def _stage_coefficients(cc: CaseArrays, t1: Array, tau0: Array, h: Array) -> Array:
    """The rows of ``A(t)`` at every DOP853 stage of every step, ``(stages, 2, 5, E)``:
    ``[W_r1, W_r2, V_r1, V_r2, w_r]`` for ``r = 1, 2`` (:func:`_second_order_rows` with
    ``m_eff = m_force = m``).

    The same arithmetic as :func:`_second_order_rows`, term by term, with the entries that do
    not depend on the time computed once (``a + m + 0 Lt`` is ``a + m`` exactly,
    ``-(x + y)`` is ``(-x) - y`` exactly): the same values to the last bit.
    """
    c_tab = NODES
    m = cc.m
    mv = 2.0 * m * cc.v0
    M0 = cc.a + m
    arm0 = cc.Lg - cc.x0
    nK0, nK1, K2, K3 = -np.asarray(cc.c), np.asarray(cc.g), -np.asarray(cc.G), np.asarray(cc.C)
    nCd0, nCd1, Cd2 = -np.asarray(cc.b), -(-cc.e - mv), -np.asarray(cc.E)
    wgt = m * cc.g0
    coef = np.empty((len(c_tab), 2, 5, len(m)))
    for i, ci in enumerate(c_tab):
        Lt = arm0 - cc.v0 * (t1 * (tau0 + ci * h))
        m_lt = m * Lt
        M1 = -cc.d + m_lt
        M2 = -cc.D + m_lt
        M3 = cc.A + m_lt * Lt
        det = M0 * M3 - M1 * M2
        i11, i12, i21, i22 = M3 / det, -M1 / det, -M2 / det, M0 / det
        Cd3 = cc.B - mv * Lt
        for r, (ia, ib) in enumerate(((i11, i12), (i21, i22))):
            row = coef[i, r]
            np.subtract(ia * nK0, ib * K2, out=row[0])
            np.subtract(ia * nK1, ib * K3, out=row[1])
            np.subtract(ia * nCd0, ib * Cd2, out=row[2])
            np.subtract(ia * nCd1, ib * Cd3, out=row[3])
            np.add(ia * wgt, ib * wgt * Lt, out=row[4])
    return coef


def _rk_propagators(cc: CaseArrays, tau0: Array, h: Array) -> Array:
    """The DOP853 step maps of the moving-mass contact phase, ``(4, 5, E)``, for E steps:
    ``cc`` holds each step's case (arrays of length E), ``tau0`` its start and ``h`` its
    length in ``tau``.

    The state is ``y = [z, theta, z', theta', 1]`` (velocities in physical time) and the
    independent variable is ``tau``: ``dy/dtau = t1 A(t) y``, built by the drivers' one step-map
    builder (:func:`shipmodel.solver.dop853.step_maps_into`, ``scale = t1``). The steps are
    taken in blocks of :data:`_RK_BLOCK`, through scratch arrays reused from block to block;
    a step's map does not depend on the steps beside it.
    """
    n_ent = len(cc)
    t1 = contact_time(cc, cc.x0, cc.v0)
    phi = np.empty((4, 5, n_ent))
    size = min(_RK_BLOCK, max(n_ent, 1))
    scratch = (np.empty(N_STAGES * 20 * size), np.empty(20 * size), np.empty(20 * size))
    span = _RK_COEF_BLOCKS * size
    for lo0 in range(0, n_ent, span):
        hi0 = min(lo0 + span, n_ent)
        part = slice(lo0, hi0)
        coef = _stage_coefficients(cc.take(part), t1[part], tau0[part], h[part])
        for lo in range(0, hi0 - lo0, size):
            hi = min(lo + size, hi0 - lo0)
            step_maps_into(
                coef[..., lo:hi],
                h[lo0 + lo : lo0 + hi],
                phi[:, :, lo0 + lo : lo0 + hi],
                scale=t1[lo0 + lo : lo0 + hi],
                scratch=scratch,
            )
    return phi


def _mass_states(cases: CaseArrays, plan: list[tuple[int, Array]]) -> list[list[Array]]:
    """The contact-phase states of several groups of moving-mass cases at once: for each group
    ``(n, idx)`` of the plan, ``[z, theta, z', theta']`` at its ``n + 1`` samples, each array
    ``(Nb, n + 1)``.

    The cases of all groups are ordered by step count, longest first, so that the cases still
    integrating at step ``k`` are a leading run of them: the step maps of every step of every
    case are built in one vectorised pass (:func:`_rk_propagators`, step-major), and the scan
    advances all groups together, ``max(n)`` vectorised products in all instead of ``sum(n)``.
    Each case's arithmetic is the same whatever the cases beside it: ``Y_{k+1} = Phi_k Y_k``,
    summed over the five columns in order.
    """
    by_n = sorted(range(len(plan)), key=lambda g: -plan[g][0])
    idx_all = np.concatenate([plan[g][1] for g in by_n])
    n_of = np.concatenate([np.full(plan[g][1].size, plan[g][0]) for g in by_n])
    start = dict(zip(by_n, np.cumsum([0] + [plan[g][1].size for g in by_n[:-1]]), strict=True))
    n_max = int(n_of[0])
    # active[k]: the cases with more than k steps (a leading run); offsets of the step-major
    # entries of each step, and of the states of each sample (sample k + 1: active[k] cases)
    active = n_of.size - np.searchsorted(n_of[::-1], np.arange(n_max), side="right")
    step_at = np.concatenate([[0], np.cumsum(active)])
    state_at = np.concatenate([[0], n_of.size + step_at])
    pos = np.arange(step_at[-1]) - np.repeat(step_at[:-1], active)  # each entry's case
    k = np.repeat(np.arange(n_max), active)
    n_e = n_of[pos]
    phi = _rk_propagators(cases.take(idx_all[pos]), k / n_e, 1.0 / n_e)
    sub = cases.take(idx_all)
    z_st, th_st = static_equilibrium(sub, sub.m, sub.x0)
    Y = np.empty((5, state_at[-1]))
    Y[0, : n_of.size], Y[1, : n_of.size], Y[2:4, : n_of.size] = z_st, th_st, 0.0
    Y[4] = 1.0
    for j in range(n_max):
        a, lo, hi = int(active[j]), state_at[j], state_at[j + 1]
        step = phi[:, :, step_at[j] : step_at[j] + a]
        np.add.reduce(step * Y[:, lo : lo + a], axis=1, out=Y[:4, hi : hi + a])
    out = []
    for g, (n, idx) in enumerate(plan):
        at = state_at[: n + 1][None, :] + (start[g] + np.arange(idx.size))[:, None]
        out.append([Y[c][at] for c in range(4)])
    return out


def _scan_constant(step: Array, y0: Array, n: int) -> Array:
    """States ``Y[k] = step^k @ y0`` for ``k = 0..n``: ``(n + 1, d, Nb)``, for a map
    ``step (d, d, Nb)`` that is the same at every step (constant coefficients).

    Two levels of about ``sqrt(n)`` vectorised products each: the powers ``step^s`` inside a
    block, the block starts ``step^(b bs) y0`` in sequence, then every state at once.
    """
    d, nb = y0.shape
    bs = max(1, int(np.ceil(np.sqrt(n + 1))))
    nblk = -(-(n + 1) // bs)
    powers = [np.broadcast_to(np.eye(d)[:, :, None], (d, d, nb))]
    for _ in range(1, bs):
        powers.append(matmul_cases(step, powers[-1]))
    jump = matmul_cases(step, powers[-1])
    starts = [y0[:, None, :]]
    for _ in range(1, nblk):
        starts.append(matmul_cases(jump, starts[-1]))
    # states[b, s] = powers[s] @ starts[b], with the block axes after the matrix axes
    pw = np.stack(powers, axis=2)[:, :, None, :, :]  # (d, d, 1, bs, Nb)
    st = np.stack(starts, axis=2)[:, :, :, None, :]  # (d, 1, nblk, 1, Nb)
    states = matmul_cases(pw, st)[:, 0]  # (d, nblk, bs, Nb)
    return states.reshape(d, nblk * bs, nb).transpose(1, 0, 2)[: n + 1]


def _force_step_maps(cc: CaseArrays, n: NDArray[np.int64]) -> Array:
    """Exact step maps ``exp(A0 t1 / n)`` of the bare hull, ``(4, 4, N)``, for the moving
    force's contact phase of every case at once."""
    a0 = _bare_hull_matrix(cc)
    t1 = contact_time(cc, cc.x0, cc.v0)
    return step_exponential((a0 * (t1 / n)[:, None, None]).transpose(1, 2, 0))


def _affine_particular(cc: CaseArrays) -> tuple[Array, Array]:
    """``q_p(t) = alpha + beta t`` solving eqs. (1)-(2) with ``P = m g0`` exactly:
    ``K beta = m g0 [0, -v0]`` and ``K alpha = m g0 [1, Lg - x0] - C0 beta``; ``(2, N)`` each."""
    K = stiffness_entries(cc)
    Cd = damping_entries(cc, 0.0, cc.v0, 0.0)
    w = cc.m * cc.g0
    det = K[0] * K[3] - K[1] * K[2]

    def solve(r1, r2):
        return np.stack([(K[3] * r1 - K[1] * r2) / det, (K[0] * r2 - K[2] * r1) / det])

    beta = solve(0.0 * w, -w * cc.v0)
    alpha = solve(
        w - Cd[0] * beta[0] - Cd[1] * beta[1],
        w * (cc.Lg - cc.x0) - Cd[2] * beta[0] - Cd[3] * beta[1],
    )
    return alpha, beta


def _affine_state(alpha: Array, beta: Array, t: Array) -> Array:
    """``[q_p, q_p']`` at the times ``t (N, S)``: ``(N, S, 4)``."""
    return np.stack(
        [
            alpha[0][:, None] + beta[0][:, None] * t,
            alpha[1][:, None] + beta[1][:, None] * t,
            np.broadcast_to(beta[0][:, None], t.shape),
            np.broadcast_to(beta[1][:, None], t.shape),
        ],
        axis=-1,
    )


def _bare_hull_matrix(cc: CaseArrays) -> Array:
    """``A0 (N, 4, 4)``: the first-order form ``y' = A0 y`` of the bare hull (``M0``, ``C0``,
    ``K``; eqs. 1-2 without forcing) in physical time, state ``[z, theta, z', theta']``
    (:func:`shipmodel.solver.free.bare_hull_matrix`, case axis first)."""
    return np.ascontiguousarray(bare_hull_matrix(cc).transpose(2, 0, 1))


# --------------------------------------------------------------------------------------------
# one group of cases with the same number of steps


@dataclass
class _Phase:
    """Samples of one phase: times ``t (N, S)``, ``q[k]`` the k-th derivative pair
    ``(z, theta)`` for k = 0..4, and a validity mask."""

    t: Array
    q: list[tuple[Array, Array]]
    valid: NDArray[np.bool_]


def _derivs(cc_col, m_eff, m_force, t, z, th, zd, thd):
    Lt = cc_col.Lg - cc_col.x0 - cc_col.v0 * t
    q2, q3, q4, q5 = state_derivatives(cc_col, m_eff, m_force, cc_col.v0, Lt, (z, th), (zd, thd))
    return [(z, th), (zd, thd), q2, q3, q4, q5], Lt


def _contact_force_samples(cc_col, is_mass, q, Lt):
    """``P, P', P''`` at the samples: eq. (17) for the mass, ``m g0`` for the force."""
    m, v0 = cc_col.m, cc_col.v0
    if is_mass:
        P = contact_force(m, cc_col.g0, v0, Lt, q[1][1], q[2][0], q[2][1])
        dP = contact_force_derivatives(
            m, v0, Lt, q[2][1], q[3][0], q[3][1], q[4][0], q[4][1], q[5][0], q[5][1]
        )
        return (P, *dP)
    P = np.broadcast_to(m * cc_col.g0, Lt.shape).copy()
    return P, np.zeros_like(P), np.zeros_like(P), np.zeros_like(P)


def _interp_at(ph: _Phase, k: Array, s: Array, h: Array, rows: Array, order: int, comp: int):
    """Septic Hermite value of the ``order``-th derivative (0 or 1) of component ``comp``
    (0 = z, 1 = theta) on the intervals ``(rows, k)`` at the fractions ``s``."""
    derivs = [ph.q[order + j][comp] for j in range(4)]
    c = hermite.hermite_coefficients(
        h, [d[rows, k] for d in derivs], [d[rows, k + 1] for d in derivs]
    )
    return hermite.poly_eval(c, s)


def _solve_group(
    cc: CaseArrays,
    n: int,
    is_mass: bool,
    settings: SolverSettings,
    tau_grid: Array | None,
    step: Array | None = None,
    states: list[Array] | None = None,
) -> tuple[dict[str, Array], dict[str, Array] | None]:
    """Metrics (and series) of a group of cases with ``n`` contact-phase steps: of moving
    masses from their ``states`` (:func:`_mass_states`), of moving forces from the exact step
    maps ``step`` (built here when None)."""
    nb = len(cc)
    col = cc.column()
    t1 = contact_time(cc, cc.x0, cc.v0)
    z_st, th_st = static_equilibrium(cc, cc.m, cc.x0)
    m_eff = col.m if is_mass else 0.0

    # ---- contact phase ------------------------------------------------------------------
    if not is_mass:
        # exact: y = y_h + y_p, with the affine particular solution of the linear forcing and
        # the homogeneous part propagated by the exact step map of the bare hull
        alpha, beta = _affine_particular(cc)
        if step is None:
            step = _force_step_maps(cc, np.full(nb, n))
        yh0 = np.stack([z_st - alpha[0], th_st - alpha[1], -beta[0], -beta[1]])
        Yh = _scan_constant(step, yh0, n).transpose(2, 0, 1)  # (Nb, n + 1, 4)
    del step
    t = t1[:, None] * (np.arange(n + 1) / n)[None, :]
    if not is_mass:
        Y = Yh + _affine_state(alpha, beta, t)
        states = [np.ascontiguousarray(Y[..., j]) for j in range(4)]
    q, Lt = _derivs(col, m_eff, col.m, t, *states)
    P = _contact_force_samples(col, is_mass, q, Lt)
    valid = np.ones((nb, n + 1), bool)

    # ---- loss of contact: where P first falls below zero, refined between samples ----------
    if is_mass:
        separated, t_sep, k_sep = hermite.first_crossing_below(t, P, valid)
    else:
        separated = np.zeros(nb, bool)
        t_sep, k_sep = np.full(nb, np.nan), np.full(nb, -1)
    t_end = np.where(separated, t_sep, t1)
    rows = np.nonzero(separated)[0]
    if rows.size:
        k = k_sep[rows]
        h = t[rows, k + 1] - t[rows, k]
        s = (t_sep[rows] - t[rows, k]) / h
        ph = _Phase(t, q, valid)
        ze = _interp_at(ph, k, s, h, rows, 0, 0)
        the = _interp_at(ph, k, s, h, rows, 0, 1)
        zde = _interp_at(ph, k, s, h, rows, 1, 0)
        thde = _interp_at(ph, k, s, h, rows, 1, 1)
        # the contact phase ends at t_sep: the sample after it becomes the end point
        sub = col.take(rows)
        qe, Lte = _derivs(
            sub,
            sub.m,
            sub.m,
            t_sep[rows, None],
            ze[:, None],
            the[:, None],
            zde[:, None],
            thde[:, None],
        )
        Pe = _contact_force_samples(sub, True, qe, Lte)
        t[rows, k + 1] = t_sep[rows]
        for j in range(6):
            for comp in range(2):
                q[j][comp][rows, k + 1] = qe[j][comp][:, 0]
        for j in range(4):
            P[j][rows, k + 1] = Pe[j][:, 0]
        after = np.arange(n + 1)[None, :] > (k + 1)[:, None]
        valid[rows] = ~after
    contact = _Phase(t, q, valid)

    # ---- contact-phase metrics -------------------------------------------------------------
    # z/z_st, theta/theta_st and P/(m g0) with their derivatives; maxima and minima at once
    out: dict[str, Array] = {}
    weight = cc.m * cc.g0
    zq = [contact.q[j][0] / z_st[:, None] for j in range(4)]
    thq = [contact.q[j][1] / th_st[:, None] for j in range(4)]
    pq = [p / weight[:, None] for p in P]
    extrema = hermite.refined_maxima(t, [zq, thq, [-x for x in thq], pq, [-x for x in pq]], valid)
    (out["z_max_norm"], tz), (out["theta_max_norm"], tth_max), (neg_min, tth_min) = extrema[:3]
    (pmax, _), (neg_pmin, tp) = extrema[3:]
    out["theta_min_norm"] = -neg_min
    out["P_max_ratio"] = pmax
    # 0 as the minimum when contact is lost (the refined value there is ~1e-16)
    out["P_min_ratio"] = np.where(separated, 0.0, -neg_pmin)
    out["tau_P_min"] = np.where(separated, t_sep / t1, tp / t1)
    out["theta_absmax_norm"] = np.maximum(out["theta_max_norm"], -out["theta_min_norm"])
    out["tau_theta_absmax"] = (
        np.where(out["theta_max_norm"] >= -out["theta_min_norm"], tth_max, tth_min) / t1
    )
    out["tau_z_max"] = tz / t1

    # ---- free vibration from the end of contact (exact) ------------------------------------
    end_idx = np.where(separated, k_sep + 1, n)
    r_all = np.arange(nb)
    y_end = np.column_stack(
        [
            q[0][0][r_all, end_idx],
            q[0][1][r_all, end_idx],
            q[1][0][r_all, end_idx],
            q[1][1][r_all, end_idx],
        ]
    )
    out["y_end"], out["t_end"] = y_end, t_end

    out.update(
        z_st=z_st,
        theta_st=th_st,
        t1=t1,
        v0_norm=cc.v0 / np.sqrt(cc.L * cc.g0),
        mass_ratio=cc.m / cc.M_ref,
        separated=separated,
        tau_sep=np.where(separated, t_sep / t1, np.nan),
        n_steps=np.full(nb, n, np.int64),
    )
    out["z_qs_max_norm"], out["theta_qs_absmax_norm"] = quasi_static_envelope(cc, cc.m, cc.x0)
    if tau_grid is None:
        return out, None
    exact_contact = None if is_mass else (yh0, alpha, beta)
    series = _series(cc, contact, P, y_end, exact_contact, t1, t_end, n, z_st, th_st, tau_grid)
    return out, series


def _free_metrics(cases: CaseArrays, y_end: Array, t_end: Array, settings: SolverSettings):
    """Maxima of ``z/z_st`` and ``|theta/theta_st|`` over the free-vibration window
    (:func:`shipmodel.solver.free.free_maxima`).

    The window spans ``free_periods`` periods of the slowest undamped mode of the bare hull,
    from the end of contact (``t_end``, state ``y_end (N, 4)``), sampled at a spacing chosen
    per case from ``rtol`` and refined between samples.
    """
    window = free_duration(cases, settings.free_periods)
    x_int = interp_spacing(settings.rtol)
    rate = _rate_bound(cases, 0.0, 0.0)
    n_win = step_count(window * rate, x_int, 8)
    z_st, th_st = static_equilibrium(cases, cases.m, cases.x0)
    return free_maxima(
        cases, y_end.T, t_end, (z_st, th_st), window, n_win, settings.max_entries
    )


def _series(cc, contact, P, y_end, exact_contact, t1, t_end, n, z_st, th_st, tau_grid):
    """The solution on the ``tau`` grid.

    Phases with constant coefficients are evaluated exactly in the modal form of the bare hull
    (:func:`shipmodel.solver.free.free_response`): the free vibration from the state at the
    end of contact, the moving force's homogeneous part from ``t = 0`` (plus its affine
    particular solution). The moving-mass contact phase is the Hermite interpolant of its
    samples, to the accuracy target. Each phase is evaluated on the grid's columns where some
    case of the group is in it.
    """
    nb = len(cc)
    tq = t1[:, None] * tau_grid[None, :]
    in_contact = tq <= t_end[:, None]
    y = np.empty((4, nb, tau_grid.size))
    p_contact = np.zeros(tq.shape)
    cols = np.nonzero(~in_contact.all(axis=0))[0]
    if cols.size:
        y[:, :, cols] = free_response(cc, y_end.T, t_end, tq[:, cols])
    cols = np.nonzero(in_contact.any(axis=0))[0]
    if exact_contact is not None:
        yh0, alpha, beta = exact_contact
        tqc = np.minimum(tq[:, cols], t_end[:, None])
        contact_y = free_response(cc, yh0, np.zeros(nb), tqc)
        for j in range(2):  # the affine particular solution alpha + beta t
            contact_y[j] += alpha[j][:, None] + beta[j][:, None] * tqc
            contact_y[2 + j] += beta[j][:, None]
        p_contact[:] = (cc.m * cc.g0)[:, None]
    else:
        tc = tq[:, cols]
        rows = np.broadcast_to(np.arange(nb)[:, None], tc.shape)
        # uniform steps of t1 / n; the last one is shortened at a separation
        last = np.where(contact.valid.all(axis=1), n - 1, np.argmax(~contact.valid, axis=1) - 2)
        k = np.clip(np.floor(tau_grid[None, cols] * n).astype(np.int64), 0, last[:, None])
        h = contact.t[rows, k + 1] - contact.t[rows, k]
        s = np.clip((tc - contact.t[rows, k]) / h, 0.0, 1.0)
        # the septic Hermite interpolant of z, theta and their rates (derivatives 0..4 at both
        # ends, each gathered once) and of the contact force
        ends = [
            [[d[comp][rows, kk] for d in contact.q[:5]] for comp in (0, 1)] for kk in (k, k + 1)
        ]
        contact_y = np.empty((4, *tc.shape))
        for order in (0, 1):
            for comp in (0, 1):
                c = hermite.hermite_coefficients(
                    h, ends[0][comp][order : order + 4], ends[1][comp][order : order + 4]
                )
                contact_y[2 * order + comp] = hermite.poly_eval(c, s)
        c = hermite.hermite_coefficients(h, [p[rows, k] for p in P], [p[rows, k + 1] for p in P])
        p_contact[:, cols] = hermite.poly_eval(c, s)
    inside = in_contact[:, cols]
    for j in range(4):  # a column's rows out of contact keep the free vibration
        y[j][:, cols] = np.where(inside, contact_y[j], y[j][:, cols])
    series = {"t": tq, "z": y[0], "theta": y[1], "zdot": y[2], "thetadot": y[3]}
    series["P"] = np.where(in_contact, p_contact, 0.0)
    series["z_norm"] = series["z"] / z_st[:, None]
    series["theta_norm"] = series["theta"] / th_st[:, None]
    series["P_norm"] = series["P"] / (cc.M_ref * cc.g0)[:, None]
    series["P_ratio"] = series["P"] / (cc.m * cc.g0)[:, None]
    series["phase"] = np.where(in_contact, 0, 1).astype(np.int8)
    return series


def solve_batch(
    cases: CaseArrays,
    settings: SolverSettings | None = None,
    tau: ArrayLike | None = None,
) -> BatchResult:
    """Solve N cases at once: contact phase, loss of contact, free vibration and metrics.

    Moving-mass cases are integrated (eqs. 18-19) with a step count chosen per case from
    ``settings.rtol`` (:func:`steps_for`); moving-force cases (eqs. 1-2, ``P = m g0``) and the
    free vibration are exact. Cases are grouped by step count; within a group every operation
    is vectorised over the cases.

    Parameters
    ----------
    cases : the cases (per-case arrays of ship and load parameters)
    settings : accuracy target, free-vibration window, memory bound
    tau : normalised times ``t / t1`` [-] at which to return the time series (for instance
        :data:`DEFAULT_TAU`, 0 to 2), or None for the metrics only

    Returns
    -------
    BatchResult
        ``metrics[name]`` of shape ``(N,)`` for every name of :data:`METRICS`;
        with ``tau``, ``series[name]`` of shape ``(N, len(tau))``.
    """
    settings = settings or SolverSettings()
    validate_loads(cases)
    n_cases = len(cases)
    tau_grid = None if tau is None else np.asarray(tau, float).ravel()
    if tau_grid is not None and (tau_grid.size == 0 or tau_grid.min() < 0):
        raise ParameterError("tau", tau, "expected a non-empty grid of tau >= 0")
    if settings.fixed_steps is None:
        n_steps = ladder(steps_for(cases, settings))
    else:
        n_steps = np.full(n_cases, settings.fixed_steps, np.int64)
    if n_cases and n_steps.max() > settings.max_steps:
        i = int(np.argmax(n_steps))
        raise SolverError(
            f"case {i} needs {int(n_steps[i])} steps (more than max_steps={settings.max_steps}): "
            f"v0={cases.v0[i]!r} is too slow for its hull"
        )
    metrics = {
        k: np.empty(n_cases, bool if k == "separated" else np.int64 if k == "n_steps" else float)
        for k in METRICS
    }
    series = None
    if tau_grid is not None:
        series = {k: np.empty((n_cases, tau_grid.size)) for k in TIMESERIES}
        series["phase"] = np.empty((n_cases, tau_grid.size), np.int8)
    y_end, t_end = np.empty((n_cases, 4)), np.empty(n_cases)
    # groups of equal step count, in sub-batches of at most max_entries (case, step) pairs;
    # the moving-mass step maps of consecutive sub-batches are built together
    plan: list[tuple[bool, int, Array]] = []
    keys = 2 * n_steps + cases.is_mass
    for key in np.unique(keys):
        n, is_mass = divmod(int(key), 2)
        idx = np.nonzero(keys == key)[0]
        per = max(1, settings.max_entries // int(n))
        plan += [(bool(is_mass), int(n), idx[lo : lo + per]) for lo in range(0, idx.size, per)]
    pending: list[tuple[int, Array]] = []
    force_idx = np.nonzero(~cases.is_mass)[0]
    if force_idx.size:
        force_steps = _force_step_maps(cases.take(force_idx), n_steps[force_idx])

    def run(is_mass: bool, n: int, sub: Array, step: Array | None, states=None) -> None:
        m, s = _solve_group(cases.take(sub), n, is_mass, settings, tau_grid, step, states)
        for k in METRICS:
            if k in m:
                metrics[k][sub] = m[k]
        y_end[sub], t_end[sub] = m["y_end"], m["t_end"]
        if series is not None:
            for k in series:
                series[k][sub] = s[k]

    def flush() -> None:
        for (n, sub), states in zip(pending, _mass_states(cases, pending), strict=True):
            run(True, n, sub, None, states)
        pending.clear()

    for is_mass, n, sub in plan:
        if not is_mass:
            run(False, n, sub, force_steps[:, :, np.searchsorted(force_idx, sub)])
            continue
        if pending and sum(k * i.size for k, i in pending) + n * sub.size > settings.max_entries:
            flush()
        pending.append((n, sub))
    if pending:
        flush()
    metrics["z_max_norm_free"], metrics["theta_absmax_norm_free"] = _free_metrics(
        cases, y_end, t_end, settings
    )
    return BatchResult(metrics=metrics, tau=tau_grid, series=series)
