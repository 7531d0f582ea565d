"""Independent references for the Cummins equation (docs/model.md, "Frequency-dependent
radiation"): the oracles of the production solver's radiation states, and of each other.

(a) :func:`solve_reference_cummins`: the augmented state ``(q, q', xr)`` of a case with a given
    realisation, integrated by ``solve_ivp`` (DOP853) at tight tolerance, with several loads,
    their kinematic instants and the loss of contact as :func:`shipmodel.loads.
    solve_reference_loads` handles them (the same load matrices, instants and dip search).
(b) :func:`moving_force_frequency_domain`: moving forces at constant speed, exactly in the
    frequency domain with the tabulated ``Ah(w)``, ``Bh(w)`` and no fit: the system is
    time-invariant, so ``q(t) = q_st + int_0^t h(t - s) (F(s) - F(0)) ds`` with ``h`` the
    impulse response of ``H(w) = [-w^2 (Mb + Ah(w)) + i w Bh(w) + K]^-1``.
(c) :func:`solve_convolution_reference`: one load at constant speed (mass or force), the memory
    integral of the tabulated ``Kr`` (:func:`shipmodel.radiation.retardation`, no fit)
    evaluated directly, step by step (trapezoidal rule), with the average-acceleration Newmark
    scheme and a Richardson extrapolation of two step sizes.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import special
from scipy.integrate import solve_ivp

from .loads import DeckLoad, kinematic_instants, kinematics, require_rigid, system_matrices
from .model import contact_time, free_duration, natural_frequencies, stiffness_entries
from .parameters import MovingLoad, ParameterError, ShipParameters
from .radiation import RadiationData, RadiationModel, retardation
from .reference import _refine_max, first_loss_of_contact, step_samples

__all__ = [
    "CumminsResult",
    "cummins_metrics",
    "cummins_ship",
    "moving_force_frequency_domain",
    "solve_convolution_reference",
    "solve_reference_cummins",
]

Array = NDArray[np.float64]


def cummins_ship(ship: ShipParameters, M_inf: ArrayLike) -> ShipParameters:
    """The ship of the Cummins equation: the inertia ``M_inf = Mb + Ah_inf`` in place of
    ``[[a, -d], [-D, A]]`` and no constant damping (``b = e = E = B = 0``: the memory term
    replaces it); stiffness, ``L``, ``Lg``, ``g0``, displacement and units from ``ship``."""
    m = np.asarray(M_inf, dtype=float)
    return replace(
        ship, a=float(m[0, 0]), d=float(-m[0, 1]), D=float(-m[1, 0]), A=float(m[1, 1]),
        b=0.0, e=0.0, E=0.0, B=0.0,
    )  # fmt: skip


def _as_loads(loads: MovingLoad | Sequence[DeckLoad]) -> list[DeckLoad]:
    if isinstance(loads, MovingLoad):
        return [DeckLoad(loads.model, loads.m, loads.x0, v0=loads.v0)]
    return list(loads)


# --------------------------------------------------------------------------------------------
# (a) The augmented state by solve_ivp
# --------------------------------------------------------------------------------------------


@dataclass
class CumminsResult:
    """The time series of a reference solve of the Cummins equation, and per-load events.

    Attributes
    ----------
    t : times [s]; z [ft], theta [rad], zdot [ft/s], thetadot [rad/s] (any consistent units)
    xr : radiation states ``(order, len(t))`` (their units split the kernel's with ``Cr``)
    mu : the memory force and moment ``Cr xr`` ``(2, len(t))`` [lbf, lbf ft]
    P : ``(n_loads, len(t))`` contact forces [lbf], 0 where the load is off the deck
    z_st, theta_st : the static response with every load at its start [ft, rad]
    separated, t_sep : per load, whether and when [s] it lost contact (NaN if not)
    t_leave : per load, when it passed the bow or stern [s] (inf if never)
    pieces : ``(t_start, t_end, dense solution, loads on the deck)`` of each integrated piece
    force : ``force(i, t)``: the contact force of load ``i`` [lbf] at ``t`` [s] from the dense
        output (0 off the deck)
    """

    t: Array
    z: Array
    theta: Array
    zdot: Array
    thetadot: Array
    xr: Array
    mu: Array
    P: Array
    z_st: float
    theta_st: float
    separated: list[bool]
    t_sep: list[float]
    t_leave: list[float]
    pieces: list[tuple[float, float, Callable[[ArrayLike], Array], list[bool]]]
    force: Callable[[int, float], float]

    def state(self, t: float) -> Array:
        """The state ``(z, theta, z', theta', xr)`` at ``t`` [s] from the dense output."""
        for ta, tb, fn, _ in self.pieces:
            if ta <= t <= tb:
                return np.asarray(fn(t))
        raise ValueError(f"t={t!r} s is outside the solution [0, {self.pieces[-1][1]}]")


def solve_reference_cummins(
    ship: ShipParameters,
    model: RadiationModel,
    loads: MovingLoad | Sequence[DeckLoad],
    *,
    t_end: float | None = None,
    rtol: float = 1e-11,
    free_periods: float = 3.0,
    theta_term: bool = False,
    samples: int = 2001,
    times: ArrayLike | None = None,
    dip_samples: int = 8,
) -> CumminsResult:
    """One case of the Cummins equation with ``solve_ivp`` (DOP853) on the augmented state.

    Integrates ``M(t) q'' + Cd(t) q' + K q + Cr xr = F(t)``, ``xr' = Ar xr + Br q'`` [s] from
    the static equilibrium with every load at its start (``q' = 0``, ``xr = 0``), where
    ``M, Cd, F`` are :func:`shipmodel.loads.system_matrices` of :func:`cummins_ship` (the
    inertia ``Mb + Ah_inf``, no constant hull damping, the loads' terms as before). Pieces run
    between the loads' kinematic instants, with a terminal event where a mass's contact force
    ``P_i = m_i [g0 - z'' + 2 u_i' theta' - theta'' Lt_i]`` reaches zero and the search for a
    dip below zero inside a step (``dip_samples`` per step;
    :func:`shipmodel.reference.first_loss_of_contact`), exactly as
    :func:`shipmodel.loads.solve_reference_loads` does; a load that loses contact leaves the
    deck. The run ends at ``t_end`` [s], by default ``free_periods`` periods of the slowest
    mode of the hull (with ``M_inf``) after the last kinematic instant on the deck. Series at
    ``times`` [s], else at ``samples`` points from 0 to ``t_end``.
    """
    loads = _as_loads(loads)
    for ld in loads:
        require_rigid(ld)  # gear states are not among the augmented state's (yet)
        if not ld.x0 < ship.L:
            raise ParameterError("x0", ld.x0, f"the start must be on the deck, x0 < L = {ship.L}")
    cship = cummins_ship(ship, model.M_inf)
    ar, br, cr = model.Ar, model.Br, model.Cr
    nr = ar.shape[0]
    instants = [
        tuple(float(x) for x in kinematic_instants(ld.x0, ld.v0, ld.a, ld.t_start, ship.L))
        for ld in loads
    ]
    leave = [tl for _, _, tl in instants]
    if t_end is None:
        last = max([t for tri in instants for t in tri if math.isfinite(t)] + [0.0])
        t_end = last + float(free_duration(cship, free_periods))
    K = np.array(stiffness_entries(ship), float).reshape(2, 2)
    f0 = sum(ld.m * ship.g0 * np.array([1.0, ship.Lg - ld.x0]) for ld in loads)
    q0 = np.linalg.solve(K, f0)
    separated = [False] * len(loads)
    t_sep = [math.nan] * len(loads)

    def on_deck(t: float) -> list[bool]:
        return [t < leave[i] and not separated[i] for i in range(len(loads))]

    def accel(t, y, on):
        M, Cd, F = system_matrices(cship, loads, on, t, y[1], theta_term)
        return np.linalg.solve(M, F - Cd @ y[2:4] - K @ y[:2] - cr @ y[4:])

    def accel_many(ts, ys, on):
        M, Cd, F = system_matrices(cship, loads, on, ts, ys[1], theta_term)
        r = F - np.einsum("nij,jn->ni", Cd, ys[2:4]) - (K @ ys[:2]).T - (cr @ ys[4:]).T
        return np.linalg.solve(M, r[..., None])[..., 0].T

    def force(i, t, y, qdd):
        ld = loads[i]
        if ld.model == "force":
            return ld.m * ship.g0 + 0.0 * np.asarray(t)
        u, ud, _ = kinematics(ld, t)
        if np.ndim(t) == 0:
            u, ud = float(u), float(ud)
        p = ld.m * (ship.g0 - qdd[0] + 2 * ud * y[3] - qdd[1] * (ship.Lg - u))
        if theta_term:
            p += ld.m * ld.h * y[1] * qdd[1]
        return p

    def first_dip(sol, on, fired: bool) -> tuple[float, int] | None:
        ts = step_samples(sol.t, dip_samples)
        if fired:
            ts = ts[:-1]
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

    marks = sorted({0.0, t_end} | {tm for tri in instants for tm in tri if 0 < tm < t_end})
    y = np.concatenate([q0, [0.0, 0.0], np.zeros(nr)])
    w_hi = float(natural_frequencies(cship)[1])
    lam = np.abs(np.linalg.eigvals(ar).real) if nr else np.ones(1)
    q_scale = max(abs(q0).max(), 1e-12)
    xr_scale = q_scale * w_hi * max(float(np.max(np.abs(br))) if nr else 1.0, 1e-300)
    atol = np.r_[np.full(2, q_scale), np.full(2, q_scale * w_hi),
                 np.full(nr, xr_scale / max(float(lam.min()), 1e-12))] * rtol  # fmt: skip
    pieces = []
    t = 0.0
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
                return np.concatenate([yy[2:4], accel(tt, yy, on), ar @ yy[4:] + br @ yy[2:4]])

            sol = solve_ivp(rhs, (t, tb), y, method="DOP853", rtol=rtol, atol=atol,
                            dense_output=True, events=[e for _, e in events] or None)  # fmt: skip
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
    out = np.full((4 + nr, ts.size), np.nan)
    P = np.zeros((len(loads), ts.size))
    for k, tk in enumerate(ts):
        for ta, tb_, fn, on in pieces:
            if ta <= tk <= tb_:
                out[:, k] = fn(tk)
                qdd = accel(tk, out[:, k], on)
                for i in range(len(loads)):
                    if on[i]:
                        P[i, k] = force(i, tk, out[:, k], qdd)
                break

    def force_at(i: int, tk: float) -> float:
        for ta, tb_, fn, on in pieces:
            if ta <= tk <= tb_:
                yk = fn(tk)
                return float(force(i, tk, yk, accel(tk, yk, on))) if on[i] else 0.0
        raise ValueError(f"t={tk!r} s is outside the solution")

    return CumminsResult(
        t=ts, z=out[0], theta=out[1], zdot=out[2], thetadot=out[3], xr=out[4:],
        mu=cr @ out[4:], P=P, z_st=float(q0[0]), theta_st=float(q0[1]),
        separated=separated, t_sep=t_sep, t_leave=leave, pieces=pieces, force=force_at,
    )  # fmt: skip


def cummins_metrics(
    result: CumminsResult, ship: ShipParameters, load: MovingLoad, samples_per_piece: int = 400
) -> dict[str, float]:
    """Peaks of a one-load case of :func:`solve_reference_cummins`, named and normalised as
    :data:`shipmodel.batch.METRICS`: ``z_max_norm``, ``theta_absmax_norm``, ``P_min_ratio``
    and ``P_max_ratio`` over the contact phase (until the load leaves or loses contact),
    ``z_max_norm_free`` and ``theta_absmax_norm_free`` over the rest of the run; each refined
    between ``samples_per_piece`` samples of every piece by Brent's method on the dense output
    (:func:`shipmodel.reference._refine_max`)."""
    t_c = result.t_sep[0] if result.separated[0] else float(contact_time(ship, load.x0, load.v0))
    contact = [p for p in result.pieces if p[0] < t_c]
    free = [p for p in result.pieces if p[1] > t_c]

    def peak(pieces, fun) -> float:
        best = -math.inf
        for ta, tb, fn, on in pieces:
            grid = np.linspace(ta, tb, samples_per_piece)

            def f(s, fn=fn, on=on):
                return fun(fn, s, on)

            best = max(best, _refine_max(f, grid, np.array([f(s) for s in grid]))[0])
        return best

    def state(k: int, scale: float, sign: float):
        return lambda fn, s, on: sign * float(fn(s)[k]) / scale

    z_st, th_st = result.z_st, result.theta_st
    met: dict[str, float] = {
        "z_max_norm": peak(contact, state(0, z_st, 1.0)),
        "theta_absmax_norm": max(peak(contact, state(1, th_st, 1.0)),
                                 peak(contact, state(1, th_st, -1.0))),
        "z_max_norm_free": peak(free, state(0, z_st, 1.0)),
        "theta_absmax_norm_free": max(peak(free, state(1, th_st, 1.0)),
                                      peak(free, state(1, th_st, -1.0))),
    }  # fmt: skip
    weight = load.m * ship.g0
    if load.model == "mass":
        met["P_max_ratio"] = peak(contact, lambda fn, s, on: result.force(0, s) / weight)
        p_min = -peak(contact, lambda fn, s, on: -result.force(0, s) / weight)
        met["P_min_ratio"] = 0.0 if result.separated[0] else p_min
    else:
        met["P_min_ratio"] = met["P_max_ratio"] = 1.0
    met["separated"] = float(result.separated[0])
    return met


# --------------------------------------------------------------------------------------------
# (b) Moving forces in the frequency domain
# --------------------------------------------------------------------------------------------


def _tail_cos2(a: Array) -> Array:
    """``int_a^inf cos(x) / x^2 dx = cos(a) / a - (pi/2 - Si(a))`` for ``a > 0`` (by parts)."""
    si, _ = special.sici(a)
    return np.cos(a) / a - (0.5 * np.pi - si)


def _tail_sine3(a: Array) -> Array:
    """``int_a^inf sin(x) / x^3 dx = sin(a) / (2 a^2) + (1/2) int_a^inf cos(x) / x^2 dx``."""
    return np.sin(a) / (2 * a * a) + 0.5 * _tail_cos2(a)


def _tail_cos4(a: Array) -> Array:
    """``int_a^inf cos(x) / x^4 dx = cos(a) / (3 a^3) - (1/3) int_a^inf sin(x) / x^3 dx``."""
    return np.cos(a) / (3 * a**3) - _tail_sine3(a) / 3.0


def moving_force_frequency_domain(
    ship: ShipParameters,
    inertia: Callable[[Array], Array],
    damping: Callable[[Array], Array],
    M_inf: ArrayLike,
    loads: MovingLoad | Sequence[DeckLoad],
    times: ArrayLike,
    *,
    omega_max: float | None = None,
    breaks: ArrayLike | None = None,
) -> tuple[Array, Array]:
    """Moving forces at constant speed, from the frequency domain (docs/model.md, reference (b)
    of the Cummins equation).

    ``q(t) = q_st + sum_i [-P_i v_i g1(t) e2 + P_i v_i g1(t - T_i) e2
    + (P_i v_i T_i e2 - P_i [1, Lg - x0_i]) g0(t - T_i)]`` with ``T_i`` when force ``i``
    leaves, ``e2 = [0, 1]``, and the step and ramp responses of the hull
    ``g0(t) = (2/pi) int_0^inf Re H(w) sin(w t) / w dw``,
    ``g1(t) = (2/pi) int_0^inf Re H(w) (1 - cos w t) / w^2 dw`` (zero for ``t < 0``),
    ``H(w) = [K - w^2 M(w) + i w Bh(w)]^-1``. The integrals run by Gauss-Legendre
    quadrature to ``omega_max`` (default 40 times the highest undamped natural frequency
    with ``M_inf``) on sub-intervals of at most 4 rad of phase and 2 % of ``max(w, w_n)``;
    beyond, ``Re H = -M_inf^-1 / w^2`` to leading order, integrated in closed form (Si, Ci;
    the next term is smaller by ``(w_n / omega_max)^2``).

    Parameters
    ----------
    ship : stiffness, ``L``, ``Lg``, ``g0`` (its inertia and damping are not used)
    inertia : ``M(w) = Mb + Ah(w)`` at an array of frequencies [rad/s], ``(n, 2, 2)``
        (:meth:`shipmodel.radiation.RadiationData.interpolants`, or a closed form)
    damping : ``Bh(w)``, ``(n, 2, 2)``
    M_inf : ``Mb + Ah_inf`` (for the tail and the default ``omega_max``)
    loads : force loads at constant speed from ``t = 0`` (``a = 0``, ``t_start = 0``)
    times : times [s] >= 0
    omega_max : the end of the numerical integral [rad/s]
    breaks : frequencies [rad/s] the sub-intervals must not straddle (a table's grid)

    Returns
    -------
    (q, qdot) : ``(len(times), 2)`` heave [ft] and pitch [rad], and their rates [ft/s, rad/s]
    """
    loads = _as_loads(loads)
    for ld in loads:
        require_rigid(ld)
        if ld.model != "force" or ld.a != 0 or ld.t_start != 0 or ld.v0 == 0:
            raise ParameterError(
                "loads", ld, "the frequency-domain reference takes forces at constant speed "
                "from t = 0 only",
            )  # fmt: skip
    tt = np.asarray(times, dtype=float)
    K = np.array(stiffness_entries(ship), float).reshape(2, 2)
    m_inf = np.asarray(M_inf, dtype=float)
    w_n = natural_frequencies(cummins_ship(ship, m_inf))
    w_lo, w_hi = float(w_n[0]), float(w_n[1])
    w_top = 40.0 * w_hi if omega_max is None else float(omega_max)
    t_max = float(np.max(tt)) if tt.size else 0.0
    # sub-intervals: phase <= 4 rad at t_max, width <= 2 % of max(w, w_lo)
    pts = [0.0]
    extra = np.sort(np.asarray([] if breaks is None else breaks, dtype=float))
    extra = extra[(extra > 0) & (extra < w_top)]
    for stop in np.r_[extra, w_top]:
        while pts[-1] < stop:
            width = min(4.0 / max(t_max, 1e-300), 0.02 * max(pts[-1], w_lo))
            pts.append(min(stop, pts[-1] + width))
    edges = np.asarray(pts)
    g, gw = np.polynomial.legendre.leggauss(16)
    lo, width = edges[:-1, None], np.diff(edges)[:, None]
    nodes = (lo + 0.5 * width * (g + 1.0)).ravel()
    weights = (0.5 * width * gw).ravel()
    mw = inertia(nodes)
    bw = damping(nodes)
    zmat = K[None] - nodes[:, None, None] ** 2 * mw + 1j * nodes[:, None, None] * bw
    re_h = np.linalg.inv(zmat).real  # (n, 2, 2)
    m_inv = np.linalg.inv(m_inf)

    def responses(t: Array) -> tuple[Array, Array, Array]:
        """``g0``, ``g1`` and ``h`` at ``t >= 0`` (``(len(t), 2, 2)``), in blocks of times."""
        flat = re_h.reshape(-1, 4) * weights[:, None]
        outs = [np.zeros((t.size, 4)) for _ in range(3)]
        pos = np.flatnonzero(t > 0)
        step = max(1, (1 << 21) // nodes.size)
        for lo in range(0, pos.size, step):
            idx = pos[lo : lo + step]
            half = 0.5 * np.multiply.outer(t[idx], nodes)
            sh, ch = np.sin(half), np.cos(half)
            outs[0][idx] = (2.0 * sh * ch / nodes) @ flat  # sin(w t) / w
            outs[1][idx] = (2.0 * sh * sh / nodes**2) @ flat  # (1 - cos(w t)) / w^2
            outs[2][idx] = (1.0 - 2.0 * sh * sh) @ flat  # cos(w t)
        g0_, g1_, h_ = (o.reshape(-1, 2, 2) for o in outs)
        # beyond w_top, Re H = -M_inf^-1 / w^2 to leading order, integrated exactly
        tp = t[pos]
        a = w_top * tp
        g0_[pos] -= m_inv[None] * (tp**2 * _tail_sine3(a))[:, None, None]
        g1_[pos] -= m_inv[None] * (1.0 / (3.0 * w_top**3) - tp**3 * _tail_cos4(a))[:, None, None]
        h_[pos] -= m_inv[None] * (tp * _tail_cos2(a))[:, None, None]
        return (2.0 / np.pi) * g0_, (2.0 / np.pi) * g1_, (2.0 / np.pi) * h_

    f0 = sum(ld.m * ship.g0 * np.array([1.0, ship.Lg - ld.x0]) for ld in loads)
    q = np.tile(np.linalg.solve(K, f0), (tt.size, 1))
    qd = np.zeros((tt.size, 2))
    e2 = np.array([0.0, 1.0])
    g0_t, g1_t, _ = responses(tt)
    for ld in loads:
        p = ld.m * ship.g0
        t_leave = float(kinematic_instants(ld.x0, ld.v0, 0.0, 0.0, ship.L)[2])
        q += -p * ld.v0 * g1_t @ e2
        qd += -p * ld.v0 * g0_t @ e2
        if math.isfinite(t_leave):
            g0_s, g1_s, h_s = responses(np.maximum(tt - t_leave, 0.0))
            jump = p * ld.v0 * t_leave * e2 - p * np.array([1.0, ship.Lg - ld.x0])
            q += p * ld.v0 * g1_s @ e2 + g0_s @ jump
            qd += p * ld.v0 * g0_s @ e2 + h_s @ jump
    return q, qd


# --------------------------------------------------------------------------------------------
# (c) Direct convolution of the tabulated kernel
# --------------------------------------------------------------------------------------------


@dataclass
class ConvolutionResult:
    """The time series of :func:`solve_convolution_reference` on its step grid.

    Attributes
    ----------
    t : times [s] (uniform, the contact phase ending on a step)
    q, qdot : ``(len(t), 2)`` heave and pitch [ft, rad] and rates [ft/s, rad/s]
    P : contact force [lbf] (0 after the load has left; ``m g0`` for a force)
    z_st, theta_st : static response [ft, rad]
    t1 : the end of the contact phase [s]
    """

    t: Array
    q: Array
    qdot: Array
    P: Array
    z_st: float
    theta_st: float
    t1: float


def _newmark_convolution(
    ship: ShipParameters, M_inf: Array, load: DeckLoad, t1: float, n_contact: int,
    n_total: int, kernel: Callable[[Array], Array],
) -> tuple[Array, Array, Array, Array]:  # fmt: skip
    """Average-acceleration Newmark with the memory integral by the trapezoidal rule, on the
    uniform grid ``t_n = n t1 / n_contact``, ``n = 0..n_total``."""
    dt = t1 / n_contact
    t = dt * np.arange(n_total + 1)
    cship = cummins_ship(ship, M_inf)
    K = np.array(stiffness_entries(ship), float).reshape(2, 2)
    kr = kernel(t)  # (n+1, 2, 2) lags k dt
    m_c, c_c, f_c = system_matrices(cship, [load], [True], t)
    m_f, c_f, f_f = system_matrices(cship, [load], [False], t)
    x = np.zeros((n_total + 1, 2))
    v = np.zeros((n_total + 1, 2))
    a = np.zeros((n_total + 1, 2))
    x[0] = np.linalg.solve(K, f_c[0])
    a_prev = np.zeros(2)  # static equilibrium: no acceleration
    half_k0 = 0.5 * dt * kr[0]
    for n in range(1, n_total + 1):
        on = n <= n_contact
        M, C, F = (m_c[n], c_c[n], f_c[n]) if on else (m_f[n], c_f[n], f_f[n])
        hist = dt * np.einsum("jab,jb->a", kr[n - 1 : 0 : -1], v[1:n]) if n > 1 else 0.0
        xp = x[n - 1] + dt * v[n - 1] + 0.25 * dt * dt * a_prev
        vp = v[n - 1] + 0.5 * dt * a_prev
        lhs = M + 0.5 * dt * (C + half_k0) + 0.25 * dt * dt * K
        rhs = F - (C + half_k0) @ vp - K @ xp - hist
        a[n] = np.linalg.solve(lhs, rhs)
        x[n] = xp + 0.25 * dt * dt * a[n]
        v[n] = vp + 0.5 * dt * a[n]
        a_prev = a[n]
        if n == n_contact:  # the load leaves: the acceleration jumps, the state does not
            mu = half_k0 @ v[n] + hist
            a_prev = np.linalg.solve(m_f[n], f_f[n] - c_f[n] @ v[n] - K @ x[n] - mu)
    return t, x, v, a


def solve_convolution_reference(
    ship: ShipParameters,
    data: RadiationData | None,
    load: MovingLoad,
    *,
    steps: int = 2000,
    free_periods: float = 3.0,
    kernel: Callable[[Array], Array] | None = None,
    M_inf: ArrayLike | None = None,
    richardson: bool = True,
) -> ConvolutionResult:
    """One load at constant speed, the memory integral of the tabulated kernel step by step.

    ``M(t) q'' + Cd(t) q' + K q + int_0^t Kr(t - s) q'(s) ds = F(t)`` (the matrices of
    :func:`cummins_ship` and the load, as :func:`solve_reference_cummins`) with ``Kr`` from
    :func:`shipmodel.radiation.retardation` of the data (no fit) at the lags of the grid, or
    ``kernel(t)`` given. ``steps`` uniform steps over the contact phase ``[0, t1]``, the same
    step through ``free_periods`` periods of the slowest mode afterwards; the average
    acceleration Newmark scheme and the trapezoidal rule for the integral are both second
    order, and with ``richardson`` the result is extrapolated from ``steps`` and
    ``2 steps`` (``(4 q_fine - q_coarse) / 3`` on the coarse grid). Loss of contact is not
    modelled: it raises.

    Returns
    -------
    ConvolutionResult
        on the grid of ``steps``.

    Raises
    ------
    RuntimeError
        the contact force of a mass falls below zero.
    """
    if data is None and (kernel is None or M_inf is None):
        raise ValueError("solve_convolution_reference needs data, or kernel and M_inf")
    m_inf = np.asarray(data.M_inf if M_inf is None else M_inf, dtype=float)
    if kernel is None:
        assert data is not None
        w, bh = data.omega, data.Bh

        def kernel(t: Array) -> Array:
            return retardation(w, bh, t)

    deck = DeckLoad(load.model, load.m, load.x0, v0=load.v0)
    t1 = float(contact_time(ship, load.x0, load.v0))
    window = float(free_duration(cummins_ship(ship, m_inf), free_periods))

    n_total = steps + int(math.ceil(window / (t1 / steps)))
    t, x, v, a = _newmark_convolution(ship, m_inf, deck, t1, steps, n_total, kernel)
    if richardson:
        _, x2, v2, a2 = _newmark_convolution(ship, m_inf, deck, t1, 2 * steps, 2 * n_total, kernel)
        n = t.size
        x = (4.0 * x2[: 2 * n - 1 : 2] - x) / 3.0
        v = (4.0 * v2[: 2 * n - 1 : 2] - v) / 3.0
        a = (4.0 * a2[: 2 * n - 1 : 2] - a) / 3.0
    on = t <= t1 * (1 + 1e-12)
    if load.model == "mass":
        lt = ship.Lg - load.x0 - load.v0 * t
        P = np.where(on, load.m * (ship.g0 - a[:, 0] + 2 * load.v0 * v[:, 1] - a[:, 1] * lt), 0.0)
        if np.any(P[on][1:] < 0):
            k = int(np.flatnonzero(P[on] < 0)[0])
            raise RuntimeError(
                f"the contact force falls below zero near t={t[k]:.6g} s: loss of contact is "
                "outside the convolution reference"
            )
    else:
        P = np.where(on, load.m * ship.g0, 0.0)
    return ConvolutionResult(t=t, q=x, qdot=v, P=P, z_st=float(x[0, 0]),
                             theta_st=float(x[0, 1]), t1=t1)  # fmt: skip
