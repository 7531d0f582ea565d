"""The reference solver: one case at a time with ``scipy.integrate.solve_ivp``.

It shares the matrices of :mod:`shipmodel.model` and nothing else with the batch solver: the
contact phase and the free vibration are integrated with DOP853 at tight tolerances, loss of
contact is a terminal event on ``P`` (eq. 17), and extrema are refined on the dense output with
Brent's method. It is the oracle of the tests and the baseline of the benchmarks, not the
production path.

The events of ``solve_ivp`` look for sign changes between the ends of accepted steps only, so a
shallow dip of ``P`` below zero that begins and ends inside one step goes unseen. After the
contact phase, :func:`first_loss_of_contact` searches the dense output between the steps'
ends for such a dip; the contact phase then ends at its first crossing, and the free
vibration starts there.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

from .model import (
    accelerations,
    contact_force,
    contact_time,
    free_duration,
    lever_arm,
    natural_frequencies,
    static_equilibrium,
)
from .parameters import MovingLoad, ShipParameters

EPS = float(np.finfo(float).eps)

__all__ = ["ReferenceResult", "first_loss_of_contact", "solve_reference", "step_samples"]


@dataclass
class ReferenceResult:
    """Metrics (the names and units of :data:`shipmodel.batch.METRICS`, normalised as in
    section 3) and, on request, the series of eqs. (1)-(2), (17)-(19) on a ``tau`` grid."""

    metrics: dict[str, float]
    series: dict[str, NDArray] | None = None


def _refine_max(fun, t_grid: NDArray, values: NDArray, deriv=None) -> tuple[float, float]:
    """Largest value of ``fun`` on ``[t_grid[0], t_grid[-1]]``: every local maximum of the
    samples, the two ends included, is polished on its neighbouring intervals (root of
    ``deriv`` by brentq when given, else bounded Brent on ``-fun``)."""
    n = len(values)
    best_i = int(np.argmax(values))
    best, t_best = float(values[best_i]), float(t_grid[best_i])
    left = np.r_[True, values[1:] >= values[:-1]]
    right = np.r_[values[:-1] >= values[1:], True]
    flat = np.r_[values[1:] == values[:-1], False] & np.r_[False, values[1:] == values[:-1]]
    for i in np.nonzero(left & right & ~flat)[0]:
        lo, hi = t_grid[max(i - 1, 0)], t_grid[min(i + 1, n - 1)]
        cands = []
        if deriv is not None:
            pts = [lo, t_grid[i], hi]
            ds = [deriv(x) for x in pts]
            for j in range(2):
                a, b, da, db = pts[j], pts[j + 1], ds[j], ds[j + 1]
                if b > a and da >= 0 >= db:
                    cands.append(a if da == db else brentq(deriv, a, b, xtol=1e-15, rtol=1e-15))
        else:
            res = minimize_scalar(
                lambda s: -fun(s),
                bounds=(lo, hi),
                method="bounded",
                options={"xatol": 1e-13 * max(1.0, hi)},
            )
            cands.append(float(res.x))
        for t_star in cands:
            v = float(fun(t_star))
            if v > best:
                best, t_best = v, float(t_star)
    return best, t_best


def step_samples(t_steps: NDArray, n_sub: int) -> NDArray:
    """Times [s] that cut each accepted step ``[t_k, t_k+1]`` of ``t_steps`` (``solve_ivp``'s
    ``sol.t``) into ``n_sub`` equal parts, from ``t_steps[0]`` to ``t_steps[-1]``."""
    t_steps = np.asarray(t_steps, float)
    if t_steps.size < 2:
        return t_steps.copy()
    frac = np.arange(n_sub) / n_sub
    inner = t_steps[:-1, None] + np.diff(t_steps)[:, None] * frac
    return np.r_[inner.ravel(), t_steps[-1]]


def first_loss_of_contact(
    force: Callable[[float], float], t: NDArray, p: NDArray, *, open_end: bool = True
) -> float | None:
    """The first instant [s] where a contact force falls below zero, searched between samples.

    ``p`` holds the values of ``force`` (a smooth function of time on the dense output of an
    integration, such as eq. 17 [lbf]) at the increasing times ``t`` [s].

    - If ``p[0] < 0``, contact is lost at once: ``t[0]`` (a jump at a kinematic instant).
    - A dip below zero between samples that are not negative shows as a sampled local
      minimum. Near a minimum ``t*`` the force is close to a parabola of curvature ``c``;
      with samples ``h`` apart the sample nearest ``t*`` is at most ``c h^2 / 8`` above
      ``P(t*)``, and its farther neighbour at least ``c h^2 / 2`` above that sample. So a
      sampled local minimum no higher than the rise to its higher neighbour (four times the
      bound) may hide a dip: it is polished by bounded Brent (``minimize_scalar``) over the
      two intervals beside it, and where ``force`` is negative at the polished minimum the
      crossing before it is located by brentq. An end sample lower than its neighbour is a
      candidate as well, its bracket the one interval beside it, its rise taken from the
      first and second differences; the right end only when ``open_end`` (not when it is a
      crossing found already, the instant of a terminal event).
    - Else, the first sign change between two samples, located by brentq.

    Returns None when ``force`` does not go below zero. A dip of depth ``d`` lasts about
    ``2 sqrt(2 d / c)``: a dip narrower than the sample spacing is found through its sampled
    minimum, so a few samples per accepted step of an integrator resolve dips much shallower
    than the step.
    """
    t, p = np.asarray(t, float), np.asarray(p, float)
    n = p.size
    if n == 0:
        return None
    if p[0] < 0.0:
        return float(t[0])
    neg = np.nonzero(p < 0.0)[0]
    k = int(neg[0]) if neg.size else n  # p[:k] >= 0
    brackets = []
    if n >= 3:
        j = np.arange(1, n - 1)
        low = (p[j] <= p[j - 1]) & (p[j] <= p[j + 1]) & (j + 1 < k)
        low &= p[j] <= np.maximum(p[j - 1], p[j + 1]) - p[j]
        brackets = [(t[i - 1], t[i + 1]) for i in j[low]]
        d2 = abs(p[0] - 2 * p[1] + p[2])
        if k > 1 and p[0] <= p[1] and p[0] <= abs(p[1] - p[0]) + d2:
            brackets.insert(0, (t[0], t[1]))
        d2 = abs(p[-1] - 2 * p[-2] + p[-3])
        if open_end and k == n and p[-1] <= p[-2] and p[-1] <= abs(p[-2] - p[-1]) + d2:
            brackets.append((t[-2], t[-1]))
    for lo, hi in brackets:
        res = minimize_scalar(
            force, bounds=(lo, hi), method="bounded", options={"xatol": 1e-12 * max(1.0, hi)}
        )
        t_min = float(res.x)
        if force(t_min) < 0.0:
            return float(brentq(force, lo, t_min, xtol=4 * EPS, rtol=4 * EPS))
    if k < n:
        return float(brentq(force, t[k - 1], t[k], xtol=4 * EPS, rtol=4 * EPS))
    return None


def solve_reference(
    ship: ShipParameters,
    load: MovingLoad,
    *,
    rtol: float = 1e-12,
    free_periods: float = 3.0,
    mass_reference: str = "virtual",
    tau: ArrayLike | None = None,
    method: str = "DOP853",
    samples_per_period: int = 64,
    dip_samples: int = 8,
) -> ReferenceResult:
    """One case with ``solve_ivp``: the same metrics as :func:`shipmodel.batch.solve_batch`.

    Integrates eqs. (18)-(19) (mass) or (1)-(2) with ``P = m g0`` (force) in physical time
    [s], with a terminal event where the contact force of eq. (17) [lbf] reaches zero, then the
    free vibration; times in the result are normalised by ``t1`` [s]. The event sees a sign
    change between the ends of accepted steps only; a shallower dip of ``P`` below zero inside
    a step is found on the dense output (:func:`first_loss_of_contact`, ``dip_samples`` per
    step), and the contact phase ends at its first crossing.

    Parameters
    ----------
    ship, load : the case
    rtol : relative tolerance of ``solve_ivp`` (``atol`` is ``rtol`` times the static scale)
    free_periods : free-vibration window in periods of the slowest mode of the bare hull
    tau : normalised times at which to return the series, or None
    method : the ``solve_ivp`` method (DOP853 as the oracle; RK45 for the benchmark baseline)
    samples_per_period : density of the dense-output scan for extremum candidates
    dip_samples : samples of ``P`` per accepted step of the contact phase, searched for a dip
        below zero between the steps' ends; 0: no search, the event alone
    """
    load.check_on(ship)
    is_mass = load.model == "mass"
    m, x0, v0, g0 = load.m, load.x0, load.v0, ship.g0
    m_eff = m if is_mass else 0.0
    t1 = float(contact_time(ship, x0, v0))
    z_st, th_st = (float(x) for x in static_equilibrium(ship, m, x0))
    w_hi = float(natural_frequencies(ship)[1])
    scale = np.array([abs(z_st), abs(th_st), abs(z_st) * w_hi, abs(th_st) * w_hi])
    atol = rtol * max(scale.max(), 1e-300) * np.ones(4)

    def rhs_contact(t, y):
        Lt = lever_arm(ship, x0, v0, t)
        z2, th2 = accelerations(ship, m_eff, m, v0, Lt, (y[0], y[1]), (y[2], y[3]))
        return [y[2], y[3], float(z2), float(th2)]

    def force_at(t, y):
        if not is_mass:
            return m * g0 + 0.0 * np.asarray(t)
        Lt = lever_arm(ship, x0, v0, t)
        z2, th2 = accelerations(ship, m_eff, m, v0, Lt, (y[0], y[1]), (y[2], y[3]))
        return contact_force(m, g0, v0, Lt, y[3], z2, th2)

    def event(t, y):
        return float(force_at(t, y))

    event.terminal, event.direction = True, -1
    sol_c = solve_ivp(
        rhs_contact,
        (0.0, t1),
        [z_st, th_st, 0.0, 0.0],
        method=method,
        rtol=rtol,
        atol=atol,
        dense_output=True,
        events=event if is_mass else None,
    )
    if not sol_c.success:
        raise RuntimeError(f"solve_ivp failed in the contact phase: {sol_c.message}")
    separated = bool(is_mass and sol_c.t_events[0].size > 0)
    t_end = float(sol_c.t_events[0][0]) if separated else t1
    if is_mass and dip_samples > 0:  # a dip of P below zero inside a step: unseen by the event
        ts = step_samples(sol_c.t, dip_samples)
        if separated:
            ts = ts[:-1]  # the last sample is the event's own crossing
        t_dip = first_loss_of_contact(
            lambda s: float(force_at(s, sol_c.sol(s))),
            ts,
            force_at(ts, sol_c.sol(ts)),
            open_end=not separated,
        )
        if t_dip is not None and t_dip < t_end:
            separated, t_end = True, t_dip
    y_end = sol_c.sol(t_end)

    def rhs_free(t, y):
        z2, th2 = accelerations(ship, 0.0, 0.0, 0.0, 0.0, (y[0], y[1]), (y[2], y[3]))
        return [y[2], y[3], float(z2), float(th2)]

    window = float(free_duration(ship, free_periods))
    t_stop = t_end + window
    if tau is not None:
        t_stop = max(t_stop, float(np.max(tau)) * t1)
    sol_f = solve_ivp(
        rhs_free, (t_end, t_stop), y_end, method=method, rtol=rtol, atol=atol, dense_output=True
    )
    if not sol_f.success:
        raise RuntimeError(f"solve_ivp failed in the free phase: {sol_f.message}")

    period = 2 * np.pi / w_hi

    def grid(a, b):
        return np.linspace(a, b, max(65, int(np.ceil((b - a) / period * samples_per_period)) + 1))

    tc, tf = grid(0.0, t_end), grid(t_end, t_end + window)

    def extremum(sol, ts, comp, scale, sign):
        def f(s):
            return sign * sol.sol(s)[comp] / scale

        def df(s):
            return sign * sol.sol(s)[comp + 2] / scale

        return _refine_max(f, ts, f(ts), df)

    met: dict[str, float] = {}
    met["z_max_norm"], tz = extremum(sol_c, tc, 0, z_st, 1.0)
    met["theta_max_norm"], tthmax = extremum(sol_c, tc, 1, th_st, 1.0)
    v, tthmin = extremum(sol_c, tc, 1, th_st, -1.0)
    met["theta_min_norm"] = -v
    met["theta_absmax_norm"] = max(met["theta_max_norm"], -met["theta_min_norm"])
    met["tau_theta_absmax"] = (
        tthmax if met["theta_max_norm"] >= -met["theta_min_norm"] else tthmin
    ) / t1
    met["tau_z_max"] = tz / t1
    met["z_max_norm_free"], _ = extremum(sol_f, tf, 0, z_st, 1.0)
    a1, _ = extremum(sol_f, tf, 1, th_st, 1.0)
    a2, _ = extremum(sol_f, tf, 1, th_st, -1.0)
    met["theta_absmax_norm_free"] = max(a1, a2)
    weight = m * g0

    def p_ratio(s):
        return force_at(s, sol_c.sol(s)) / weight

    pr = p_ratio(tc)
    met["P_max_ratio"], _ = _refine_max(p_ratio, tc, pr)
    pmin, tpmin = _refine_max(lambda s: -p_ratio(s), tc, -pr)
    met["P_min_ratio"] = 0.0 if separated else -pmin
    met["tau_P_min"] = (t_end if separated else tpmin) / t1
    met.update(
        z_st=z_st,
        theta_st=th_st,
        t1=t1,
        v0_norm=v0 / np.sqrt(ship.L * g0),
        mass_ratio=m / ship.reference_mass(mass_reference),
        separated=separated,
        tau_sep=t_end / t1 if separated else float("nan"),
    )
    series = None
    if tau is not None:
        tq = np.asarray(tau, float) * t1
        in_c = tq <= t_end
        y = np.where(in_c, sol_c.sol(np.minimum(tq, t_end)), sol_f.sol(np.maximum(tq, t_end)))
        tc_q = np.minimum(tq, t_end)
        P = np.where(in_c, force_at(tc_q, sol_c.sol(tc_q)), 0.0)
        series = dict(
            t=tq,
            z=y[0],
            theta=y[1],
            zdot=y[2],
            thetadot=y[3],
            P=P,
            z_norm=y[0] / z_st,
            theta_norm=y[1] / th_st,
            P_norm=P / (ship.reference_mass(mass_reference) * g0),
            P_ratio=P / weight,
            phase=np.where(in_c, 0, 1).astype(np.int8),
        )
    return ReferenceResult(metrics=met, series=series)
