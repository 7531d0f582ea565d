"""The extension seam of the state (:mod:`shipmodel.solver.blocks`): extra first-order states
declared by a block outside the package, through every kernel, against solutions found by
routes that share nothing with the solver but the model's matrices.

The block here is a first-order filter of the heave,

    x' = -(x - z) / T + z',        and, two-way, + kappa x on the left of the heave equation,

- one-way (``kappa = 0``): whatever the hull does, ``(x - z)' = -(x - z) / T``, so
  ``x(t) = z(t) + delta exp(-t / T)`` from ``x(0) = z(0) + delta``: a closed form for every
  case (moving masses, a loss of contact, parked loads, the free vibration), every kernel;
- two-way, a moving force: constant coefficients and a forcing linear in ``t``, so the
  augmented system ``y' = A y + b0 + b1 t`` has the solution ``expm(A t) (y0 - y_p(0)) +
  y_p(t)`` (``scipy.linalg.expm``, the particular solution by ``numpy.linalg.solve``), then
  the free vibration ``expm(A (t - t1)) y(t1)``;
- two-way, a moving mass (with eq. 16's term, which takes the ``rk`` kernel): ``solve_ivp``
  (DOP853, rtol 1e-12) on the augmented equations built from
  :func:`shipmodel.loads.system_matrices`, in segments between the kinematic instants.

Tolerances: the solver's target, rtol of the scales (the static heave for ``z`` and ``x``,
the static pitch for ``theta``), except where the route is exact on both sides (1e-10).
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from shipmodel import LoadCases, SolverSettings, StateBlock, paper_ship, solve
from shipmodel.loads import DeckLoad, kinematic_instants, system_matrices
from shipmodel.model import stiffness_entries
from shipmodel.solver import Terms

SHIP = paper_ship()
TAU = np.linspace(0.0, 2.0, 121)
T_FILTER = 0.4  # [s]: slower than the hull's modes (about 1.6 s and 0.3 s periods)


class Filter(StateBlock):
    """``x' = -(x - z) / T + z'`` [ft], from ``x(0) = z(0) + delta``, with ``kappa x`` [lbf]
    on the left of the heave equation; reports ``x_filter``."""

    size = 1
    quantity_names = ("x_filter",)

    def __init__(self, n: int, delta: float = 0.0, kappa: float = 0.0) -> None:
        self.T, self.delta, self.kappa = (np.full(n, v) for v in (T_FILTER, delta, kappa))

    def take(self, idx):
        out = copy.copy(self)
        out.T, out.delta, out.kappa = (np.take(v, idx) for v in (self.T, self.delta, self.kappa))
        return out

    def initial(self, lc, q0):
        return (q0[0] + self.delta)[None, :]

    def terms(self, lc, mode, t0):
        n = len(t0)
        cx, ax = np.zeros((1, 2, 1, n)), np.zeros((1, 1, 1, n))
        xq, xv = np.zeros((1, 1, 2, n)), np.zeros((1, 1, 2, n))
        cx[0, 0, 0], ax[0, 0, 0] = self.kappa, -1.0 / self.T
        xq[0, 0, 0], xv[0, 0, 0] = 1.0 / self.T, 1.0
        return Terms(Cx=cx, Ax=ax, Xq=xq, Xv=xv, fx=np.zeros((1, 1, n)))

    def rate(self, lc, mode, t):
        return np.broadcast_to(1.0 / self.T, np.shape(t))

    def quantities(self, lc, mode, q, x, kin):
        return {"x_filter": [d[0] for d in x[:4]]}


CASES = {
    "paper_mass": [DeckLoad("mass", 10.0, 0.0, v0=20.0)],
    "paper_force": [DeckLoad("force", 10.0, 0.0, v0=20.0)],
    "launch": [DeckLoad("mass", 10.0, 2.0, a=20.0, t_start=0.5, h=1.0, driven=True)],
    "separation": [DeckLoad("mass", 0.3 * SHIP.a, 0.0, v0=3.0 * np.sqrt(SHIP.L * SHIP.g0))],
    "parked": [DeckLoad("force", 10.0, 12.0, v0=-6.0), DeckLoad("mass", 25.0, 9.0)],
}


def _solve(cases: list, block: Filter | None, kernel: str, rtol: float, theta_term=False):
    lc = LoadCases.from_cases(SHIP, cases, blocks=() if block is None else (block,))
    settings = SolverSettings(rtol=rtol, theta_term=theta_term)
    return solve(lc, settings, TAU, kernel=kernel, general=True)


@pytest.mark.parametrize("kernel", ["auto", "maps", "rk"])
def test_a_one_way_filter_follows_the_heave_in_closed_form(kernel):
    """``x - z = delta exp(-t / T)`` within rtol of the static heave, whatever the kernel and
    the case; the filter leaves the hull's motion as it is (the run without it, within
    rtol); its refined maximum over the contact phase with ``delta = 0`` is the heave's."""
    rtol, cases = 1e-8, list(CASES.values())
    bare = _solve(cases, None, kernel, rtol)
    delta = 0.2 * float(bare.metrics["z_st"][0])  # [ft]
    res = _solve(cases, Filter(len(cases), delta), kernel, rtol)
    for i, name in enumerate(CASES):
        s = res.series
        inside = np.isfinite(s["z"][i])
        t, scale = s["t"][i][inside], abs(float(bare.metrics["z_st"][i]))
        want = s["z"][i][inside] + delta * np.exp(-t / T_FILTER)
        np.testing.assert_allclose(s["x_filter"][i][inside], want, rtol=0, atol=rtol * scale,
                                   err_msg=name)  # fmt: skip
        np.testing.assert_allclose(s["z"][i], bare.series["z"][i], rtol=0, atol=rtol * scale,
                                   equal_nan=True, err_msg=name)  # fmt: skip
    flat = _solve(cases, Filter(len(cases)), kernel, rtol)
    z_max = flat.metrics["z_max_norm"] * flat.metrics["z_st"]
    np.testing.assert_allclose(flat.metrics["x_filter_max"], z_max, rtol=rtol)


def _augmented(load: DeckLoad, kappa: float):
    """``A (5, 5)`` and the forcing ``b0 + b1 t`` of the moving force with the two-way filter,
    ``y = [z, theta, z', theta', x]``, from the coefficients of eqs. (1)-(2)."""
    s = SHIP
    m0 = np.array([[s.a, -s.d], [-s.D, s.A]])
    c0 = np.array([[s.b, -s.e], [-s.E, s.B]])
    k = np.array(stiffness_entries(s), float).reshape(2, 2)
    a = np.zeros((5, 5))
    a[0, 2] = a[1, 3] = 1.0
    a[2:4, 0:2] = -np.linalg.solve(m0, k)
    a[2:4, 2:4] = -np.linalg.solve(m0, c0)
    a[2:4, 4] = -np.linalg.solve(m0, [kappa, 0.0])
    a[4] = [1.0 / T_FILTER, 0.0, 1.0, 0.0, -1.0 / T_FILTER]
    w = load.m * s.g0
    b0, b1 = np.zeros(5), np.zeros(5)
    b0[2:4] = np.linalg.solve(m0, [w, w * (s.Lg - load.x0)])
    b1[2:4] = np.linalg.solve(m0, [0.0, -w * load.v0])
    return a, b0, b1, k


@pytest.mark.parametrize("kernel", ["auto", "maps"])
def test_a_two_way_filter_under_a_moving_force_is_the_exponential_of_its_system(kernel):
    """A moving force with ``kappa x`` on the heave equation: ``z``, ``theta`` and ``x`` at
    every sample against ``expm`` of the augmented system and its particular solution, then
    the free vibration: within 1e-10 of the scales for the exact kernel (both exact: their
    rounding), within rtol for the step maps."""
    load, kappa = DeckLoad("force", 10.0, 0.0, v0=20.0), 0.3 * SHIP.c
    rtol = 1e-8
    res = _solve([[load]], Filter(1, kappa=kappa), kernel, rtol)
    a, b0, b1, k = _augmented(load, kappa)
    p1 = np.linalg.solve(a, -b1)  # y_p = p0 + p1 t: A p1 = -b1, A p0 = p1 - b0
    p0 = np.linalg.solve(a, p1 - b0)
    q0 = np.linalg.solve(k, [load.m * SHIP.g0, load.m * SHIP.g0 * (SHIP.Lg - load.x0)])
    y0 = np.array([q0[0], q0[1], 0.0, 0.0, q0[0]])
    t1 = (SHIP.L - load.x0) / load.v0
    y1 = scipy.linalg.expm(a * t1) @ (y0 - p0) + p0 + p1 * t1
    t = res.series["t"][0]
    want = np.stack([  # the load gone: the same matrix, no forcing
        scipy.linalg.expm(a * tj) @ (y0 - p0) + p0 + p1 * tj if tj <= t1
        else scipy.linalg.expm(a * (tj - t1)) @ y1
        for tj in t
    ], axis=1)  # fmt: skip
    tol = 1e-10 if kernel == "auto" else rtol
    for row, name, scale in ((0, "z", q0[0]), (1, "theta", q0[1]), (4, "x_filter", q0[0])):
        np.testing.assert_allclose(res.series[name][0], want[row], rtol=0, atol=tol * abs(scale),
                                   err_msg=name)  # fmt: skip


def _reference(loads: list[DeckLoad], kappa: float, t_end: float, times, theta_term: bool):
    """``solve_ivp`` (DOP853, rtol 1e-12) on ``M q'' + Cd q' + K q + [kappa x, 0] = F``,
    ``x' = -(x - z) / T + z'`` (:func:`shipmodel.loads.system_matrices`), in segments between
    the loads' kinematic instants (no loss of contact in the case used)."""
    k = np.array(stiffness_entries(SHIP), float).reshape(2, 2)
    leave = [float(kinematic_instants(ld.x0, ld.v0, ld.a, ld.t_start, SHIP.L)[2]) for ld in loads]
    f0 = sum(ld.m * SHIP.g0 * np.array([1.0, SHIP.Lg - ld.x0]) for ld in loads)
    q0 = np.linalg.solve(k, f0)

    def rhs(t, y):
        on = [t < tl for tl in leave]
        M, Cd, F = system_matrices(SHIP, loads, on, t, y[1], theta_term)
        qdd = np.linalg.solve(M, F - Cd @ y[2:4] - k @ y[:2] - [kappa * y[4], 0.0])
        return np.r_[y[2:4], qdd, -(y[4] - y[0]) / T_FILTER + y[2]]

    marks = sorted({0.0, t_end, *(ld.t_start for ld in loads), *leave} - {np.inf})
    y = np.r_[q0, 0.0, 0.0, q0[0]]
    out = np.full((5, len(times)), np.nan)
    for ta, tb in zip(marks[:-1], marks[1:], strict=True):
        if tb <= ta or ta >= t_end:
            continue
        sol = solve_ivp(rhs, (ta, tb), y, method="DOP853", rtol=1e-12, atol=1e-14,
                        dense_output=True)  # fmt: skip
        sel = (times >= ta) & (times <= tb)
        out[:, sel] = sol.sol(times[sel])
        y = sol.y[:, -1]
    return out, q0


@pytest.mark.parametrize(("kernel", "theta_term"), [("auto", False), ("rk", False), ("auto", True)])
@pytest.mark.slow
def test_a_two_way_filter_under_a_moving_mass_matches_the_reference(kernel, theta_term):
    """A catapult launch (a driven mass accelerating from rest, ``h = 1 ft``) with the two-way
    filter, through the step maps, the DOP853 loop, and with eq. (16)'s term (the loop): ``z``,
    ``theta`` and ``x`` within rtol of the scales of the reference."""
    loads = CASES["launch"]
    kappa, rtol = 0.3 * SHIP.c, 1e-8
    res = _solve([loads], Filter(1, kappa=kappa), kernel, rtol, theta_term)
    t = res.series["t"][0]
    t = t[t <= res.metrics["t_end"][0]]
    ref, q0 = _reference(loads, kappa, float(res.metrics["t_end"][0]), t, theta_term)
    for row, name, scale in ((0, "z", q0[0]), (1, "theta", q0[1]), (4, "x_filter", q0[0])):
        got = res.series[name][0][: t.size]
        np.testing.assert_allclose(got, ref[row], rtol=0, atol=rtol * abs(scale), err_msg=name)


class ResetFilter(Filter):
    """The one-way filter, with ``x := z`` at ``t_reset`` [s] (an instant of the block)."""

    def __init__(self, n: int, delta: float, t_reset: float) -> None:
        super().__init__(n, delta)
        self.t_reset = np.full(n, t_reset)

    def take(self, idx):
        out = super().take(idx)
        out.t_reset = np.take(self.t_reset, idx)
        return out

    def instants(self, lc):
        return self.t_reset[:, None]

    def transition(self, lc, t, status, y):
        at = t == self.t_reset  # a piece starts at the mark itself
        y = y.copy()
        y[4] = np.where(at, y[0], y[4])
        return status, y


class Landing(StateBlock):
    """A load off the deck (status 2) until ``t_land`` [s], and out of the static
    equilibrium; no states of its own (``size = 0``)."""

    size = 0

    def __init__(self, load: int, t_land: float) -> None:
        self.load, self.t_land = load, t_land

    def take(self, idx):
        return self

    def initial(self, lc, q0):
        return np.zeros((0, len(lc)))

    def static_load(self, lc):
        i, m = self.load, lc.m[:, self.load]
        return -np.stack([m * lc.g0, m * lc.g0 * (lc.Lg - lc.x0[:, i])])

    def instants(self, lc):
        return np.full((len(lc), 1), self.t_land)

    def terms(self, lc, mode, t0):
        z = np.zeros((1, 0, 0, len(t0)))
        return Terms(Cx=np.zeros((1, 2, 0, len(t0))), Ax=z, Xq=np.zeros((1, 0, 2, len(t0))),
                     Xv=np.zeros((1, 0, 2, len(t0))), fx=np.zeros((1, 0, len(t0))))  # fmt: skip

    def rate(self, lc, mode, t):
        return np.zeros(np.shape(t))

    def transition(self, lc, t, status, y):
        status = status.copy()
        now = status[:, self.load]
        status[:, self.load] = np.where(t < self.t_land, 2, np.where(now == 2, 0, now))
        return status, y


def test_a_blocks_instant_cuts_the_run_and_resets_its_state():
    """A reset of the filter at its own instant: ``x - z = delta exp(-t / T)`` before it, 0
    after it, within rtol of the static heave (the instant is a mark: the piece ends there)."""
    rtol, loads = 1e-8, CASES["launch"]
    bare = _solve([loads], None, "auto", rtol)
    delta, t_reset = 0.2 * float(bare.metrics["z_st"][0]), 0.9
    res = _solve([loads], ResetFilter(1, delta, t_reset), "auto", rtol)
    s = res.series
    inside = np.isfinite(s["z"][0])
    t = s["t"][0][inside]
    want = s["z"][0][inside] + np.where(t < t_reset, delta * np.exp(-t / T_FILTER), 0.0)
    scale = abs(float(bare.metrics["z_st"][0]))
    np.testing.assert_allclose(s["x_filter"][0][inside], want, rtol=0, atol=rtol * scale)


def test_a_load_that_lands_later_is_off_the_deck_until_then():
    """A block keeps a mass off the deck (and out of the static equilibrium) until ``t_land``
    [s], beside a parked one: before it the hull rests in the equilibrium with the parked one
    alone (a constant piece from its particular solution: to rounding), the landing load's
    contact force is 0 and it is not on the deck; after it the load weighs on the hull, which
    settles to the equilibrium with both (the damping of eq. 22, 40 periods of free window)."""
    loads, t_land = [DeckLoad("mass", 10.0, 3.0), DeckLoad("mass", 25.0, 9.0)], 2.0
    lc = LoadCases.from_cases(SHIP, [loads], blocks=(Landing(1, t_land),))
    res = solve(lc, SolverSettings(free_periods=40.0), np.linspace(0.0, 1.0, 201))
    k = np.array(stiffness_entries(SHIP), float).reshape(2, 2)
    g0 = SHIP.g0
    q_off = np.linalg.solve(k, [10.0 * g0, 10.0 * g0 * (SHIP.Lg - 3.0)])
    q_on = q_off + np.linalg.solve(k, [25.0 * g0, 25.0 * g0 * (SHIP.Lg - 9.0)])
    t, ls = res.series["t"][0], res.load_series
    before = t < t_land
    assert not ls["on_deck"][0, 1][before].any() and ls["on_deck"][0, 1][~before].all()
    np.testing.assert_array_equal(ls["P"][0, 1][before], 0.0)
    np.testing.assert_allclose(res.metrics["z_st"][0], q_off[0], rtol=1e-12)
    np.testing.assert_allclose(res.series["z"][0][before], q_off[0], rtol=1e-12)
    np.testing.assert_allclose(res.series["z"][0][-1], q_on[0], rtol=1e-4)


class HeavierContact(Landing):
    """A block that adds ``extra`` [lbf] to each mass's contact force on the deck (its
    derivatives unchanged), and nothing else."""

    def __init__(self, extra: float) -> None:
        self.extra = extra

    def static_load(self, lc):
        return None

    def instants(self, lc):
        return None

    def transition(self, lc, t, status, y):
        return status, y

    def contact(self, lc, mode, q, x, kin, P):
        return [np.where(mode.on & lc.is_mass, P[0] + self.extra, P[0]), *P[1:]]


def test_a_blocks_share_of_the_contact_force_moves_its_metrics_and_series():
    """The contact force a block adds reaches the series, the refined extremes of every load
    and the loss of contact: with ``extra = c`` the ratios move by ``c / (m g0)`` (the same
    peaks: the derivatives are the same), and with ``-0.9 m g0`` the launched mass leaves the
    deck where its force without the block first falls to ``0.9 m g0`` (bracketed by a fine
    series of the run without it)."""
    loads = CASES["launch"] + [DeckLoad("mass", 25.0, 9.0)]
    settings, tau = SolverSettings(rtol=1e-8), np.linspace(0.0, 1.0, 51)
    bare = solve(LoadCases.from_cases(SHIP, [loads]), settings, tau)
    extra = 0.05 * 10.0 * SHIP.g0
    res = solve(LoadCases.from_cases(SHIP, [loads], blocks=(HeavierContact(extra),)), settings, tau)
    w = np.array([10.0, 25.0]) * SHIP.g0
    for k in ("P_max_ratio", "P_min_ratio"):
        np.testing.assert_allclose(res.load_metrics[k][0], bare.load_metrics[k][0] + extra / w,
                                   rtol=1e-12, err_msg=k)  # fmt: skip
    on = bare.load_series["on_deck"][0]
    np.testing.assert_allclose(res.load_series["P"][0][on], bare.load_series["P"][0][on] + extra,
                               rtol=1e-12)  # fmt: skip
    cut = solve(LoadCases.from_cases(SHIP, [loads], blocks=(HeavierContact(-0.9 * w[0]),)),
                settings)  # fmt: skip
    assert cut.load_metrics["separated"][0].tolist() == [True, False]  # the parked one: 0.64 w
    fine = solve(LoadCases.from_cases(SHIP, [loads]), settings, np.linspace(0.0, 1.0, 4001))
    t, ratio = fine.series["t"][0], fine.load_series["P_ratio"][0, 0]
    i = int(np.argmax(ratio < 0.9))
    assert i > 0 and t[i - 1] <= cut.load_metrics["t_sep"][0, 0] <= t[i]
