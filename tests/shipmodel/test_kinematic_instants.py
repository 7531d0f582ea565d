"""Issue #13: the kinematic instants of a load are only those it reaches while on the deck.

A braking load that passes the bow or the stern before its speed reaches zero never stops, so
the stop it would have made beyond the deck neither ends the run nor cuts a piece. Oracles: the
departure as the root of the kinematics' quadratic, solved here by hand, and the bare hull's
slowest undamped period from the eigenvalues of ``M0^-1 K`` (numpy, not the solver's own
frequencies). The step budget ``solver.max_steps`` covers the whole run of a case.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from shipmodel import LoadCases, SolverError, SolverSettings, paper_ship, solve
from shipmodel import loads as loads_module
from shipmodel.loads import DeckLoad, solve_reference_loads

SHIP = paper_ship()
FREE_PERIODS = SolverSettings().free_periods


def slowest_period() -> float:
    """The bare hull's slowest undamped period [s]: 2 pi / sqrt of the smallest eigenvalue of
    ``M0^-1 K`` (eq. 22's matrices as printed, signs kept)."""
    s = SHIP
    M0 = np.array([[s.a, -s.d], [-s.D, s.A]])
    K = np.array([[s.c, -s.g], [-s.G, s.C]])
    w2 = np.linalg.eigvals(np.linalg.solve(M0, K)).real
    return 2.0 * math.pi / math.sqrt(w2.min())


def departure_by_hand(x0: float, v0: float, a: float) -> float:
    """The first root of ``x0 + v0 t + a t^2 / 2 = X`` [s], ``X`` the bow (``v0 > 0``) or the
    stern (``v0 < 0``), by the textbook formula ``t = (-v0 +- sqrt(v0^2 + 2 a (X - x0))) / a``
    (the smaller positive root)."""
    end = SHIP.L if v0 > 0 else 0.0
    disc = v0 * v0 + 2.0 * a * (end - x0)
    assert disc >= 0, "the load must reach that end"
    roots = [(-v0 + sg * math.sqrt(disc)) / a for sg in (1.0, -1.0)]
    return min(r for r in roots if r > 0)


# x0 [ft], v0 [ft/s], a [ft/s^2]: each brakes, and leaves before it would stop (v0 / |a|)
LEAVING_BRAKERS = [
    (0.8, 14.0, -4.0),  # over the bow at 1.754 s; it would stop at 3.5 s
    (0.8, 14.0, -1.0),  # over the bow; it would stop at 14 s
    (0.8, -10.0, 1.0),  # over the stern; it would stop at 10 s
]


@pytest.mark.parametrize(("x0", "v0", "a"), LEAVING_BRAKERS)
def test_a_braking_load_that_leaves_ends_the_run_after_its_departure(x0, v0, a):
    """``t_end = max(t_leave + 3 T, 2 t_leave)`` with ``t_leave`` the quadratic's root: the
    README's rule (the last kinematic instant, and at least twice it when every load leaves).
    Fails on the code before the fix, which ended the run after the phantom stop."""
    t_leave = departure_by_hand(x0, v0, a)
    assert t_leave < abs(v0 / a)  # it leaves before its speed reaches zero
    if (x0, v0, a) == (0.8, 14.0, -4.0):
        assert t_leave == pytest.approx(1.754, abs=5e-4)  # the figure
    expected = max(t_leave + FREE_PERIODS * slowest_period(), 2.0 * t_leave)
    load = DeckLoad("mass", 10.0, x0, v0=v0, a=a)
    res = solve(LoadCases.from_cases(SHIP, [[load]]), tau=np.linspace(0, 2, 21))
    # rel 1e-12: the root and the eigenvalues by two routes, each to a few ulps
    assert res.metrics["t_end"][0] == pytest.approx(expected, rel=1e-12)
    start, stop, leave = loads_module.kinematic_instants(x0, v0, a, 0.0, SHIP.L)
    assert stop == np.inf and leave == pytest.approx(t_leave, rel=1e-13)
    assert res.metrics["t1"][0] == pytest.approx(t_leave, rel=1e-12)
    assert res.load_metrics["t_leave"][0, 0] == pytest.approx(t_leave, rel=1e-12)
    assert res.load_metrics["departure"][0, 0] == (0 if v0 > 0 else 1)  # bow, stern
    # the reference solver's default end: free_periods after the last instant on the deck
    ref = solve_reference_loads(SHIP, [load], samples=3, rtol=1e-8)
    assert ref.t[-1] == pytest.approx(t_leave + FREE_PERIODS * slowest_period(), rel=1e-12)


def test_a_load_that_stops_on_the_deck_keeps_its_stop():
    """The landing roll-out that parks: its stop is a kinematic instant, it never leaves."""
    x0, v0, a = 0.5, 25.0, -30.0
    start, stop, leave = loads_module.kinematic_instants(x0, v0, a, 0.0, SHIP.L)
    assert leave == np.inf and stop == pytest.approx(v0 / -a, rel=1e-15)
    res = solve(LoadCases.from_cases(SHIP, [[DeckLoad("mass", 10.0, x0, v0, a)]]))
    t_end = v0 / -a + FREE_PERIODS * slowest_period()
    assert res.metrics["t_end"][0] == pytest.approx(t_end, rel=1e-12)
    assert res.metrics["t1"][0] == res.metrics["t_end"][0]  # it stays: t1 = t_end


def test_a_very_gentle_braking_load_that_leaves_costs_a_constant_speed_load():
    """``a = -0.001`` would stop after 14,000 s: before the fix it ran for minutes. It leaves
    after 1.31 s, so its run and its steps are those of the constant-speed load."""
    settings = SolverSettings()

    def run(a: float):
        cases = LoadCases.from_cases(SHIP, [[DeckLoad("mass", 10.0, 0.8, 14.0, a)]])
        t0 = time.perf_counter()
        res = solve(cases, settings, general=True)
        return res, time.perf_counter() - t0

    gentle, t_gentle = run(-0.001)
    steady, t_steady = run(0.0)
    assert gentle.metrics["n_steps"][0] <= 1.5 * steady.metrics["n_steps"][0]
    assert gentle.metrics["t_end"][0] == pytest.approx(steady.metrics["t_end"][0], rel=1e-4)
    # wall time, loose: the machine is shared; before the fix this took minutes
    assert t_gentle < 10.0 * t_steady + 5.0


def test_a_case_beyond_the_step_budget_fails_at_once():
    """A gentle take-off from rest (``a = 1e-4`` ft/s^2, leaving after about 600 s) needs tens
    of thousands of steps in total: with ``max_steps = 10000`` it fails before any step is
    taken, naming the case and the budget; alone, the other case solves."""
    slow = [DeckLoad("mass", 10.0, 1.0, a=1e-4)]
    fine = [DeckLoad("mass", 10.0, 1.0, a=20.0)]
    settings = SolverSettings(max_steps=10_000)
    t0 = time.perf_counter()
    with pytest.raises(SolverError, match=r"case 1 needs \d+ steps over its run.*max_steps=10000"):
        solve(LoadCases.from_cases(SHIP, [fine, slow]), settings)
    assert time.perf_counter() - t0 < 5.0
    ok = solve(LoadCases.from_cases(SHIP, [fine]), settings)
    assert np.isfinite(ok.metrics["z_max_norm"][0])


def test_the_budget_counts_every_piece_of_a_run():
    """Each piece of a run under the budget, the whole run above it, still fails: the steps of
    every piece are summed."""
    load = [DeckLoad("mass", 10.0, 1.0, a=0.05, t_start=0.5)]
    cases = LoadCases.from_cases(SHIP, [load])
    n = int(solve(cases).metrics["n_steps"][0])
    with pytest.raises(SolverError, match="max_steps"):
        solve(cases, SolverSettings(max_steps=n - 1))
    assert solve(cases, SolverSettings(max_steps=n)).metrics["n_steps"][0] == n


def test_a_driven_force_takes_the_tangential_push_too():
    """The deck's push ``m a`` acts at deck height whatever the vertical model: a driven force
    load and a driven mass add the same ``m h u''`` to eq. (2)'s right-hand side."""
    from shipmodel.loads import system_matrices

    for model in ("mass", "force"):
        driven = DeckLoad(model, 10.0, 4.0, a=6.0, driven=True, h=2.0)
        rolling = DeckLoad(model, 10.0, 4.0, a=6.0, h=2.0)
        _, _, f_d = system_matrices(SHIP, [driven], [True], 0.5)
        _, _, f_r = system_matrices(SHIP, [rolling], [True], 0.5)
        np.testing.assert_allclose(f_d - f_r, [0.0, 10.0 * 2.0 * 6.0], rtol=1e-14)
    # and in the batch: a driven force's pitch differs from a rolling one's
    base = dict(m=10.0, x0=2.0, a=20.0, t_start=0.5, h=1.0)
    res = solve(
        LoadCases.from_cases(SHIP, [[DeckLoad("force", driven=d, **base)] for d in (True, False)])
    )
    assert res.metrics["theta_max_norm"][0] != res.metrics["theta_max_norm"][1]


def test_a_load_parked_for_an_hour_takes_the_steps_of_its_transient_only():
    """Issue #12: a launch sequence with 3000 s between launches parks the later aircraft for
    50 minutes. Once the hull's transient has decayed below a hundredth of rtol the parked
    rest is one exact step, so the run takes about as many steps as with 300 s between
    launches (the transient lasts about 125 s on the paper's ship), not the ~25,000 that
    sampling the parked pieces took. The oracle is an invariance: after the decay the hull
    is at rest under the parked weights, so every metric of a launch equals the 300 s
    case's to 1e-9 (the pieces start from the same static state to 1e-10 of the scale)."""
    def sequence(interval):
        return [
            DeckLoad("mass", 10.0, 2.0, a=20.0, t_start=0.5 + k * interval, h=1.0, driven=True)
            for k in range(3)
        ]

    settings = SolverSettings(max_steps=5_000)
    short, long = (
        solve(LoadCases.from_cases(SHIP, [sequence(iv)]), settings)
        for iv in (300.0, 3000.0)
    )
    assert long.metrics["n_steps"][0] <= short.metrics["n_steps"][0] + 100
    for k in ("z_max_norm", "theta_absmax_norm", "P_max_ratio", "P_min_ratio"):
        np.testing.assert_allclose(long.metrics[k], short.metrics[k], rtol=1e-9)
    for k in ("P_min_ratio", "P_max_ratio"):
        np.testing.assert_allclose(long.load_metrics[k], short.load_metrics[k], rtol=1e-9)
