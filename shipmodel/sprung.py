"""Sprung loads in the production solver (docs/model.md, "Sprung loads"): a state block of the
one driver (:mod:`shipmodel.solver.blocks`) for the loads with a landing gear or a touch-down.

Each such load has a slot of four states ``x = [w, w', r, v]``: the sprung mass's vertical
displacement ``w`` [ft] (down, from "deck level + unloaded gear") and its rate, the wheel's
position ``r`` [ft] in the air and, with an unsprung mass ``mu > 0``, the wheel's speed ``v``
[ft/s] (the slot's unused states are decoupled, ``x' = -x``, and stay zero). The load's own
row in :class:`shipmodel.cases.LoadCases` carries the unsprung mass ``mu`` (it moves with the
deck: the paper's moving-mass terms, its contact force ``mu (g0 - a_n)``), so the block adds,
with ``Lt = Lg - u``, the compression ``s = w - z - Lt theta``, ``s' = w' - z' - Lt theta' +
u' theta`` and the gear force ``P = k s + c s'``, on the deck::

    hull:   + P [1, Lt] on the right (dK, dCd, Cx), + ms h u'' on the pitch row if driven
    sprung: ms w'' = (1 - lift) ms g0 - P - ms u'' theta
    wheel:  its contact force N = P + mu (g0 - a_n) (the driver's loss of contact: lift-off)

and in the air (no deck terms; the push's reaction ``m h u''`` stays on the hull)::

    ms w'' = (1 - lift) ms g0 - Pa,   mu r'' = mu g0 + Pa,   Pa = k (w - r) + c (w' - r')

(``mu = 0``: ``Pa = 0``, the wheel relaxes, ``r' = w' + (k / c)(w - r)``, or ``r = w`` without
damper). The events: the touch-down at its instant (a mark; ``w = y``, ``w' = y' + Vs``), the
lift-off where ``N`` falls through zero (the driver's loss of contact; the block turns it into
flight), the re-contact where the gap ``y - r`` falls through zero (:meth:`SprungBlock.events`;
the deck takes the wheel back, an unsprung mass in a plastic impact), the departure over the
bow or the stern (gone). The status codes beside the driver's ``ON_DECK`` and ``LEFT``:
:data:`PENDING`, :data:`AIR`, :data:`RECONTACT`, :data:`GONE`.
"""

from __future__ import annotations

import copy
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from .loads import DeckLoad, kinematic_instants
from .solver.arith import solve2
from .solver.blocks import StateBlock, Terms
from .solver.equations import LEFT, ON_DECK, kinematics, mode_at, sums

__all__ = [
    "AIR", "GONE", "PENDING", "RECONTACT", "SLOT_QUANTITIES", "SPRUNG_LOAD_METRICS",
    "SPRUNG_LOAD_SERIES", "SprungBlock", "with_sprung"
]  # fmt: skip

Array = NDArray[np.float64]

#: Status codes of a sprung load besides ``ON_DECK`` (0) and ``LEFT`` (1): not landed yet, in
#: the air, at a re-contact (the event's code, turned into ``ON_DECK`` by the transition), gone
#: over the bow or the stern.
PENDING, AIR, RECONTACT, GONE = 2, 3, 4, 5
#: The per-slot quantities (``{name}_{j}`` for slot ``j``): ``w`` [ft], ``compression`` [ft],
#: ``gear_force`` [lbf].
SLOT_QUANTITIES = ("w", "compression", "gear_force")
#: The per-load metrics of a sprung load (``load_metrics``; NaN for a rigid load): peak gear
#: force [lbf], its time [s], peak compression [ft], lift-offs [-], time in the air [s].
SPRUNG_LOAD_METRICS = (
    "gear_force_max", "t_gear_force_max", "compression_max", "bounces", "airborne_time"
)  # fmt: skip
#: Its per-load series (``load_series``; NaN for a rigid load): the sprung mass's
#: displacement [ft], the compression [ft], the gear force [lbf]; the wheel's contact force is
#: the load's ``P``.
SPRUNG_LOAD_SERIES = SLOT_QUANTITIES
_W, _WD, _R, _V = range(4)
_RECONTACT_OFFSET = 1e-10  # the gap's event at -1e-10 of the static compression: no re-root


def sprung_arrays(cases: list[list[DeckLoad]], shape: tuple[int, int]) -> list[Array]:
    """The gear's ``k, c, m_unsprung, lift`` and the touch-down's ``t, sink_rate`` of every
    load ``(N, n_loads)`` (NaN where a load has none)."""
    out = [np.full(shape, np.nan) for _ in range(6)]
    for i, loads in enumerate(cases):
        for j, ld in enumerate(loads):
            if ld.gear is not None:
                for x, v in zip(out[:4], (ld.gear.k, ld.gear.c, ld.gear.m_unsprung, ld.gear.lift),
                                strict=True):  # fmt: skip
                    x[i, j] = v
            if ld.touchdown is not None:
                out[4][i, j], out[5][i, j] = ld.touchdown.t, ld.touchdown.sink_rate
    return out


def with_sprung(lc, k, c, m_unsprung, lift, t, sink_rate):
    """The cases ``lc`` (their loads' rows as rigid ones) with their sprung loads
    (:meth:`SprungBlock.from_arrays`'s arrays): a gear's row carries its unsprung mass, a
    touch-down's motion starts at its instant, and the block joins the cases' blocks; ``lc``
    itself when no load is sprung."""
    block = SprungBlock.from_arrays(lc, k, c, m_unsprung, lift, t, sink_rate)
    if block is None:
        return lc
    geared = np.isfinite(np.asarray(k, float)) & lc.present
    landing = (np.isfinite(t) | np.isfinite(sink_rate)) & lc.present
    mu = np.where(np.isfinite(m_unsprung), m_unsprung, 0.0)
    t_td = np.where(np.isfinite(t), t, 0.0)
    return replace(
        lc,
        m=np.where(geared, mu, lc.m),
        t_start=np.where(landing, t_td, lc.t_start),
        blocks=(*lc.blocks, block),
    )


def _pick(a: Array, load: NDArray[np.int64]) -> Array:
    """``a[..., r, load[r]]`` of a per-load array ``(..., R, n_loads)``."""
    idx = np.broadcast_to(np.maximum(load, 0)[:, None], a.shape[-2:-1] + (1,))
    idx = np.broadcast_to(idx, a.shape[:-1] + (1,))
    return np.take_along_axis(a, idx, axis=-1)[..., 0]


class SprungBlock(StateBlock):
    """The sprung loads of N cases: ``G`` slots per case (a load with a gear or a touch-down;
    cases with fewer padded with ``load = -1``), each with the per-case arrays ``(N, G)``:
    ``load`` (its row), ``geared``, ``k`` [lbf/ft], ``c`` [lbf s/ft], ``mu``, ``ms`` [slug],
    ``lift`` [-], ``t_td`` [s] (inf: standing from ``t = 0``), ``vs`` [ft/s], ``leave`` [s]
    (its kinematic departure), ``h`` [ft], ``driven``.

    Build it with :meth:`from_cases` (:meth:`shipmodel.cases.LoadCases.from_cases` does when
    a load has a gear or a touch-down)."""

    #: eq. (16)'s ``h theta theta''`` term is not derived for a sprung load: the solver refuses
    takes_theta_term = False
    _FIELDS = ("load", "geared", "k", "c", "mu", "ms", "lift", "t_td", "vs", "leave", "h",
               "driven")  # fmt: skip

    def __init__(self, **arrays) -> None:
        for name in self._FIELDS:
            setattr(self, name, np.asarray(arrays[name]))
        self.G = int(self.load.shape[1])
        self.size = 4 * self.G
        self.quantity_names = tuple(f"{q}_{j}" for j in range(self.G) for q in SLOT_QUANTITIES)

    @classmethod
    def from_arrays(cls, lc, k, c, m_unsprung, lift, t, sink_rate) -> SprungBlock | None:
        """The block of the cases ``lc`` (their rows as rigid loads: ``m`` the whole mass,
        ``t_start`` the load's own) from per-load arrays ``(N, n_loads)``: a gear's ``k``
        [lbf/ft], ``c`` [lbf s/ft], ``m_unsprung`` [slug], ``lift`` [-] (``k`` NaN: no gear;
        the others NaN: 0) and a touch-down's ``t`` [s], ``sink_rate`` [ft/s] (both NaN:
        none; one NaN: 0); None when no load is sprung."""
        k = np.asarray(k, float)
        geared = np.isfinite(k) & lc.present
        landing = (np.isfinite(t) | np.isfinite(sink_rate)) & lc.present
        sprung = geared | landing
        G = int(sprung.sum(axis=1).max(initial=0))
        if G == 0:
            return None
        n = len(lc)
        # slot j of a case: its j-th sprung load, in load order
        rank = np.cumsum(sprung, axis=1) - 1
        a = {f: np.zeros((n, G)) for f in cls._FIELDS}
        a["load"] = np.full((n, G), -1, np.int64)
        a["geared"], a["driven"] = np.zeros((n, G), bool), np.zeros((n, G), bool)
        a["t_td"], a["leave"] = np.full((n, G), np.inf), np.full((n, G), np.inf)
        zero = {name: np.where(np.isfinite(v), v, 0.0)
                for name, v in (("c", c), ("mu", m_unsprung), ("lift", lift), ("t", t),
                                ("vs", sink_rate))}  # fmt: skip
        starts = np.where(landing, zero["t"], lc.t_start)
        leave = kinematic_instants(lc.x0, lc.v0, lc.acc, starts, lc.L[:, None])[2]
        rows, loads = np.nonzero(sprung)
        slot = rank[rows, loads]
        a["load"][rows, slot] = loads
        a["geared"][rows, slot] = geared[rows, loads]
        a["driven"][rows, slot] = lc.driven[rows, loads]
        a["h"][rows, slot] = lc.h[rows, loads]
        g = geared[rows, loads]
        a["k"][rows, slot] = np.where(g, k[rows, loads], 0.0)
        a["c"][rows, slot] = np.where(g, zero["c"][rows, loads], 0.0)
        a["lift"][rows, slot] = np.where(g, zero["lift"][rows, loads], 0.0)
        a["mu"][rows, slot] = np.where(g, zero["mu"][rows, loads], 0.0)
        a["ms"][rows, slot] = lc.m[rows, loads] - a["mu"][rows, slot]
        td = landing[rows, loads]
        a["t_td"][rows, slot] = np.where(td, zero["t"][rows, loads], np.inf)
        a["vs"][rows, slot] = np.where(td, zero["vs"][rows, loads], 0.0)
        a["leave"][rows, slot] = leave[rows, loads]
        return cls(**a)

    @classmethod
    def from_cases(cls, lc, cases: list[list[DeckLoad]]) -> SprungBlock | None:
        """The block of the cases' sprung loads (None when there is none): ``lc`` their rows
        as rigid loads."""
        return cls.from_arrays(lc, *sprung_arrays(cases, lc.m.shape))

    # ---- per-case views -------------------------------------------------------------------
    def take(self, idx):
        out = copy.copy(self)
        for name in self._FIELDS:
            setattr(out, name, np.take(getattr(self, name), idx, axis=0))
        return out

    def _valid(self, j: int) -> NDArray[np.bool_]:
        return self.load[:, j] >= 0

    def _status(self, mode, j: int) -> NDArray[np.int8]:
        """The slot's status in ``mode`` (GONE where the mode holds none: the bare hull)."""
        if mode.status is None:
            return np.where(_pick(mode.on, self.load[:, j]), ON_DECK, GONE).astype(np.int8)
        return _pick(mode.status, self.load[:, j])

    def _kinds(self, mode, j: int):
        """Masks ``(N,)`` of the slot: a gear on the deck, a gear in the air."""
        ok = self._valid(j) & self.geared[:, j]
        deck = ok & _pick(mode.on, self.load[:, j])
        air = ok & (self._status(mode, j) == AIR)
        return deck, air

    # ---- the seam ------------------------------------------------------------------------
    def initial_status(self, lc) -> NDArray[np.int8]:
        """The loads' status at ``t = 0``: PENDING for those that touch down."""
        status = np.zeros(lc.m.shape, np.int8)
        for j in range(self.G):
            rows = np.nonzero(self._valid(j) & np.isfinite(self.t_td[:, j]))[0]
            status[rows, self.load[rows, j]] = PENDING
        return status

    def static_load(self, lc) -> Array:
        """A standing gear adds its sprung weight ``(1 - lift) ms g0`` at ``Lg - x0``; a load
        that touches down takes its row's weight back out."""
        f = np.zeros((2, len(lc)))
        for j in range(self.G):
            ok, li = self._valid(j), self.load[:, j]
            lt = lc.Lg - _pick(lc.x0, li)
            standing = ok & self.geared[:, j] & ~np.isfinite(self.t_td[:, j])
            pending = ok & np.isfinite(self.t_td[:, j])
            w = np.where(standing, (1.0 - self.lift[:, j]) * self.ms[:, j] * lc.g0, 0.0)
            w = w - np.where(pending, _pick(lc.m, li) * lc.g0, 0.0)
            f[0] += w
            f[1] += w * lt
        return f

    def scale_load(self, lc) -> Array:
        """The scales of a case with sprung loads: every load standing at its start with its
        whole weight (a landing aircraft as the rigid mass parked where it touches down)."""
        w = self.weights(lc, np.where(lc.present, lc.m * lc.g0[:, None], 0.0))
        w = np.where(lc.present, w, 0.0)
        return np.stack([w.sum(axis=1), (w * (lc.Lg[:, None] - lc.x0)).sum(axis=1)])

    def initial(self, lc, q0: Array) -> Array:
        """A standing gear compressed by ``(1 - lift) ms g0 / k`` under its deck point, moving
        with it (``w' = -u'(0) theta_st``); every other state 0."""
        x = np.zeros((self.size, len(lc)))
        for j in range(self.G):
            ok, li = self._valid(j), self.load[:, j]
            standing = ok & self.geared[:, j] & ~np.isfinite(self.t_td[:, j])
            lt = lc.Lg - _pick(lc.x0, li)
            ud0 = np.where(_pick(lc.t_start, li) == 0, _pick(lc.v0, li), 0.0)
            s_st = np.where(standing, (1.0 - self.lift[:, j]) * self.ms[:, j] * lc.g0, 0.0)
            s_st = s_st / np.where(self.k[:, j] > 0, self.k[:, j], 1.0)
            x[4 * j + _W] = np.where(standing, q0[0] + lt * q0[1] + s_st, 0.0)
            x[4 * j + _WD] = np.where(standing, -ud0 * q0[1], 0.0)
        return x

    def instants(self, lc):
        return np.where(np.isfinite(self.t_td) & (self.t_td > 0), self.t_td, np.inf)

    def terms(self, lc, mode, t0: Array) -> Terms:
        n, nx = len(t0), self.size
        u, u1, _ = kinematics(lc, mode, t0[:, None])
        p2all = np.where(mode.run, 0.5 * lc.acc, 0.0)
        Cx, Ax = np.zeros((3, 2, nx, n)), np.zeros((1, nx, nx, n))
        Xq, Xv = np.zeros((3, nx, 2, n)), np.zeros((3, nx, 2, n))
        fx, dF = np.zeros((1, nx, n)), np.zeros((1, 2, n))
        dK, dCd = np.zeros((5, 2, 2, n)), np.zeros((5, 2, 2, n))
        singular = np.zeros(n, bool)
        for j in range(self.G):
            li = self.load[:, j]
            deck, air = self._kinds(mode, j)
            k, c, mu, ms = self.k[:, j], self.c[:, j], self.mu[:, j], self.ms[:, j]
            ms_ = np.where(ms > 0, ms, 1.0)
            w, wd, r, v = (4 * j + i for i in range(4))
            # the kinematics as polynomials in s: u = u0 + p1 s + p2 s^2, Lt = Lg - u
            p1, p2 = _pick(u1, li), _pick(p2all, li)
            l0, l1, l2 = lc.Lg - _pick(u, li), -p1, -p2
            lt2 = (l0 * l0, 2 * l0 * l1, l1 * l1 + 2 * l0 * l2, 2 * l1 * l2, l2 * l2)
            ult = (p1 * l0, p1 * l1 + 2 * p2 * l0, p1 * l2 + 2 * p2 * l1, 2 * p2 * l2)
            on = np.where(deck, 1.0, 0.0)
            for p, x in enumerate((l0, l1, l2)):
                Cx[p, 1, w], Cx[p, 1, wd] = -on * k * x, -on * c * x
                Xq[p, wd, 1] += on * k * x / ms_
                Xv[p, wd, 1] = on * c * x / ms_
                dK[p, 0, 1] += on * k * x
                dK[p, 1, 0] += on * k * x
                dCd[p, 0, 1] += on * c * x
                dCd[p, 1, 0] += on * c * x
            Cx[0, 0, w], Cx[0, 0, wd] = -on * k, -on * c
            dK[0, 0, 0] += on * k
            dCd[0, 0, 0] += on * c
            for p, x in enumerate(lt2):
                dK[p, 1, 1] += on * k * x
                dCd[p, 1, 1] += on * c * x
            dK[0, 0, 1] -= on * c * p1  # c [1, Lt]^T [0, -u']
            dK[1, 0, 1] -= on * c * 2 * p2
            for p, x in enumerate(ult):
                dK[p, 1, 1] -= on * c * x
            # the sprung mass on the deck: w'' = (1 - lift) g0 - P / ms - u'' theta
            Xq[0, wd, 0] = on * k / ms_
            Xq[0, wd, 1] -= on * (c * p1 / ms_ + 2 * p2)
            Xq[1, wd, 1] -= on * c * 2 * p2 / ms_
            Xv[0, wd, 0] = on * c / ms_
            # the driven push's reaction: the sprung mass's on the deck, the whole in the air
            udd = 2.0 * p2
            m_push = np.where(deck, ms, 0.0) + np.where(air, ms + mu, 0.0)
            dF[0, 1] += np.where(self.driven[:, j], m_push * self.h[:, j] * udd, 0.0)
            # the states' own rows
            flying = deck | air
            Ax[0, w, wd] = np.where(flying, 1.0, 0.0)
            Ax[0, w, w] = np.where(flying, 0.0, -1.0)
            Ax[0, wd, wd] = np.where(deck, -c / ms_, np.where(air, 0.0, -1.0))
            Ax[0, wd, w] = np.where(deck, -k / ms_, 0.0)
            fx[0, wd] = np.where(flying, (1.0 - self.lift[:, j]) * lc.g0, 0.0)
            heavy, damped = air & (mu > 0), air & (mu == 0) & (c > 0)
            mu_ = np.where(mu > 0, mu, 1.0)
            c_ = np.where(c > 0, c, 1.0)
            # in the air with an unsprung mass: both masses on the gear
            Ax[0, wd, w] += np.where(heavy, -k / ms_, 0.0)
            Ax[0, wd, r] = np.where(heavy, k / ms_, 0.0)
            Ax[0, wd, wd] += np.where(heavy, -c / ms_, 0.0)
            Ax[0, wd, v] = np.where(heavy, c / ms_, 0.0)
            Ax[0, r, v] = np.where(heavy, 1.0, 0.0)
            Ax[0, v, w] = np.where(heavy, k / mu_, 0.0)
            Ax[0, v, r] = np.where(heavy, -k / mu_, 0.0)
            Ax[0, v, wd] = np.where(heavy, c / mu_, 0.0)
            Ax[0, v, v] = np.where(heavy, -c / mu_, -1.0)
            fx[0, v] = np.where(heavy, lc.g0, 0.0)
            # a massless wheel: it relaxes under the damper, or follows the sprung mass
            Ax[0, r, w] = np.where(damped, k / c_, 0.0)
            Ax[0, r, r] = np.where(damped, -k / c_, np.where(air, 0.0, -1.0))
            Ax[0, r, wd] = np.where(air & (mu == 0), 1.0, 0.0)
            singular |= air
        return Terms(Cx=Cx, Ax=Ax, Xq=Xq, Xv=Xv, fx=fx, dK=dK, dCd=dCd, dF=dF,
                     singular=singular)  # fmt: skip

    def rate(self, lc, mode, t: Array) -> Array:
        rho = np.ones(len(lc))
        for j in range(self.G):
            deck, air = self._kinds(mode, j)
            k, c, mu, ms = self.k[:, j], self.c[:, j], self.mu[:, j], self.ms[:, j]
            lt = lc.Lg - _pick(lc.x0, self.load[:, j])
            # the gear against the sprung mass and the hull's point under it (bounds)
            inv = 1.0 / np.where(ms > 0, ms, 1.0) + 1.0 / lc.a + lt * lt / lc.A
            inv_air = 1.0 / np.where(ms > 0, ms, 1.0) + 1.0 / np.where(mu > 0, mu, 1.0)
            # a damped oscillator's eigenvalues: |lambda| = wn when underdamped, the larger
            # root <= 2 zeta wn = c / m when overdamped
            on_deck = np.maximum(np.sqrt(k * inv), c * inv)
            flying = np.where(mu > 0, np.maximum(np.sqrt(k * inv_air), c * inv_air),
                              np.where(c > 0, k / np.where(c > 0, c, 1.0), 1.0))  # fmt: skip
            rho = np.maximum(rho, np.where(deck, on_deck, np.where(air, flying, 1.0)))
        return np.broadcast_to(rho, np.shape(t))

    def transition(self, lc, t: Array, status, y: Array):
        """Touch-down at its instant, lift-off (the driver's ``LEFT`` on a gear) into flight,
        re-contact back onto the deck (an unsprung mass's plastic impact), departure: gone.
        (The driver calls it on the whole batch's block with the running cases ``lc``: their
        own block is the one they hold.)"""
        self = next(b for b in lc.blocks if isinstance(b, SprungBlock))
        status, y = status.copy(), y.copy()
        leave = kinematic_instants(lc.x0, lc.v0, lc.acc, lc.t_start, lc.L[:, None])[2]
        leave = np.where(lc.present, leave, np.inf)
        for j in range(self.G):
            ok, li = self._valid(j), self.load[:, j]
            rows = np.arange(len(lc))
            st = status[rows, np.maximum(li, 0)]
            geared = ok & self.geared[:, j]
            landing = ok & (st == PENDING) & (t >= self.t_td[:, j])
            lifting = geared & (st == LEFT)
            back = geared & (st == RECONTACT)
            gone = geared & (t >= self.leave[:, j]) & (st != GONE)
            if not (landing | lifting | back | gone).any():
                continue
            w, wd, r, v = (self._offset(lc) + 4 * j + i for i in range(4))
            # the deck point under the load just after the instant (its kinematics from here)
            after = np.where(landing | back, ON_DECK, st).astype(np.int8)
            st_after = status.copy()
            st_after[rows, np.maximum(li, 0)] = after
            mode = mode_at(lc, t, leave, st_after)
            u, u1, _ = kinematics(lc, mode, t[:, None])
            lt, ud = lc.Lg - _pick(u, li), _pick(u1, li)
            yd = y[0] + lt * y[1]
            ydd = y[2] + lt * y[3] - ud * y[1]
            land_g = landing & self.geared[:, j]
            y[w] = np.where(land_g, yd, y[w])
            y[wd] = np.where(land_g, ydd + self.vs[:, j], y[wd])
            # the wheel at a lift-off: on the deck point, with its speed (massless without
            # damper: on the sprung mass, whose gear is unloaded there)
            follows = (self.mu[:, j] == 0) & (self.c[:, j] == 0)
            y[r] = np.where(lifting, np.where(follows, y[w], yd), y[r])
            y[v] = np.where(lifting & (self.mu[:, j] > 0), ydd, y[v])
            # an unsprung mass meeting the deck: a plastic impact, the hull's q' jumps
            wheel = np.where(land_g, ydd + self.vs[:, j], y[v])
            hit = (land_g | back) & (self.mu[:, j] > 0)
            if hit.any():
                self._impact(lc, hit, t, leave, status, y, lt, wheel - ydd, self.mu[:, j])
            y[r] = np.where(land_g | back, 0.0, y[r])
            y[v] = np.where(land_g | back, 0.0, y[v])
            new = np.where(landing | back, ON_DECK, np.where(lifting, AIR, st))
            new = np.where(gone, GONE, new)
            status[rows[ok], li[ok]] = new[ok]
        return status, y

    def _offset(self, lc) -> int:
        """The first row of the block's states in the state ``y = (q, q', x)``."""
        off = 4
        for b in lc.blocks:
            if isinstance(b, SprungBlock):
                return off
            off += b.size
        raise ValueError("the cases do not hold this block")

    def _impact(self, lc, hit, t, leave, status, y, lt, v_rel, mu) -> None:
        """``q' += M^-1 b J``, ``J = v_rel / (1/mu + b^T M^-1 b)``, ``b = [1, Lt]``, ``M`` the
        hull's with the masses riding on the deck (the wheel's own not among them)."""
        mode = mode_at(lc, t, leave, status)
        u, u1, u2 = kinematics(lc, mode, t[:, None])
        M, *_ = sums(lc, mode, u, u1, u2)
        mb = solve2(*M, np.ones_like(lt), lt)
        bmb = mb[0] + lt * mb[1]
        mu = np.where(mu > 0, mu, 1.0)
        J = np.where(hit, v_rel / (1.0 / mu + bmb), 0.0)
        y[2] += mb[0] * J
        y[3] += mb[1] * J

    # ---- what the block reports ------------------------------------------------------------
    def _deck_point(self, q: list, kin, li, order: int) -> list[Array]:
        """``y = z + Lt theta`` and its derivatives up to ``order`` (``u''' = 0``) under the
        load ``li``; ``kin = (u', u'', Lt)``."""
        u1, u2, lt = (_pick(k, li) for k in kin)
        z = [c[0] for c in q]
        th = [c[1] for c in q]
        out = [z[0] + lt * th[0]]
        if order >= 1:
            out.append(z[1] + lt * th[1] - u1 * th[0])
        if order >= 2:
            out.append(z[2] + lt * th[2] - 2 * u1 * th[1] - u2 * th[0])
        if order >= 3:
            out.append(z[3] + lt * th[3] - 3 * u1 * th[2] - 3 * u2 * th[1])
        if order >= 4:
            out.append(z[4] + lt * th[4] - 4 * u1 * th[3] - 6 * u2 * th[2])
        return out

    def _slot(self, mode, q, x, kin, j: int, order: int):
        """The compression and its derivatives up to ``order`` (on the deck against the deck
        point, in the air against the wheel), with the masks of the slot's modes."""
        deck, air = self._kinds(mode, j)
        li = self.load[:, j]
        yd = self._deck_point(q, kin, li, order)
        if len(x) < order + 1:  # the state alone (contact_forces): w' is a state
            x = [x[0], x[0][[4 * i + c for i in range(self.G) for c in (_WD, _WD, _V, _V)]]]
        w = [x[k][4 * j + _W] for k in range(order + 1)]
        r = [x[k][4 * j + _R] for k in range(order + 1)]
        s = [
            np.where(deck, w[k] - yd[k], np.where(air, w[k] - r[k], 0.0))
            for k in range(order + 1)
        ]
        return deck, air, s, w, r, yd

    def contact(self, lc, mode, q, x, kin, P):
        if len(P) == 1:  # contact_forces: kin = (u, u', Lt), the value alone
            kin = (kin[1], np.zeros_like(kin[1]), kin[2])
        out = [p.copy() for p in P]
        n = len(P)
        for j in range(self.G):
            deck, _, s, *_ = self._slot(mode, q, x, kin, j, n)
            li = self.load[:, j]
            for k in range(n):
                pg = self.k[:, j] * s[k] + self.c[:, j] * s[k + 1]
                for i in range(lc.n_loads):
                    sel = deck & (li == i)
                    out[k][..., i] = np.where(sel, out[k][..., i] + pg, out[k][..., i])
        return out

    def quantities(self, lc, mode, q, x, kin):
        out = {}
        order = 4 if len(x) >= 5 else len(x) - 1
        for j in range(self.G):
            deck, air, s, w, _, _ = self._slot(mode, q, x, kin, j, order)
            on = deck | air
            k, c = self.k[:, j], self.c[:, j]
            nq = min(4, order + 1)
            out[f"w_{j}"] = [np.where(on, w[i], 0.0) for i in range(nq)]
            out[f"compression_{j}"] = [s[i] for i in range(nq)]
            out[f"gear_force_{j}"] = [k * s[i] + c * s[i + 1] for i in range(min(nq, order))]
            if len(out[f"gear_force_{j}"]) < nq:  # the state alone: no s' (eq. 16's term)
                out[f"gear_force_{j}"].append(k * s[0])
        return out

    def events(self, lc, mode, q, x, kin):
        """The re-contact of each gear in the air: the gap ``y - r`` between the deck point
        and the wheel through ``-1e-10`` of the load's static compression."""
        out = []
        for j in range(self.G):
            _, air = self._kinds(mode, j)
            if not air.any():
                continue
            li = self.load[:, j]
            yd = self._deck_point(q, kin, li, 3)
            k = np.where(self.k[:, j] > 0, self.k[:, j], 1.0)
            off = _RECONTACT_OFFSET * (self.ms[:, j] + self.mu[:, j]) * lc.g0 / k
            gap = [yd[i] - x[i][4 * j + _R] + (off if i == 0 else 0.0) for i in range(4)]
            gap = [np.where(air, g, np.nan) for g in gap]
            out.append((np.where(air, li, -1), RECONTACT, gap))
        return out

    def weights(self, lc, w: Array) -> Array:
        w = w.copy()
        for j in range(self.G):
            rows = np.nonzero(self._valid(j))[0]
            li = self.load[rows, j]
            w[rows, li] = (self.ms[rows, j] + self.mu[rows, j]) * lc.g0[rows]
        return w

    def load_metrics(self, lc, rec, info, maxima):
        """``gear_force_max`` [lbf], ``t_gear_force_max`` [s], ``compression_max`` [ft],
        ``bounces`` (lift-offs) and ``airborne_time`` [s] per load (NaN: no gear)."""
        n, nl = len(lc), lc.n_loads
        names = ("gear_force_max", "t_gear_force_max", "compression_max", "bounces",
                 "airborne_time")  # fmt: skip
        out = {k: np.full((n, nl), np.nan) for k in names}
        status = rec.mode.status
        for j in range(self.G):
            rows = np.nonzero(self._valid(j) & self.geared[:, j])[0]
            if not rows.size:
                continue
            li = self.load[rows, j]
            gf, tg = maxima[f"gear_force_{j}"]
            out["gear_force_max"][rows, li] = gf[rows]
            out["t_gear_force_max"][rows, li] = tg[rows]
            out["compression_max"][rows, li] = maxima[f"compression_{j}"][0][rows]
            # from the records (sorted by case and time): each stretch of AIR pieces
            lr = self.load[rec.case, j]
            air = (lr >= 0) & (_pick(status, lr) == AIR) & self.geared[rec.case, j]
            prev = np.r_[False, air[:-1]] & np.r_[False, rec.case[1:] == rec.case[:-1]]
            starts = np.bincount(rec.case[air & ~prev], minlength=n)
            dur = np.bincount(rec.case[air], weights=(rec.t_end - rec.t0)[air], minlength=n)
            out["bounces"][rows, li] = starts[rows]
            out["airborne_time"][rows, li] = dur[rows]
        return out

    def load_series(self, lc, series):
        """``w`` [ft], ``compression`` [ft], ``gear_force`` [lbf] per load (NaN: no gear)."""
        n, nl = len(lc), lc.n_loads
        q = series["t"].shape[1]
        out = {k: np.full((n, nl, q), np.nan) for k in SLOT_QUANTITIES}
        for j in range(self.G):
            rows = np.nonzero(self._valid(j) & self.geared[:, j])[0]
            li = self.load[rows, j]
            for name in SLOT_QUANTITIES:
                out[name][rows, li] = series[f"{name}_{j}"][rows]
        return out
