"""Metrics of several loads derived from the ``solve_ivp`` reference alone: an oracle for the
tests (not a test module).

:func:`shipmodel.loads.solve_reference_loads` (DOP853, one case at a time) returns the state
and the contact forces at requested times, but no metrics. :func:`reference_metrics` derives
the metrics of docs/model.md ("Metrics and windows", "Per-load and per-case results") from
such samples, by its own route, sharing nothing with the batch solvers but the model:

1. the run is cut at the kinematic instants (:func:`shipmodel.loads.kinematic_instants`), at
   the end of the free window and at every loss of contact the reference reports; each piece
   is sampled on its own uniform grid, its ends taken 64 ulps inside (the coefficients jump
   at the instants, so each side's limit is sampled on its own side, as a one-sided limit:
   the batch solver's pieces include both ends). The spacing is ``h = min(STEP, RATE_STEP /
   rho)``, with ``rho`` the largest eigenvalue modulus of the first-order system matrix
   ``[[0, I], [-M^-1 K, -M^-1 Cd]]`` on the piece (from :func:`shipmodel.loads.system_matrices`
   at 5 times of it; below 6 /s for the hulls within +-30 % of eq. 22, so ``h = STEP``
   there);
2. each quantity (``z / z_st``, ``theta / theta_st``, ``P_i / (m_i g0)``) is maximised over
   its window: every sample local maximum of a piece within ``BAND`` of the best sample is a
   candidate (a piece end is one when it beats its neighbour), its bracket the two intervals
   beside it;
3. the reference is run again, sampled at ``FINE = 13`` points across every bracket (spacing
   ``h / 6``), and the degree-8 polynomial through the 9 samples nearest the best is maximised
   by :func:`scipy.optimize.minimize_scalar` (bounded). Its error is
   ``|f^(9)| / 9! * prod_k |t - t_k|``, about ``(r h / 6)^9 * 5e-4`` of the quantity's scale
   for a quantity whose derivatives grow like ``r^k``. ``r`` is not the system's eigenvalue
   modulus: a fast heavy mass makes the coefficients (``Lt_i^2``, ``u_i' Lt_i``) change on the
   time scale of its passage, and the contact force of ``test_loads_batch.PATHS
   ["separation"]`` (50 slug at 60 ft/s) has ``r ~ 25 /s`` where ``rho = 5 /s``; the error
   is then 2e-16, and below 1e-12 up to ``r = 100 /s``. The sampled maximum alone is off by
   about ``(r h)^2 / 8`` of the local amplitude, 0.8 % at ``r = 25 /s``: the band (5 %)
   covers it, and a refinement that gains more than ``BAND / 4`` of the range over its
   bracket's best sample raises (the first pass would then be too coarse to trust).

The quasi-static envelope (``z_qs_max_norm``, ``theta_qs_absmax_norm``) is ``K^-1 F(t)`` with
``F`` of :func:`shipmodel.loads.system_matrices`, every load counted until its departure; it
is a quadratic in ``t`` on each piece and is maximised exactly (no integration).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from shipmodel import ShipParameters
from shipmodel.loads import (
    DeckLoad,
    LoadsResult,
    kinematic_instants,
    solve_reference_loads,
    system_matrices,
)
from shipmodel.model import free_duration, stiffness_entries

STEP = 0.01  # [s] the largest sample spacing inside a piece (see the module docstring)
RATE_STEP = 0.05  # [-] the largest rho h
BAND = 0.05  # candidates: within 5 % of the range of the best sample (see the module)
NODES = 9  # samples of the local interpolant (degree 8)
FINE = 13  # samples of the second pass across a bracket of two first-pass intervals


@dataclass
class ReferenceRun:
    """The reference solution of one case and the metrics derived from it.

    Attributes
    ----------
    series : the reference at the requested ``times`` (or None)
    at : the reference at the requested ``extra`` times (or None)
    metrics : case metrics named as in :data:`shipmodel.batch.METRICS` (normalised [-]),
        plus ``t_contact`` [s], the end of the contact phase
    load_metrics : per load, lists ``P_min_ratio``, ``P_max_ratio`` [-], ``separated``,
        ``t_sep`` [s] (NaN if not) and ``t_leave`` [s] (the kinematic departure, inf if none)
    """

    series: LoadsResult | None
    at: LoadsResult | None
    metrics: dict[str, float]
    load_metrics: dict[str, list]


def _inside(a: float, b: float, n: int) -> np.ndarray:
    """``n + 1`` equally spaced points from ``a`` to ``b``, the ends moved 64 ulps inside."""
    t = np.linspace(a, b, n + 1)
    t[0] = a + 64 * np.spacing(max(abs(a), 1.0))
    t[-1] = b - 64 * np.spacing(max(abs(b), 1.0))
    return t


def _marks(ship: ShipParameters, loads: list[DeckLoad], t_end: float, extra=()) -> list[float]:
    """0, ``t_end`` and the kinematic instants and ``extra`` times between them [s]."""
    ms = {0.0, float(t_end)}
    for ld in loads:
        for tm in kinematic_instants(ld.x0, ld.v0, ld.a, ld.t_start, ship.L):
            ms.add(float(tm))
    ms.update(float(x) for x in extra)
    return sorted(x for x in ms if 0 <= x <= t_end)


def _part(res: LoadsResult, a: int, b: int | None) -> LoadsResult:
    """The samples ``a:b`` of a reference result."""
    return LoadsResult(
        t=res.t[a:b], z=res.z[a:b], theta=res.theta[a:b], zdot=res.zdot[a:b],
        thetadot=res.thetadot[a:b], P=res.P[:, a:b], z_st=res.z_st, theta_st=res.theta_st,
        separated=res.separated, t_sep=res.t_sep, t_leave=res.t_leave,
    )  # fmt: skip


def _brackets(pieces: list[tuple[np.ndarray, np.ndarray]]) -> tuple[float, list]:
    """The best sample of a quantity over its window, given as (times, values) per piece, and
    the brackets ``(lo, hi)`` around the sample maxima worth refining (see the module)."""
    pieces = [(t, f) for t, f in pieces if t.size]
    if not pieces:
        return math.nan, []
    allf = np.concatenate([f for _, f in pieces])
    best, spread = float(allf.max()), float(allf.max() - allf.min())
    if spread <= 1e-13 * max(1.0, abs(best)):
        return best, []  # constant (a force's ratio, a hull at rest): the samples are exact
    out = []
    for t, f in pieces:
        peak = np.r_[True, f[1:] >= f[:-1]] & np.r_[f[:-1] >= f[1:], True]
        for j in np.nonzero(peak & (f >= best - BAND * spread))[0]:
            out.append((t[max(j - 1, 0)], t[min(j + 1, t.size - 1)]))
    return best, out


def _local_max(t: np.ndarray, f: np.ndarray) -> float:
    """Maximum of ``f`` sampled on the uniform ``t`` (a bracket): the degree-8 interpolant
    through the 9 samples nearest the best one, maximised over the two intervals beside it."""
    j = int(np.argmax(f))
    lo = min(max(j - NODES // 2, 0), t.size - NODES)
    tt, ff = t[lo : lo + NODES], f[lo : lo + NODES]
    mid, half = 0.5 * (tt[0] + tt[-1]), 0.5 * (tt[-1] - tt[0])
    c = np.polynomial.chebyshev.chebfit((tt - mid) / half, ff, NODES - 1)
    a, b = t[max(j - 1, 0)], t[min(j + 1, t.size - 1)]
    res = minimize_scalar(
        lambda s: -np.polynomial.chebyshev.chebval((s - mid) / half, c),
        bounds=(a, b), method="bounded", options={"xatol": 1e-15 * max(1.0, b)},
    )  # fmt: skip
    return max(float(-res.fun), float(f[j]))


def reference_metrics(
    ship: ShipParameters,
    loads: list[DeckLoad],
    t_end: float,
    *,
    times: np.ndarray | None = None,
    extra: np.ndarray | None = None,
    rtol: float = 1e-12,
    free_periods: float = 3.0,
) -> ReferenceRun:
    """The reference run of one case (DOP853 at ``rtol``, from 0 to ``t_end`` [s]) and its
    metrics, derived as the module docstring says.

    ``times`` [s]: where to return the series; ``extra`` [s]: further times whose state and
    forces are returned in ``at`` (e.g. the instants of the batch solver's extrema). Metrics:
    ``z_max_norm``, ``theta_max_norm``, ``theta_min_norm``, ``theta_absmax_norm`` (contact
    phase), ``z_max_norm_free``, ``theta_absmax_norm_free`` (free window; NaN when a load
    stays), ``P_min_ratio``, ``P_max_ratio`` (extremes over the loads), ``z_qs_max_norm``,
    ``theta_qs_absmax_norm``, ``z_st``, ``theta_st``, ``separated``, ``t1``, ``t_contact``.
    """
    n = len(loads)
    window = float(free_duration(ship, free_periods))
    leave = [float(kinematic_instants(ld.x0, ld.v0, ld.a, ld.t_start, ship.L)[2]) for ld in loads]
    ext = np.zeros(0) if extra is None else np.asarray(extra, float).ravel()
    out_t = np.zeros(0) if times is None else np.asarray(times, float).ravel()

    def contact_end(gone: list[float]) -> float:
        return max(gone) if all(math.isfinite(g) for g in gone) else t_end

    def solve(gone: list[float], seps: list[float]):
        marks = _marks(ship, loads, t_end, seps + [contact_end(gone) + window])
        grids = []
        for a, b in pairwise(marks):
            h = min(STEP, RATE_STEP / _rate(ship, loads, gone, a, b))
            grids.append(_inside(a, b, max(NODES, math.ceil((b - a) / h))))
        every = np.concatenate(grids + [ext, out_t])
        res = solve_reference_loads(
            ship, loads, t_end=t_end, rtol=rtol, free_periods=free_periods, times=every
        )
        return marks, grids, res

    marks, grids, run = solve(leave, [])
    gone = [s if sep else tl for s, sep, tl in zip(run.t_sep, run.separated, leave, strict=True)]
    if any(run.separated):  # the coefficients also jump where a mass leaves: cut there too
        seps = [s for s, sep in zip(run.t_sep, run.separated, strict=True) if sep]
        marks, grids, run = solve(gone, seps)
    k = sum(g.size for g in grids)
    at = _part(run, k, k + ext.size) if ext.size else None
    series = _part(run, k + ext.size, None) if times is not None else None
    z_st, th_st = run.z_st, run.theta_st
    all_gone = all(math.isfinite(g) for g in gone)
    t_contact = contact_end(gone)
    t1 = max(leave) if all(math.isfinite(tl) for tl in leave) else t_end
    weights = [ld.m * ship.g0 for ld in loads]

    def values(res: LoadsResult, key: str, sign: float) -> np.ndarray:
        if key == "z":
            return sign * res.z / z_st
        if key == "theta":
            return sign * res.theta / th_st
        return sign * res.P[int(key)] / weights[int(key)]

    # the quantities: (quantity, sign, which pieces, by their start a [s])
    def contact(a: float) -> bool:
        return a < t_contact

    def free(a: float) -> bool:
        return all_gone and t_contact <= a < t_contact + window

    asks = {
        "z_max_norm": ("z", 1.0, contact),
        "theta_max_norm": ("theta", 1.0, contact),
        "theta_min_norm": ("theta", -1.0, contact),
        "z_max_free": ("z", 1.0, free),
        "theta_max_free": ("theta", 1.0, free),
        "theta_min_free": ("theta", -1.0, free),
    }
    for i in range(n):  # a piece that starts while load i is on the deck
        asks[f"P_max_{i}"] = (str(i), 1.0, lambda a, i=i: a < gone[i])
        asks[f"P_min_{i}"] = (str(i), -1.0, lambda a, i=i: a < gone[i])
    bounds = np.cumsum([0] + [g.size for g in grids])
    best, brackets, spread = {}, {}, {}
    for name, (key, sign, sel) in asks.items():
        f = values(run, key, sign)
        pcs = [
            (grids[j], f[bounds[j] : bounds[j + 1]])
            for j, (a, _) in enumerate(pairwise(marks)) if sel(a)
        ]  # fmt: skip
        best[name], brackets[name] = _brackets(pcs)
        spread[name] = np.ptp(np.concatenate([f for _, f in pcs])) if pcs else 0.0
    # the second pass: FINE samples across each bracket
    fine = [np.linspace(lo, hi, FINE) for name in asks for lo, hi in brackets[name]]
    if fine:
        second = solve_reference_loads(
            ship, loads, t_end=t_end, rtol=rtol, free_periods=free_periods,
            times=np.concatenate(fine),
        )  # fmt: skip
        if second.separated != run.separated:
            raise AssertionError("the reference's two runs disagree on the losses of contact")
    got, pos = {}, 0
    for name, (key, sign, _) in asks.items():
        v = best[name]
        for lo, hi in brackets[name]:
            tt, ff = np.linspace(lo, hi, FINE), values(second, key, sign)[pos : pos + FINE]
            r = _local_max(tt, ff)
            if r - max(ff[0], ff[FINE // 2], ff[-1]) > 0.25 * BAND * spread[name]:
                raise AssertionError(f"{name}: the first pass is too coarse near t = {lo:.6g}")
            v = max(v, r)
            pos += FINE
        got[name] = v
    met = {
        "z_max_norm": got["z_max_norm"],
        "theta_max_norm": got["theta_max_norm"],
        "theta_min_norm": -got["theta_min_norm"],
        "theta_absmax_norm": max(got["theta_max_norm"], got["theta_min_norm"]),
        "z_max_norm_free": got["z_max_free"],
        "theta_absmax_norm_free": max(got["theta_max_free"], got["theta_min_free"]),
    }
    p_min = [0.0 if run.separated[i] else -got[f"P_min_{i}"] for i in range(n)]
    p_max = [got[f"P_max_{i}"] for i in range(n)]
    met.update(
        P_min_ratio=min(p_min),
        P_max_ratio=max(p_max),
        z_st=z_st,
        theta_st=th_st,
        separated=any(run.separated),
        t1=t1,
        t_contact=t_contact,
    )
    met.update(_quasi_static(ship, loads, leave, t1, z_st, th_st))
    lm = {
        "P_min_ratio": p_min,
        "P_max_ratio": p_max,
        "separated": list(run.separated),
        "t_sep": list(run.t_sep),
        "t_leave": leave,
    }
    return ReferenceRun(series, at, met, lm)


def _rate(ship, loads, gone, a: float, b: float) -> float:
    """The largest eigenvalue modulus [1/s] of the first-order system on ``[a, b]`` (at 5
    times), the loads on the deck until ``gone``."""
    K = np.array(stiffness_entries(ship), float).reshape(2, 2)
    rho = 0.0
    for t in _inside(a, b, 4):
        M, Cd, _ = system_matrices(ship, loads, [t < g for g in gone], t)
        top = np.hstack([np.zeros((2, 2)), np.eye(2)])
        A = np.vstack([top, np.hstack([-np.linalg.solve(M, K), -np.linalg.solve(M, Cd)])])
        rho = max(rho, float(np.abs(np.linalg.eigvals(A)).max()))
    return rho


def pairwise(x: list[float]) -> list[tuple[float, float]]:
    """Consecutive pairs of ``x``."""
    return list(zip(x[:-1], x[1:], strict=True))


def _quasi_static(ship, loads, leave, t1, z_st, th_st) -> dict[str, float]:
    """``K^-1 F(t)`` over ``[0, t1]``, every load counted until its departure (whether or not
    it lost contact), normalised by the static state and at least 1 (docs/model.md).

    Between kinematic instants every ``u_i`` is quadratic in ``t`` and ``u_i''`` constant, so
    ``F`` and ``K^-1 F`` are quadratics: the parabola through three points of a piece is
    exact, and its extremum lies at an end of the piece or at its vertex."""
    K = np.array(stiffness_entries(ship), float).reshape(2, 2)

    def qs(t: float) -> np.ndarray:
        _, _, F = system_matrices(ship, loads, [t < tl for tl in leave], t)
        return np.linalg.solve(K, F) / np.array([z_st, th_st])

    zq, thq = -math.inf, -math.inf
    for a, b in pairwise(_marks(ship, loads, t1)):
        t3 = _inside(a, b, 2)
        vals = np.array([qs(t) for t in t3])  # (3, 2): z / z_st, theta / theta_st
        for row in (0, 1):
            c = np.polyfit(t3, vals[:, row], 2)
            cand = list(vals[[0, 2], row])
            if c[0] != 0 and a < -c[1] / (2 * c[0]) < b:
                cand.append(float(np.polyval(c, -c[1] / (2 * c[0]))))
            if row == 0:
                zq = max(zq, *cand)
            else:
                thq = max(thq, *(abs(x) for x in cand))
    return {"z_qs_max_norm": max(1.0, zq), "theta_qs_absmax_norm": max(1.0, thq)}
