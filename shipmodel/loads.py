"""Several loads on the deck, accelerating or decelerating (docs/model.md, "Several
loads"; not in the paper). This module holds the load description, its kinematics and a
per-case reference solver (``solve_ivp``); the batched solver is :func:`shipmodel.solve`.

A load ``i`` sits at ``u_i(t)`` from the stern, lever arm ``Lt_i = Lg - u_i``. Either it moves
from ``t = 0`` with ``x0, v0`` and a constant acceleration ``a`` (a take-off run for ``a > 0``;
a landing roll-out for ``a < 0``, which parks where its speed reaches zero), or it is parked at
``x0`` until ``t_start`` and then accelerates from rest. Speeds and accelerations are positive
towards the bow. It leaves when it passes the bow or the stern, or when its contact force falls
to zero (a mass). A load may ride on a landing gear or a suspension (:class:`Gear`) and may
arrive from the air (:class:`Touchdown`); those sprung loads are solved by
:mod:`shipmodel.reference_sprung` (docs/model.md, "Sprung loads").
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from .model import damping_entries, free_duration, mass_entries, stiffness_entries
from .parameters import MODELS, ParameterError, ShipParameters
from .reference import first_loss_of_contact, step_samples

__all__ = [
    "DeckLoad",
    "Gear",
    "Touchdown",
    "LoadsResult",
    "kinematic_instants",
    "kinematics",
    "leave_time",
    "leave_times",
    "require_rigid",
    "stop_times",
    "system_matrices",
    "solve_reference_loads",
]

Array = NDArray[np.float64]


def _finite_fields(obj: object, prefix: str) -> None:
    for f in fields(obj):  # type: ignore[arg-type]
        value = getattr(obj, f.name)
        ok = isinstance(value, int | float) and not isinstance(value, bool)
        if not (ok and math.isfinite(value)):
            raise ParameterError(f"{prefix}.{f.name}", value, "expected a finite number")


@dataclass(frozen=True)
class Gear:
    """A load's landing gear or suspension: a linear spring and damper between the sprung
    mass and an unsprung mass that rolls on the deck (docs/model.md, "Sprung loads").

    The gear force on the deck is ``P = k s + c s'``, ``s`` the compression from the gear's
    unloaded length [ft].

    Attributes
    ----------
    k : spring stiffness [lbf/ft], > 0
    c : damper coefficient [lbf s/ft], >= 0
    m_unsprung : unsprung mass (wheels, axles) [slug], ``0 <= m_unsprung < m`` of the load;
        the sprung mass is ``m - m_unsprung``
    lift : share of the sprung weight carried aerodynamically [-], in [0, 1], held constant
    """

    k: float
    c: float = 0.0
    m_unsprung: float = 0.0
    lift: float = 0.0

    def __post_init__(self) -> None:
        _finite_fields(self, "gear")
        if self.k <= 0:
            raise ParameterError("gear.k", self.k, "the gear stiffness must be > 0")
        if self.c < 0:
            raise ParameterError("gear.c", self.c, "the gear damping must be >= 0")
        if self.m_unsprung < 0:
            raise ParameterError("gear.m_unsprung", self.m_unsprung, "expected >= 0")
        if not 0 <= self.lift <= 1:
            raise ParameterError("gear.lift", self.lift, "the lift share must lie in [0, 1]")


@dataclass(frozen=True)
class Touchdown:
    """A load that arrives from the air: it is not on the deck before ``t``, and at ``t`` its
    wheel meets the deck at ``x0`` with the load's ``v0`` and ``a`` along the deck, its gear
    at its unloaded length and its sprung mass sinking at ``sink_rate`` relative to the deck.

    Attributes
    ----------
    t : touch-down time [s], >= 0
    sink_rate : downward speed of the sprung mass relative to the deck at ``t`` [ft/s], >= 0
    """

    t: float = 0.0
    sink_rate: float = 0.0

    def __post_init__(self) -> None:
        _finite_fields(self, "touchdown")
        if self.t < 0:
            raise ParameterError("touchdown.t", self.t, "the touch-down must be at t >= 0")
        if self.sink_rate < 0:
            raise ParameterError("touchdown.sink_rate", self.sink_rate, "expected >= 0")


def _as_part(cls, value, key: str):
    """``value`` as a ``cls`` (a :class:`Gear` or :class:`Touchdown`): itself, or built from a
    mapping of its fields (a config or JSON object); None stays None."""
    if value is None or isinstance(value, cls):
        return value
    if isinstance(value, Mapping):
        names = {f.name for f in fields(cls)}
        for name in value:
            if name not in names:
                raise ParameterError(f"{key}.{name}", value[name], f"expected keys {sorted(names)}")
        return cls(**value)
    raise ParameterError(key, value, f"expected a mapping of {[f.name for f in fields(cls)]}")


@dataclass(frozen=True)
class DeckLoad:
    """One load on the deck.

    Attributes
    ----------
    model : ``"mass"`` or ``"force"`` (a constant force ``m g0``)
    m : mass [slug]
    x0 : start, measured from the stern [ft], ``0 <= x0 < L``
    v0 : speed at ``t = 0`` [ft/s], positive towards the bow; must be 0 when ``t_start > 0``
    a : constant acceleration along the deck [ft/s^2], positive towards the bow; one that
        opposes ``v0`` decelerates the load until it parks
    t_start : time until which the load stays parked at ``x0`` [s]
    h : height of the deck above G [ft] (tangential moment, and eq. 16's ``h theta theta''``)
    driven : the deck drives the load tangentially (catapult, arresting wire, brakes): the
        force ``m a`` on the deck adds the pitch moment ``m h u''`` to eq. (2). The push acts
        at deck height whatever the vertical model, so it applies to a force load as to a mass
    gear : a :class:`Gear` (or a mapping of its fields) under a mass, None for a rigid load
    touchdown : a :class:`Touchdown` (or a mapping of its fields): the load arrives at
        ``touchdown.t`` instead of standing on the deck from ``t = 0``; ``t_start`` stays 0
    """

    model: str
    m: float
    x0: float
    v0: float = 0.0
    a: float = 0.0
    t_start: float = 0.0
    h: float = 0.0
    driven: bool = False
    gear: Gear | None = None
    touchdown: Touchdown | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "gear", _as_part(Gear, self.gear, "gear"))
        object.__setattr__(self, "touchdown", _as_part(Touchdown, self.touchdown, "touchdown"))
        if self.model not in MODELS:
            raise ParameterError("model", self.model, f"expected one of {list(MODELS)}")
        for key in ("m", "x0", "v0", "a", "t_start", "h"):
            value = getattr(self, key)
            if not (isinstance(value, int | float) and math.isfinite(value)):
                raise ParameterError(key, value, "expected a finite number")
        if self.m <= 0:
            raise ParameterError("m", self.m, "the load mass must be > 0")
        if self.x0 < 0:
            raise ParameterError("x0", self.x0, "the start must be on the deck, x0 >= 0")
        if self.t_start < 0:
            raise ParameterError("t_start", self.t_start, "expected t_start >= 0")
        if self.t_start > 0 and self.v0 != 0:
            raise ParameterError("v0", self.v0, "a load parked until t_start starts from rest")
        heads_aft = self.v0 < 0 or (self.v0 == 0 and self.a < 0)
        if self.x0 == 0 and self.t_start == 0 and heads_aft:
            raise ParameterError(
                "x0",
                self.x0,
                "a load at the stern heading aft leaves at once: start it on the deck",
            )
        if self.gear is not None or self.touchdown is not None:
            self._check_sprung()

    def _check_sprung(self) -> None:
        """The combinations a gear or a touch-down allows (docs/model.md, "Sprung loads")."""
        gear, td = self.gear, self.touchdown
        if gear is not None and self.model != "mass":
            raise ParameterError("gear", gear, "a force load takes no gear (it needs model=mass)")
        if gear is not None and not gear.m_unsprung < self.m:
            raise ParameterError(
                "gear.m_unsprung", gear.m_unsprung, f"must be < the load's mass m = {self.m}"
            )
        if td is not None and self.t_start != 0:
            raise ParameterError(
                "t_start", self.t_start, "a touch-down load starts moving at touchdown.t"
            )
        if td is not None and gear is None and td.sink_rate > 0:
            raise ParameterError(
                "touchdown.sink_rate",
                td.sink_rate,
                "a load without a gear can touch down only at sink_rate = 0",
            )

    @property
    def sprung(self) -> bool:
        """Whether the load has a gear or a touch-down (solved by the sprung reference only)."""
        return self.gear is not None or self.touchdown is not None

    @property
    def motion_start(self) -> float:
        """When the load's motion along the deck starts [s]: ``touchdown.t`` for a load that
        touches down, else ``t_start``."""
        return self.touchdown.t if self.touchdown is not None else self.t_start

    def check_on(self, ship: ShipParameters) -> None:
        """Raise :class:`ParameterError` unless the load starts (or touches down) on the deck."""
        if not self.x0 < ship.L:
            where = "the touch-down" if self.touchdown is not None else "the start"
            raise ParameterError("x0", self.x0, f"{where} must be on the deck, x0 < L = {ship.L}")

    @property
    def stop_time(self) -> float:
        """How long after it starts moving a decelerating load comes to rest and parks [s]
        (inf if it never does)."""
        return float(stop_times(self.v0, self.a))


def require_rigid(load: DeckLoad) -> None:
    """Raise :class:`ParameterError` for a load with a gear or a touch-down: the solvers of
    rigid loads would treat it as rigid, so they refuse it (use
    :func:`shipmodel.reference_sprung.solve_reference_sprung`)."""
    if load.sprung:
        key = "gear" if load.gear is not None else "touchdown"
        raise ParameterError(
            key,
            getattr(load, key),
            "sprung loads are solved by shipmodel.reference_sprung only (for now)",
        )


def stop_times(v0: ArrayLike, a: ArrayLike) -> Array:
    """Time from the start of motion until the speed ``v0 + a t`` reaches zero [s], where the
    acceleration opposes the initial speed (``a v0 < 0``); inf elsewhere. Vectorised."""
    v0, a = np.asarray(v0, float), np.asarray(a, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(a * v0 < 0, -v0 / a, np.inf)


def leave_times(x0: ArrayLike, v0: ArrayLike, a: ArrayLike, t_start: ArrayLike, L: ArrayLike):
    """When a load passes the bow (``u = L``) or the stern (``u = 0``) [s]; inf if it parks on
    the deck or never moves. Vectorised over any broadcastable arrays.

    The motion ``u = x0 + v0 tau + a tau^2 / 2`` (``tau = t - t_start``) is monotonic until it
    stops, so the load heads for the bow when ``v0 > 0`` (or ``v0 = 0``, ``a > 0``) and for
    the stern otherwise; the first root of ``u(tau) = X`` before the stop is the departure."""
    x0, v0, a, t_start, L = np.broadcast_arrays(
        *(np.asarray(x, float) for x in (x0, v0, a, t_start, L))
    )
    heading = np.where(v0 != 0, np.sign(v0), np.sign(a))
    gap = np.where(heading > 0, L, 0.0) - x0  # distance to the end it heads for [ft]
    # a speed so small that gap / v0 overflows departs at t = inf, which is the limit
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        disc = v0 * v0 + 2.0 * a * gap
        root = np.sqrt(np.maximum(disc, 0.0))
        # the root of a tau^2 / 2 + v0 tau - gap = 0 nearest zero, in the form without
        # cancellation: tau = 2 gap / (v0 + heading sqrt(disc))
        tau = np.where(a == 0, gap / v0, 2.0 * gap / (v0 + heading * root))
    ok = (heading != 0) & (disc >= 0) & (tau >= 0) & (tau <= stop_times(v0, a))
    return np.where(ok, t_start + np.where(ok, tau, 0.0), np.inf)


def kinematic_instants(
    x0: ArrayLike, v0: ArrayLike, a: ArrayLike, t_start: ArrayLike, L: ArrayLike
) -> tuple[Array, Array, Array]:
    """The kinematic instants of a load [s]: its start, its stop and its departure, each inf
    where there is none. Vectorised over broadcastable arrays.

    Only the instants the load reaches while on the deck count: a braking load that passes
    the bow or the stern before its speed reaches zero never stops (its stop is inf), so the
    stop it would have made beyond the deck cuts no piece and does not lengthen the run."""
    x0, v0, a, t_start, L = np.broadcast_arrays(
        *(np.asarray(x, float) for x in (x0, v0, a, t_start, L))
    )
    leave = leave_times(x0, v0, a, t_start, L)
    stop = np.where(np.isfinite(leave), np.inf, t_start + stop_times(v0, a))
    return t_start.copy(), stop, leave


def kinematics(load: DeckLoad, t: ArrayLike) -> tuple[Array, Array, Array]:
    """Position ``u`` [ft], speed ``u'`` [ft/s] and acceleration ``u''`` [ft/s^2] at ``t`` [s]."""
    t = np.asarray(t, float)
    tau = np.maximum(t - load.motion_start, 0.0)  # time since it started moving
    moving = t >= load.motion_start
    if load.v0 == 0 and load.a == 0:
        moving = np.zeros_like(t, bool)  # a load at rest that is not pushed stays parked
    t_run = np.minimum(tau, load.stop_time)
    u = load.x0 + load.v0 * t_run + 0.5 * load.a * t_run**2
    ud = np.where(moving & (tau < load.stop_time), load.v0 + load.a * t_run, 0.0)
    udd = np.where(moving & (tau < load.stop_time), load.a, 0.0)
    return u, ud, udd


def leave_time(load: DeckLoad, L: float) -> float:
    """When the load passes the bow (``u = L``) or the stern (``u = 0``) [s]; inf if never."""
    return float(leave_times(load.x0, load.v0, load.a, load.motion_start, L))


def system_matrices(
    ship: ShipParameters,
    loads: list[DeckLoad],
    on: list[bool],
    t: ArrayLike,
    theta: ArrayLike = 0.0,
    theta_term: bool = False,
):
    """``M, Cd, F`` [2x2, 2x2, 2] at ``t`` [s] with the loads flagged ``on`` the deck:
    ``M = M0 + sum m_i [[1, Lt_i], [Lt_i, Lt_i^2]]``,
    ``Cd = C0 + sum [[0, -2 m_i u_i'], [0, -2 m_i u_i' Lt_i]]`` (masses) and
    ``F = sum m_i g0 [1, Lt_i] + [0, m_i h_i u_i'']`` (the last for driven loads). With
    ``theta_term``, eq. (16)'s ``+ h theta theta''`` in ``P_i`` adds ``-m_i h_i theta`` to the
    ``theta''`` column of ``M`` (row 1) and ``-m_i h_i theta Lt_i`` (row 2).

    For an array ``t`` (``theta`` [rad] broadcastable to it) the results carry ``t``'s shape
    in front, ``(..., 2, 2)``, ``(..., 2, 2)``, ``(..., 2)``, the same numbers bit for bit as
    at each time alone; a scalar ``t`` takes the quicker path of plain floats (the right-hand
    side of the integration calls it once per stage)."""
    if np.ndim(t) > 0:
        return _system_matrices_many(ship, loads, on, t, theta, theta_term)
    M = np.array(mass_entries(ship, 0.0, 0.0), float).reshape(2, 2)
    Cd = np.array(damping_entries(ship, 0.0, 0.0, 0.0), float).reshape(2, 2)
    F = np.zeros(2)
    for load, here in zip(loads, on, strict=True):
        if not here:
            continue
        u, ud, udd = (float(x) for x in kinematics(load, t))
        lt = ship.Lg - u
        w = load.m * ship.g0
        F += w * np.array([1.0, lt])
        if load.driven:
            F[1] += load.m * load.h * udd
        if load.model == "mass":
            M += load.m * np.array([[1.0, lt], [lt, lt * lt]])
            Cd += np.array([[0.0, -2 * load.m * ud], [0.0, -2 * load.m * ud * lt]])
            if theta_term:
                M[0, 1] -= load.m * load.h * theta
                M[1, 1] -= load.m * load.h * theta * lt
    return M, Cd, F


def _system_matrices_many(ship, loads, on, t, theta, theta_term):
    """:func:`system_matrices` at an array of times, the same operations in the same order."""
    t = np.asarray(t, float)
    theta = np.broadcast_to(np.asarray(theta, float), t.shape)
    lead = np.zeros(t.shape + (1, 1))
    M = np.array(mass_entries(ship, 0.0, 0.0), float).reshape(2, 2) + lead
    Cd = np.array(damping_entries(ship, 0.0, 0.0, 0.0), float).reshape(2, 2) + lead
    F = np.zeros(t.shape + (2,))
    for load, here in zip(loads, on, strict=True):
        if not here:
            continue
        u, ud, udd = kinematics(load, t)
        lt = ship.Lg - u
        w = load.m * ship.g0
        F[..., 0] += w
        F[..., 1] += w * lt
        if load.driven:
            F[..., 1] += load.m * load.h * udd
        if load.model == "mass":
            M[..., 0, 0] += load.m
            M[..., 0, 1] += load.m * lt
            M[..., 1, 0] += load.m * lt
            M[..., 1, 1] += load.m * (lt * lt)
            Cd[..., 0, 1] += -2 * load.m * ud
            Cd[..., 1, 1] += -2 * load.m * ud * lt
            if theta_term:
                M[..., 0, 1] -= load.m * load.h * theta
                M[..., 1, 1] -= load.m * load.h * theta * lt
    return M, Cd, F


@dataclass
class LoadsResult:
    """The time series of :func:`solve_reference_loads` and per-load events.

    Attributes
    ----------
    t : times [s]; z [ft], theta [rad], zdot [ft/s], thetadot [rad/s]
    P : ``(n_loads, len(t))`` contact forces [lbf], 0 where the load is off the deck
    z_st, theta_st : the static response with every load at its start [ft, rad]
    separated : per load, whether it lost contact; t_sep : when [s] (NaN if not)
    t_leave : per load, when it passed the bow or stern [s] (inf if it parks on the deck)
    """

    t: Array
    z: Array
    theta: Array
    zdot: Array
    thetadot: Array
    P: Array
    z_st: float
    theta_st: float
    separated: list[bool]
    t_sep: list[float]
    t_leave: list[float]


def solve_reference_loads(
    ship: ShipParameters,
    loads: list[DeckLoad],
    *,
    t_end: float | None = None,
    rtol: float = 1e-11,
    free_periods: float = 3.0,
    theta_term: bool = False,
    samples: int = 2001,
    times: ArrayLike | None = None,
    dip_samples: int = 8,
) -> LoadsResult:
    """Several loads, one case, with ``solve_ivp`` (DOP853): the reference for the extension.

    Integrates ``M(t) q'' + Cd(t) q' + K q = F(t)`` of :func:`system_matrices` [s] from the
    static equilibrium with every load at its start, in segments between the kinematic
    instants (a start, a stop, a departure), with a terminal event where a mass's contact
    force ``P_i = m_i [g0 - z'' + 2 u_i' theta' - theta'' Lt_i]`` (eq. 17 with ``v0 -> u_i'``)
    reaches zero. The events see a sign change between the ends of accepted steps only, so
    each segment's dense output is also searched for a shallower dip of a ``P_i`` below zero
    inside a step (``dip_samples`` samples per step, 0 for none: the events alone;
    :func:`shipmodel.reference.first_loss_of_contact`); the segment then ends at the dip's
    first crossing. The run ends at ``t_end`` [s], by default ``free_periods`` periods of the
    slowest mode after the last kinematic instant reached on the deck (a start, a stop or a
    departure; :func:`kinematic_instants`). The series are sampled at ``times`` [s] if given,
    else at ``samples`` points from 0 to ``t_end``.
    """
    for ld in loads:
        require_rigid(ld)
        if not ld.x0 < ship.L:
            raise ParameterError("x0", ld.x0, f"the start must be on the deck, x0 < L = {ship.L}")
    instants = [
        tuple(float(x) for x in kinematic_instants(ld.x0, ld.v0, ld.a, ld.t_start, ship.L))
        for ld in loads
    ]
    leave = [tl for _, _, tl in instants]
    if t_end is None:
        # the last kinematic instant reached on the deck (a start, a stop or a departure)
        last = max([t for tri in instants for t in tri if math.isfinite(t)] + [0.0])
        t_end = last + float(free_duration(ship, free_periods))
    K = np.array(stiffness_entries(ship), float).reshape(2, 2)
    f0 = sum(ld.m * ship.g0 * np.array([1.0, ship.Lg - ld.x0]) for ld in loads)
    q0 = np.linalg.solve(K, f0)
    separated = [False] * len(loads)
    t_sep = [math.nan] * len(loads)

    def on_deck(t: float) -> list[bool]:
        return [t < leave[i] and not separated[i] for i in range(len(loads))]

    def accel(t, y, on):
        M, Cd, F = system_matrices(ship, loads, on, t, y[1], theta_term)
        return np.linalg.solve(M, F - Cd @ y[2:] - K @ y[:2])

    def accel_many(ts, ys, on):
        """:func:`accel` at the times ``ts`` [s], states ``ys`` (4, n): (2, n)."""
        M, Cd, F = system_matrices(ship, loads, on, ts, ys[1], theta_term)
        r = F - np.einsum("nij,jn->ni", Cd, ys[2:]) - (K @ ys[:2]).T
        return np.linalg.solve(M, r[..., None])[..., 0].T

    def force(i, t, y, qdd):
        """Contact force of load i [lbf] given the accelerations ``qdd`` at (t, y); ``t`` may
        be an array of times, ``y`` and ``qdd`` then (4, n) and (2, n)."""
        ld = loads[i]
        if ld.model == "force":
            return ld.m * ship.g0 + 0.0 * np.asarray(t)
        u, ud, _ = kinematics(ld, t)
        if np.ndim(t) == 0:
            u, ud = float(u), float(ud)  # plain floats: quicker in the event's scalar calls
        p = ld.m * (ship.g0 - qdd[0] + 2 * ud * y[3] - qdd[1] * (ship.Lg - u))
        if theta_term:
            p += ld.m * ld.h * y[1] * qdd[1]
        return p

    def first_dip(sol, on, fired: bool) -> tuple[float, int] | None:
        """The first loss of contact inside the steps of ``sol`` that its events missed (a
        shallow dip of some ``P_i`` below zero between the ends of two accepted steps):
        ``(t, i)`` or None. Before a terminal event only (``fired``)."""
        ts = step_samples(sol.t, dip_samples)
        if fired:
            ts = ts[:-1]  # the last sample is the event's own crossing
        if ts.size < 2:
            return None
        ys = sol.sol(ts)
        qdd = accel_many(ts, ys, on)
        found = []
        for i, ld in enumerate(loads):
            if not (on[i] and ld.model == "mass"):
                continue

            def p_i(tt, i=i):
                yy = sol.sol(tt)
                return float(force(i, tt, yy, accel(tt, yy, on)))

            t_dip = first_loss_of_contact(p_i, ts, force(i, ts, ys, qdd), open_end=not fired)
            if t_dip is not None:
                found.append((t_dip, i))
        return min(found) if found else None

    marks = {0.0, t_end}
    for tri in instants:
        for tm in tri:
            if 0 < tm < t_end:
                marks.add(tm)
    marks = sorted(marks)
    y = np.concatenate([q0, [0.0, 0.0]])
    pieces = []
    t = 0.0
    scale = max(abs(q0).max(), 1e-12)
    for tb in marks[1:]:
        while t < tb:
            on = on_deck(t + 1e-12 * max(1.0, tb))
            events = []
            for i, ld in enumerate(loads):
                if on[i] and ld.model == "mass":

                    def ev(tt, yy, i=i, on=on):
                        return force(i, tt, yy, accel(tt, yy, on))

                    ev.terminal, ev.direction = True, -1
                    events.append((i, ev))

            t_start = t

            def rhs(tt, yy, on=on):
                return np.concatenate([yy[2:], accel(tt, yy, on)])

            sol = solve_ivp(
                rhs,
                (t, tb),
                y,
                method="DOP853",
                rtol=rtol,
                atol=rtol * scale,
                dense_output=True,
                events=[e for _, e in events] or None,
            )
            if not sol.success:
                raise RuntimeError(f"solve_ivp failed: {sol.message}")
            y = sol.y[:, -1]
            hit = [
                (sol.t_events[k][0], i) for k, (i, _) in enumerate(events) if sol.t_events[k].size
            ]
            dip = first_dip(sol, on, bool(hit)) if events and dip_samples > 0 else None
            if dip is not None and (not hit or dip[0] < min(hit)[0]):
                hit = [dip]
                y = sol.sol(dip[0])
            if hit:
                te, i = min(hit)
                separated[i], t_sep[i] = True, float(te)
                t = float(te)
            else:
                t = tb
            pieces.append((t_start, t, sol.sol, on))
    ts = np.linspace(0.0, t_end, samples) if times is None else np.asarray(times, float)
    out = np.full((4, ts.size), np.nan)
    P = np.zeros((len(loads), ts.size))
    # a piece of no length is a loss of contact at its start (a load whose contact force
    # would be negative from then on, e.g. braking from t = 0): a sample there is taken in
    # the piece after it, where that load is off the deck (its P zero, not negative)
    held = [pc for pc in pieces if pc[0] < pc[1]] + [pc for pc in pieces if pc[0] == pc[1]]
    for k, tk in enumerate(ts):
        for ta, tb_, fn, on in held:
            if ta <= tk <= tb_:
                out[:, k] = fn(tk)
                qdd = accel(tk, out[:, k], on)  # once per sample, for every load
                for i in range(len(loads)):
                    if on[i]:
                        P[i, k] = force(i, tk, out[:, k], qdd)
                break
    return LoadsResult(
        t=ts,
        z=out[0],
        theta=out[1],
        zdot=out[2],
        thetadot=out[3],
        P=P,
        z_st=float(q0[0]),
        theta_st=float(q0[1]),
        separated=separated,
        t_sep=t_sep,
        t_leave=leave,
    )
