"""The kernels of the several-loads solver against each other where they overlap, and each
against the reference (issue #12: "the kernels against each other where they overlap (a
moving force through the step maps equals its exact solution)").

``shipmodel.solve(..., kernel=...)`` picks the kernel of every piece of a run: ``"auto"``
(the default: the exact matrix exponential for constant coefficients, the vectorised step
maps for moving masses, the DOP853 loop only for eq. 16's term), ``"maps"`` (the step maps
even on constant pieces) and ``"rk"`` (the DOP853 loop with dense output for every piece with
a moving mass). Where two kernels solve the same piece they must agree:

- a piece with constant coefficients (moving forces, parked masses, the free phase): the
  step maps (``"maps"``) against the exact solution (``"auto"``);
- a piece with moving masses: the step maps against the DOP853 loop (``"maps"`` and
  ``"rk"``), and the default against the loop (``"auto"`` and ``"rk"``).

Tolerance: each kernel is held to rtol of the truth by the step rule (so their difference
could reach 2 rtol in principle); the issue asks them to agree within rtol, and they are held
to 1 x rtol of the scales: series of z and theta by their largest magnitude in the run, each
load's contact force by its weight, metrics by the scales of
``test_step_rule_mixtures._metric_scale``. Each kernel's series are also held to rtol of the
reference (DOP853 per case at rtol 1e-12, :func:`shipmodel.loads.solve_reference_loads`),
whose own error is ~1e-12 of the scale.

Measured against the lead's kernel while it was being written (rtol 1e-6, 1e-8, 1e-10): maps
against exact on the forces 0.0003, 0.007, 0.004 rtol (series) and 0.0002, 0.005, 0.001 rtol
(metrics); maps against the loop on the masses about the same (from their constant pieces);
auto against the loop 2e-5 rtol at most (the step maps are the loop's DOP853 steps, to
rounding); no failure in 80 random draws.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, example, given, settings

from shipmodel import LoadCases, ParameterError, ShipParameters, SolverSettings, paper_ship, solve
from shipmodel.loads import DeckLoad as DL
from shipmodel.loads import solve_reference_loads
from tests.shipmodel.test_loads_batch import PATHS
from tests.shipmodel.test_step_rule_mixtures import CASE_METRICS, _metric_scale
from tests.strategies import mixtures

SHIP = paper_ship()
TAU = np.linspace(0.0, 2.0, 121)
RTOLS = (1e-6, 1e-8, 1e-10)  # the step rule's calibration range
AGREE = 1.0  # kernels agree within AGREE x rtol of the scales (module docstring)
TRUTH = 1.0  # each kernel within TRUTH x rtol of the reference's series

# Only constant coefficients: every load a force (moving at constant speed, accelerating,
# braking to a stop, parked until it starts), or a parked mass. ``general=True`` sends the
# single constant-speed force through the several-loads solver too.
FORCES = {
    "paper_force": [DL("force", 10.0, 0.0, v0=20.0)],
    "take_off": [DL("force", 10.0, 2.0, a=20.0, t_start=0.5, h=1.0, driven=True)],
    "roll_out": [DL("force", 10.0, 0.5, v0=20.0, a=-25.0, h=1.0, driven=True)],
    "sequence": [
        DL("force", 10.0, 2.0, a=20.0, t_start=0.5 + 1.5 * k, h=1.0, driven=True) for k in range(3)
    ],
    "parked_mass": [DL("force", 15.0, 3.0, v0=10.0), DL("force", 10.0, 12.0, v0=-6.0),
                    DL("mass", 25.0, 9.0)],
}  # fmt: skip
# Moving masses: the seven kinds of case the step rule was calibrated on.
MASSES = PATHS
GROUPS = {"forces": FORCES, "masses": MASSES}


def _solve(cases: dict, kernel: str, rtol: float, theta_term: bool = False):
    lc = LoadCases.from_cases(SHIP, list(cases.values()))
    solver = SolverSettings(rtol=rtol, theta_term=theta_term)
    return solve(lc, solver, tau=TAU, general=True, kernel=kernel)


def _series_error(a, b, i: int, loads: list, g0: float) -> float:
    """Largest difference of z, theta (by their largest magnitude in ``b``) and of each
    load's contact force (by its weight) between results ``a`` and ``b``, case ``i``."""
    n = len(loads)
    z, th = b.series["z"][i], b.series["theta"][i]
    on = np.isfinite(z)
    assert np.array_equal(on, np.isfinite(a.series["z"][i]))  # the same run
    w = np.array([ld.m * g0 for ld in loads])[:, None]
    return max(
        np.max(np.abs(a.series["z"][i][on] - z[on])) / np.max(np.abs(z[on])),
        np.max(np.abs(a.series["theta"][i][on] - th[on])) / np.max(np.abs(th[on])),
        np.max(np.abs(a.load_series["P"][i, :n][:, on] - b.load_series["P"][i, :n][:, on]) / w),
    )


def _metric_errors(a, b, i: int, n: int) -> dict[str, float]:
    """Metric differences between results ``a`` and ``b`` (case ``i``) by their scales."""
    ref = {k: float(b.metrics[k][i]) for k in CASE_METRICS}
    out = {}
    for k in CASE_METRICS:
        x, y = float(a.metrics[k][i]), ref[k]
        if np.isnan(x) and np.isnan(y):
            continue  # no free phase when a load stays: NaN for both
        out[k] = abs(x - y) / _metric_scale(k, ref)
    for k in ("P_min_ratio", "P_max_ratio"):
        x, y = a.load_metrics[k][i, :n], b.load_metrics[k][i, :n]
        if not np.array_equal(np.isnan(x), np.isnan(y)):
            out[f"load {k}"] = np.inf
            continue  # NaN for both: a load without contact (it leaves the deck at t = 0)
        out[f"load {k}"] = float(np.max(np.abs(x - y), where=~np.isnan(y), initial=0.0))
    out["separated"] = 0.0 if np.array_equal(
        a.load_metrics["separated"][i, :n], b.load_metrics["separated"][i, :n]
    ) else np.inf  # fmt: skip
    return out


def _check_agree(cases: dict, k1: str, k2: str, rtol: float, theta_term: bool = False) -> None:
    a, b = _solve(cases, k1, rtol, theta_term), _solve(cases, k2, rtol, theta_term)
    for i, (name, loads) in enumerate(cases.items()):
        e = _series_error(a, b, i, loads, SHIP.g0)
        assert e <= AGREE * rtol, f"{name}: {k1} vs {k2} series differ by {e / rtol:.3g} rtol"
        bad = {
            k: v / rtol for k, v in _metric_errors(a, b, i, len(loads)).items()
            if not v <= AGREE * rtol
        }  # fmt: skip
        assert not bad, f"{name}: {k1} vs {k2} metrics differ by (rtol) {bad}"


@pytest.mark.parametrize("rtol", RTOLS)
def test_a_moving_force_through_the_step_maps_equals_its_exact_solution(rtol):
    """Constant coefficients: ``"maps"`` against the exact ``"auto"``, within rtol."""
    _check_agree(FORCES, "maps", "auto", rtol)


@pytest.mark.slow
@pytest.mark.parametrize("rtol", RTOLS)
def test_the_step_maps_and_the_dopri_loop_agree_on_moving_masses(rtol):
    """Moving masses: ``"maps"`` against ``"rk"``, and ``"auto"`` against ``"rk"``."""
    _check_agree(MASSES, "maps", "rk", rtol)
    _check_agree(MASSES, "auto", "rk", rtol)


@pytest.mark.slow
def test_with_eq_16s_term_every_kernel_integrates_it_alike():
    """Eq. (16)'s ``h theta theta''`` makes the pieces with a mass at ``h != 0`` quadratic in
    the state: every kernel takes the DOP853 loop there; the linear pieces still differ by
    kernel, within rtol."""
    _check_agree(MASSES, "maps", "rk", 1e-8, theta_term=True)
    _check_agree(MASSES, "auto", "rk", 1e-8, theta_term=True)


@pytest.fixture(scope="module")
def references():
    """The reference's series of every case at the batch's tau grid (its t1 and t_end)."""
    out = {}
    for label, group in GROUPS.items():
        res = _solve(group, "auto", 1e-10)
        for i, (name, loads) in enumerate(group.items()):
            t_end = float(res.metrics["t_end"][i])
            t = TAU * res.metrics["t1"][i]
            out[label, name] = solve_reference_loads(
                SHIP, loads, t_end=t_end, rtol=1e-12, times=t[t <= t_end]
            )  # fmt: skip
    return out


@pytest.mark.slow
@pytest.mark.parametrize("kernel", ["auto", "maps", "rk"])
@pytest.mark.parametrize("rtol", RTOLS)
def test_every_kernel_against_the_reference(references, kernel, rtol):
    """Series of z, theta and the contact forces of every case (forces and masses) within
    rtol of the reference's, whichever kernel solves them."""
    for label, group in GROUPS.items():
        res = _solve(group, kernel, rtol)
        for i, (name, loads) in enumerate(group.items()):
            ref = references[label, name]
            q, n = ref.t.size, len(loads)
            w = np.array([ld.m * SHIP.g0 for ld in loads])[:, None]
            e = max(
                np.max(np.abs(res.series["z"][i, :q] - ref.z)) / np.max(np.abs(ref.z)),
                np.max(np.abs(res.series["theta"][i, :q] - ref.theta)) / np.max(np.abs(ref.theta)),
                np.max(np.abs(res.load_series["P"][i, :n, :q] - ref.P) / w),
            )
            assert e <= TRUTH * rtol, f"{label} {name}, {kernel}: {e / rtol:.3g} rtol off"


_RANDOM = settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@pytest.mark.slow
@_RANDOM
@given(mixtures(model="force"))
def test_random_moving_forces_through_the_step_maps_equal_their_exact_solution(case):
    """Random forces (every kind of motion, ships within +-30 %): ``"maps"`` against the
    exact ``"auto"``, within rtol at rtol 1e-6, 1e-8, 1e-10 (batch solves only: fast)."""
    ship, loads = case
    lc = LoadCases.from_cases(ship, [loads])
    for rtol in RTOLS:
        kw = dict(tau=TAU, general=True)
        a = solve(lc, SolverSettings(rtol=rtol), kernel="maps", **kw)
        b = solve(lc, SolverSettings(rtol=rtol), kernel="auto", **kw)
        e = _series_error(a, b, 0, loads, ship.g0)
        assert e <= AGREE * rtol, f"rtol {rtol:g}: series differ by {e / rtol:.3g} rtol"
        bad = {k: v for k, v in _metric_errors(a, b, 0, len(loads)).items() if not v <= rtol}
        assert not bad, f"rtol {rtol:g}: metrics differ by {bad}"


# found by hypothesis: a mass parked at midship that starts from rest (its contact force's
# slope is zero at the start, rounding noise of either sign), whose peak 7.6e-6 above its
# weight the refinement missed when the noise was negative (1.1 rtol at rtol 1e-6)
_FLAT_START = (
    ShipParameters(
        a=164.4, b=133.375, c=2588.5, d=-14.27, e=-112.73, g=-1242.5, A=3148.7, B=2105.9,
        C=48306.24, D=-14.27, E=-112.73, G=-1242.5, L=19.2, Lg=9.6, g0=32.2,
        displacement=2837.76, units="US",
    ),
    [DL("mass", 20.55, 9.6, v0=0.0, a=-5.0, t_start=1.0, h=1.0)],
)  # fmt: skip


# found by hypothesis: a mass that loses contact at t = 0 (moving aft from 16.2 ft at 24.9
# ft/s beside a braking driven mass): no contact phase, P_max_ratio NaN for both kernels
_LEAVES_AT_ONCE = (
    replace(_FLAT_START[0], b=106.7),
    [DL("mass", 10.275, 16.2, v0=-24.864432428672085, h=1.0),
     DL("mass", 30.825, 14.4, v0=24.864432428672085, a=-257.6, h=3.0, driven=True)],
)  # fmt: skip


@pytest.mark.slow
@_RANDOM
@given(mixtures())
@example(_FLAT_START)
@example(_LEAVES_AT_ONCE)
def test_random_mixtures_through_the_step_maps_and_the_dopri_loop_agree(case):
    """Random mixtures with at least one moving mass: ``"maps"`` against ``"rk"`` within
    rtol at rtol 1e-6, 1e-8, 1e-10."""
    ship, loads = case
    assume(any(ld.model == "mass" and (ld.v0 != 0 or ld.a != 0) for ld in loads))
    lc = LoadCases.from_cases(ship, [loads])
    for rtol in RTOLS:
        kw = dict(tau=TAU, general=True)
        a = solve(lc, SolverSettings(rtol=rtol), kernel="maps", **kw)
        b = solve(lc, SolverSettings(rtol=rtol), kernel="rk", **kw)
        p_min = b.load_metrics["P_min_ratio"][0, : len(loads)]
        assume(not np.any((p_min > 0) & (p_min < 1e-4)))  # a graze: separation is a coin toss
        e = _series_error(a, b, 0, loads, ship.g0)
        assert e <= AGREE * rtol, f"rtol {rtol:g}: series differ by {e / rtol:.3g} rtol"
        bad = {k: v for k, v in _metric_errors(a, b, 0, len(loads)).items() if not v <= rtol}
        assert not bad, f"rtol {rtol:g}: metrics differ by {bad}"


def test_an_unknown_kernel_is_refused_naming_the_key():
    with pytest.raises(ParameterError) as err:
        _solve(FORCES, "euler", 1e-8)
    assert err.value.key == "kernel"


# --- the integration's arithmetic: the same sums bit for bit, a case alike in any batch ---


def test_weighted_sum_into_gives_weighted_sums_bit_for_bit():
    """The step maps' stage sums without temporaries are the tableau sums of
    ``weighted_sum`` (the same terms, the same order; zero weights skipped), bit for bit,
    whatever the scratch array held before."""
    from shipmodel.solver.arith import weighted_sum, weighted_sum_into

    rng = np.random.default_rng(12)
    stack = rng.normal(size=(7, 4, 5, 3, 11))
    weights = np.array([0.3, 0.0, -1.7, 2.5e-3, 0.0, 11.0, -0.4])
    out, tmp = np.empty(stack.shape[1:]), np.full(stack.shape[1:], np.nan)
    for n in (1, 2, 5, 7):
        got = weighted_sum_into(out, tmp, weights[:n], stack)
        assert got is out
        assert np.array_equal(got, weighted_sum(weights[:n], stack[:n]))


def test_distinct_rows_are_numpys_unique_rows():
    """The decay bound's de-duplication of its matrices: the distinct rows and each row's
    index among them, as ``np.unique(..., axis=0, return_inverse=True)``."""
    from shipmodel.solver.arith import distinct_rows

    rng = np.random.default_rng(3)
    base = rng.normal(size=(6, 20))
    base[2, 5:] = base[1, 5:]  # rows sharing a long prefix
    x = base[rng.integers(0, 6, 200)]
    key, inv = distinct_rows(x)
    want, want_inv = np.unique(x, axis=0, return_inverse=True)
    assert np.array_equal(key, want)
    assert np.array_equal(inv, want_inv.reshape(-1))
    assert np.array_equal(key[inv], x)


def test_a_case_integrates_alike_alone_and_in_a_batch():
    """Every reduction of the integration is accumulated elementwise in a fixed order, so
    a case's records (every step's time, state and refinement data) are the same bit for bit
    whether it is solved alone or among others, in groups of other sizes (issue #12's launch
    sequence over the interval between starts)."""
    from shipmodel.solver.driver import solve_records

    cases = [
        [DL("mass", 10.0, 2.0, a=20.0, t_start=0.5 + k * iv, h=1.0, driven=True) for k in range(3)]
        for iv in np.linspace(0.1, 3.0, 12)
    ]
    lc = LoadCases.from_cases(SHIP, cases)
    settings = SolverSettings()
    rec, _, _ = solve_records(lc, settings)
    for i in (0, 4, 11):
        alone, _, _ = solve_records(lc.take([i]), settings)
        rows = slice(rec.first[i], rec.first[i + 1])
        for name in ("t0", "h", "t_end"):
            assert np.array_equal(getattr(rec, name)[..., rows], getattr(alone, name)), name
        for src in ("src0", "src1"):  # the refinement data at both ends of every step
            mine = np.take(rec.data, getattr(rec, src)[rows], axis=1)
            assert np.array_equal(mine, np.take(alone.data, getattr(alone, src), axis=1)), src
