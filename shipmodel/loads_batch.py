"""The batch solver for several loads (docs/model.md, "Several loads").

Every case carries any number of loads (cases with fewer are padded with absent ones), each
moving mass or force with its own kinematics (:mod:`shipmodel.loads`): constant speed, a
take-off run, a roll-out that parks, or parked until ``t_start``. The run of each case is cut
into pieces at its kinematic instants (a start, a stop, a departure over the bow or stern), so
that the coefficients are polynomials in time inside a piece, and at every loss of contact.
Each piece gets the cheapest exact-enough kernel: a piece with constant coefficients (no mass
moving on the deck: loads parked or gone, moving forces) is solved exactly (matrix exponential
and the polynomial particular solution), its decayed rest as one exact step, and the bare
hull after the last load has gone exactly from that instant (:mod:`shipmodel.solver.free`); a
piece with moving masses takes the vectorised DOP853 step maps (every step of the piece built
at once, then a scan); only eq. (16)'s term takes the DOP853 loop with its dense output. The
pieces of all cases advance in rounds, the cases of a round grouped by kernel and step count.
The derivatives from the equations at every sample give the septic Hermite interpolant of the
state, the losses of contact and the refined extrema
(golden-section search on the dense output with ``theta_term``). Equations, with
``Lt_i = Lg - u_i``::

    M = M0 + sum_i m_i [[1, Lt_i], [Lt_i, Lt_i^2]]              (masses on the deck)
    Cd = Cd0 + sum_i [[0, -2 m_i u_i'], [0, -2 m_i u_i' Lt_i]]
    F = sum_i m_i g0 [1, Lt_i] + [0, m_i h_i u_i'']            (the last for driven loads)
    P_i = m_i [g0 - z'' + 2 u_i' theta' - theta'' Lt_i]        (eq. 17 with v0 -> u_i')

and, with ``theta_term``, eq. (16)'s ``+ h_i theta theta''`` in ``P_i`` (the system is then
no longer linear in the state; the integrator does not need it to be).

A case with one load at constant speed from ``t = 0`` is the paper's model: it goes through
:func:`shipmodel.batch.solve_batch` and gives its metrics bit for bit (``general=True``
integrates it here instead; a test holds the two together).
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from functools import partial

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import DOP853

from . import hermite
from .batch import (
    METRICS,
    TIMESERIES,
    CaseArrays,
    HullArrays,
    SolverError,
    SolverSettings,
    solve_batch,
)
from .loads import DeckLoad, kinematic_instants, require_rigid, stop_times
from .model import free_duration, stiffness_entries, undamped_frequencies
from .parameters import ParameterError, ShipParameters
from .solver.dop853 import N_STAGES, NODES, step_maps_into
from .solver.free import HullRows, free_maxima, free_response
from .solver.kernels import (
    HULL_FIELDS,
    contact_force_gain,
    damping_norm,
    scan,
    solve2,
    step_exponential,
    step_exponential_distinct,
    weighted_sum,
)
from .solver.result import SolveResult
from .solver.steps import interp_spacing, rk_spacing, step_count

__all__ = [
    "DEPARTURES",
    "KERNELS",
    "LOAD_METRICS",
    "LOAD_TIMESERIES",
    "LoadCases",
    "LoadsBatchResult",
    "solve_loads_batch",
]

Array = NDArray[np.float64]

#: Per-load metrics (arrays ``(N, n_loads)``; definitions in the README).
LOAD_METRICS: tuple[str, ...] = (
    "P_min_ratio",
    "P_max_ratio",
    "separated",
    "tau_sep",
    "t_sep",
    "t_leave",
    "tau_leave",
    "departure",
)
#: How a load left the deck (codes of the ``departure`` metric).
DEPARTURES: tuple[str, ...] = ("bow", "stern", "separated", "stays")
#: Per-load time series (arrays ``(N, n_loads, len(tau))``).
LOAD_TIMESERIES: tuple[str, ...] = ("u", "P", "P_ratio", "on_deck")

# the DOP853 tableau (scipy's public class attributes): 12 stages of a step, the 13th the
# first-same-as-last at the step's end, 3 more for the dense output; _DOP_A (16, 16) and
# _DOP_C (16,) the extended tableau's rows and nodes
_N_STAGES = DOP853.n_stages
_DOP_A = np.zeros((_N_STAGES + 1 + len(DOP853.A_EXTRA), DOP853.A_EXTRA.shape[1]))
_DOP_A[:_N_STAGES, :_N_STAGES] = DOP853.A
_DOP_A[_N_STAGES, :_N_STAGES] = DOP853.B
_DOP_A[_N_STAGES + 1 :] = DOP853.A_EXTRA
_DOP_C = np.concatenate([DOP853.C, [1.0], DOP853.C_EXTRA])
_GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0
_GOLDEN_ITERATIONS = 36  # brackets shrink to 3e-8 of a step: the value to ~1e-15 of its scale
_BISECTIONS = 60
# Error model of the pieces, as for one load: C (rho h)^8 rho T <= rtol with rho h at most
# _MAX_STEP. Calibrated against DOP853 at rtol 1e-13 on the seven kinds of case of
# tests/shipmodel/test_loads_batch.py (states and contact forces on 121 samples each): the worst
# error is 0.02, 0.08 and 0.03 of rtol at rtol 1e-6, 1e-8 and 1e-10 (the single-load constant,
# 3e-6, measured on tau-maps, gave 0.03 rtol at 1e-8 for 1.6 times the steps).
_LOADS_ERROR_CONSTANT = 3.0e-7
_COEF_BLOCK = 400_000  # (stage time, case, load) entries of the coefficients computed at once
_MAX_STEP = 0.7  # [rad]: beyond it the dense output between samples limits the accuracy
_ROUND_MAP_BLOCK = 1024  # steps of a round's maps built at once: their stages (2 MB) stay in cache


@dataclass(frozen=True)
class LoadCases(HullArrays):
    """N cases of several loads: the hull per case, the loads as ``(N, n_loads)`` arrays.

    The hull's fields of :class:`shipmodel.batch.HullArrays`; ``M_ref`` the reference mass
    [slug]; per load ``is_mass``, ``m`` [slug], ``x0`` [ft], ``v0`` [ft/s], ``acc`` (the
    acceleration ``a`` of :class:`shipmodel.loads.DeckLoad`) [ft/s^2], ``t_start`` [s], ``h``
    [ft], ``driven`` and ``present`` (False for the padding of cases with fewer loads).
    """

    M_ref: Array
    is_mass: NDArray[np.bool_]
    m: Array
    x0: Array
    v0: Array
    acc: Array
    t_start: Array
    h: Array
    driven: NDArray[np.bool_]
    present: NDArray[np.bool_]

    def __len__(self) -> int:
        return int(self.M_ref.shape[0])

    @property
    def n_loads(self) -> int:
        return int(self.m.shape[1])

    def take(self, idx: ArrayLike) -> LoadCases:
        """The cases at ``idx``."""
        return LoadCases(**{k: getattr(self, k)[idx] for k in _LOAD_CASE_FIELDS})

    @classmethod
    def from_cases(
        cls,
        ships: list[ShipParameters] | ShipParameters,
        cases: list[list[DeckLoad]],
        mass_reference: str = "virtual",
    ) -> LoadCases:
        """Cases from validated objects: one list of loads per case; one ship for all cases or
        one per case. Each load must start on its ship's deck."""
        if isinstance(ships, ShipParameters):
            ships = [ships] * len(cases)
        if len(ships) != len(cases):
            raise ValueError(f"{len(ships)} ships for {len(cases)} cases")
        n_loads = max([len(c) for c in cases] + [1])
        shape = (len(cases), n_loads)
        arr = {k: np.zeros(shape) for k in ("m", "x0", "v0", "acc", "t_start", "h")}
        flags = {k: np.zeros(shape, bool) for k in ("is_mass", "driven", "present")}
        for i, (ship, loads) in enumerate(zip(ships, cases, strict=True)):
            if not loads:
                raise ParameterError("loads", [], "a case needs at least one load")
            for j, ld in enumerate(loads):
                require_rigid(ld)
                if not ld.x0 < ship.L:
                    raise ParameterError(
                        "x0", ld.x0, f"the start must be on the deck, x0 < L = {ship.L}"
                    )
                for k, v in (("m", ld.m), ("x0", ld.x0), ("v0", ld.v0), ("acc", ld.a)):
                    arr[k][i, j] = v
                arr["t_start"][i, j], arr["h"][i, j] = ld.t_start, ld.h
                flags["is_mass"][i, j] = ld.model == "mass"
                flags["driven"][i, j] = ld.driven
                flags["present"][i, j] = True
        cols = {k: np.array([getattr(s, k) for s in ships], float) for k in HULL_FIELDS}
        refs = np.array([s.reference_mass(mass_reference) for s in ships], float)
        return cls(**cols, M_ref=refs, **arr, **flags)

    @classmethod
    def from_arrays(
        cls, hull: dict[str, ArrayLike], M_ref: ArrayLike, cases: list[list[DeckLoad]]
    ) -> LoadCases:
        """Cases from per-case hull arrays (the fields of :data:`shipmodel.batch.CaseArrays`'s
        ship, e.g. a table's columns), reference masses [slug] and the loads of each case."""
        ships = [
            ShipParameters(
                **{k: float(np.asarray(hull[k])[i]) for k in HULL_FIELDS}, displacement=1.0
            )
            for i in range(len(cases))
        ]
        out = cls.from_cases(ships, cases)
        return replace(out, M_ref=np.asarray(M_ref, float).copy())


_LOAD_CASE_FIELDS = tuple(f.name for f in fields(LoadCases))


def _take(x, idx: NDArray[np.int64]):
    """``x.take(idx)`` of :class:`LoadCases` or :class:`_Mode`, or ``x`` itself when ``idx``
    is every row in order (the integration's rounds and groups often hold every case; the
    integration never writes into them)."""
    n = len(x) if isinstance(x, LoadCases) else len(x.on)
    if idx.shape == (n,) and (n == 0 or bool((np.diff(idx) == 1).all()) and idx[0] == 0):
        return x
    return x.take(idx)


#: The several-loads solver's results are the one result type (kept under its old name).
LoadsBatchResult = SolveResult


# --------------------------------------------------------------------------------------------
# the equations, elementwise over the cases (loads on the last axis)


def _lsum(x: Array) -> Array:
    """Sum over the loads (last axis) in a fixed order: absent loads add exact zeros, so a
    case's sums do not depend on how many loads the batch is padded to."""
    if x.shape[-1] == 1:
        return x[..., 0].copy()
    total = x[..., 0] + x[..., 1]
    for j in range(2, x.shape[-1]):
        total += x[..., j]
    return total


@dataclass
class _Mode:
    """What holds for one piece of each case: which loads are ``on`` the deck, which ``run``
    (move with their acceleration), and the frozen time of motion ``t_frozen`` [s] of the
    others (0 before the start, the stop time once parked)."""

    on: NDArray[np.bool_]
    run: NDArray[np.bool_]
    t_frozen: Array

    def take(self, idx: ArrayLike) -> _Mode:
        return _Mode(self.on[idx], self.run[idx], self.t_frozen[idx])


def _mode_at(lc: LoadCases, t: Array, leave: Array, separated: NDArray[np.bool_]) -> _Mode:
    """The mode of the piece that contains ``t`` (its midpoint) [s]."""
    since = t[:, None] - lc.t_start
    stop = stop_times(lc.v0, lc.acc)
    still = (lc.v0 == 0) & (lc.acc == 0)
    run = (since >= 0) & (since < stop) & ~still
    frozen = np.where(since < 0, 0.0, np.minimum(np.maximum(since, 0.0), stop))
    on = lc.present & ~separated & (t[:, None] < leave)
    return _Mode(on, run, np.where(run, 0.0, np.where(still, 0.0, frozen)))


def _kinematics(lc: LoadCases, mode: _Mode, t: Array):
    """``u, u', u''`` of every load [ft, ft/s, ft/s^2] at ``t`` (broadcast ``(..., N, 1)``):
    a polynomial in ``t`` inside a piece, as the mode fixes the branch of each load."""
    tr = np.where(mode.run, t - lc.t_start, mode.t_frozen)
    u = lc.x0 + lc.v0 * tr + 0.5 * lc.acc * tr * tr
    ud = np.where(mode.run, lc.v0 + lc.acc * tr, 0.0)
    udd = np.where(mode.run, lc.acc, 0.0)
    return u, ud, udd


def _sums(lc: LoadCases, mode: _Mode, u: Array, ud: Array, udd: Array):
    """The matrices' entries with the loads on the deck: ``M`` (11, 12, 21, 22), the loaded
    entries ``Cd12, Cd22`` of ``Cd``, and ``F`` (1, 2), each ``(..., N)``."""
    lt = lc.Lg[:, None] - u
    mm = np.where(mode.on & lc.is_mass, lc.m, 0.0)  # masses in contact
    mw = np.where(mode.on, lc.m, 0.0)  # weights in contact (masses and forces)
    s1 = _lsum(mm * lt)
    M = (lc.a + _lsum(mm), -lc.d + s1, -lc.D + s1, lc.A + _lsum(mm * lt * lt))
    c12 = -lc.e - 2.0 * _lsum(mm * ud)
    c22 = lc.B - 2.0 * _lsum(mm * ud * lt)
    moment = _lsum(np.where(mode.on & lc.driven, lc.m * lc.h * udd, 0.0))
    F = (lc.g0 * _lsum(mw), lc.g0 * _lsum(mw * lt) + moment)
    return M, (c12, c22), F, lt, mm


def _coefficients(lc: LoadCases, mode: _Mode, t: Array, theta_term: bool) -> list[Array]:
    """The coefficients of the equations at the times ``t`` [s] (any shape ending in the case
    axis): ``M`` (11, 12, 21, 22), ``Cd12``, ``Cd22``, ``F`` (1, 2) and, with ``theta_term``,
    the sums ``m_i h_i`` and ``m_i h_i Lt_i`` of eq. (16)'s term; each broadcast to ``t``.
    They depend on the time only, so a piece's are computed for all its stages at once."""
    u, ud, udd = _kinematics(lc, mode, t[..., None])
    M, (c12, c22), F, lt, mm = _sums(lc, mode, u, ud, udd)
    out = [*M, c12, c22, *F]
    if theta_term:
        out += [_lsum(mm * lc.h), _lsum(mm * lc.h * lt)]
    return [np.broadcast_to(x, t.shape) for x in out]


def _coefficient_polynomials(lc: LoadCases, mode: _Mode, t0: Array) -> list[list[Array]]:
    """The coefficients of :func:`_coefficients` (``theta_term`` off) inside a piece as
    polynomials in ``s = t - t0`` [s], each a list of per-case coefficients ``(N,)`` of
    ``s^0, s^1, ...``: inside a piece every ``u_i`` is a quadratic in the time (the mode fixes
    each load's branch), so ``M12 = M21`` and ``F2`` are quadratics, ``M22`` a quartic,
    ``Cd12`` linear and ``Cd22`` a cubic, and the sums over the loads are taken once per
    piece instead of at every stage time."""
    u, u1, u2 = _kinematics(lc, mode, t0[:, None])  # u, u', u'' at the piece's start
    p1, p2 = u1, np.where(mode.run, 0.5 * lc.acc, 0.0)  # u = u + p1 s + p2 s^2
    l0, l1, l2 = lc.Lg[:, None] - u, -p1, -p2  # Lt = Lg - u
    mm = np.where(mode.on & lc.is_mass, lc.m, 0.0)
    mw = np.where(mode.on, lc.m, 0.0)
    s1 = [_lsum(mm * x) for x in (l0, l1, l2)]
    s2 = [
        _lsum(mm * x)
        for x in (l0 * l0, 2.0 * l0 * l1, l1 * l1 + 2.0 * l0 * l2, 2.0 * l1 * l2, l2 * l2)
    ]
    # u' Lt = (p1 + 2 p2 s)(l0 + l1 s + l2 s^2)
    ul = [
        _lsum(mm * x)
        for x in (p1 * l0, p1 * l1 + 2.0 * p2 * l0, p1 * l2 + 2.0 * p2 * l1, 2.0 * p2 * l2)
    ]
    moment = _lsum(np.where(mode.on & lc.driven, lc.m * lc.h * u2, 0.0))
    m12 = [-lc.d + s1[0], s1[1], s1[2]]
    m21 = [-lc.D + s1[0], s1[1], s1[2]]
    return [
        [lc.a + _lsum(mm)],
        m12,
        m21,
        [lc.A + s2[0], *s2[1:]],
        [-lc.e - 2.0 * _lsum(mm * p1), -4.0 * _lsum(mm * p2)],
        [lc.B - 2.0 * ul[0], *(-2.0 * x for x in ul[1:])],
        [lc.g0 * _lsum(mw)],
        [lc.g0 * _lsum(mw * l0) + moment, lc.g0 * _lsum(mw * l1), lc.g0 * _lsum(mw * l2)],
    ]


def _horner(c: list[Array], s: Array) -> Array:
    """``sum_j c[j] s^j`` (per-case coefficients broadcast against ``s``, case axis last)."""
    total = np.broadcast_to(c[-1], s.shape)
    for x in c[-2::-1]:
        total = total * s + x
    return total


def _accel_from(lc: LoadCases, cf: list[Array], y: Array, theta_term: bool):
    """``z'', theta''`` [ft/s^2, rad/s^2] from the coefficients ``cf`` of
    :func:`_coefficients` and the state ``y = [z, theta, z', theta']``."""
    z, th, zd, thd = y[0], y[1], y[2], y[3]
    m11, m12, m21, m22, c12, c22, f1, f2 = cf[:8]
    if theta_term:  # eq. (16): + h theta theta'' in P_i moves -m_i h_i theta to the theta'' column
        m12 = m12 - cf[8] * th
        m22 = m22 - cf[9] * th
    r1 = f1 - lc.b * zd - c12 * thd - lc.c * z + lc.g * th
    r2 = f2 + lc.E * zd - c22 * thd + lc.G * z - lc.C * th
    return solve2(m11, m12, m21, m22, r1, r2)


def _accel(lc: LoadCases, mode: _Mode, t: Array, y: Array, theta_term: bool):
    """``z'', theta''`` [ft/s^2, rad/s^2] at ``t`` [s] and state ``y = [z, theta, z', theta']``
    (each ``(..., N)``), and the kinematics ``(u, u', Lt)`` reused for ``P_i``."""
    u, ud, udd = _kinematics(lc, mode, t[..., None])
    M, (c12, c22), F, lt, mm = _sums(lc, mode, u, ud, udd)
    cf = [*M, c12, c22, *F]
    if theta_term:
        cf += [_lsum(mm * lc.h), _lsum(mm * lc.h * lt)]
    return (*_accel_from(lc, cf, y, theta_term), (u, ud, lt))


def _contact_forces(lc, mode, y, zdd, thdd, kin, theta_term: bool) -> Array:
    """``P_i`` [lbf] of every load, ``(..., N, n_loads)``: eq. (17) with ``v0 -> u_i'`` for
    a mass, ``m g0`` for a force, 0 off the deck."""
    _, ud, lt = kin
    p = lc.m * (lc.g0[:, None] - zdd[..., None] + 2.0 * ud * y[3][..., None] - thdd[..., None] * lt)
    if theta_term:
        p = p + lc.m * lc.h * (y[1] * thdd)[..., None]
    p = np.where(lc.is_mass, p, lc.m * lc.g0[:, None])
    return np.where(mode.on, p, 0.0)


def _derivatives(lc: LoadCases, mode: _Mode, t: Array, y: Array):
    """``q, q', ..., q^(5)`` (pairs ``(z, theta)``) at ``t`` [s] and state ``y (4, R)`` from
    the equations (``theta_term`` off, so that they are linear in the state), and the
    kinematics ``(u', u'', Lt)`` of every load ``(R, n_loads)``. ``t`` may also be
    ``(S, R)`` (samples of a piece) with ``y (4, S, R)``, broadcast against the cases.

    Inside a piece every ``u_i`` is a quadratic in ``t``, so ``M``, ``Cd`` and ``F`` are
    polynomials in ``t``; ``k`` derivatives of ``M q'' + Cd q' + K q = F`` give (Leibniz)
    ``M q^(2+k) = F^(k) - K q^(k) - sum_j C(k,j) [Cd^(j) q^(1+k-j) + M^(j) q^(2+k-j)]``, the
    last sum over ``j >= 1`` for ``M``.
    """
    u, u1, u2 = _kinematics(lc, mode, t[..., None])
    lt = lc.Lg[:, None] - u
    mm = np.where(mode.on & lc.is_mass, lc.m, 0.0)
    mw = np.where(mode.on, lc.m, 0.0)
    s_u1, s_u2 = _lsum(mm * u1), _lsum(mm * u2)
    # M, Cd and F at t as _sums forms them, with the sums above shared
    s1 = _lsum(mm * lt)
    M0 = (lc.a + _lsum(mm), -lc.d + s1, -lc.D + s1, lc.A + _lsum(mm * lt * lt))
    c12, c22 = -lc.e - 2.0 * s_u1, lc.B - 2.0 * _lsum(mm * u1 * lt)
    moment = _lsum(np.where(mode.on & lc.driven, lc.m * lc.h * u2, 0.0))
    F0 = (lc.g0 * _lsum(mw), lc.g0 * _lsum(mw * lt) + moment)
    s_6 = _lsum(6.0 * mm * u1 * u2)  # in the third derivative of M22 and the second of Cd22
    # derivatives of M (entries 11, 12, 21, 22), with d/dt Lt = -u' and u''' = 0:
    # (Lt^2)' = -2 Lt u', (Lt^2)'' = 2 u'^2 - 2 Lt u'', (Lt^2)''' = 6 u' u''; None for the
    # entries that are zero (their terms are left out: the sums are the same)
    dM = [
        None,
        (None, -s_u1, -s_u1, _lsum(-2.0 * mm * lt * u1)),
        (None, -s_u2, -s_u2, _lsum(mm * (2.0 * u1 * u1 - 2.0 * lt * u2))),
        (None, None, None, s_6),
    ]
    # of Cd: (u' Lt)' = u'' Lt - u'^2, (u' Lt)'' = -3 u' u'', (u' Lt)''' = -3 u''^2
    Cd = [
        (lc.b, c12, -lc.E, c22),
        (None, -2.0 * s_u2, None, _lsum(-2.0 * mm * (u2 * lt - u1 * u1))),
        (None, None, None, s_6),
        (None, None, None, _lsum(6.0 * mm * u2 * u2)),
    ]
    F = [F0, (None, -lc.g0 * _lsum(mw * u1)), (None, -lc.g0 * _lsum(mw * u2)), (None, None)]
    K = stiffness_entries(lc)

    def dot(a, x, b, y):  # a x + b y, a term left out where its coefficient is None
        if a is None:
            return None if b is None else b * y
        return a * x if b is None else a * x + b * y

    def mv(m, v):
        return dot(m[0], v[0], m[1], v[1]), dot(m[2], v[0], m[3], v[1])

    def sub(r, w, x):  # r - w x (r None: zero)
        if x is None:
            return r
        x = x if w == 1 else w * x
        return -x if r is None else r - x

    binom = [[1], [1, 1], [1, 2, 1], [1, 3, 3, 1]]
    q = [(y[0], y[1]), (y[2], y[3])]
    for k in range(4):
        kq = mv(K, q[k])
        r1, r2 = sub(F[k][0], 1, kq[0]), sub(F[k][1], 1, kq[1])
        for j in range(k + 1):
            cq = mv(Cd[j], q[1 + k - j])
            r1, r2 = sub(r1, binom[k][j], cq[0]), sub(r2, binom[k][j], cq[1])
            if j >= 1:
                mq = mv(dM[j], q[2 + k - j])
                r1, r2 = sub(r1, binom[k][j], mq[0]), sub(r2, binom[k][j], mq[1])
        q.append(solve2(*M0, r1, r2))
    return q, (u1, u2, lt)


def _force_derivatives(lc: LoadCases, mode: _Mode, q, kin) -> list[Array]:
    """``P_i`` [lbf] and its first three time derivatives for every load, each
    ``(R, n_loads)``, from ``q^(k)`` of :func:`_derivatives`: eq. (17) with ``v0 -> u_i'``
    differentiated with ``u_i''' = 0``; ``m g0`` (and zeros) for a force; zeros off the deck."""
    u1, u2, lt = kin
    z = [c[0][..., None] for c in q]
    th = [c[1][..., None] for c in q]
    # P_0 = g0 - z'' + 2 u' theta' - theta'' Lt and its derivatives, each in place in the
    # order of its terms (a + b is b + a, and m p is p m, exactly)
    terms = [
        (lc.g0[:, None] - z[2], [(2.0, u1, th[1])], th[2]),
        (-z[3], [(2.0, u2, th[1]), (3.0, u1, th[2])], th[3]),
        (-z[4], [(5.0, u2, th[2]), (4.0, u1, th[3])], th[4]),
        (-z[5], [(9.0, u2, th[3]), (5.0, u1, th[4])], th[5]),
    ]
    mass = mode.on & lc.is_mass
    every = bool(mass.all())
    shape = np.broadcast_shapes(u1.shape, u2.shape, lt.shape, th[0].shape)
    tmp = np.empty(shape)
    out = []
    for head, products, tail in terms:
        (c, u, x), *more = products
        p = np.multiply(c, u, out=np.empty(shape))
        p *= x
        p += head
        for c, u, x in more:
            np.multiply(c, u, out=tmp)
            tmp *= x
            p += tmp
        np.multiply(tail, lt, out=tmp)
        p -= tmp
        if every:  # a mass on the deck for every entry: m p itself
            p *= lc.m
            out.append(p)
        else:
            out.append(np.where(mass, lc.m * p, 0.0))
    forces = mode.on & ~lc.is_mass
    if forces.any():
        out[0] = np.where(forces, lc.m * lc.g0[:, None], out[0])
    return out


def _rate(lc: LoadCases, mode: _Mode, t: Array) -> Array:
    """The largest rate of the first-order system [1/s] at ``t``: the higher undamped
    frequency plus the scaled norm of ``M^-1 Cd``, as for one load
    (as ``shipmodel.batch.solve_batch`` does). ``t`` is ``(N,)`` or ``(S, N)``, several
    times of each case at once."""
    u, ud, udd = _kinematics(lc, mode, t[..., None])
    M, (c12, c22), _, _, _ = _sums(lc, mode, u, ud, udd)
    _, w_hi = undamped_frequencies(M, stiffness_entries(lc))
    v11, v21 = solve2(*M, lc.b, -lc.E)  # M^-1 Cd, column by column
    v12, v22 = solve2(*M, c12, c22)
    return w_hi + damping_norm(lc, (v11, v12, v21, v22))


# --------------------------------------------------------------------------------------------
# one piece of a group of cases: fixed-step DOP853 with dense output


def _integrate(lc, mode, t0, t1, y0, n: int, theta_term: bool, dense: bool = True):
    """``n`` DOP853 steps from ``t0`` to ``t1`` [s] (per case) from ``y0 (4, Nb)``.

    Returns the sample times ``(n + 1, Nb)``, states ``(n + 1, 4, Nb)``, accelerations at
    the samples ``(n + 1, 2, Nb)`` and the dense-output coefficients ``(n, 7, 4, Nb)`` of
    scipy's ``Dop853DenseOutput``."""
    A, B, C, D = _DOP_A, DOP853.B, _DOP_C, DOP853.D
    nb = y0.shape[1]
    h = (t1 - t0) / n
    ts = t0[None, :] + h[None, :] * np.arange(n + 1)[:, None]
    ts[n] = t1
    Y = np.empty((n + 1, 4, nb))
    acc = np.empty((n + 1, 2, nb))
    dense = np.empty((n, 7, 4, nb))
    Y[0] = y0
    n_ext = len(_DOP_C)
    K = np.empty((n_ext, 4, nb))
    # the coefficients at every stage time of a block of steps, computed at once (they
    # depend on the time only); the stage times as the step loop would form them
    block = max(1, _COEF_BLOCK // (n_ext * nb * max(1, lc.n_loads)))
    cf: list[Array] = []
    k_lo = 0

    def f(cf_at, y, out):
        zdd, thdd = _accel_from(lc, cf_at, y, theta_term)
        out[0], out[1], out[2], out[3] = y[2], y[3], zdd, thdd

    f(_coefficients(lc, mode, ts[0], theta_term), Y[0], K[0])
    for k in range(n):
        if k == k_lo + block or k == 0:
            k_lo = k
            kk = np.arange(k, min(n, k + block))
            st = ts[kk][:, None, :] + C[None, :, None] * h[None, None, :]
            st[:, _N_STAGES] = ts[kk + 1]
            cf = _coefficients(lc, mode, st, theta_term)
        j = k - k_lo
        y = Y[k]
        for s in range(1, _N_STAGES):
            f([x[j, s] for x in cf], y + h * weighted_sum(A[s, :s], K[:s]), K[s])
        Y[k + 1] = y + h * weighted_sum(B, K[:_N_STAGES])
        f([x[j, _N_STAGES] for x in cf], Y[k + 1], K[_N_STAGES])
        for s in range(_N_STAGES + 1, n_ext):
            f([x[j, s] for x in cf], y + h * weighted_sum(A[s, :s], K[:s]), K[s])
        dy = Y[k + 1] - y
        dense[k, 0] = dy
        dense[k, 1] = h * K[0] - dy
        dense[k, 2] = 2.0 * dy - h * (K[_N_STAGES] + K[0])
        for i in range(4):
            dense[k, 3 + i] = h * weighted_sum(D[i], K)
        acc[k] = K[0, 2:4]
        K[0] = K[_N_STAGES]  # first-same-as-last
    acc[n] = K[0, 2:4]
    return ts, Y, acc, dense, None


def _dense_basis_inverse() -> Array:
    """The map from the monomial coefficients ``p_1 .. p_7`` of a septic ``p(x) - p(0)`` on a
    step (``x`` in [0, 1]) to the seven coefficients of :func:`_dense_eval`'s nested form."""
    x, one = np.polynomial.Polynomial([0.0, 1.0]), np.polynomial.Polynomial([1.0])
    cols = []
    for i in range(7):
        y = 0.0 * one
        for j, c in enumerate(np.eye(7)[i][::-1]):
            y = (y + c) * (x if j % 2 == 0 else one - x)
        cols.append(np.pad(y.coef, (0, 8 - y.coef.size))[1:8])
    return np.linalg.inv(np.array(cols).T)


_DENSE_FROM_MONOMIAL = _dense_basis_inverse()


def _constant(lc: LoadCases, mode: _Mode, theta_term: bool) -> NDArray[np.bool_]:
    """Pieces with constant coefficients: no mass on the deck moves (each is parked, or gone;
    forces may move: they only change the right-hand side, a polynomial in ``t``), and with
    ``theta_term`` no mass on the deck with a deck height (its term depends on the state)."""
    mass_on = mode.on & lc.is_mass
    const = ~(mass_on & mode.run).any(axis=1)
    if theta_term:
        const &= ~(mass_on & (lc.h != 0)).any(axis=1)
    return const


#: The kernels of a piece (``kernel`` of :func:`solve_loads_batch`): ``auto`` takes the exact
#: solution for constant coefficients, the step maps for equations linear in the state and
#: the DOP853 loop only for eq. (16)'s term; ``maps`` takes the step maps for every linear
#: piece, constant or not; ``rk`` the DOP853 loop for every piece with moving masses.
KERNELS: tuple[str, ...] = ("auto", "maps", "rk")
_EXACT, _MAPS, _RK = 0, 1, 2


def _kernel_codes(lc: LoadCases, mode: _Mode, theta_term: bool, kernel: str):
    """The kernel of each piece (``_EXACT``, ``_MAPS`` or ``_RK``) for the option ``kernel``."""
    const = _constant(lc, mode, theta_term)
    linear = np.ones(len(lc), bool)
    if theta_term:
        linear = ~(mode.on & lc.is_mass & (lc.h != 0)).any(axis=1)
    nonconst = np.where(linear, _MAPS, _RK) if kernel != "rk" else np.full(len(lc), _RK)
    if kernel == "maps":
        return np.where(linear, _MAPS, _RK)
    return np.where(const, _EXACT, nonconst)


def _exact_piece(
    lc: LoadCases,
    mode: _Mode,
    t0: Array,
    t1: Array,
    y0: Array,
    n: int,
    dense: bool = True,
    particular: tuple | None = None,
):
    """A piece with constant coefficients, exactly: the state at ``n + 1`` equal steps from
    ``t0`` to ``t1`` [s] (per case) from ``y0 (4, Nb)``, and on each step the septic Hermite
    interpolant of ``q`` and ``q'`` with derivatives from the equations, in the dense-output
    form of :func:`_integrate` (same returns).

    ``M q'' + Cd q' + K q = F0 + F1 s + F2 s^2`` (``s = t - t0``; moving forces make ``F``
    polynomial) has the particular solution ``q_p = alpha + beta s + gamma s^2`` with
    ``K gamma = F2``, ``K beta = F1 - 2 Cd gamma``, ``K alpha = F0 - Cd beta - 2 M gamma``;
    the rest is ``exp(A (t - t0))`` of the first-order system applied to ``y0 - y_p(t0)``,
    stepped by the exact step map ``exp(A h)``. ``particular``: :func:`_particular`'s
    returns at ``t0`` when the caller has them."""
    nb = y0.shape[1]
    h = (t1 - t0) / n
    ts = t0[None, :] + h[None, :] * np.arange(n + 1)[:, None]
    ts[n] = t1
    alpha, beta, gamma, a = _particular(lc, mode, t0) if particular is None else particular
    step = step_exponential_distinct(a * h)
    yh = np.empty((n + 1, 4, nb))
    yh[0] = y0 - np.stack([alpha[0], alpha[1], beta[0], beta[1]])
    for k in range(n):
        yh[k + 1] = step[:, 0] * yh[k, 0]
        for j in (1, 2, 3):
            yh[k + 1] += step[:, j] * yh[k, j]
    s = ts - t0[None, :]
    Y = yh.copy()
    for c in range(2):
        Y[:, c] += alpha[c] + beta[c] * s + gamma[c] * s * s
        Y[:, 2 + c] += beta[c] + 2.0 * gamma[c] * s
    return (ts, Y, *_hermite_dense(lc, mode, ts, Y, h, dense))


def _particular(lc: LoadCases, mode: _Mode, t0: Array):
    """The particular solution ``q_p = alpha + beta s + gamma s^2`` (``s = t - t0`` [s],
    each a pair of ``(N,)``) of a piece with constant coefficients (:func:`_exact_piece`),
    and its first-order matrix ``A (4, 4, N)`` [1/s, 1/s^2]."""
    nb = len(lc)
    u, u1, u2 = _kinematics(lc, mode, t0[:, None])
    M, (c12, c22), F, _, _ = _sums(lc, mode, u, u1, u2)
    mw = np.where(mode.on, lc.m, 0.0)
    Cd = (lc.b, c12, -lc.E, c22)
    K = stiffness_entries(lc)

    def mv(m, v):
        return m[0] * v[0] + m[1] * v[1], m[2] * v[0] + m[3] * v[1]

    zero = np.zeros(nb)
    f1 = (zero, -lc.g0 * _lsum(mw * u1))
    f2 = (zero, -0.5 * lc.g0 * _lsum(mw * u2))
    gamma = solve2(*K, *f2)
    cg = mv(Cd, gamma)
    beta = solve2(*K, f1[0] - 2.0 * cg[0], f1[1] - 2.0 * cg[1])
    cb, mg = mv(Cd, beta), mv(M, gamma)
    alpha = solve2(*K, F[0] - cb[0] - 2.0 * mg[0], F[1] - cb[1] - 2.0 * mg[1])
    # the first-order system's matrix (N, 4, 4) and its exact step map
    w = [solve2(*M, -K[0], -K[2]), solve2(*M, -K[1], -K[3])]  # columns of -M^-1 K
    v = [solve2(*M, -Cd[0], -Cd[2]), solve2(*M, -Cd[1], -Cd[3])]  # of -M^-1 Cd
    a = np.zeros((4, 4, nb))
    a[0, 2] = a[1, 3] = 1.0
    for j in range(2):
        a[2, j], a[3, j] = w[j]
        a[2, 2 + j], a[3, 2 + j] = v[j]
    return alpha, beta, gamma, a


def _distinct_rows(x: Array) -> tuple[Array, NDArray[np.int64]]:
    """The distinct rows of ``x (R, W)`` and the index of each row's among them (as
    ``np.unique(x, axis=0, return_inverse=True)``, by one lexicographic sort, ten times
    faster on a few hundred rows)."""
    order = np.lexsort(x.T[::-1])
    xs = x[order]
    new = np.ones(len(x), bool)
    new[1:] = (xs[1:] != xs[:-1]).any(axis=1)
    inv = np.empty(len(x), np.int64)
    inv[order] = np.cumsum(new) - 1
    return xs[new], inv


def _decay_time(lc: LoadCases, mode: _Mode, t0: Array, y0: Array, scale, eps: float) -> Array:
    """How long [s] after ``t0`` the transient of a constant-coefficient piece from ``y0``
    takes to stay below ``eps`` of the response's scale for good (inf for a hull without
    damping): with ``A = V diag(lambda) V^-1``, ``|y_h(t)| <= cond(V) exp(-sigma t) |y_h(0)|``
    in the scaled norm (``z`` by ``z_scale``, ``theta`` by ``theta_scale``, rates by the
    fastest rate ``rho`` too), ``sigma`` the slowest decay rate. Also returns
    :func:`_particular`'s returns at ``t0`` (for :func:`_exact_piece`)."""
    particular = _particular(lc, mode, t0)
    alpha, beta, _, a = particular
    rho = _rate(lc, mode, t0)
    zs, ths = np.abs(scale[0]), np.abs(scale[1])
    d = np.stack([1.0 / zs, 1.0 / ths, 1.0 / (rho * zs), 1.0 / (rho * ths)])  # (4, N)
    yh = (y0 - np.stack([alpha[0], alpha[1], beta[0], beta[1]])) * d
    # the eigen-decomposition once per distinct (A, scales): a sweep's parked pieces share few
    # (LAPACK takes tens of microseconds a matrix, the rest of this function a few)
    key, inv = _distinct_rows(np.concatenate([a.reshape(16, -1), d]).T)
    au, du = key[:, :16].reshape(-1, 4, 4), key[:, 16:]
    lam, vec = np.linalg.eig(au)
    cond = np.linalg.cond(vec * du[:, :, None])[inv]
    sigma = -lam.real.max(axis=1)[inv]
    amp = cond * np.sqrt((yh * yh).sum(axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        t_d = np.log(np.maximum(amp / eps, 1.0)) / sigma
    return np.where((sigma > 0) & np.isfinite(t_d), t_d, np.inf), particular


def _tail_record(lc: LoadCases, mode: _Mode, t0: Array, t1: Array, y0: Array, leave: Array):
    """The rest ``[t0, t1]`` [s] of a constant-coefficient piece once its transient has
    decayed (:func:`_decay_time`) as one exact step: the state at ``t1`` (the particular
    solution plus the transient propagated by ``exp(A (t1 - t0))``), and the record's data at
    both ends from the particular polynomial alone, which the septic Hermite interpolant
    reproduces exactly (the transient left out is below a hundredth of rtol)."""
    alpha, beta, gamma, a = _particular(lc, mode, t0)
    H = t1 - t0
    yp0 = np.stack([alpha[0], alpha[1], beta[0], beta[1]])
    yp1 = np.stack(
        [alpha[c] + beta[c] * H + gamma[c] * H * H for c in range(2)]
        + [beta[c] + 2.0 * gamma[c] * H for c in range(2)]
    )
    step = step_exponential(a * H)
    yh = y0 - yp0
    y1 = yp1 + step[:, 0] * yh[0] + step[:, 1] * yh[1] + step[:, 2] * yh[2] + step[:, 3] * yh[3]
    ts = np.stack([t0, t1])
    on_qs = lc.present & ((0.5 * (t0 + t1))[:, None] < leave)
    data = _sample_data(lc, mode, ts, np.stack([yp0, yp1], axis=1), on_qs)
    return y1, dict(t0=t0, h=H, t_end=t1, y0=yp0), _pack(data, ts.shape)


#: The padding a batch of :func:`_round_samples` may add: its table (the longest group's samples
#: times the batch's columns) at most this multiple of the groups' own samples.
_PAD_RATIO = 1.5


def _sample_batches(sizes: list[tuple[int, int]]) -> list[list[int]]:
    """The groups of a round (``sizes``: each one's steps ``n`` and pieces) in batches for
    :func:`_round_samples`, which pads a batch's groups to its longest: groups taken by
    increasing ``n``, each joining the batch before it while the padded table stays within
    :data:`_PAD_RATIO` of the batch's own samples. A round's step counts can span a factor of
    50 (a speed sweep: 16 steps for a slow mass, 725 for a fast heavy one), and one padded
    table of them all cost 5 times the time and 6 times the memory of the samples."""
    batches: list[list[int]] = []
    own = width = 0
    for i in sorted(range(len(sizes)), key=lambda j: sizes[j][0]):
        n, w = sizes[i]
        if batches and (n + 1) * (width + w) <= _PAD_RATIO * (own + (n + 1) * w):
            batches[-1].append(i)
            own, width = own + (n + 1) * w, width + w
        else:
            batches.append([i])
            own, width = (n + 1) * w, w
    return batches


def _round_samples(lc: LoadCases, mode: _Mode, tc: Array, tn: Array, leave: Array, groups):
    """The refinement data at the samples of every group of a round (``theta_term`` off), at
    once: the groups' samples side by side as the columns of one table ``(n + 1, width)``
    (``n`` the longest group's steps; a shorter group's last sample repeated after its end,
    which adds no candidate of a loss of contact: its intervals have no length and equal ends),
    :func:`_sample_data` and :func:`_first_separation_hermite` on it (elementwise, so each
    column's values are the group's own to the bit), and :func:`_pack`'s rows flat
    ``(W, (n + 1) width)``, sample ``s`` of column ``c`` at ``s width + c``.

    ``groups`` holds ``(n, g, ..., ts, Y, ...)`` per group, ``g`` its pieces among the round's
    (``lc``, ``mode``, ``tc``, ``tn`` [s], ``leave`` [s]); returns the flat data, ``width``
    and :func:`_first_separation_hermite`'s returns per column."""
    g_all = np.concatenate([x[1] for x in groups])
    width = g_all.size
    if len(groups) == 1:  # one group: its own samples
        ts, Y = groups[0][4], groups[0][5]
    else:
        n_max = max(x[0] for x in groups)
        ts = np.empty((n_max + 1, width))
        Y = np.empty((n_max + 1, 4, width))
        lo = 0
        for nk, g, _, _, ts_g, Y_g, _, _ in groups:
            cols = slice(lo, lo + g.size)
            ts[: nk + 1, cols], Y[: nk + 1, :, cols] = ts_g, Y_g
            ts[nk + 1 :, cols], Y[nk + 1 :, :, cols] = ts_g[-1], Y_g[-1]
            lo += g.size
    gl, gm = _take(lc, g_all), _take(mode, g_all)
    on_qs = gl.present & ((0.5 * (tc[g_all] + tn[g_all]))[:, None] < leave[g_all])
    data = _sample_data(gl, gm, ts, Y.transpose(1, 0, 2), on_qs)
    k, load, t_hit, y_hit = _first_separation_hermite(gl, gm, ts, data)
    full = _pack(data, ts.shape)
    return full.reshape(full.shape[0], -1), width, k, load, t_hit, y_hit


def _hermite_dense(lc: LoadCases, mode: _Mode, ts: Array, Y: Array, h: Array, dense: bool):
    """The accelerations ``(n + 1, 2, Nb)`` at the samples ``ts (n + 1, Nb)`` of a piece with
    states ``Y (n + 1, 4, Nb)``, on each of its ``n`` steps the septic Hermite interpolant of
    ``q`` and ``q'`` (derivatives from the equations, :func:`_derivatives`) in the
    dense-output form of :func:`_integrate`, ``(n, 7, 4, Nb)``, and the derivatives with the
    kinematics (:func:`_derivatives`'s returns). Without ``dense``, three None: the solver's
    rounds take the derivatives at the samples of all their groups at once
    (:func:`_round_samples`) and interpolate from them."""
    if not dense:
        return None, None, None
    n, nb = ts.shape[0] - 1, ts.shape[1]
    q, kin = _derivatives(lc, mode, ts, Y.transpose(1, 0, 2))
    acc = np.stack([q[2][0], q[2][1]], axis=1)
    out = np.empty((n, 7, 4, nb))
    powers = hermite.hermite_powers(h, 4)
    for row in range(4):
        order, comp = divmod(row, 2)
        d = [q[order + j][comp] for j in range(4)]
        c = hermite.hermite_coefficients(h, [x[:-1] for x in d], [x[1:] for x in d], powers)
        mono = np.stack(c[1:])  # (7, n, Nb)
        for i in range(7):  # term by term: a case's result does not depend on its batch
            out[:, i, row] = weighted_sum(_DENSE_FROM_MONOMIAL[i], mono)
    return acc, out, (q, kin)


def _linear_piece(
    lc: LoadCases, mode: _Mode, t0: Array, t1: Array, y0: Array, n: int, dense: bool = True
):
    """A piece whose equations are linear in the state, by the DOP853 step maps: the states
    at ``n + 1`` equal steps from ``t0`` to ``t1`` [s] (per case) from ``y0 (4, Nb)``, and the
    septic Hermite interpolant of every step (:func:`_hermite_dense`); same returns as
    :func:`_integrate`. The states are those of :func:`_integrate` to rounding; the
    interpolant differs from DOP853's dense output within the accuracy target (the step rule
    takes the tighter of the two spacings). One group of :func:`_linear_round`."""
    return _linear_round(lc, mode, t0, t1, y0, [(n, np.arange(len(lc)))], dense)[0]


def _linear_round(lc: LoadCases, mode: _Mode, t0: Array, t1: Array, y0: Array, plan, dense: bool):
    """The linear pieces of every group of a round at once: :func:`_linear_piece` for each
    ``(n, g)`` of ``plan`` (``g`` the group's pieces among ``lc``, ``mode``, ``t0``, ``t1``
    [s], ``y0``, ``n`` its equal steps). Returns :func:`_linear_piece`'s tuple per group.

    With the augmented state ``y = [z, theta, z', theta', 1]`` the equations are
    ``y' = A(t) y``, ``A = [[0, I, 0], [W, V, w], [0, 0, 0]]`` (``W = -M^-1 K``,
    ``V = -M^-1 Cd``, ``w = M^-1 F``); the DOP853 step maps come from the drivers' one
    builder (:func:`shipmodel.solver.dop853.step_maps_into`). The coefficients are
    polynomials in the time inside a piece (:func:`_coefficient_polynomials`), so every step
    of every case of every group is built in one vectorised pass: the (step, case) entries of
    the groups side by side on one flat axis, in blocks of :data:`_ROUND_MAP_BLOCK` (their
    stages stay in cache), each entry's arithmetic elementwise, from its case's coefficients,
    so that a case's maps do not depend on the cases beside it and the per-pass overhead
    (about 1 ms of small numpy calls) is paid once per round, not per group. Only the scans
    ``Y[k + 1] = Phi_k Y[k]`` run step by step, per group. The last row of a map,
    ``[0, 0, 0, 0, 1]``, is not stored."""
    n_st = N_STAGES
    samples, cols, offsets = [], [], [0]
    at = 0
    for n, g in plan:
        h = (t1[g] - t0[g]) / n
        ts = t0[g][None, :] + h[None, :] * np.arange(n + 1)[:, None]
        ts[n] = t1[g]
        samples.append((ts, h))
        cols.append(np.tile(np.arange(at, at + g.size), n))  # entry (k, c) at k nb + c
        at += g.size
        offsets.append(offsets[-1] + n * g.size)
    g_all = np.concatenate([g for _, g in plan])
    sub, sm = _take(lc, g_all), _take(mode, g_all)
    col = np.concatenate(cols)
    t_k = np.concatenate([ts[:-1].ravel() for ts, _ in samples])  # each step's start
    t_0 = np.concatenate([np.tile(ts[0], ts.shape[0] - 1) for ts, _ in samples])
    h_k = np.concatenate([np.tile(h, ts.shape[0] - 1) for ts, h in samples])
    polys = _coefficient_polynomials(sub, sm, t0[g_all])
    for j in (1, 2, 4):  # M12, M21, Cd12 negated (exactly: Horner's sums change sign)
        polys[j] = [-x for x in polys[j]]
    K = stiffness_entries(sub)
    nK = [-x for x in K]
    E, b = np.asarray(sub.E), np.asarray(sub.b)
    n_e = col.size
    phi = np.empty((4, 5, n_e))
    block = min(n_e, _ROUND_MAP_BLOCK)
    scratch = (np.empty(n_st * 20 * block), np.empty(20 * block), np.empty(20 * block))
    for lo in range(0, n_e, block):
        hi = min(n_e, lo + block)
        c = col[lo:hi]
        # the stage times as the DOP853 loop forms them, as offsets from the piece's start
        st = t_k[None, lo:hi] + NODES[:, None] * h_k[None, lo:hi]
        s = st - t_0[lo:hi]
        m11, nm12, nm21, m22, nc12, c22, f1, f2 = (
            _horner([x[c] for x in p], s) for p in polys
        )
        det = m11 * m22 - nm12 * nm21
        i11, i12, i21, i22 = m22 / det, nm12 / det, nm21 / det, m11 / det
        kk = [x[c] for x in K]
        nkk = [x[c] for x in nK]
        coef = np.empty((n_st, 2, 5, hi - lo))
        for r, (ia, ib) in enumerate(((i11, i12), (i21, i22))):
            np.subtract(ia * nkk[0], ib * kk[2], out=coef[:, r, 0])
            np.subtract(ia * nkk[1], ib * kk[3], out=coef[:, r, 1])
            np.subtract(ib * E[c], ia * b[c], out=coef[:, r, 2])
            np.subtract(ia * nc12, ib * c22, out=coef[:, r, 3])
            np.add(ia * f1, ib * f2, out=coef[:, r, 4])
        step_maps_into(coef, h_k[lo:hi], phi[:, :, lo:hi], scratch=scratch)
    out = []
    for p, (n, g) in enumerate(plan):
        ts, h = samples[p]
        step = phi[:, :, offsets[p] : offsets[p + 1]].reshape(4, 5, n, g.size)
        Y = scan(step.transpose(2, 0, 1, 3), np.concatenate([y0[:, g], np.ones((1, g.size))]), n)
        Y = Y[:, :4]
        if not dense:  # the round takes the derivatives at every group's samples at once
            out.append((ts, Y, None, None, None))
            continue
        out.append((ts, Y, *_hermite_dense(_take(lc, g), _take(mode, g), ts, Y, h, dense)))
    return out


def _dense_eval(t0: Array, h: Array, y0: Array, coef: Array, t: Array) -> Array:
    """The DOP853 dense output ``(4, Q)`` at ``t`` in steps starting at ``t0`` of length
    ``h`` (``y0 (4, Q)``, ``coef (7, 4, Q)``), as scipy's ``Dop853DenseOutput``."""
    x = (t - t0) / h
    y = np.zeros_like(y0)
    for i, c in enumerate(coef[::-1]):
        y = (y + c) * (x if i % 2 == 0 else 1.0 - x)
    return y + y0


@dataclass
class _Records:
    """Every accepted step of every case, sorted by case and time: the solution anywhere."""

    case: NDArray[np.int64]
    t0: Array
    h: Array
    t_end: Array  # end of validity: t0 + h, or the loss of contact inside the step
    y0: Array  # (4, R)
    coef: Array | None  # (7, 4, R) of the dense output, or None: Hermite from start and end
    mode: _Mode  # (R, n_loads)
    first: NDArray[np.int64]  # (N + 1,): the records of case i are first[i]:first[i + 1]
    # the refinement data (:func:`_pack`'s rows) at the samples of the pieces, ``(W, S)``
    # (None when a kernel has none: eq. 16's term), the positions in it of the data at the
    # start and the end of each record (``src0``, ``src1``), and the records whose end is a
    # loss of contact inside the step (their end data is not a sample's)
    data: Array | None = None
    src0: NDArray[np.int64] | None = None
    src1: NDArray[np.int64] | None = None
    cut: NDArray[np.bool_] | None = None

    @property
    def start(self) -> Array | None:
        """The refinement data at the start of every record ``(W, R)``."""
        return None if self.data is None else np.take(self.data, self.src0, axis=1)

    @property
    def end(self) -> Array | None:
        """The refinement data at the end of every record's step ``(W, R)``."""
        return None if self.data is None else np.take(self.data, self.src1, axis=1)

    def locate(self, case: NDArray[np.int64], t: Array) -> NDArray[np.int64]:
        """The record of each ``(case, t)``: the last one of the case starting before ``t``
        (the first at ``t = 0``). At a piece boundary this is the piece that ends there, so
        that a load counts as on the deck at the instant it departs, as for one load."""
        lo, hi = self.first[case].copy(), self.first[case + 1] - 1
        for _ in range(int(np.ceil(np.log2(max(2, int(np.diff(self.first).max()))))) + 1):
            mid = (lo + hi + 1) // 2
            go = self.t0[np.minimum(mid, len(self.t0) - 1)] < t
            lo, hi = np.where(go, mid, lo), np.where(go, hi, mid - 1)
        return lo


class _At:
    """The records ``r`` gathered once, to be evaluated at many times (a search)."""

    def __init__(self, lc: LoadCases, rec: _Records, r: NDArray[np.int64]) -> None:
        self.r, self.case = r, rec.case[r]
        self.t0, self.h = rec.t0[r], rec.h[r]
        self.y0 = rec.y0[:, r]
        self.mode = _Mode(
            *(np.take(x, r, axis=0) for x in (rec.mode.on, rec.mode.run, rec.mode.t_frozen))
        )
        self._lc, self._sub = lc, None
        if rec.coef is not None:
            self.coef, self.hermite = rec.coef[:, :, r], None
        else:  # the septic Hermite interpolant of each row from the data at both ends
            # (q .. q^(4): the first ten rows of _pack's)
            a = np.take(rec.data[:10], rec.src0[r], axis=1)
            b = np.take(rec.data[:10], rec.src1[r], axis=1)
            self.coef = None
            powers = hermite.hermite_powers(self.h, 4)
            self.hermite = [
                hermite.hermite_coefficients(
                    self.h,
                    [a[2 * (order + j) + comp] for j in range(4)],
                    [b[2 * (order + j) + comp] for j in range(4)],
                    powers,
                )
                for order in (0, 1)
                for comp in (0, 1)
            ]

    @property
    def sub(self) -> LoadCases:
        """The cases of the records."""
        if self._sub is None:
            # np.take: the same rows, twice as fast as fancy indexing on 1e4 records
            lc = self._lc
            self._sub = LoadCases(
                **{k: np.take(getattr(lc, k), self.case, axis=0) for k in _LOAD_CASE_FIELDS}
            )
        return self._sub

    def state(self, t: Array, rows: slice = slice(None)) -> Array:
        """``[z, theta, z', theta'][rows]`` at ``t``, from the dense output or the Hermite
        interpolant."""
        if self.coef is not None:
            return _dense_eval(self.t0, self.h, self.y0[rows], self.coef[:, rows], t)
        s = (t - self.t0) / self.h
        return np.stack([hermite.poly_eval(c, s) for c in self.hermite[rows]])

    def forces(self, t: Array, theta_term: bool) -> tuple[Array, Array]:
        """State ``(4, Q)`` and contact forces ``(Q, n_loads)`` [lbf] at ``t``."""
        y = self.state(t)
        zdd, thdd, kin = _accel(self.sub, self.mode, t, y, theta_term)
        return y, _contact_forces(self.sub, self.mode, y, zdd, thdd, kin, theta_term)


def _evaluate(lc: LoadCases, rec: _Records, r, t, theta_term: bool):
    """State ``(4, Q)``, the cases and modes, and contact forces ``(Q, n_loads)`` at the
    records ``r`` and times ``t`` (flat arrays)."""
    at = _At(lc, rec, r)
    y, P = at.forces(t, theta_term)
    return y, at.sub, at.mode, P


# --------------------------------------------------------------------------------------------
# the rounds: pieces of all cases, grouped by step count


def _first_separation(lc, mode, t0, Y, acc, ts, dense, theta_term):
    """First sample index ``k`` (``(Nb,)``, -1 if none) at which a mass on the deck has
    ``P_i < 0``, the load ``i`` and its refined instant [s] (a root of ``P_i`` in the step
    before ``k``, by bisection on the dense output; ``t0`` itself when ``k = 0``)."""
    nb = Y.shape[2]
    u, ud, _ = _kinematics(lc, mode, ts[..., None])
    kin = (u, ud, lc.Lg[:, None] - u)
    P = _contact_forces(lc, mode, Y.transpose(1, 0, 2), acc[:, 0], acc[:, 1], kin, theta_term)
    neg = (P < 0) & (mode.on & lc.is_mass)[None]  # (n + 1, Nb, n_loads)
    any_neg = neg.any(axis=2)
    hit = any_neg.any(axis=0)
    k = np.where(hit, np.argmax(any_neg, axis=0), -1)
    rows = np.nonzero(hit)[0]
    load = np.full(nb, -1)
    t_hit = np.full(nb, np.nan)
    if not rows.size:
        return k, load, t_hit
    kr = k[rows]
    at_start = kr == 0
    # at the first sample: the load with the most negative force leaves at once
    p_k = np.where(neg[kr, rows], P[kr, rows], np.inf)
    load[rows] = np.argmin(p_k, axis=1)
    t_hit[rows[at_start]] = t0[rows[at_start]]
    inner = rows[~at_start]
    if inner.size:
        ki = k[inner] - 1
        sub, sm = lc.take(inner), mode.take(inner)
        lo, hi = ts[ki, inner].copy(), ts[ki + 1, inner].copy()
        h = ts[ki + 1, inner] - ts[ki, inner]
        y0, coef = Y[ki, :, inner].T, dense[ki, :, :, inner].transpose(1, 2, 0)
        # every load that goes negative in this step: its root, then the earliest
        cand = neg[ki + 1, inner]
        best_t = np.full(inner.size, np.inf)
        best_i = np.full(inner.size, -1)
        for i in range(lc.n_loads):
            rows_i = cand[:, i]
            if not rows_i.any():
                continue
            a_, b_ = lo.copy(), hi.copy()
            for _ in range(_BISECTIONS):
                mid = 0.5 * (a_ + b_)
                y = _dense_eval(ts[ki, inner], h, y0, coef, mid)
                zdd, thdd, kn = _accel(sub, sm, mid, y, theta_term)
                p = _contact_forces(sub, sm, y, zdd, thdd, kn, theta_term)[:, i]
                below = p < 0
                a_, b_ = np.where(below, a_, mid), np.where(below, mid, b_)
            better = rows_i & (b_ < best_t)
            best_t, best_i = np.where(better, b_, best_t), np.where(better, i, best_i)
        t_hit[inner], load[inner] = best_t, best_i
    return k, load, t_hit


def _first_separation_hermite(lc: LoadCases, mode: _Mode, ts: Array, data: list):
    """As :func:`_first_separation`, from the contact forces and their derivatives at the
    samples (``data`` of :func:`_sample_data`): the root of each load's septic Hermite
    interpolant of ``P_i`` (:func:`shipmodel.hermite.first_crossing_below`, which also finds
    a dip below zero between two positive samples), the earliest over the loads. Also
    returns the state at the refined instant ``(4, Nb)`` (NaN where none)."""
    nb = ts.shape[1]
    P = data[1]  # 4 x (n + 1, Nb, n_loads)
    mass_on = mode.on & lc.is_mass
    k = np.full(nb, -1)
    load = np.full(nb, -1)
    t_hit = np.full(nb, np.inf)
    # at the first sample: the load with the most negative force leaves at once
    p0 = np.where(mass_on & (P[0][0] < 0), P[0][0], np.inf)
    at0 = np.isfinite(p0).any(axis=1)
    # every (case, load) in one search (the rows are independent), then the earliest over the
    # loads in their order, as a loop over the loads would take them
    loads, rows = np.nonzero((mass_on & ~at0[:, None]).T)  # load-major
    if rows.size:
        valid = np.ones((rows.size, ts.shape[0]), bool)
        crossed, tcr, kcr = hermite.first_crossing_below(
            ts.T[rows], [P[j][:, rows, loads].T for j in range(4)], valid
        )
        for i in range(lc.n_loads):
            of_i = loads == i
            rows_i, c_i, t_i, k_i = rows[of_i], crossed[of_i], tcr[of_i], kcr[of_i]
            better = c_i & (t_i < t_hit[rows_i])
            r = rows_i[better]
            t_hit[r], load[r], k[r] = t_i[better], i, k_i[better] + 1
    load[at0] = np.argmin(p0[at0], axis=1)
    k[at0], t_hit[at0] = 0, ts[0, at0]
    t_hit[k < 0] = np.nan
    # the state at the refined instant, from the interpolant of its step
    y_hit = np.full((4, nb), np.nan)
    inner = np.nonzero(k > 0)[0]
    if inner.size:
        ks = k[inner] - 1
        q = data[0]
        h = ts[ks + 1, inner] - ts[ks, inner]
        s = (t_hit[inner] - ts[ks, inner]) / h
        powers = hermite.hermite_powers(h, 4)
        for row in range(4):
            order, comp = divmod(row, 2)
            d = [q[order + j][comp] for j in range(4)]
            c = hermite.hermite_coefficients(
                h, [x[ks, inner] for x in d], [x[ks + 1, inner] for x in d], powers
            )
            y_hit[row, inner] = hermite.poly_eval(c, s)
    return k, load, t_hit, y_hit


def _piece_steps(
    lc: LoadCases,
    tc: Array,
    tn: Array,
    leave: Array,
    separated,
    x_step: Array,
    x_exact: float,
    theta_term: bool,
    kernel: str = "auto",
    min_steps: int = 1,
):
    """The mode of the pieces ``[tc, tn]`` [s], their kernels (:func:`_kernel_codes`), and
    their step counts (:func:`shipmodel.solver.steps.step_count`, at least ``min_steps``):
    every step has ``rho h <= x`` [rad], with ``rho``
    the largest rate at both ends and the midpoint and ``x`` the integrator's ``x_step`` for
    the DOP853 loop, ``x_exact`` (the Hermite interpolation between samples) for an exact
    piece, and the smaller of the two for the step maps (DOP853 steps, Hermite between)."""
    mode = _mode_at(lc, 0.5 * (tc + tn), leave, separated)
    code = _kernel_codes(lc, mode, theta_term, kernel)
    rho = _rate(lc, mode, np.stack([tc, 0.5 * (tc + tn), tn])).max(axis=0)
    x = np.choose(code, [np.full(len(lc), x_exact), np.minimum(x_step, x_exact), x_step])
    return mode, code, step_count(rho * (tn - tc), x, min_steps)


def _solve_general(lc: LoadCases, settings: SolverSettings, theta_term: bool, kernel: str = "auto"):
    """Integrate every case to the end of its run; return the records and per-case data."""
    n_cases, n_loads = len(lc), lc.n_loads
    pres = np.where(lc.present, lc.m, 0.0)
    f1, f2 = lc.g0 * _lsum(pres), lc.g0 * _lsum(pres * (lc.Lg[:, None] - lc.x0))
    z_st, th_st = solve2(*stiffness_entries(lc), f1, f2)
    start, stop, leave = kinematic_instants(lc.x0, lc.v0, lc.acc, lc.t_start, lc.L[:, None])
    leave = np.where(lc.present, leave, np.inf)
    # only the instants reached on the deck: a stop beyond a departure is none
    instants = np.concatenate([start, stop, leave], axis=1)
    instants = np.where(np.concatenate([lc.present] * 3, axis=1), instants, np.inf)
    finite = np.where(np.isfinite(instants), instants, 0.0)
    t_last = finite.max(axis=1)
    all_leave = np.where(lc.present, np.isfinite(leave), True).all(axis=1)  # padding aside
    window = free_duration(lc, settings.free_periods)
    t_run = np.where(all_leave, np.maximum(t_last + window, 2.0 * t_last), t_last + window)
    marks = np.sort(np.column_stack([np.where(instants > 0, instants, np.inf), t_run]), axis=1)
    marks = np.where(marks <= t_run[:, None], marks, np.inf)

    t_cur = np.zeros(n_cases)
    y_cur = np.zeros((4, n_cases))
    t_free, y_free = np.full(n_cases, np.inf), np.full((4, n_cases), np.nan)
    t_gone, y_gone = np.full(n_cases, np.inf), np.full((4, n_cases), np.nan)
    y_cur[0], y_cur[1] = z_st, th_st
    separated = np.zeros((n_cases, n_loads), bool)
    t_sep = np.full((n_cases, n_loads), np.nan)
    parts: list[dict[str, NDArray]] = []
    # the refinement data of the samples (_pack's rows), a block per round and per tail; the
    # records point into them (src0, src1: flat positions of their start and end data)
    blocks: list[Array] = []
    n_flat = 0
    n_steps = np.zeros(n_cases, np.int64)
    # every step of a case has rho h <= x_step [rad]: C (rho h)^8 rho T <= rtol over the whole
    # run T (rho at the start), and at most _MAX_STEP
    rho0 = _rate(lc, _mode_at(lc, t_cur, leave, separated), t_cur)
    span = rho0 * t_run
    # the contact forces amplify the state's error: the moving pieces' target is tightened by
    # that gain, as for one load
    rtol_m = settings.rtol / contact_force_gain(rho0, z_st, th_st, lc)
    x_step = np.minimum(rk_spacing(rtol_m, span, _LOADS_ERROR_CONSTANT), _MAX_STEP)
    # exact pieces: the septic Hermite interpolation between samples within a tenth of rtol
    # (at the bound itself the launch cases reached 0.7 rtol at rtol 1e-10); the step maps
    # take the tighter of that (with the moving pieces' target) and x_step
    x_exact = min(interp_spacing(0.1 * settings.rtol), _MAX_STEP)
    x_step = np.minimum(x_step, interp_spacing(0.1 * rtol_m))
    # the whole run's steps, before any is taken: a case beyond the budget fails at once
    planned = np.zeros(n_cases, np.int64)
    t_prev = np.zeros(n_cases)
    for j in range(marks.shape[1]):
        rows = np.nonzero(np.isfinite(marks[:, j]) & (marks[:, j] > t_prev))[0]
        if rows.size:
            tn = marks[rows, j]
            mode, code_j, n = _piece_steps(
                _take(lc, rows),
                t_prev[rows],
                tn,
                leave[rows],
                separated[rows],
                x_step[rows],
                x_exact,
                theta_term,
                kernel,
                settings.min_steps,
            )
            # the bare hull takes no steps, and a constant piece as many as its transient
            # needs (known once it starts): counted when it is taken, below
            counted = mode.on.any(axis=1) & ((code_j != _EXACT) | theta_term)
            planned[rows] += np.where(counted, n, 0)
            t_prev[rows] = tn
    if n_cases and planned.max() > settings.max_steps:
        i = int(np.argmax(planned))
        raise SolverError(
            f"case {i} needs {int(planned[i])} steps over its run "
            f"(more than max_steps={settings.max_steps})"
        )
    while True:
        active = np.nonzero(t_cur < t_run)[0]
        if not active.size:
            break
        sub = _take(lc, active)
        tc = t_cur[active]
        tn = np.where(marks[active] > tc[:, None], marks[active], np.inf).min(axis=1)
        mode, code, n = _piece_steps(
            sub,
            tc,
            tn,
            leave[active],
            separated[active],
            x_step[active],
            x_exact,
            theta_term,
            kernel,
            settings.min_steps,
        )
        # every load gone for good: from here the hull is bare, and its free vibration is
        # solved exactly afterwards (shipmodel.solver.free) from the state at that instant
        off = ~mode.on.any(axis=1)
        first_off = off & ~np.isfinite(t_gone[active])
        t_gone[active[first_off]] = tc[first_off]
        y_gone[:, active[first_off]] = y_cur[:, active[first_off]]
        # the rest of the run takes no steps once every load has also passed its kinematic
        # departure (the quasi-static envelope follows the paths up to there)
        passed = np.where(sub.present, leave[active] <= tc[:, None], True).all(axis=1)
        bare = off & passed
        if bare.any():
            done_b = active[bare]
            t_free[done_b], y_free[:, done_b] = tc[bare], y_cur[:, done_b]
            t_cur[done_b] = t_run[done_b]
            live = np.nonzero(~bare)[0]
            if not live.size:
                continue
            active, sub, tc, tn, n, code = (
                active[live],
                sub.take(live),
                tc[live],
                tn[live],
                n[live],
                code[live],
            )
            mode = mode.take(live)
        # a long constant piece (loads parked, forces moving): once its transient has decayed
        # below a hundredth of rtol the rest is the particular solution, one exact step
        tail_end = np.full(active.size, np.nan)
        ex = np.nonzero(code == _EXACT)[0] if not theta_term else np.zeros(0, np.int64)
        pre, pre_at = None, np.full(active.size, -1)  # the exact pieces' _particular
        if ex.size:
            span = tn[ex] - tc[ex]
            t_d, pre = _decay_time(
                _take(sub, ex),
                _take(mode, ex),
                tc[ex],
                y_cur[:, active[ex]],
                (z_st[active[ex]], th_st[active[ex]]),
                0.01 * settings.rtol,
            )
            pre_at[ex] = np.arange(ex.size)
            t_d = np.maximum(t_d, 8.0 * span / n[ex])  # the transient keeps a few samples
            saved = n[ex] * (1.0 - t_d / span)
            long = np.nonzero((t_d < span) & (saved > 16))[0]
            if long.size:
                sel = ex[long]
                tail_end[sel] = tn[sel]
                tn[sel] = tc[sel] + t_d[long]
                n[sel] = step_count(n[sel] * t_d[long] / span[long], 1.0, settings.min_steps)
        # the step budget covers the whole run of a case, across its pieces: checked before
        # a piece is integrated, so a case beyond it fails at once, never after a long run
        total = n_steps[active] + n
        if total.max() > settings.max_steps:
            i = int(np.argmax(total))
            raise SolverError(
                f"case {int(active[i])} needs at least {int(total[i])} steps over its run "
                f"(more than max_steps={settings.max_steps})"
            )
        key = 3 * n + code
        kernels = (_exact_piece, _linear_piece, partial(_integrate, theta_term=theta_term))
        groups = []
        keys = np.unique(key)
        # the step maps of every linear group of the round in one pass
        plan = [(int(kk) // 3, np.nonzero(key == kk)[0]) for kk in keys if kk % 3 == _MAPS]
        linear = iter(
            _linear_round(sub, mode, tc, tn, y_cur[:, active], plan, theta_term) if plan else ()
        )
        for kk in keys:
            nk, kc = divmod(int(kk), 3)
            g = np.nonzero(key == kk)[0]
            cases = active[g]
            gl, gm = _take(sub, g), _take(mode, g)
            extra = {}
            if kc == _EXACT and pre is not None:  # _decay_time formed its particular solution
                at_g = pre_at[g]
                extra = dict(particular=_tree(lambda x, at_g=at_g: x[..., at_g], pre))
            if kc == _MAPS:
                ts, Y, acc, dense, qk = next(linear)
            else:
                ts, Y, acc, dense, qk = kernels[kc](
                    gl, gm, tc[g], tn[g], y_cur[:, cases], nk, dense=theta_term, **extra
                )
            groups.append((nk, g, gl, gm, ts, Y, acc, dense))
        seps = {}  # per group: its columns' start in the flat data, the width, separations
        if not theta_term:  # the data of the Hermite refinement, once per sample
            for batch in _sample_batches([(x[0], x[1].size) for x in groups]):
                full, width, k_b, load_b, t_b, y_b = _round_samples(
                    sub, mode, tc, tn, leave[active], [groups[i] for i in batch]
                )
                lo = 0
                for i in batch:
                    cols = slice(lo, lo + groups[i][1].size)
                    seps[i] = (n_flat + lo, width, k_b[cols], load_b[cols], t_b[cols], y_b[:, cols])
                    lo = cols.stop
                blocks.append(full)
                n_flat += full.shape[1]
        for gi, (nk, g, gl, gm, ts, Y, acc, dense) in enumerate(groups):
            cases = active[g]
            if theta_term:  # eq. (16)'s term: bisection on the dense output
                k, load, t_hit = _first_separation(gl, gm, tc[g], Y, acc, ts, dense, theta_term)
            else:  # the round's data and losses of contact at the group's columns
                start, width, k, load, t_hit, y_hit = seps[gi]
                # the flat position of sample (step s, column c) in the block: s width + c
                base = start + width * np.arange(nk + 1)[:, None] + np.arange(g.size)
            # steps kept per case: all, or those up to the one holding the loss of contact
            keep = np.where(k < 0, nk, np.maximum(k, 0))
            if (k < 0).all() and not theta_term:  # every step kept: no gathers
                w = nk * len(g)
                part = dict(
                    src0=base[:-1].ravel(),
                    src1=base[1:].ravel(),
                    cut=np.zeros(w, bool),
                    case=np.tile(cases, nk),
                    t0=ts[:-1].ravel(),
                    h=(ts[1:] - ts[:-1]).ravel(),
                    t_end=ts[1:].ravel(),
                    y0=Y[:-1].transpose(1, 0, 2).reshape(4, w),
                    on=np.tile(gm.on, (nk, 1)),
                    run=np.tile(gm.run, (nk, 1)),
                    t_frozen=np.tile(gm.t_frozen, (nk, 1)),
                )
            else:
                steps = np.arange(int(nk))[:, None]
                kept = steps < keep[None, :]  # (n, Nb)
                si, ci = np.nonzero(kept)
                t_end = ts[si + 1, ci].copy()
                cut = (k[ci] > 0) & (si == k[ci] - 1)
                t_end[cut] = t_hit[ci[cut]]
                if theta_term:
                    extra = dict(coef=dense[si, :, :, ci].transpose(1, 2, 0))
                else:
                    extra = dict(src0=base[si, ci], src1=base[si + 1, ci], cut=cut)
                part = dict(
                    **extra,
                    case=cases[ci],
                    t0=ts[si, ci],
                    h=ts[si + 1, ci] - ts[si, ci],
                    t_end=t_end,
                    y0=Y[si, :, ci].T,
                    on=gm.on[ci],
                    run=gm.run[ci],
                    t_frozen=gm.t_frozen[ci],
                )
            parts.append(part)
            n_steps[cases] += keep
            done = k < 0
            t_cur[cases[done]] = tn[g][done]
            y_cur[:, cases[done]] = Y[int(nk), :, done].T
            tails = np.nonzero(done & np.isfinite(tail_end[g]))[0]
            if tails.size:
                ct = cases[tails]
                gt, mt = gl.take(tails), gm.take(tails)
                y1, rec_t, full_t = _tail_record(
                    gt, mt, tn[g][tails], tail_end[g][tails], y_cur[:, ct], leave[ct]
                )
                tail_at = n_flat + np.arange(tails.size)  # (W, 2, n) flat: s n + c
                blocks.append(full_t.reshape(full_t.shape[0], -1))
                n_flat += blocks[-1].shape[1]
                parts.append(
                    dict(
                        case=ct,
                        **rec_t,
                        src0=tail_at,
                        src1=tail_at + tails.size,
                        cut=np.zeros(tails.size, bool),
                        on=mt.on,
                        run=mt.run,
                        t_frozen=mt.t_frozen,
                    )
                )
                n_steps[ct] += 1
                t_cur[ct], y_cur[:, ct] = tail_end[g][tails], y1
            sep = np.nonzero(~done)[0]
            if sep.size:
                cs = cases[sep]
                separated[cs, load[sep]] = True
                t_sep[cs, load[sep]] = t_hit[sep]
                t_cur[cs] = t_hit[sep]
                at = k[sep] > 0
                ks = np.maximum(k[sep] - 1, 0)
                if theta_term:
                    y_mid = _dense_eval(
                        ts[ks, sep],
                        ts[ks + 1, sep] - ts[ks, sep],
                        Y[ks, :, sep].T,
                        dense[ks, :, :, sep].transpose(1, 2, 0),
                        t_hit[sep],
                    )
                else:
                    y_mid = y_hit[:, sep]
                y_cur[:, cs] = np.where(at, y_mid, Y[0, :, sep].T)
    cat = {
        k: np.concatenate([p[k] for p in parts], axis=-1 if k in ("y0", "coef") else 0)
        for k in parts[0]
    }
    order = _record_order(cat["case"], cat["t0"], n_cases)
    # np.take: a gather along an axis, twice as fast as fancy indexing; the refinement data
    # stays where the rounds put it (the records point into it), its rows are gathered where
    # they are read
    srt = {k: np.take(v, order, axis=-1 if k in ("y0", "coef") else 0) for k, v in cat.items()}
    if blocks:
        srt["data"] = blocks[0] if len(blocks) == 1 else np.concatenate(blocks, axis=1)
    rec = _Records(
        case=srt["case"],
        t0=srt["t0"],
        h=srt["h"],
        t_end=srt["t_end"],
        y0=srt["y0"],
        coef=srt.get("coef"),
        mode=_Mode(srt["on"], srt["run"], srt["t_frozen"]),
        first=np.searchsorted(srt["case"], np.arange(n_cases + 1)),
        data=srt.get("data"),
        src0=srt.get("src0"),
        src1=srt.get("src1"),
        cut=srt.get("cut"),
    )
    return rec, dict(
        z_st=z_st,
        theta_st=th_st,
        leave=leave,
        separated=separated,
        t_sep=t_sep,
        t_run=t_run,
        n_steps=n_steps,
        t_free=t_free,
        y_free=y_free,
        t_gone=t_gone,
        y_gone=y_gone,
        x_exact=x_exact,
    )


def _record_order(case: NDArray[np.int64], t0: Array, n_cases: int) -> NDArray[np.int64]:
    """The order of the records by case, then by start time [s], as
    ``np.lexsort((t0, case))``. The rounds append a case's records in time order, so a
    stable sort by case alone gives it (a radix sort on 16-bit codes: thirty times faster
    than the lexsort on 2e4 records); the order of the times is checked, and the lexsort
    taken where it does not hold."""
    key = case.astype(np.int16) if n_cases < 2**15 else case
    order = np.argsort(key, kind="stable")
    cs, ts = case[order], t0[order]
    if bool(((cs[1:] != cs[:-1]) | (ts[1:] >= ts[:-1])).all()):
        return order
    return np.lexsort((t0, case))


# --------------------------------------------------------------------------------------------
# metrics: extrema refined on the dense output


def _golden_max(fn, at: _At, a: Array, b: Array) -> tuple[Array, Array]:
    """Maximum of ``fn(at, t)`` over ``[a, b]`` per record (golden-section search; a step is
    short against the periods, so the quantity is unimodal on it)."""
    c, d = b - _GOLDEN * (b - a), a + _GOLDEN * (b - a)
    fc, fd = fn(at, c), fn(at, d)
    for _ in range(_GOLDEN_ITERATIONS):
        left = fc > fd
        a, b = np.where(left, a, c), np.where(left, d, b)
        c, d = np.where(left, b - _GOLDEN * (b - a), d), np.where(left, c, a + _GOLDEN * (b - a))
        new = fn(at, np.where(left, c, d))
        fc, fd = np.where(left, new, fd), np.where(left, fc, new)
    return np.where(fc >= fd, fc, fd), np.where(fc >= fd, c, d)


def _extremum(lc: LoadCases, rec: _Records, fn, valid, lo: Array, hi: Array, n_cases: int):
    """Largest value of ``fn`` per case over the records ``valid`` clipped to the window
    ``[lo, hi]`` of the case [s], and its time. NaN where a case has no valid record.

    ``fn`` is sampled at both ends of every step (one-sided at a piece boundary, where the
    accelerations and the contact forces jump). Every local maximum of those samples is
    refined by golden-section search in the steps on either side of it, so a peak between
    samples is found wherever it lies, not only near the largest sample."""
    ta = np.maximum(rec.t0, lo[rec.case])
    tb = np.minimum(rec.t_end, hi[rec.case])
    idx = np.nonzero(valid & (tb >= ta))[0]
    value, t_at = np.full(n_cases, np.nan), np.full(n_cases, np.nan)
    if not idx.size:
        return value, t_at
    case = rec.case[idx]
    at = _At(lc, rec, idx)
    v = np.column_stack([fn(at, ta[idx]), fn(at, tb[idx])]).ravel()  # start, end, ...
    tv = np.column_stack([ta[idx], tb[idx]]).ravel()
    cv = np.repeat(case, 2)
    prev = np.r_[-np.inf, v[:-1]]
    nxt = np.r_[v[1:], -np.inf]
    prev[1:][cv[1:] != cv[:-1]] = -np.inf
    nxt[:-1][cv[1:] != cv[:-1]] = -np.inf
    peak = np.nonzero((v >= prev) & (v >= nxt))[0]
    pos = peak // 2
    side = np.where(peak % 2 == 0, -1, 1)  # the step on the other side of the sample
    other = pos + side
    ok = (other >= 0) & (other < idx.size)
    other = np.clip(other, 0, idx.size - 1)
    ok &= case[other] == case[pos]
    flagged = np.unique(np.concatenate([pos, other[ok]]))
    r = idx[flagged]
    g, gt = _golden_max(fn, _At(lc, rec, r), ta[r], tb[r])
    vals = np.concatenate([v, g])
    times = np.concatenate([tv, gt])
    cases = np.concatenate([cv, case[flagged]])
    order = np.lexsort((-vals, cases))
    head = order[np.r_[True, cases[order][1:] != cases[order][:-1]]]
    value[cases[head]], t_at[cases[head]] = vals[head], times[head]
    return value, t_at


def _quasi_static(sub: LoadCases, mode: _Mode, t: Array):
    """``K^-1 F(t)`` [ft, rad] with the loads on the deck at their places at ``t``."""
    u, ud, udd = _kinematics(sub, mode, t[:, None])
    _, _, F, _, _ = _sums(sub, mode, u, ud, udd)
    return solve2(*stiffness_entries(sub), *F)


def _tree(fn, *data):
    """``fn`` applied leaf by leaf to nested lists and tuples of arrays."""
    if isinstance(data[0], list | tuple):
        return type(data[0])(_tree(fn, *parts) for parts in zip(*data, strict=True))
    return fn(*data)


def _sample_data(lc: LoadCases, mode: _Mode, t: Array, y: Array, on_qs, qk=None) -> list:
    """At the times ``t`` [s] (``(R,)``, or ``(S, R)`` samples of a piece) with states ``y``
    (``(4, ...)`` like ``t``): ``q .. q^(5)`` (:func:`_derivatives`, or ``qk`` when the
    kernel computed them), the contact forces and their derivatives
    (:func:`_force_derivatives`), and the quasi-static response ``K^-1 F`` with its
    derivatives with the loads ``on_qs`` on the deck, along their paths whether or not they
    are in contact (as the single-load envelope, every position up to the departure)."""
    q, kin = _derivatives(lc, mode, t, y) if qk is None else qk
    P = _force_derivatives(lc, mode, q, kin)
    # the loads' kinematics do not depend on which are on the deck: those of the derivatives;
    # F as _sums forms it with the loads on_qs
    u1, u2, lt = kin
    w = np.where(on_qs, lc.m, 0.0)
    moment = _lsum(np.where(on_qs & lc.driven, lc.m * lc.h * u2, 0.0))
    F = (lc.g0 * _lsum(w), lc.g0 * _lsum(w * lt) + moment)
    zero = 0.0 * F[0]
    dF = [F, (zero, -lc.g0 * _lsum(w * u1)), (zero, -lc.g0 * _lsum(w * u2))]
    K = stiffness_entries(lc)
    qs = [solve2(*K, *f) for f in dF] + [(zero, zero)]
    return [q, P, qs]


def _pack(data: list, shape: tuple) -> Array:
    """The refinement data of :func:`_sample_data` on the samples ``shape`` as one array
    ``(width, *shape)``: ``q`` (12 rows), ``P`` and its derivatives (4 per load),
    ``K^-1 F`` (8). Entries that do not vary along the samples are broadcast."""
    q, P, qs = data
    n_loads = P[0].shape[-1]
    full = np.empty((20 + 4 * n_loads, *shape))
    for j, x in enumerate(x for pair in q for x in pair):
        full[j] = x
    for j, x in enumerate(P):
        full[12 + n_loads * j : 12 + n_loads * (j + 1)] = np.moveaxis(x, -1, 0)
    for j, x in enumerate(x for pair in qs for x in pair):
        full[12 + 4 * n_loads + j] = x
    return full


def _unpack(a: Array, n_loads: int) -> list:
    """The nested form of :func:`_sample_data` from :func:`_pack`'s rows ``(width, R)``:
    views, except ``P`` (its loads back on the last axis, ``(R, n_loads)``, strided)."""
    q = [(a[2 * k], a[2 * k + 1]) for k in range(6)]
    P = [a[12 + n_loads * k : 12 + n_loads * (k + 1)].T for k in range(4)]
    lo = 12 + 4 * n_loads
    qs = [(a[lo + 2 * k], a[lo + 2 * k + 1]) for k in range(4)]
    return [q, P, qs]


def _end_data(lc: LoadCases, rec: _Records, r: NDArray[np.int64], t: Array, leave: Array):
    """:func:`_sample_data` at the times ``t`` [s] in the records ``r``."""
    at = _At(lc, rec, r)
    on_qs = at.sub.present & ((at.t0 + 0.5 * at.h)[:, None] < leave[at.case])
    return _sample_data(at.sub, at.mode, t, at.state(t), on_qs)


class _Rows:
    """Rows ``j`` of the data ``(W, S)`` at the positions ``src`` (``data[j, src]``), each
    gathered once, on its first use (the metrics read only some of :func:`_pack`'s rows), with
    ``patch`` (positions, their rows ``(W, P)``) written over them."""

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


class _Ends:
    """The data of the Hermite refinement (``theta_term`` off) at both ends of every record,
    computed once; the windows ``[lo, hi]`` [s] per case reuse it, recomputing only the ends
    of the records that a window clips (those of all windows in one pass)."""

    def __init__(self, lc: LoadCases, rec: _Records, leave: Array):
        self._lc, self._rec, self._leave = lc, rec, leave
        if rec.data is None:  # a kernel without the data at its samples
            every = np.arange(len(rec.t0))
            self._base = [self._packed(every, rec.t0), self._packed(every, rec.t_end)]
            return
        # the rows of the samples' data at the records' ends, gathered as a quantity reads
        # them; the ends at a loss of contact inside the step recomputed there
        cut = np.nonzero(rec.cut)[0]
        patch = (cut, self._packed(cut, rec.t_end[cut])) if cut.size else None
        self._base = [_Rows(rec.data, rec.src0), _Rows(rec.data, rec.src1, patch)]

    def _packed(self, r: NDArray[np.int64], t: Array) -> Array:
        return _pack(_end_data(self._lc, self._rec, r, t, self._leave), (r.size,))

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
    the refinement data (:func:`_pack`'s rows) at both ends: the records' own, except at the
    ends the window clips (``patches``: per end, the positions and their data)."""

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


def _general_metrics(lc, rec, info, settings, theta_term):
    n_cases, n_loads = len(lc), lc.n_loads
    z_st, th_st = info["z_st"], info["theta_st"]
    leave, separated, t_sep, t_run = info["leave"], info["separated"], info["t_sep"], info["t_run"]
    gone = np.where(separated, t_sep, leave)
    all_gone = np.where(lc.present, np.isfinite(gone), True).all(axis=1)
    # tau's scale: the last departure over the bow or stern (as t1 for one load, whether or
    # not a load lost contact before), or the end of the run when a load stays on the deck
    all_leave = np.where(lc.present, np.isfinite(leave), True).all(axis=1)
    t_ref = np.where(all_leave, np.where(lc.present, leave, 0.0).max(axis=1), t_run)
    # the contact phase lasts until the last load is gone (departure or loss of contact)
    t_contact = np.where(all_gone, np.where(lc.present, gone, 0.0).max(axis=1), t_run)
    window = free_duration(lc, settings.free_periods)
    zero = np.zeros(n_cases)
    all_rec = np.ones(len(rec.t0), bool)

    windows = {
        "contact": (zero, t_contact),
        "run": (zero, t_run),
        "ref": (zero, t_ref),
    }
    weights = np.where(lc.present, lc.m * lc.g0[:, None], 1.0)  # padding: never valid
    hm: dict[tuple, tuple[Array, Array]] = {}
    if not theta_term:
        # linear equations: Hermite refinement with derivatives from the equations, every
        # quantity of every window in one pass (rows of _pack: q, P, K^-1 F)
        win = _Ends(lc, rec, leave).windows(windows)
        lo_qs = 12 + 4 * n_loads
        spec = {
            ("state", 0, 1.0): win["contact"].quantity(0, 2, 1.0, z_st),
            ("state", 1, 1.0): win["contact"].quantity(1, 2, 1.0, th_st),
            ("state", 1, -1.0): win["contact"].quantity(1, 2, -1.0, th_st),
            ("qs", 0, 1.0): win["ref"].quantity(lo_qs, 2, 1.0, z_st),
            ("qs", 1, 1.0): win["ref"].quantity(lo_qs + 1, 2, 1.0, th_st),
            ("qs", 1, -1.0): win["ref"].quantity(lo_qs + 1, 2, -1.0, th_st),
        }
        for i in range(n_loads):
            on, w_i = rec.mode.on[:, i], weights[:, i]
            for sg in (1.0, -1.0):
                spec[("force", i, sg)] = win["run"].quantity(12 + i, n_loads, sg, w_i, on)
        maxima = hermite.interval_maxima_many(list(spec.values()), n_cases)
        hm = dict(zip(spec, maxima, strict=True))

    def state_max(row: int, scale: Array, sign: float, win: str):
        if theta_term:  # eq. (16)'s term: golden-section search on the dense output

            def fn(at: _At, t):
                return sign * at.state(t, slice(row, row + 1))[0] / scale[at.case]

            return _extremum(lc, rec, fn, all_rec, *windows[win], n_cases)
        return hm[("state", row, sign)]  # the window "contact"

    def force_max(i: int, sign: float):
        weight = weights[:, i]
        valid = rec.mode.on[:, i]
        if theta_term:

            def fn(at: _At, t):
                return sign * at.forces(t, theta_term)[1][:, i] / weight[at.case]

            return _extremum(lc, rec, fn, valid, *windows["run"], n_cases)
        return hm[("force", i, sign)]

    def qs_max(row: int, scale: Array, absolute: bool):
        """The quasi-static response along the loads' paths, whether or not they are in
        contact (as the single-load envelope, over every position up to the departure)."""
        if theta_term:

            def fn(at: _At, t):
                c, sub = at.case, at.sub
                on = sub.present & ((at.t0 + 0.5 * at.h)[:, None] < leave[c])
                mode = _Mode(on, at.mode.run, at.mode.t_frozen)
                v = _quasi_static(sub, mode, t)[row] / scale[c]
                return np.abs(v) if absolute else v

            return _extremum(lc, rec, fn, all_rec, *windows["ref"], n_cases)[0]
        signs = (1.0, -1.0) if absolute else (1.0,)
        return np.maximum.reduce([hm[("qs", row, sg)][0] for sg in signs])

    out: dict[str, NDArray] = {}
    lm: dict[str, NDArray] = {}
    out["z_max_norm"], tz = state_max(0, z_st, 1.0, "contact")
    # the free vibration after the last load has gone: the bare hull, exactly
    rate = _rate(lc, _Mode(lc.present & False, lc.present & False, 0.0 * lc.m), zero)
    n_free = step_count(window * rate, info["x_exact"], 8)
    t_gone = np.where(all_gone, info["t_gone"], np.inf)  # = t_contact
    out["z_max_norm_free"], out["theta_absmax_norm_free"] = free_maxima(
        lc, info["y_gone"], t_gone, (z_st, th_st), window, n_free, settings.max_entries
    )
    th_hi, t_hi = state_max(1, th_st, 1.0, "contact")
    th_lo, t_lo = state_max(1, th_st, -1.0, "contact")
    out["theta_max_norm"], out["theta_min_norm"] = th_hi, -th_lo
    out["theta_absmax_norm"] = np.maximum(th_hi, th_lo)
    out["tau_theta_absmax"] = np.where(th_hi >= th_lo, t_hi, t_lo) / t_ref
    out["tau_z_max"] = tz / t_ref

    p_min = np.full((n_cases, n_loads), np.nan)
    p_max = np.full((n_cases, n_loads), np.nan)
    t_pmin = np.full((n_cases, n_loads), np.nan)
    for i in range(n_loads):
        p_max[:, i], _ = force_max(i, 1.0)
        neg, t_pmin[:, i] = force_max(i, -1.0)
        p_min[:, i] = -neg
    # a load that loses contact has 0 as its minimum (the refined value there is ~1e-16)
    p_min = np.where(separated, 0.0, p_min)
    t_pmin = np.where(separated, t_sep, t_pmin)
    lm["P_min_ratio"], lm["P_max_ratio"] = p_min, p_max
    lm["separated"], lm["t_sep"] = separated, np.where(separated, t_sep, np.nan)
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
    out["P_max_ratio"] = np.where(lc.present, p_max, -np.inf).max(axis=1)
    out["separated"] = separated.any(axis=1)
    first_sep = np.where(separated, t_sep, np.inf).min(axis=1)
    out["tau_sep"] = np.where(out["separated"], first_sep, np.nan) / t_ref

    zq = qs_max(0, z_st, False)
    thq = qs_max(1, th_st, True)
    out["z_qs_max_norm"], out["theta_qs_absmax_norm"] = np.maximum(1.0, zq), np.maximum(1.0, thq)
    total = _lsum(np.where(lc.present, lc.m, 0.0))
    out.update(
        z_st=z_st,
        theta_st=th_st,
        t1=t_ref,
        v0_norm=np.full(n_cases, np.nan),
        mass_ratio=total / lc.M_ref,
        n_steps=info["n_steps"],
        t_end=t_run,
    )
    return out, lm, t_ref, t_contact


def _general_series(lc, rec, info, t_ref, t_contact, tau, theta_term):
    """The solution on ``tau`` (times ``tau t1``), NaN beyond the end of the run; the phase
    is contact until the last load is gone (``t_contact`` [s]).

    Up to the bare hull's free vibration (``t_free``) the state is the records' interpolant
    and the contact forces follow from the equations at it; after it the state is the exact
    free vibration (:func:`shipmodel.solver.free.free_response`, per case on the grid's
    columns where some case is free), without contact forces."""
    n_cases, n_loads, q = len(lc), lc.n_loads, tau.size
    t = t_ref[:, None] * tau[None, :]
    case = np.repeat(np.arange(n_cases), q)
    tf = t.ravel()
    inside = tf <= info["t_run"][case] * (1 + 1e-14)
    t_free = info["t_free"][case]
    is_free = tf > t_free
    y = np.empty((4, tf.size))
    P = np.zeros((tf.size, n_loads))
    on = np.zeros((tf.size, n_loads), bool)
    u = np.full((tf.size, n_loads), np.nan)
    rec_pts = np.nonzero(~is_free)[0]
    if rec_pts.size:
        c = case[rec_pts]
        tr = np.minimum(tf[rec_pts], info["t_run"][c])
        y[:, rec_pts], sub, mode, P[rec_pts] = _evaluate(lc, rec, rec.locate(c, tr), tr, theta_term)
        u[rec_pts] = _kinematics(sub, mode, tf[rec_pts, None])[0]
        on[rec_pts] = mode.on
    # after the last load has gone: the bare hull's free vibration, exactly
    grid_free = is_free.reshape(n_cases, q)
    rows = np.nonzero(grid_free.any(axis=1))[0]
    if rows.size:
        cols = np.nonzero(grid_free[rows].any(axis=0))[0]
        y_f = free_response(
            HullRows(lc, rows), info["y_free"][:, rows], info["t_free"][rows], t[rows][:, cols]
        )
        at = np.full((n_cases, q), -1)
        at[rows[:, None], cols[None, :]] = np.arange(rows.size * cols.size).reshape(
            rows.size, cols.size
        )
        free = np.nonzero(is_free)[0]
        y[:, free] = y_f.reshape(4, -1)[:, at.ravel()[free]]
    nan = np.where(inside, 1.0, np.nan)
    series = {"t": t}
    for j, k in enumerate(("z", "theta", "zdot", "thetadot")):
        series[k] = (y[j] * nan).reshape(n_cases, q)
    ptot = (_lsum(P) * nan).reshape(n_cases, q)
    weights = _lsum(np.where(lc.present, lc.m, 0.0)) * lc.g0
    series["P"] = ptot
    series["z_norm"] = series["z"] / info["z_st"][:, None]
    series["theta_norm"] = series["theta"] / info["theta_st"][:, None]
    series["P_norm"] = ptot / (lc.M_ref * lc.g0)[:, None]
    series["P_ratio"] = ptot / weights[:, None]
    series["phase"] = np.where(t <= t_contact[:, None], 0, 1).astype(np.int8)
    on = (on & inside[:, None]).reshape(n_cases, q, n_loads).transpose(0, 2, 1)
    loads = {
        "u": np.where(on, u.reshape(n_cases, q, n_loads).transpose(0, 2, 1), np.nan),
        "P": (P * nan[:, None]).reshape(n_cases, q, n_loads).transpose(0, 2, 1),
        "on_deck": on,
    }
    with np.errstate(invalid="ignore", divide="ignore"):  # padding: 0 / 0
        loads["P_ratio"] = loads["P"] / (lc.m * lc.g0[:, None])[:, :, None]
    return series, loads


# --------------------------------------------------------------------------------------------
# the entry point


def _is_single(lc: LoadCases, theta_term: bool) -> NDArray[np.bool_]:
    """Cases that are the paper's model: one load, moving at constant speed from ``t = 0``
    (then neither the tangential push nor, with ``h = 0`` or the option off, eq. 16's term
    acts)."""
    one = lc.present.sum(axis=1) == 1
    j = np.argmax(lc.present, axis=1)
    rows = np.arange(len(lc))
    ok = (lc.acc[rows, j] == 0) & (lc.t_start[rows, j] == 0) & (lc.v0[rows, j] > 0)
    if theta_term:
        ok &= ~lc.is_mass[rows, j] | (lc.h[rows, j] == 0)
    return one & ok


def solve_loads_batch(
    cases: LoadCases,
    settings: SolverSettings | None = None,
    tau: ArrayLike | None = None,
    *,
    theta_term: bool | None = None,
    general: bool = False,
    kernel: str = "auto",
) -> SolveResult:
    """Solve N cases of several loads: contact of every load, its loss, departures, parking,
    the free vibration after the last departure, and the metrics.

    Parameters
    ----------
    cases : the cases (:meth:`LoadCases.from_cases`)
    settings : accuracy target (``rtol``), free-vibration window, step bounds
    tau : normalised times ``t / t1`` [-] of the time series, or None (``t1`` is the last
        departure, or the end of the run when a load stays on the deck)
    theta_term : include eq. (16)'s ``h theta theta''`` in the contact forces; None takes
        ``settings.theta_term``
    general : integrate the single constant-speed loads here too, instead of with
        :func:`shipmodel.batch.solve_batch` (for tests; the results agree to ``rtol``)
    kernel : the kernels of the pieces, one of :data:`KERNELS` (``auto``; the others for
        tests and convergence studies: the results agree to ``rtol``)

    Returns
    -------
    SolveResult
        The run ends ``free_periods`` periods of the slowest mode of the bare hull after the
        last kinematic instant reached on the deck (a start, a stop or a departure; a load
        that leaves before its speed reaches zero never stops), and no earlier than twice
        that instant when every load leaves, so that ``tau`` in [0, 2] is covered.
    """
    settings = settings or SolverSettings()
    if theta_term is None:
        theta_term = settings.theta_term
    if kernel not in KERNELS:
        raise ParameterError("kernel", kernel, f"expected one of {', '.join(KERNELS)}")
    n_cases, n_loads = len(cases), cases.n_loads
    tau_grid = None if tau is None else np.asarray(tau, float).ravel()
    if tau_grid is not None and (tau_grid.size == 0 or tau_grid.min() < 0):
        raise ParameterError("tau", tau, "expected a non-empty grid of tau >= 0")
    single = np.zeros(n_cases, bool) if general else _is_single(cases, theta_term)
    metrics = {
        k: np.full(n_cases, np.nan)
        for k in METRICS + ("t_end",)
        if k not in ("separated", "n_steps")
    }
    metrics["separated"] = np.zeros(n_cases, bool)
    metrics["n_steps"] = np.zeros(n_cases, np.int64)
    metrics["general"] = ~single
    lmet = {k: np.full((n_cases, n_loads), np.nan) for k in LOAD_METRICS}
    lmet["separated"] = np.zeros((n_cases, n_loads), bool)
    lmet["departure"] = np.full((n_cases, n_loads), 3, np.int8)
    series = lseries = None
    if tau_grid is not None:
        q = tau_grid.size
        series = {k: np.full((n_cases, q), np.nan) for k in TIMESERIES}
        series["phase"] = np.zeros((n_cases, q), np.int8)
        lseries = {k: np.full((n_cases, n_loads, q), np.nan) for k in LOAD_TIMESERIES}
        lseries["on_deck"] = np.zeros((n_cases, n_loads, q), bool)

    idx = np.nonzero(single)[0]
    if idx.size:
        sub = cases.take(idx)
        j = np.argmax(sub.present, axis=1)
        rows = np.arange(idx.size)
        one = CaseArrays(
            **{k: getattr(sub, k) for k in HULL_FIELDS},
            m=sub.m[rows, j],
            x0=sub.x0[rows, j],
            v0=sub.v0[rows, j],
            is_mass=sub.is_mass[rows, j],
            M_ref=sub.M_ref,
        )
        res = solve_batch(one, settings, tau_grid)
        for k in METRICS:
            metrics[k][idx] = res.metrics[k]
        window = free_duration(one, settings.free_periods)
        t1 = res.metrics["t1"]
        metrics["t_end"][idx] = np.maximum(t1 + window, 2.0 * t1)  # as for several loads
        sep = res.metrics["separated"]
        t1 = res.metrics["t1"]
        gone = np.where(sep, res.metrics["tau_sep"] * t1, t1)
        for k, v in (
            ("P_min_ratio", res.metrics["P_min_ratio"]),
            ("P_max_ratio", res.metrics["P_max_ratio"]),
            ("separated", sep),
            ("tau_sep", res.metrics["tau_sep"]),
            ("t_sep", np.where(sep, gone, np.nan)),
            ("t_leave", gone),
            ("tau_leave", gone / t1),
            ("departure", np.where(sep, 2, 0)),
        ):
            lmet[k][idx, j] = v
        if series is not None:
            for k in series:
                series[k][idx] = res.series[k]
            on = res.series["phase"] == 0
            lseries["P"][idx, j] = res.series["P"]
            lseries["P_ratio"][idx, j] = res.series["P_ratio"]
            lseries["on_deck"][idx, j] = on
            u = one.x0[:, None] + one.v0[:, None] * res.series["t"]
            lseries["u"][idx, j] = np.where(on, u, np.nan)
    idx = np.nonzero(~single)[0]
    if idx.size:
        sub = cases.take(idx)
        rec, info = _solve_general(sub, settings, theta_term, kernel)
        out, lm, t_ref, t_contact = _general_metrics(sub, rec, info, settings, theta_term)
        for k, v in out.items():
            metrics[k][idx] = v
        for k, v in lm.items():
            lmet[k][idx] = v
        if series is not None:
            s, ls = _general_series(sub, rec, info, t_ref, t_contact, tau_grid, theta_term)
            for k in series:
                series[k][idx] = s[k]
            for k in lseries:
                lseries[k][idx] = ls[k]
    pad = ~cases.present
    for k in ("P_min_ratio", "P_max_ratio", "tau_sep", "t_sep", "t_leave", "tau_leave"):
        lmet[k][pad] = np.nan
    return SolveResult(metrics, lmet, tau_grid, series, lseries)
