"""The step rule of the several-loads solver holds its accuracy target (issue #12: "the step
rule holds its rtol on the calibration cases and on random mixtures"; "every metric within
1e-6 of DOP853 at rtol 1e-12; contact-force metrics within 10 rtol at any solver.rtol from
1e-6 to 1e-11").

Oracle: the per-case reference :func:`shipmodel.loads.solve_reference_loads`, DOP853 at rtol
1e-12 (``atol`` 1e-12 of the static response), which shares only the model's matrices with
the batch solver. It returns states and contact forces, not metrics: the metrics are derived
from its samples by ``tests/shipmodel/reference_metrics.py`` (extrema on a fine grid per
piece, refined by an interpolant maximised with scipy.optimize; see that module for its
error, below 1e-12 of the quantity's scale).

The calibration cases' states and forces at rtol 1e-6, 1e-8, 1e-10 are held by
``test_loads_batch.py::test_every_path_meets_each_accuracy_target``; this file adds their
metrics, and random mixtures (1-4 loads, masses and forces, every kind of motion, ``h > 0``,
driven or not, ships within +-30 % of eq. 22 in every coefficient) for states, forces and
metrics.

The oracle of the calibration cases, of 24 seeded random mixtures
(:func:`tests.strategies.random_mixtures`) and of the heavy fast loads is computed once and
stored (``tests/oracle/mixtures_reference.npz``, ``python -m tests.oracle.generate_mixtures``:
about 45 CPU-s), with the oracle's state around the batch solver's extrema for the check of
their instants (the oracle is run here whenever the solver's instant leaves its stored
window); three more mixtures are drawn by Hypothesis on every run and judged against the
oracle run then, and one stored case is recomputed and compared with its stored arrays.

Measured on 80 random draws while writing this (worst over the draws): states and forces
0.004, 0.022, 0.13 rtol at rtol 1e-6, 1e-8, 1e-10 (the last is the oracle's own error: the
same absolute error at rtol 1e-11, where the batch solver is within 5e-13 of DOP853 at rtol
1e-13); contact-force metrics 0.009, 0.006, 0.38 rtol at
rtol 1e-6, 1e-8, 1e-11; every other metric within 1.3e-10 (rtol 1e-8) and 1.2e-11
(rtol 1e-10) of its scale.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, example, given, settings

from shipmodel import (
    CaseArrays,
    LoadCases,
    MovingLoad,
    ShipParameters,
    SolverSettings,
    paper_ship,
    solve,
    solve_batch,
    solve_reference,
)
from shipmodel.loads import DeckLoad
from tests.oracle import generate_mixtures
from tests.oracle.reference import reference_metrics as stored_reference_metrics
from tests.shipmodel.reference_metrics import reference_metrics
from tests.shipmodel.test_loads_batch import PATHS
from tests.strategies import V_REF, mixtures, random_cases

#: The tests that run the oracle (DOP853 at rtol 1e-12) are slow-marked: make test runs them,
#: make check does not; those against the stored oracle are not.

SHIP = paper_ship()
TAU = np.linspace(0.0, 2.0, 121)
REF_RTOL = 1e-12  # the oracle's tolerance (the issue's): its error, 1e-12 to 1e-11 of the
# scale (measured against DOP853 at rtol 1e-13 on random draws), is at most 1/10 of the
# tightest target compared here (rtol 1e-10 on states, 10 x 1e-11 on contact-force metrics)
STATE_RTOLS = (1e-6, 1e-8, 1e-10)  # the step rule's calibration range (shipmodel.loads_batch)
METRIC_RTOLS = (1e-8, 1e-10)  # "rtol 1e-8 or tighter": the 1e-6 on every metric
FORCE_RTOLS = (1e-6, 1e-8, 1e-11)  # "any solver.rtol from 1e-6 to 1e-11": both ends, a middle
ALL_RTOLS = tuple(sorted(set(STATE_RTOLS + METRIC_RTOLS + FORCE_RTOLS), reverse=True))

# The step rule's target: the states and the contact forces within rtol of their scales
# (SolverSettings.rtol: "accuracy target of the solution relative to its scale"). Held at 1 x
# rtol, no margin: the rule is calibrated to stay an order below it (0.08 rtol at worst on the
# calibration cases, shipmodel.loads_batch).
STATE_MULTIPLE = 1.0
# Every metric within 1e-6 of the oracle's, relative to its family's scale (below): the
# issue's accuracy target for one load, held for several.
METRIC_TOL = 1e-6
# The contact-force metrics P_min_ratio, P_max_ratio [-] (per load) within 10 rtol, absolute
# in the ratio to the load's weight (the target).
FORCE_MULTIPLE = 10.0
# A load whose contact force only grazes zero (its minimum within GRAZE of 0 in the oracle)
# may or may not separate within the solver's accuracy; such draws are rejected, not judged.
GRAZE = 1e-4

CASE_METRICS = (
    "z_max_norm", "theta_max_norm", "theta_min_norm", "theta_absmax_norm", "z_max_norm_free",
    "theta_absmax_norm_free", "P_min_ratio", "P_max_ratio", "z_qs_max_norm",
    "theta_qs_absmax_norm", "z_st", "theta_st", "t1",
)  # fmt: skip


def _metric_scale(name: str, ref: dict[str, float]) -> float:
    """The scale a metric's error is measured against: heave metrics by the contact phase's
    largest heave (>= 1, the static start), pitch metrics by the largest |pitch| (>= 1),
    contact forces by the weight (ratio 1), the static state and t1 by themselves."""
    if name.startswith("z_") and name != "z_st":
        return abs(ref["z_max_norm"])
    if name.startswith("theta_") and name != "theta_st":
        return abs(ref["theta_absmax_norm"])
    if name.startswith("P_"):
        return 1.0
    return abs(ref[name])


@dataclass
class Measured:
    """What one case gives at each rtol, against the oracle (see the module docstring)."""

    state: dict[float, float] = field(default_factory=dict)  # worst error / rtol
    force_metrics: dict[float, float] = field(default_factory=dict)  # worst error / rtol
    metrics: dict[float, dict[str, float]] = field(default_factory=dict)  # error / scale
    separated: dict[float, bool] = field(default_factory=dict)  # same losses of contact
    grazing: bool = False


@dataclass
class Oracle:
    """The oracle of one case: its series on the test's times (``z`` [ft], ``theta`` [rad],
    ``P`` [lbf] per load), its metrics and per-load metrics (as
    :class:`tests.shipmodel.reference_metrics.ReferenceRun`'s), and its ``z`` and ``theta``
    at the instants of the batch solver's extrema (``at``, see :func:`instants`)."""

    z: np.ndarray
    theta: np.ndarray
    P: np.ndarray
    metrics: dict
    load_metrics: dict
    at_z: np.ndarray
    at_theta: np.ndarray


def solve_all(ship, loads: list[DeckLoad], general: bool = False) -> dict:
    """The case solved by :func:`shipmodel.solve` at every rtol of :data:`ALL_RTOLS`
    (``general``: through the several-loads integrator even if it is one constant-speed
    load)."""
    return solve_many([(ship, loads)], general)[0]


@dataclass
class _One:
    """Case ``i`` of a batch's result, as a batch of one (what :func:`judge` reads)."""

    metrics: dict
    series: dict
    load_metrics: dict
    load_series: dict


def solve_many(cases: list[tuple], general: bool = False) -> list[dict]:
    """Each ``(ship, loads)`` of ``cases`` solved as by :func:`solve_all`, all in one batch per
    rtol (a case's results do not depend on its batch: test_loads_batch and test_invariances
    hold that bit for bit)."""
    lc = LoadCases.from_cases([c[0] for c in cases], [c[1] for c in cases])
    batch = {r: solve(lc, SolverSettings(rtol=r), tau=TAU, general=general) for r in ALL_RTOLS}
    kinds = ("metrics", "series", "load_metrics", "load_series")
    return [
        {r: _One(*({k: v[i : i + 1] for k, v in getattr(b, kind).items()} for kind in kinds))
         for r, b in batch.items()}
        for i in range(len(cases))
    ]  # fmt: skip


def _same_run(res: dict) -> dict:
    m0 = res[ALL_RTOLS[0]].metrics
    for r in ALL_RTOLS:  # the kinematic time scale and the run do not depend on rtol
        assert res[r].metrics["t1"][0] == m0["t1"][0]
        assert res[r].metrics["t_end"][0] == m0["t_end"][0]
    return res


def instants(res: dict) -> tuple[float, float, np.ndarray, np.ndarray]:
    """``t1``, ``t_end`` [s], the series' times and, for each rtol of :data:`METRIC_RTOLS`,
    the instants [s] of the batch solver's heave and pitch extrema (their instants are
    metrics too: the oracle's state there must be the extremum, to the metric tolerance)."""
    m0 = res[ALL_RTOLS[0]].metrics
    t1, t_end = float(m0["t1"][0]), float(m0["t_end"][0])
    t = TAU * t1
    t = t[t <= t_end]
    keys = ("tau_z_max", "tau_theta_absmax")
    at = np.array([res[r].metrics[k][0] * t1 for r in METRIC_RTOLS for k in keys])
    return t1, t_end, t, at


def live_oracle(ship, loads: list[DeckLoad], t_end: float, t: np.ndarray, at: np.ndarray):
    """The oracle run now (:func:`tests.shipmodel.reference_metrics.reference_metrics`)."""
    ref = reference_metrics(ship, loads, t_end, times=t, extra=at, rtol=REF_RTOL)
    s = ref.series
    return Oracle(s.z, s.theta, s.P, ref.metrics, ref.load_metrics, ref.at.z, ref.at.theta)


def measure(ship, loads: list[DeckLoad], general: bool = False, stored: str | None = None,
            res: dict | None = None):  # fmt: skip
    """Solve one case at every rtol (unless its solutions ``res`` are given, from
    :func:`solve_many`) and judge it against the oracle: the stored one of case ``stored``
    (``set/case`` of ``tests/oracle/mixtures_reference.npz``) if given and if the batch
    solver's extrema lie within its stored windows, else the oracle run now."""
    res = _same_run(res if res is not None else solve_all(ship, loads, general))
    t1, t_end, t, at = instants(res)
    oracle = None
    if stored is not None:
        oracle = generate_mixtures.stored_oracle(stored, ship, loads, t1, t_end, at)
    if oracle is None:
        oracle = live_oracle(ship, loads, t_end, t, at)
    return judge(res, oracle, ship, loads, t1)


def judge(res: dict, ref: Oracle, ship, loads: list[DeckLoad], t1: float) -> Measured:
    """What the solutions ``res`` (by rtol) give against the oracle."""
    rm, rl = ref.metrics, ref.load_metrics
    n, q = len(loads), ref.z.size
    out = Measured()
    out.grazing = any(
        not sep and p < GRAZE for sep, p in zip(rl["separated"], rl["P_min_ratio"], strict=True)
    )
    z_scale, th_scale = np.max(np.abs(ref.z)), np.max(np.abs(ref.theta))
    weight = np.array([ld.m * ship.g0 for ld in loads])[:, None]
    gone = np.where(rl["separated"], rl["t_sep"], rl["t_leave"])
    for r in ALL_RTOLS:
        b = res[r]
        err = max(
            np.max(np.abs(b.series["z"][0, :q] - ref.z)) / z_scale,
            np.max(np.abs(b.series["theta"][0, :q] - ref.theta)) / th_scale,
            np.max(np.abs(b.load_series["P"][0, :n, :q] - ref.P) / weight),
        )
        out.state[r] = float(err / r)
        lm = b.load_metrics
        df = max(
            np.max(np.abs(lm["P_min_ratio"][0, :n] - rl["P_min_ratio"])),
            np.max(np.abs(lm["P_max_ratio"][0, :n] - rl["P_max_ratio"])),
        )
        out.force_metrics[r] = float(df / r)
        out.separated[r] = list(lm["separated"][0, :n]) == list(rl["separated"])
        errs = {}
        for k in CASE_METRICS:
            a, e = float(b.metrics[k][0]), float(rm[k])
            if math.isnan(e) and math.isnan(a):
                continue  # no free phase when a load stays on the deck: NaN in both
            errs[k] = abs(a - e) / _metric_scale(k, rm)
        # when each load left (departure or loss of contact), as a fraction of t1
        left = np.where(np.isfinite(gone), gone, np.nan)
        d = np.abs(np.nan_to_num(lm["t_leave"][0, :n], nan=-1.0) - np.nan_to_num(left, nan=-1.0))
        errs["tau_leave"] = float(np.max(d) / t1)
        out.metrics[r] = errs
    k = 0
    for r in METRIC_RTOLS:
        zt, tht = ref.at_z[k] / rm["z_st"], ref.at_theta[k + 1] / rm["theta_st"]
        k += 2
        # abs: the oracle's state there above its own maximum would be the oracle's fault
        out.metrics[r]["tau_z_max"] = abs(rm["z_max_norm"] - zt) / _metric_scale("z_max_norm", rm)
        th_scale = _metric_scale("theta_absmax_norm", rm)
        out.metrics[r]["tau_theta_absmax"] = abs(rm["theta_absmax_norm"] - abs(tht)) / th_scale
    return out


def check_states(m: Measured) -> None:
    for r in STATE_RTOLS:
        v = m.state[r]
        assert v <= STATE_MULTIPLE, f"rtol {r:g}: states/forces off by {v:.3g} rtol"


def check_metrics(m: Measured) -> None:
    for r in METRIC_RTOLS:
        assert m.separated[r], f"rtol {r:g}: not the oracle's losses of contact"
        bad = {k: v for k, v in m.metrics[r].items() if not v <= METRIC_TOL}
        assert not bad, f"rtol {r:g}: metrics off by (of their scale) {bad}"


def check_force_metrics(m: Measured) -> None:
    for r in FORCE_RTOLS:
        assert m.separated[r], f"rtol {r:g}: not the oracle's losses of contact"
        v = m.force_metrics[r]
        assert v <= FORCE_MULTIPLE, f"rtol {r:g}: P_min/P_max_ratio off by {v:.3g} rtol"


# --- random mixtures ------------------------------------------------------------------------
# Each draw costs one oracle run (~0.3-1 s: DOP853 at rtol 1e-12, per case, two or three
# times) and six batch solves, which measure every claim at once: so each draw is held to all
# three claims. The oracle of RANDOM[0] seeded draws is stored (tests/oracle/
# generate_mixtures.py); LIVE_DRAWS more are drawn by Hypothesis and judged against the oracle
# run now (new draws on every local run; the oracle's own code path kept live).

RANDOM_DRAWS = generate_mixtures.cases("random")
LIVE_DRAWS = 3


@pytest.fixture(scope="module")
def random_solved() -> dict[str, dict]:
    """The stored draws solved at every rtol, in one batch per rtol."""
    return dict(zip(RANDOM_DRAWS, solve_many([c[:2] for c in RANDOM_DRAWS.values()]), strict=True))


@pytest.mark.parametrize("case", list(RANDOM_DRAWS))
@pytest.mark.slow
def test_stored_random_mixtures_hold_every_accuracy_target(random_solved, case):
    """Series of z, theta and every load's contact force on 121 times of tau in [0, 2]
    within rtol of their scales (the largest |z| and |theta| of the oracle over the run,
    which is the static response up to the dynamic amplification; each load's weight) at
    rtol 1e-6, 1e-8, 1e-10; at rtol 1e-8 and 1e-10 every case metric (extrema in the
    contact and the free phase, contact-force extremes, quasi-static envelope, static state,
    t1), each load's departure or loss-of-contact instant, and the instants of the heave and
    pitch extrema (the oracle's state there equals the extremum) within 1e-6 of their scales,
    with the same losses of contact; each load's P_min_ratio and P_max_ratio within 10 rtol
    of the oracle's at rtol 1e-6, 1e-8 and 1e-11. The draws of
    :func:`tests.strategies.random_mixtures` (the ranges of ``mixtures``) against the stored
    oracle; a draw with a load that only grazes zero is not judged (as below), and none of
    the stored seed's does."""
    ship, loads, _ = RANDOM_DRAWS[case]
    m = measure(ship, loads, stored=f"random/{case}", res=random_solved[case])
    assert not m.grazing, "a grazing draw: pick another seed in tests/oracle/generate_mixtures"
    check_states(m)
    check_metrics(m)
    check_force_metrics(m)


#: A draw that found a defect of the oracle (2026-12-18): a driven load braking from t = 0
#: lost contact at once, and the oracle's sample at t = 0 had it still on the deck, its
#: contact force negative (the solver's was right).
_LIFTS_AT_T0 = (
    ShipParameters(a=213.71999999999997, b=74.69, c=2847.3500000000004, d=-15.697000000000001,
                   e=-78.911, g=-869.75, A=2446.5367561847142, B=2217.9234888626706,
                   C=38296.35149179078, D=-9.988999999999999, E=-134.0719549347151,
                   G=-1468.1489365125892, L=19.2, Lg=9.6, g0=32.2, displacement=2837.76,
                   units="US"),
    [DeckLoad("mass", 33.26850343779161, 12.573692773095337, v0=-16.738502453336203, h=1.5),
     DeckLoad("mass", 42.419765052166184, 15.192055304416398, v0=27.421745206373167,
              a=-351.21085635116975, h=2.8023994277026274, driven=True),
     DeckLoad("mass", 2.1371999999999995, 11.52, v0=-1.989154594293767, h=0.1),
     DeckLoad("mass", 2.1371999999999995, 12.90195209453149, v0=-1.989154594293767,
              h=0.8411233628721336)],
)  # fmt: skip


@pytest.mark.slow
@settings(max_examples=LIVE_DRAWS, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mixtures())
@example(_LIFTS_AT_T0)
def test_random_mixtures_hold_every_accuracy_target(case):
    """As above, on draws of the Hypothesis strategy ``mixtures``, against the oracle run
    now."""
    m = measure(*case)
    assume(not m.grazing)
    check_states(m)
    check_metrics(m)
    check_force_metrics(m)


@pytest.mark.slow
def test_the_stored_oracle_is_what_the_oracle_gives():
    """One stored case (the calibration case ``stern``) recomputed as the generator computes
    it: every array within 1e-11 of its scale (the same code on the same inputs: bit for bit
    on one machine; 1e-11 leaves room for another BLAS or libm's rounding, far below the
    1e-6 and 1e-8 rtol the tests judge with)."""
    ship, loads, general = generate_mixtures.cases("paths")["stern"]
    fresh = generate_mixtures.compute_case(ship, loads, general)
    with np.load(generate_mixtures.OUT) as f:
        kept = {k[len("paths/stern/") :]: f[k] for k in f.files if k.startswith("paths/stern/")}
    assert set(fresh) == set(kept)
    for k, v in fresh.items():
        v, w = np.asarray(v, float), np.asarray(kept[k], float)
        finite = np.abs(w[np.isfinite(w)])
        scale = finite.max() if finite.size else 0.0
        np.testing.assert_allclose(v, w, rtol=0, atol=1e-11 * scale, equal_nan=True, err_msg=k)


# --- the calibration cases --------------------------------------------------------------------


@pytest.fixture(scope="module")
def calibration() -> dict[str, Measured]:
    """The calibration cases against their stored oracle."""
    solved = solve_many([(SHIP, loads) for loads in PATHS.values()])
    return {name: measure(SHIP, loads, stored=f"paths/{name}", res=res)
            for (name, loads), res in zip(PATHS.items(), solved, strict=True)}  # fmt: skip


@pytest.mark.parametrize("name", list(PATHS))
def test_the_calibration_cases_hold_every_metric_to_1e_6(calibration, name):
    """The seven kinds of case the step rule was calibrated on (test_loads_batch.PATHS):
    every metric as in the random test above, at rtol 1e-8 and 1e-10."""
    check_metrics(calibration[name])


@pytest.mark.parametrize("name", list(PATHS))
def test_the_calibration_cases_hold_contact_force_metrics_to_10_rtol(calibration, name):
    check_force_metrics(calibration[name])


# --- one load (the paper's model) ---------------------------------------------------------------


@pytest.fixture(scope="module")
def one_load():
    """24 single-load cases over the issue's ranges (tests.strategies.random_cases: both
    models, ``v0/sqrt(L g0)`` in [0.02, 5], ``m/a`` in [0.01, 0.3], ships within +-30 %) and
    their metrics from the single-load oracle, :func:`shipmodel.solve_reference` (DOP853 at
    rtol 1e-12, extrema refined on its dense output; computed once and stored,
    ``tests/oracle/reference.py``)."""
    cases = random_cases(24, seed=20261214)
    refs = stored_reference_metrics("one_load", cases)
    return CaseArrays.from_cases([s for s, _ in cases], [ld for _, ld in cases]), refs


@pytest.mark.parametrize("rtol", FORCE_RTOLS)
def test_one_load_holds_contact_force_metrics_to_10_rtol(one_load, rtol):
    """The issue's target for one load, "contact-force metrics within 10 rtol at any
    solver.rtol from 1e-6 to 1e-11": P_min_ratio and P_max_ratio of the single-load solver
    (the path of every one-load constant-speed case) against the oracle's. Measured while
    writing this: at most 0.15 rtol."""
    cases, refs = one_load
    got = solve_batch(cases, SolverSettings(rtol=rtol)).metrics
    for k in ("P_min_ratio", "P_max_ratio"):
        err = np.abs(got[k] - np.array([r[k] for r in refs]))
        assert err.max() <= FORCE_MULTIPLE * rtol, (k, err.max() / rtol)


# Heavy fast single loads, found by a wider random search than the strategies above (m/a 0.15
# to 0.3 at v0/sqrt(L g0) 1.5 to 3.5). Found failing: the single-load solver took its floor
# of 8 steps (SolverSettings.min_steps) at every rtol from 1e-6 to 1e-10 for the first, its
# error then the same 3e-9 of the weight on P_max_ratio whatever rtol asked (30 rtol at rtol
# 1e-10; 12 rtol at 1e-11 on the paper's ship), and the several-loads step rule left the
# paper-ship case's contact-force series 3.3 rtol off at rtol 1e-8. Both step rules now
# tighten a mass's target by the contact force's gain rho^2 (static scale) / g0 (23 on the
# paper-ship case): measured 0.68 rtol at 1e-11 and 0.12 rtol on the series at 1e-8.
HEAVY_FAST = {
    # m/a = 0.24 at v0/sqrt(L g0) = 2.66 from x0 = 7.2 ft, on a ship within +-30 % of eq. 22
    "perturbed_ship": (
        replace(
            SHIP, a=206.15493620009602, b=86.29278594558244, c=2145.096792853587,
            d=-15.697000000000001, e=-88.44068395364702, g=-1143.4441132913817, A=3463.57,
            B=2105.8789410000004, C=53136.864, D=-10.518119520178445, E=-88.44068395364702,
            G=-1143.4441132913817,
        ),
        MovingLoad("mass", 49.40380626665904, 7.229632164837784, 66.17083189174639),
        1e-10,
    ),
    # the paper's ship, m/a = 0.2 at v0/sqrt(L g0) = 4 from the stern: 12 rtol at rtol 1e-11
    "paper_ship": (SHIP, MovingLoad("mass", 0.2 * SHIP.a, 0.0, 4.0 * V_REF), 1e-11),
}  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("name", list(HEAVY_FAST))
def test_one_heavy_fast_load_holds_contact_force_metrics_to_10_rtol(name):
    """As above (the oracle: the single-load solve_reference at rtol 1e-12, whose P_max_ratio
    moves by 6e-13 at rtol 1e-13), on the heavy fast cases of HEAVY_FAST."""
    ship, load, rtol = HEAVY_FAST[name]
    ref = solve_reference(ship, load, rtol=REF_RTOL).metrics
    got = solve_batch(CaseArrays.from_cases([ship], [load]), SolverSettings(rtol=rtol)).metrics
    for k in ("P_min_ratio", "P_max_ratio"):
        err = abs(float(got[k][0]) - ref[k])
        assert err <= FORCE_MULTIPLE * rtol, (k, err / rtol)


@pytest.mark.parametrize("name", list(HEAVY_FAST))
def test_heavy_fast_loads_through_the_several_loads_integrator_hold_every_target(name):
    """The same heavy fast loads through the several-loads integrator (``general=True``),
    whose step rule budgets the whole run: states and forces within rtol, every metric within
    1e-6, contact-force metrics within 10 rtol, against the several-loads oracle (stored:
    ``DeckLoad("mass", m, x0, v0)`` of HEAVY_FAST's load)."""
    ship, loads, general = generate_mixtures.cases("heavy")[name]
    m = measure(ship, loads, general=general, stored=f"heavy/{name}")
    check_states(m)
    check_metrics(m)
    check_force_metrics(m)
