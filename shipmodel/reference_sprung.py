"""The reference solver of sprung loads: landing gear, touch-down, bounces (docs/model.md,
"Sprung loads"; not in the paper).

One case at a time with ``scipy.integrate.solve_ivp`` (DOP853) at a tight tolerance: the oracle
of the production solver's sprung loads, not the production path. It solves any mixture of
rigid masses, forces and geared loads, parked, accelerating or driven, some touching down.

Every load has a mode: ``pending`` (it touches down later), ``deck``, ``air`` (a geared load
whose wheel left the deck) or ``gone`` (departed over the bow or stern, or a rigid mass that
lost contact). The state is ``[z, theta, z', theta']`` followed by four slots per geared load,
``[h, h', s, s']``: ``h = w - y`` [ft], the sprung mass's displacement ``w`` (down) less the
deck's ``y = z + Lt theta`` under the load, and in the air the gear's compression ``s``
(on the deck ``s = h``; a massless wheel needs ``s`` only when the gear is damped). The run
is cut at the loads' kinematic instants (:func:`shipmodel.loads.kinematic_instants`,
touch-downs included) and at the events, each a terminal event of ``solve_ivp`` whose dense
output is also searched for a dip inside a step
(:func:`shipmodel.reference.first_loss_of_contact`):

- lift-off: the wheel's contact force ``N = P + mu (g0 - a_n)`` through zero;
- re-contact: the gap ``y - r`` between the deck and the wheel through zero;
- loss of contact of a rigid mass: eq. (17) with ``v0 -> u'`` through zero.

It assembles the equations itself, a rigid mass being its special case of a wheel without a
gear, so that on rigid loads it is an independent check of
:func:`shipmodel.loads.solve_reference_loads` (``system_matrices``); it shares with the other
references the hull's coefficient matrices, the kinematics and their instants, the dip search
and the extremum refinement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from .loads import DeckLoad, kinematic_instants, kinematics
from .model import (
    damping_entries,
    free_duration,
    mass_entries,
    natural_frequencies,
    stiffness_entries,
)
from .parameters import ShipParameters
from .reference import _refine_max, first_loss_of_contact, step_samples

__all__ = [
    "MODES",
    "SprungEvent",
    "SprungResult",
    "solve_reference_sprung",
    "standing_weight",
    "static_state",
]

Array = NDArray[np.float64]

#: The modes of a load, by code.
MODES: tuple[str, ...] = ("pending", "deck", "air", "gone")
PENDING, DECK, AIR, GONE = range(4)


def standing_weight(load: DeckLoad, g0: float) -> float:
    """The weight a load standing on the deck puts on the hull [lbf]: ``m g0``, or for a geared
    load ``((1 - lift) ms + mu) g0``: the air carries ``lift ms g0`` of its sprung mass ``ms``."""
    gear = load.gear
    if gear is None:
        return load.m * g0
    return ((1.0 - gear.lift) * (load.m - gear.m_unsprung) + gear.m_unsprung) * g0


def static_state(ship: ShipParameters, loads: list[DeckLoad]) -> tuple[Array, Array]:
    """The initial state: the static equilibrium with every load that does not touch down at
    its start, ``K q_st = sum_i Wh_i [1, Lg - x0_i]`` (:func:`standing_weight`), ``q' = 0``.

    Returns ``q_st`` [ft, rad] and, per load, ``(w, w')`` [ft, ft/s]: a standing geared load's
    gear is compressed by ``s = (1 - lift) ms g0 / k``, its sprung mass at ``w = y + s`` with
    the deck's rate along the path ``w' = y' = -u'(0) theta_st``; NaN for the other loads."""
    K = np.array(stiffness_entries(ship), float).reshape(2, 2)
    f = np.zeros(2)
    for ld in loads:
        if ld.touchdown is None:
            f += standing_weight(ld, ship.g0) * np.array([1.0, ship.Lg - ld.x0])
    q = np.linalg.solve(K, f)
    ww = np.full((len(loads), 2), np.nan)
    for i, ld in enumerate(loads):
        if ld.gear is not None and ld.touchdown is None:
            _, ud, _ = kinematics(ld, 0.0)
            ms = ld.m - ld.gear.m_unsprung
            s = (1.0 - ld.gear.lift) * ms * ship.g0 / ld.gear.k
            ww[i] = (q[0] + (ship.Lg - ld.x0) * q[1] + s, -float(ud) * q[1])
    return q, ww


@dataclass(frozen=True)
class SprungEvent:
    """An event of one load.

    Attributes
    ----------
    t : when [s]; load : its index; kind : ``touchdown``, ``liftoff``, ``recontact``,
    ``separation`` (a rigid mass) or ``departure`` (over the bow or stern)
    sink_rate : at a touch-down or re-contact, the compression rate ``s'`` just after it
        [ft/s] (after the wheel's impact when ``m_unsprung > 0``); NaN otherwise
    impulse : the wheel's impact on the deck [lbf s] (0 with a massless wheel)
    """

    t: float
    load: int
    kind: str
    sink_rate: float = math.nan
    impulse: float = 0.0


@dataclass(frozen=True)
class Piece:
    """A stretch ``[t0, t1]`` [s] with fixed modes, its dense solution ``sol``."""

    t0: float
    t1: float
    sol: object
    stretch: _Stretch


@dataclass
class SprungResult:
    """The samples, events and dense solution of :func:`solve_reference_sprung`.

    Attributes
    ----------
    t : sample times [s]; z [ft], theta [rad], zdot [ft/s], thetadot [rad/s]
    w : ``(n_loads, n)`` sprung mass displacement [ft], down (NaN: no gear, pending or gone)
    s : compression of the gear [ft] (NaN as ``w``)
    P : gear force [lbf] (a rigid load: its contact force; 0 off the deck)
    N : the wheel's contact force on the deck [lbf] (rigid load: = P; 0 off the deck)
    mode : ``(n_loads, n)`` codes of :data:`MODES`
    z_st, theta_st : the initial static state [ft, rad]
    events : every event in time order; pieces : the dense solution by stretch
    metrics : per load (arrays over the loads): ``gear_force_max`` [lbf],
        ``t_gear_force_max`` [s], ``compression_max`` [ft], ``bounces`` (lift-offs after
        the first touch-down), ``airborne_time`` [s] (NaN for loads without gear); per case
        ``z_max`` [ft], ``theta_max``, ``theta_min`` [rad] over the run
    t_end : end of the run [s]
    """

    t: Array
    z: Array
    theta: Array
    zdot: Array
    thetadot: Array
    w: Array
    s: Array
    P: Array
    N: Array
    mode: Array
    z_st: float
    theta_st: float
    events: list[SprungEvent]
    pieces: list[Piece]
    metrics: dict[str, Array] = field(default_factory=dict)
    t_end: float = math.nan
    _system: object = None

    def at(self, t: ArrayLike, before: bool = False) -> dict[str, Array]:
        """Every quantity of the model at the times ``t`` [s] from the dense solution: the
        state ``y`` (size, n), ``qdd`` (2, n), and per load (n_loads, n) ``P``, ``N``, ``s``,
        ``sd`` (compression rate), ``w``, ``wd`` (its rate), ``gap``, ``a_n`` (the deck's normal
        acceleration under the load), ``mode``. At an event time, the
        values just after it (just before it with ``before``)."""
        t = np.atleast_1d(np.asarray(t, float))
        return _sample(self._system, self.pieces, t, before)


@dataclass(frozen=True)
class _Stretch:
    """What is fixed between two instants: each load's mode and, for the loads on the deck or
    in the air, the polynomial of its motion, ``(t_ref, u, u', u'')`` [s, ft, ft/s, ft/s^2]
    at a time inside the stretch (:func:`shipmodel.loads.kinematics` there), and its start
    ``t0`` [s]."""

    modes: tuple[int, ...]
    branch: tuple[tuple[float, float, float, float] | None, ...]
    t0: float = 0.0


class _System:
    """The case's constants and the equations by mode (docs/model.md, "Sprung loads").

    :meth:`derive` evaluates them with plain arithmetic, so that one function serves the
    right-hand side of the integration (floats, one time) and the sampling of a stretch
    (arrays, many times); a rigid mass is the special case of a geared load that is all
    unsprung mass."""

    def __init__(self, ship: ShipParameters, loads: list[DeckLoad]) -> None:
        self.ship, self.loads = ship, loads
        self.n = len(loads)
        self.K = tuple(float(x) for x in stiffness_entries(ship))
        self.M0 = tuple(float(x) for x in mass_entries(ship, 0.0, 0.0))
        self.C0 = tuple(float(x) for x in damping_entries(ship, 0.0, 0.0, 0.0))
        self.geared = [ld.gear is not None for ld in loads]
        self.slot: dict[int, int] = {}
        for i, ld in enumerate(loads):
            if ld.gear is not None:
                self.slot[i] = 4 + 4 * len(self.slot)
        self.size = 4 + 4 * len(self.slot)
        self.tol: dict[int, list[float]] = {}

    def stretch(self, modes: tuple[int, ...], ta: float, tb: float | None = None) -> _Stretch:
        """The stretch from ``ta`` to ``tb`` [s] (no ``tb``: the instant ``ta``, on the branch
        the loads follow from ``ta`` on)."""
        t_ref = ta if tb is None or tb <= ta else 0.5 * (ta + tb)
        branch = []
        for ld, mode in zip(self.loads, modes, strict=True):
            if mode in (DECK, AIR):
                branch.append((t_ref, *(float(x) for x in kinematics(ld, t_ref))))
            else:
                branch.append(None)
        return _Stretch(tuple(modes), tuple(branch), ta)

    def derive(self, t, Y, st: _Stretch) -> dict:
        """The accelerations, forces and state derivatives at the time(s) ``t`` [s] for the
        state(s) ``Y`` (a float and a vector, or arrays of times and states ``(size, n)``).

        Hull: ``M q'' = F - Cd q' - K q`` with, per mass riding on the deck (a rigid mass
        ``m``, the unsprung mass ``mu`` of a geared load on the deck), ``M += m_r [[1, Lt],
        [Lt, Lt^2]]``, ``Cd += [[0, -2 m_r u'], [0, -2 m_r u' Lt]]``, ``F += (m_r g0 + P)
        [1, Lt]`` (``P`` the gear force; a force load adds ``m g0 [1, Lt]`` alone), and per
        driven load on the deck or in the air the push ``[0, m h u'']``."""
        g0, Lg = self.ship.g0, self.ship.Lg
        z, th, zd, thd = Y[0], Y[1], Y[2], Y[3]
        m11, m12, m21, m22 = self.M0
        c11, c12, c21, c22 = self.C0
        f1 = f2 = 0.0
        kin, gear_p = {}, {}
        for i, ld in enumerate(self.loads):
            mode = st.modes[i]
            if mode not in (DECK, AIR):
                continue
            t_ref, u0, v0, acc = st.branch[i]
            tau = t - t_ref
            u, ud = u0 + (v0 + 0.5 * acc * tau) * tau, v0 + acc * tau
            lt = Lg - u
            kin[i] = (lt, ud, acc)
            if ld.driven:
                f2 = f2 + ld.m * ld.h * acc
            if mode != DECK:
                continue
            if ld.model == "force":
                f1, f2 = f1 + ld.m * g0, f2 + ld.m * g0 * lt
                continue
            p = 0.0
            m_r = ld.m
            if self.geared[i]:
                gear, j = ld.gear, self.slot[i]
                y, yd = z + lt * th, zd + lt * thd - ud * th
                p = gear.k * Y[j] + gear.c * Y[j + 1]  # on the deck h = s
                gear_p[i] = (y, yd, p)
                m_r = gear.m_unsprung
            m12, m21, m22 = m12 + m_r * lt, m21 + m_r * lt, m22 + m_r * lt * lt
            m11 = m11 + m_r
            c12, c22 = c12 - 2 * m_r * ud, c22 - 2 * m_r * ud * lt
            f1, f2 = f1 + m_r * g0 + p, f2 + (m_r * g0 + p) * lt
        k11, k12, k21, k22 = self.K
        r1 = f1 - c11 * zd - c12 * thd - k11 * z - k12 * th
        r2 = f2 - c21 * zd - c22 * thd - k21 * z - k22 * th
        det = m11 * m22 - m12 * m21
        zdd, thdd = (m22 * r1 - m12 * r2) / det, (m11 * r2 - m21 * r1) / det
        dY = [zd, thd, zdd, thdd] + [0.0 * z] * (self.size - 4)
        n = self.n
        out = dict(qdd=(zdd, thdd), M=(m11, m12, m21, m22), dY=dY, kin=kin)
        out.update(P=[0.0] * n, N=[0.0] * n, s=[math.nan] * n, sd=[math.nan] * n)
        out.update(w=[math.nan] * n, wd=[math.nan] * n, gap=[math.nan] * n, a_n=[math.nan] * n)
        for i, ld in enumerate(self.loads):
            if i not in kin:
                continue
            lt, ud, acc = kin[i]
            a_n = zdd + lt * thdd - 2 * ud * thd
            out["a_n"][i] = a_n
            if not self.geared[i]:
                if st.modes[i] == DECK:
                    p = ld.m * g0 + 0.0 * z if ld.model == "force" else ld.m * (g0 - a_n)
                    out["P"][i] = out["N"][i] = p
                continue
            y, yd = z + lt * th, zd + lt * thd - kin[i][1] * th
            self._gear_terms(i, ld, Y, out, (y, yd), gear_p.get(i), th, acc, a_n, t, st.t0)
        return out

    def _gear_terms(self, i, ld, Y, out, deck_point, deck, th, acc, a_n, t, t0) -> None:
        """Geared load ``i``: its sprung mass's equation, gear force, compression, contact
        force on the deck or gap in the air (docs/model.md, "Sprung loads").

        Its slots hold ``h = w - y``, the sprung mass's height below the unloaded gear over
        the deck point under the load, and ``h'`` (``w' - y'``), then in the air the
        compression ``s`` and ``s'``: relative coordinates, which keep their precision where
        the sprung mass and the deck travel together (``w = y + h``). A massless wheel under
        a damped gear relaxes in closed form from the stretch's start (its slot holds
        ``s(t0)``): exact, where an explicit integrator would meet a stiff decay."""
        g0, gear, j, dY = self.ship.g0, ld.gear, self.slot[i], out["dY"]
        ms, mu, g_eff = ld.m - gear.m_unsprung, gear.m_unsprung, (1 - gear.lift) * self.ship.g0
        y, yd = deck_point
        h, hd = Y[j], Y[j + 1]
        out["w"][i], out["wd"][i], dY[j] = y + h, yd + hd, hd
        if deck is not None:  # on the deck the wheel is the deck: s = h
            p = deck[2]
            out["s"][i], out["sd"][i], out["P"][i] = h, hd, p
            out["N"][i] = p + mu * (g0 - a_n)
            dY[j + 1] = g_eff - p / ms - a_n  # = w'' - y'', w'' with its u'' theta term
            return
        s, sd = Y[j + 2], Y[j + 3]
        y_dd = a_n - acc * th  # the deck path point's vertical acceleration
        if mu > 0:  # two masses on the linear gear: s'' = w'' - r''
            p = gear.k * s + gear.c * sd
            dY[j + 2], dY[j + 3] = sd, -gear.lift * g0 - p * (1 / ms + 1 / mu)
        elif gear.c > 0:  # a massless wheel, k s + c s' = 0: s = s(t0) exp(-k (t - t0) / c)
            s = s * np.exp(-gear.k / gear.c * (t - t0))
            p, sd = 0.0, -gear.k / gear.c * s
        else:  # massless and undamped: the gear keeps its unloaded length
            p, s, sd = 0.0, 0.0 * h, 0.0 * h
        dY[j + 1] = g_eff - p / ms - y_dd
        out["P"][i] = p + 0.0 * h
        out["s"][i], out["sd"][i], out["gap"][i] = s, sd, s - h

    def contact(self, i: int, d: dict, mode: int):
        """The function whose fall through zero is load ``i``'s next event: its contact force
        on the deck [lbf], the gap between deck and wheel in the air [ft], each plus its
        tolerance ``self.tol`` (``rtol`` times its scale), so that a contact held at zero
        (a weightless load set down without a sink rate) does not chatter on rounding."""
        return (d["gap"][i] if mode == AIR else d["N"][i]) + self.tol[mode][i]

    def scales(self, rtol: float) -> Array:
        """``atol`` of each state component, ``rtol`` times its scale; sets ``self.tol``, per
        mode and load the value below which a contact function counts as zero (``rtol`` times
        the load's weight on the deck, times the length scale in the air)."""
        ship, loads = self.ship, self.loads
        f = sum(ld.m * ship.g0 * np.array([1.0, ship.Lg - ld.x0]) for ld in loads)
        K = np.array(self.K).reshape(2, 2)
        q = np.abs(np.linalg.solve(K, f))
        zs, ts = max(q[0], 1e-300), max(q[1], q[0] / ship.L, 1e-300)
        rates = [float(natural_frequencies(ship)[1])]
        lengths = [zs + ship.L * ts]
        for ld in loads:
            if ld.gear is not None:
                ms = ld.m - ld.gear.m_unsprung
                wg = math.sqrt(ld.gear.k / ms)
                rates.append(wg)
                vs = ld.touchdown.sink_rate if ld.touchdown is not None else 0.0
                lengths += [ms * ship.g0 / ld.gear.k, vs / wg]
        w_fast, ls = max(rates), max(lengths)
        atol = np.empty(self.size)
        atol[:4] = np.array([zs, ts, zs * w_fast, ts * w_fast])
        atol[4:] = np.tile([ls, ls * w_fast], 2 * len(self.slot))
        self.tol = {DECK: [rtol * ld.m * ship.g0 for ld in loads], AIR: [rtol * ls] * self.n}
        return rtol * atol


def _events_for(sysm: _System, modes) -> list[int]:
    """The loads whose contact can end (or start again) in these modes."""
    return [
        i
        for i, ld in enumerate(sysm.loads)
        if (modes[i] == DECK and ld.model == "mass") or modes[i] == AIR
    ]


def _impact(sysm: _System, t: float, y: Array, modes, i: int, v_rel: float, landing=()):
    """The wheel of load ``i`` meets the deck at the relative speed ``v_rel`` [ft/s] (down):
    a plastic impact of its unsprung mass ``mu`` on the hull, whose matrix ``M`` holds the
    masses already riding on the deck. Impulse ``J = v_rel / (1/mu + b^T M^-1 b)`` [lbf s],
    ``b = [1, Lt]``; the hull's ``q'`` jumps by ``M^-1 b J``. Every sprung mass keeps its own
    speed ``w'``, so the ``h' = w' - y'`` of each geared load on the deck, in the air or
    ``landing`` at this instant drops by its deck point's jump ``dz' + Lt dtheta'``. Returns
    the state and ``J``."""
    mu = sysm.loads[i].gear.m_unsprung
    if mu == 0 or v_rel == 0:
        return y, 0.0
    d = sysm.derive(t, y, sysm.stretch(modes, t))
    lt = sysm.ship.Lg - float(kinematics(sysm.loads[i], t)[0])
    b = np.array([1.0, lt])
    mb = np.linalg.solve(np.array(d["M"], float).reshape(2, 2), b)
    J = v_rel / (1.0 / mu + b @ mb)
    y = y.copy()
    y[2:4] += mb * J
    for k, j in sysm.slot.items():
        if modes[k] in (DECK, AIR) or k in landing or k == i:
            lt_k = sysm.ship.Lg - float(kinematics(sysm.loads[k], t)[0])
            y[j + 1] -= (mb[0] + lt_k * mb[1]) * J
    return y, float(J)


def _deck_point(sysm: _System, t: float, y: Array, i: int) -> tuple[float, float]:
    """The deck's displacement ``y = z + Lt theta`` [ft] under load ``i`` and its rate along
    the path ``y' = z' + Lt theta' - u' theta`` [ft/s]."""
    u, ud, _ = kinematics(sysm.loads[i], t)
    lt = sysm.ship.Lg - float(u)
    return y[0] + lt * y[1], y[2] + lt * y[3] - float(ud) * y[1]


def _touch_down(sysm, t, y, modes, events):
    """Every load that touches down at ``t``: a geared one with its gear unloaded and its
    sprung mass sinking at its ``sink_rate`` relative to the deck as it was before the
    instant (``h = 0``, ``h' = Vs``), then the wheels' impacts one after the other (the
    plastic impacts of one instant give the same state in any order)."""
    now = [
        i for i, ld in enumerate(sysm.loads) if modes[i] == PENDING and ld.touchdown.t == t
    ]
    y = y.copy()
    for i in now:
        j = sysm.slot.get(i)
        if j is not None:
            y[j : j + 4] = 0.0, sysm.loads[i].touchdown.sink_rate, 0.0, 0.0
    for i in now:
        y, modes = _land(sysm, t, y, modes, i, "touchdown", events, now)
    return y, modes


def _land(sysm, t, y, modes, i, kind, events, landing=()):
    """Load ``i``'s wheel meets the deck (a touch-down or a re-contact): mode deck. Its wheel
    approaches at ``h'`` (touch-down: the gear unloaded, the wheel with the sprung mass) or
    ``h' - s'`` (re-contact); a massless wheel takes the deck's speed without an impulse."""
    j = sysm.slot.get(i)
    new = list(modes)
    new[i] = DECK
    if j is None:  # a rigid load arriving at the deck's speed
        events.append(SprungEvent(t, i, kind))
        return y, tuple(new)
    v_rel = y[j + 1] if kind == "touchdown" else y[j + 1] - y[j + 3]
    y, J = _impact(sysm, t, y, modes, i, v_rel, landing)
    y = y.copy()
    y[j + 2 : j + 4] = 0.0
    events.append(SprungEvent(t, i, kind, sink_rate=float(y[j + 1]), impulse=J))
    return y, tuple(new)


def _leave(sysm, t, y, modes, i, events):
    """Load ``i``'s contact force fell through zero: a geared load flies, a rigid one is gone."""
    new = list(modes)
    j = sysm.slot.get(i)
    if j is None:
        new[i] = GONE
        events.append(SprungEvent(t, i, "separation"))
        return y, tuple(new)
    y = y.copy()
    y[j + 2], y[j + 3] = y[j], y[j + 1]  # s = h, s' = h' as the wheel leaves
    if sysm.loads[i].gear.m_unsprung == 0 and sysm.loads[i].gear.c == 0:
        y[j + 2 : j + 4] = 0.0
    new[i] = AIR
    events.append(SprungEvent(t, i, "liftoff"))
    return y, tuple(new)


def _first_event(sysm, sol, st, watch, fired):
    """The first fall through zero of a watched function on ``sol`` missed by the events (a
    dip inside a step): ``(t, i)`` or None. ``fired``: the segment ended at a terminal event.
    A function that starts the stretch at zero (the gap at a lift-off, the contact force of
    an unloaded touch-down) rises from it: its first sample is left out of the search."""
    ts_all = step_samples(sol.t, 8)
    if fired:
        ts_all = ts_all[:-1]
    if ts_all.size < 3:
        return None
    vals = sysm.derive(ts_all, sol.sol(ts_all), st)
    found = []
    for i in watch:
        p, ts = np.asarray(sysm.contact(i, vals, st.modes[i])), ts_all
        if p[0] <= 2 * sysm.tol[st.modes[i]][i]:
            p, ts = p[1:], ts[1:]

        def fun(tt, i=i):
            return float(sysm.contact(i, sysm.derive(tt, sol.sol(tt), st), st.modes[i]))

        t_dip = first_loss_of_contact(fun, ts, p, open_end=not fired)
        if t_dip is not None:
            found.append((t_dip, i))
    return min(found) if found else None


def solve_reference_sprung(
    ship: ShipParameters,
    loads: list[DeckLoad],
    *,
    t_end: float | None = None,
    rtol: float = 1e-11,
    free_periods: float = 3.0,
    samples: int = 2001,
    times: ArrayLike | None = None,
    max_events: int = 1000,
) -> SprungResult:
    """One case of rigid and sprung loads with ``solve_ivp`` (DOP853): the reference of the
    sprung-load model (docs/model.md, "Sprung loads").

    Integrates the hull, ``M(t) q'' + Cd(t) q' + K q = F(t)`` with the rigid loads' terms of
    the several-loads model (docs/model.md), the unsprung masses as moving masses and each
    gear force ``P = k s + c s'`` at its lever arm, and each geared load's sprung mass,
    ``ms w'' = (1 - lift) ms g0 - P - ms u'' theta`` on the deck (``u'' theta``: the vertical
    part of the along-deck force) and ``ms w'' = (1 - lift) ms g0 - P`` in the air, from the
    static equilibrium of :func:`static_state`, through every touch-down, lift-off,
    re-contact, loss of contact and departure. ``atol`` is ``rtol`` times each component's
    scale. The run ends at ``t_end`` [s], by default ``free_periods`` periods of the bare
    hull's slowest mode after the last kinematic instant (touch-downs included). Series are
    sampled at ``times`` [s] if given, else at ``samples`` points from 0 to ``t_end``.

    Raises
    ------
    ParameterError
        a load that does not start (or touch down) on the deck
    RuntimeError
        ``solve_ivp`` failed, or more than ``max_events`` events (bounces without end)
    """
    for ld in loads:
        ld.check_on(ship)
    sysm = _System(ship, loads)
    atol = sysm.scales(rtol)
    inst = [
        tuple(float(x) for x in kinematic_instants(ld.x0, ld.v0, ld.a, ld.motion_start, ship.L))
        for ld in loads
    ]
    if t_end is None:
        last = max([t for tri in inst for t in tri if math.isfinite(t)] + [0.0])
        t_end = last + float(free_duration(ship, free_periods))
    q0, ww = static_state(ship, loads)
    y = np.zeros(sysm.size)
    y[:2] = q0
    for i, j in sysm.slot.items():
        if loads[i].touchdown is None:
            lt = ship.Lg - loads[i].x0
            y[j : j + 2] = ww[i, 0] - (q0[0] + lt * q0[1]), 0.0  # h = s_st, h' = w' - y' = 0
    modes = tuple(PENDING if ld.touchdown is not None else DECK for ld in loads)
    marks = sorted({0.0, t_end} | {x for tri in inst for x in tri if 0 < x < t_end})
    events: list[SprungEvent] = []
    pieces: list[Piece] = []

    def at_mark(tm, y, modes):
        y, modes = _touch_down(sysm, tm, y, modes, events)
        for i in range(len(loads)):
            if modes[i] in (DECK, AIR) and inst[i][2] == tm:
                modes = tuple(GONE if k == i else m for k, m in enumerate(modes))
                events.append(SprungEvent(tm, i, "departure"))
        return y, modes

    t = 0.0
    y, modes = at_mark(0.0, y, modes)
    for tb in marks[1:]:
        while t < tb:
            if len(events) > max_events:
                raise RuntimeError(f"more than max_events={max_events} events by t = {t} s")
            st = sysm.stretch(modes, t, tb)
            watch = _events_for(sysm, modes)
            d0 = sysm.derive(t, y, st)
            now = [i for i in watch if sysm.contact(i, d0, modes[i]) < 0]
            if now:  # a contact that cannot hold at all (a jump at a kinematic instant)
                y, modes = _switch(sysm, t, y, modes, now[0], events)
                continue
            sol = _integrate(sysm, st, watch, t, tb, y, rtol, atol)
            hit = [(sol.t_events[k][0], i) for k, i in enumerate(watch) if sol.t_events[k].size]
            dip = _first_event(sysm, sol, st, watch, bool(hit)) if watch else None
            if dip is not None and (not hit or dip[0] < min(hit)[0]):
                hit = [dip]
            if hit:
                te, i = min(hit)
                pieces.append(Piece(t, float(te), sol.sol, st))
                y, t = _advance(sysm, st, sol.sol(te), float(te)), float(te)
                y, modes = _switch(sysm, t, y, modes, i, events)
            else:
                pieces.append(Piece(t, tb, sol.sol, st))
                y, t = _advance(sysm, st, sol.y[:, -1], tb), tb
        y, modes = at_mark(tb, y, modes)
    ts = np.linspace(0.0, t_end, samples) if times is None else np.asarray(times, float)
    res = _result(sysm, pieces, ts, q0, events, t_end)
    res.metrics = _metrics(sysm, pieces, events)
    return res


def _advance(sysm: _System, st: _Stretch, y: Array, t: float) -> Array:
    """The state at the end ``t`` of a stretch with the closed-form relaxations (a massless
    wheel under a damped gear in the air) carried to ``t``."""
    y = y.copy()
    for i, j in sysm.slot.items():
        gear = sysm.loads[i].gear
        if st.modes[i] == AIR and gear.m_unsprung == 0 and gear.c > 0:
            y[j + 2] *= math.exp(-gear.k / gear.c * (t - st.t0))
    return y


def _integrate(sysm, st, watch, t0, t1, y0, rtol, atol):
    """``solve_ivp`` (DOP853, dense output) over one stretch, a terminal event per watched
    load (its contact function falling through zero)."""
    evs = []
    for i in watch:

        def ev(tt, yy, i=i):
            return float(sysm.contact(i, sysm.derive(tt, yy, st), st.modes[i]))

        ev.terminal, ev.direction = True, -1
        evs.append(ev)

    def rhs(tt, yy):
        return sysm.derive(tt, yy, st)["dY"]

    sol = solve_ivp(
        rhs, (t0, t1), y0, method="DOP853", rtol=rtol, atol=atol, dense_output=True,
        events=evs or None,
    )  # fmt: skip
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    return sol


def _switch(sysm, t, y, modes, i, events):
    """The transition of load ``i`` whose watched function fell through zero at ``t``."""
    if modes[i] == AIR:
        return _land(sysm, t, y, modes, i, "recontact", events)
    return _leave(sysm, t, y, modes, i, events)


def _sample(sysm: _System, pieces: list[Piece], ts: Array, before: bool = False) -> dict:
    """The state and the derived quantities at the times ``ts`` from the pieces; a time on a
    boundary takes the later piece (the earlier with ``before``)."""
    out: dict[str, Array] = {}
    starts = np.array([p.t0 for p in pieces])
    if before:
        ends = np.array([p.t1 for p in pieces])
        which = np.clip(np.searchsorted(ends, ts, side="left"), 0, len(pieces) - 1)
    else:
        which = np.clip(np.searchsorted(starts, ts, side="right") - 1, 0, len(pieces) - 1)
    for k in np.unique(which):
        p = pieces[k]
        sel = which == k
        tk = ts[sel]
        Y = p.sol(np.clip(tk, p.t0, p.t1))
        d = sysm.derive(tk, Y, p.stretch)
        d = dict(d, y=Y, mode=np.repeat(np.array(p.stretch.modes)[:, None], tk.size, axis=1))
        for key, v in d.items():
            if key in ("M", "kin"):
                continue
            if isinstance(v, list | tuple):
                v = np.array([np.broadcast_to(x, tk.shape) for x in v])
            if key not in out:
                out[key] = np.full(v.shape[:-1] + ts.shape, np.nan)
            out[key][..., sel] = v
    return out


def _result(sysm, pieces, ts, q0, events, t_end) -> SprungResult:
    d = _sample(sysm, pieces, ts)
    Y = d["y"]
    return SprungResult(
        t=ts, z=Y[0], theta=Y[1], zdot=Y[2], thetadot=Y[3], w=d["w"], s=d["s"], P=d["P"],
        N=d["N"], mode=d["mode"].astype(np.int8), z_st=float(q0[0]), theta_st=float(q0[1]),
        events=events, pieces=pieces, t_end=float(t_end), _system=sysm,
    )  # fmt: skip


def _piece_max(fun, p: Piece) -> tuple[float, float]:
    """The largest value of ``fun`` on a piece, refined between the steps' samples."""
    ts = np.clip(step_samples(p.sol.ts, 8), p.t0, p.t1)
    return _refine_max(fun, ts, fun(ts))


def _metrics(sysm: _System, pieces, events) -> dict[str, Array]:
    """Per load: peak gear force and its time, peak compression, bounces, airborne time; per
    case: the peaks of heave and pitch over the run (docs/model.md, "Sprung loads")."""
    n = sysm.n
    met = {k: np.full(n, np.nan) for k in ("gear_force_max", "t_gear_force_max")}
    met["compression_max"] = np.full(n, np.nan)
    met["bounces"] = np.zeros(n, int)
    met["airborne_time"] = np.where(sysm.geared, 0.0, np.nan)
    hull = {"z_max": [-np.inf, 0, 1.0], "theta_max": [-np.inf, 1, 1.0]}
    hull["theta_min"] = [-np.inf, 1, -1.0]
    for p in pieces:
        if p.t1 <= p.t0:
            continue

        def quantity(key, i, p=p):
            def f(tt):
                v = sysm.derive(tt, p.sol(tt), p.stretch)[key][i]
                return float(v) if np.ndim(tt) == 0 else np.broadcast_to(v, np.shape(tt))

            return f

        for h in hull.values():

            def f(tt, comp=h[1], sign=h[2], p=p):
                return sign * p.sol(tt)[comp]

            h[0] = max(h[0], _piece_max(f, p)[0])
        for i in range(n):
            mode = p.stretch.modes[i]
            if not sysm.geared[i] or mode not in (DECK, AIR):
                continue
            if mode == AIR:
                met["airborne_time"][i] += p.t1 - p.t0
            if mode == DECK or sysm.loads[i].gear.m_unsprung > 0:
                v, tv = _piece_max(quantity("P", i), p)
                if not v <= met["gear_force_max"][i] * (1 + 1e-9):  # the first of equal peaks
                    met["gear_force_max"][i], met["t_gear_force_max"][i] = v, tv
            v, _ = _piece_max(quantity("s", i), p)
            met["compression_max"][i] = np.nanmax([met["compression_max"][i], v])
    for i in range(n):
        met["bounces"][i] = sum(e.kind == "liftoff" and e.load == i for e in events)
    for name, (best, _, sign) in hull.items():
        met[name] = np.array(sign * best)
    return met
