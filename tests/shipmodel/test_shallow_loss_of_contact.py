"""A shallow loss of contact: a dip of ``P`` (eq. 17) below zero inside one accepted step.

The events of ``solve_ivp`` compare the signs at the ends of accepted steps, so a dip that
starts and ends within one step goes unseen. On the paper's ship a mass ``m = 0.1 a`` from the
stern at ``v0 / sqrt(L g0) = 1.784`` (44.358 ft/s) dips to about -2.7e-4 of its weight near
``tau = 0.96`` (found by scanning ``v0`` in steps of 0.001 ``sqrt(L g0)``: from 1.7835 to about
1.786 both ``solve_ivp`` references used to keep it on the deck while both batch solvers
separated it, and ``theta_min_norm`` / ``z_max_norm_free`` then differed by 0.06 / 0.04).
With a second mass rolling aft, ``v0 / sqrt(L g0) = 1.854`` (46.099 ft/s) dips to -3.1e-4 the
same way in the several-loads reference.

The oracles here, beside the batch solvers (an independent method: step maps and Hermite
refinement):

- the brute force of :func:`_brute_force`, written here: DOP853 at rtol 1e-13 with steps of at
  most 0.5 ms, so that about ten step ends fall inside each half of the dip (its half-width is
  about 5 ms) and the plain terminal event sees the sign change. It shares the hull's matrices
  and the loads' kinematics (through :func:`shipmodel.loads.system_matrices`) and writes the
  contact force of eq. (17) itself;
- functions whose dips are known exactly, for the search itself
  (:func:`shipmodel.reference.first_loss_of_contact`).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from shipmodel import (
    CaseArrays,
    LoadCases,
    MovingLoad,
    paper_ship,
    solve,
    solve_batch,
    solve_reference,
)
from shipmodel.loads import (
    DeckLoad,
    kinematic_instants,
    kinematics,
    solve_reference_loads,
    system_matrices,
)
from shipmodel.model import stiffness_entries
from shipmodel.reference import first_loss_of_contact
from tests.oracle import generate_shallow

SHIP = paper_ship()
V_REF = math.sqrt(SHIP.L * SHIP.g0)  # [ft/s]
M_DIP = 0.1 * SHIP.a  # [slug]
V_DIP = 1.784 * V_REF  # [ft/s] P dips to -2.7e-4 m g0 inside one step
V_ATTACHED = 1.78 * V_REF  # [ft/s] a little slower: P_min = +1.2e-3 m g0, stays on the deck
# the several-loads case: the same mass, and 3 slug at 12 ft rolling aft (leaves at 1.58 s)
V_DIP_TWO = 1.854 * V_REF  # [ft/s] dips to -3.1e-4 m g0
V_ATTACHED_TWO = 1.85 * V_REF  # [ft/s] P_min = +1.1e-3 m g0
MARGIN = 5e-4  # [-] the attached cases' P_min / (m g0) is above this (measured: 1.1e-3)

# The crossing's tolerances. Near it P' is about 0.1 m g0 per second (a dip of 3e-4 m g0 over
# a half-width of 5 ms), so an error e of P (relative to m g0) moves the crossing by about
# 10 e seconds, 25 e in tau (t1 = 0.43 s): DOP853 at rtol 1e-12 (e ~ 1e-11) and the brute
# force agree to ~3e-10 in tau, held to 1e-9 (measured: 2e-12); the batch solvers at their
# default rtol 1e-8 to ~3e-7, held to 1e-6 (measured: 2e-9); RK45 at rtol 1e-7 (the
# benchmark's baseline) to ~3e-6, held to 1e-5 (measured: 2e-8).
TAU_TOL_REF = 1e-9
TAU_TOL_BATCH = 1e-6
TAU_TOL_RK45 = 1e-5
METRIC_TOL = 1e-6  # every metric of the batch solvers within 1e-6 of DOP853 (issue #12)


def _one(v0: float) -> list[DeckLoad]:
    return [DeckLoad("mass", M_DIP, 0.0, v0)]


def _two(v0: float) -> list[DeckLoad]:
    return [DeckLoad("mass", M_DIP, 0.0, v0), DeckLoad("mass", 3.0, 12.0, v0=-6.0, a=-2.0)]


def _brute_force(loads: list[DeckLoad], max_step: float = 5e-4) -> float:
    """When the first load (a mass) loses contact [s], NaN if it does not before the first
    kinematic instant: DOP853 at rtol 1e-13, steps of at most ``max_step`` [s], a plain
    terminal event on its contact force (eq. 17 with ``v0 -> u'``)."""
    K = np.array(stiffness_entries(SHIP), float).reshape(2, 2)
    on = [True] * len(loads)
    f0 = sum(ld.m * SHIP.g0 * np.array([1.0, SHIP.Lg - ld.x0]) for ld in loads)
    q0 = np.linalg.solve(K, f0)
    ends = [
        float(x) for ld in loads for x in kinematic_instants(ld.x0, ld.v0, ld.a, ld.t_start, SHIP.L)
    ]
    t_stop = min(x for x in ends if x > 0)

    def qdd(t, y):
        M, Cd, F = system_matrices(SHIP, loads, on, t)
        return np.linalg.solve(M, F - Cd @ y[2:] - K @ y[:2])

    def rhs(t, y):
        return np.concatenate([y[2:], qdd(t, y)])

    def contact(t, y):
        u, ud, _ = (float(x) for x in kinematics(loads[0], t))
        zdd, thdd = qdd(t, y)
        return loads[0].m * (SHIP.g0 - zdd + 2.0 * ud * y[3] - thdd * (SHIP.Lg - u))

    contact.terminal, contact.direction = True, -1
    rtol = 1e-13
    sol = solve_ivp(
        rhs, (0.0, t_stop), np.r_[q0, 0.0, 0.0], method="DOP853", rtol=rtol,
        atol=rtol * np.abs(q0).max(), events=contact, max_step=max_step,
    )  # fmt: skip
    assert sol.success, sol.message
    return float(sol.t_events[0][0]) if sol.t_events[0].size else math.nan


def brute_cases() -> dict[str, list[DeckLoad]]:
    """The cases of the brute force: the dips and the slower cases that keep contact."""
    return {
        "one": _one(V_DIP),
        "one_attached": _one(V_ATTACHED),
        "two": _two(V_DIP_TWO),
        "two_attached": _two(V_ATTACHED_TWO),
    }


@pytest.fixture(scope="module")
def brute() -> dict[str, float]:
    """The brute force's loss of contact [s] of each case (NaN: none), computed once and
    stored (``python -m tests.oracle.generate_shallow``: 6 CPU-s);
    :func:`test_the_stored_brute_force_is_what_it_gives` reruns it on one case."""
    return generate_shallow.stored(SHIP, brute_cases())


@pytest.mark.slow
def test_the_stored_brute_force_is_what_it_gives(brute):
    """The brute force rerun on the one-load dip equals the stored crossing within a thousandth
    of the tolerance it is compared with (TAU_TOL_REF in tau; the same code: bit for bit on one
    machine)."""
    t1 = SHIP.L / V_DIP  # the load's passage from the stern [s]
    assert abs(_brute_force(_one(V_DIP)) - brute["one"]) <= 1e-3 * TAU_TOL_REF * t1


# --- the search on functions whose dips are known --------------------------------------------


def _search(f, t, open_end=True):
    return first_loss_of_contact(f, t, np.array([f(s) for s in t]), open_end=open_end)


def test_a_dip_between_two_positive_samples_is_found_at_its_first_crossing():
    """``(t - 0.3)^2 - d`` on samples 0.25 apart, all positive: the crossing is
    ``0.3 - sqrt(d)``, exactly (brentq's tolerance, 4 eps)."""
    t = np.linspace(0.0, 1.0, 5)
    for d in (1e-4, 1e-6, 1e-9):
        got = _search(lambda s, d=d: (s - 0.3) ** 2 - d, t)
        assert got == pytest.approx(0.3 - math.sqrt(d), rel=0, abs=1e-14), d


def test_a_minimum_above_zero_is_no_loss_of_contact():
    t = np.linspace(0.0, 1.0, 5)
    for d in (1e-4, 1e-9):
        assert _search(lambda s, d=d: (s - 0.3) ** 2 + d, t) is None
    assert _search(lambda s: 2.0 + np.sin(7.0 * s), np.linspace(0.0, 3.0, 40)) is None


def test_a_sign_change_and_a_negative_start():
    t = np.linspace(0.0, 1.0, 11)
    assert _search(lambda s: 0.537 - s, t) == pytest.approx(0.537, rel=0, abs=1e-14)
    assert _search(lambda s: s - 0.5, t) == 0.0  # negative from the first sample


def test_a_dip_in_the_last_interval_counts_only_at_an_open_end():
    """A dip between the last two samples: found when the end is open (the end of a phase),
    not when the last sample is a crossing found already (a terminal event)."""
    t = np.linspace(0.0, 1.0, 5)

    def f(s):
        return (s - 0.96) ** 2 - 1e-6

    assert _search(f, t) == pytest.approx(0.959, rel=0, abs=1e-14)
    assert _search(f, t, open_end=False) is None
    assert _search(lambda s: (s - 0.04) ** 2 - 1e-6, t) == pytest.approx(0.039, abs=1e-14)


def test_the_earliest_of_two_dips():
    t = np.linspace(0.0, 1.0, 9)

    def f(s):
        return min((s - 0.3) ** 2 - 1e-6, (s - 0.7) ** 2 - 1e-2)

    assert _search(f, t) == pytest.approx(0.299, rel=0, abs=1e-14)


# --- the shallow dip on the paper's ship ------------------------------------------------------


@pytest.mark.slow
def test_the_events_alone_step_over_the_dip_and_the_brute_force_does_not(brute):
    """What makes these cases worth testing: with the search between steps switched off
    (``dip_samples=0``: the terminal events alone, as before) both references keep the mass on
    the deck at their own step choice, while the brute force (steps of 0.5 ms) separates it
    shortly before the end of its passage."""
    load = MovingLoad("mass", M_DIP, 0.0, V_DIP)
    assert not solve_reference(SHIP, load, rtol=1e-12, dip_samples=0).metrics["separated"]
    for loads, name in ((_one(V_DIP), "one"), (_two(V_DIP_TWO), "two")):
        assert not any(solve_reference_loads(SHIP, loads, rtol=1e-12, dip_samples=0).separated)
        t_stop = (SHIP.L - loads[0].x0) / loads[0].v0  # the first load's passage [s]
        assert 0.9 * t_stop < brute[name] < t_stop, name
    assert math.isnan(brute["one_attached"]) and math.isnan(brute["two_attached"])


@pytest.mark.parametrize(
    ("method", "rtol", "tol"), [("DOP853", 1e-12, TAU_TOL_REF), ("RK45", 1e-7, TAU_TOL_RK45)]
)
def test_the_single_load_reference_separates_where_the_brute_force_does(brute, method, rtol, tol):
    load = MovingLoad("mass", M_DIP, 0.0, V_DIP)
    met = solve_reference(SHIP, load, rtol=rtol, method=method).metrics
    assert met["separated"] and met["P_min_ratio"] == 0.0
    assert abs(met["tau_sep"] - brute["one"] / met["t1"]) <= tol


def test_the_single_load_reference_and_the_batch_solver_agree_on_the_dip(brute):
    """Every metric the two share (the ones that differed by 0.06 and 0.04 before)."""
    load = MovingLoad("mass", M_DIP, 0.0, V_DIP)
    ref = solve_reference(SHIP, load, rtol=1e-12).metrics
    got = solve_batch(CaseArrays.from_cases(SHIP, [load])).metrics
    assert got["separated"][0]
    assert abs(got["tau_sep"][0] - ref["tau_sep"]) <= TAU_TOL_BATCH
    for key in (
        "z_max_norm", "theta_max_norm", "theta_min_norm", "theta_absmax_norm",
        "z_max_norm_free", "theta_absmax_norm_free", "P_max_ratio", "P_min_ratio",
    ):  # fmt: skip
        assert abs(got[key][0] - ref[key]) <= METRIC_TOL * max(1.0, abs(ref[key])), key


@pytest.mark.parametrize(("name", "v0"), [("one", V_DIP), ("two", V_DIP_TWO)])
@pytest.mark.slow
def test_the_several_loads_reference_separates_where_the_brute_force_and_the_batch_do(
    brute, name, v0
):
    loads = _one(v0) if name == "one" else _two(v0)
    ref = solve_reference_loads(SHIP, loads, rtol=1e-12)
    assert ref.separated[0] and not any(ref.separated[1:])
    t1 = (SHIP.L - loads[0].x0) / v0  # the first load's passage [s]: the time scale
    assert abs(ref.t_sep[0] - brute[name]) <= TAU_TOL_REF * t1
    res = solve(LoadCases.from_cases(SHIP, [loads]))
    assert res.load_metrics["separated"][0, 0]
    assert abs(res.load_metrics["t_sep"][0, 0] - ref.t_sep[0]) <= TAU_TOL_BATCH * t1
    # after the crossing the load is off the deck: no contact force in the series
    after = ref.t > ref.t_sep[0]
    assert after.any() and (ref.P[0][after] == 0).all()


@pytest.mark.slow
def test_a_little_slower_both_references_keep_contact(brute):
    """At ``v0 / sqrt(L g0) = 1.78`` (one load) and 1.85 (two) the minimum of P stays above
    zero by MARGIN: no loss of contact in either reference, the brute force or the batch
    solvers, and the single-load reference's minimum equals the batch solver's."""
    load = MovingLoad("mass", M_DIP, 0.0, V_ATTACHED)
    ref = solve_reference(SHIP, load, rtol=1e-12).metrics
    got = solve_batch(CaseArrays.from_cases(SHIP, [load])).metrics
    assert not ref["separated"] and not got["separated"][0]
    assert ref["P_min_ratio"] > MARGIN
    assert abs(got["P_min_ratio"][0] - ref["P_min_ratio"]) <= METRIC_TOL
    for loads in (_one(V_ATTACHED), _two(V_ATTACHED_TWO)):
        many = solve_reference_loads(SHIP, loads, rtol=1e-12)
        assert not any(many.separated)
        res = solve(LoadCases.from_cases(SHIP, [loads]))
        assert not res.load_metrics["separated"][0].any()
        assert res.load_metrics["P_min_ratio"][0, 0] > MARGIN


@pytest.mark.parametrize("theta_term", [False, True])
def test_system_matrices_at_an_array_of_times_equal_each_time_alone_bit_for_bit(theta_term):
    """The several-loads reference samples its contact forces through the vectorised
    :func:`shipmodel.loads.system_matrices`; it must give what the integration's scalar calls
    give. Loads of every kind: driven, braking to a stop, a force, parked until ``t_start``,
    one off the deck."""
    loads = [
        DeckLoad("mass", 10.0, 2.0, a=20.0, t_start=0.5, h=1.0, driven=True),
        DeckLoad("mass", 7.0, 15.0, v0=-10.0, a=4.0, h=2.0),
        DeckLoad("force", 5.0, 8.0, v0=-3.0),
        DeckLoad("mass", 4.0, 9.0),
    ]
    on = [True, True, True, False]
    t = np.linspace(0.0, 3.0, 31)
    theta = 1e-3 * np.cos(t)
    many = system_matrices(SHIP, loads, on, t, theta, theta_term)
    for k, tk in enumerate(t):
        alone = system_matrices(SHIP, loads, on, float(tk), float(theta[k]), theta_term)
        for got, want in zip(many, alone, strict=True):
            np.testing.assert_array_equal(got[k], want)


@pytest.mark.slow
def test_a_dip_a_thousand_times_shallower_is_found_too():
    """At ``v0 / sqrt(L g0) = 1.78325`` P dips to only -3.6e-7 m g0 (the minimum with the
    search off), for about 0.4 ms. Its slope at the crossing, ``sqrt(2 d P'')`` with
    ``P'' ~ 19 m g0 / s^2``, is 4e-3 m g0 / s, so an error e of P (relative to m g0) moves the
    crossing by 250 e seconds, 600 e in tau: the two references (e ~ 1e-11) are held to each
    other within 1e-8 (measured: 3e-11), the batch solver (rtol 1e-8) within 1e-5 (measured:
    4e-8)."""
    v0 = 1.78325 * V_REF
    one = solve_reference(SHIP, MovingLoad("mass", M_DIP, 0.0, v0), rtol=1e-12).metrics
    many = solve_reference_loads(SHIP, _one(v0), rtol=1e-12)
    got = solve_batch(CaseArrays.from_cases(SHIP, [MovingLoad("mass", M_DIP, 0.0, v0)])).metrics
    assert one["separated"] and many.separated[0] and got["separated"][0]
    assert abs(many.t_sep[0] / one["t1"] - one["tau_sep"]) <= 1e-8
    assert abs(got["tau_sep"][0] - one["tau_sep"]) <= 1e-5
