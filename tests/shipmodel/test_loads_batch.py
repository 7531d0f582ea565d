"""The one driver on several loads (docs/model.md, "Several loads").

Oracles: invariances of the one driver (a case alone and padded by a companion case with more
loads, bit for bit; its two step calibrations, to rtol), the per-case DOP853 reference of
:mod:`shipmodel.loads` at rtol 1e-12 (1e-13 for the accuracy targets), the static equilibrium
of the loaded hull, and the hand-derived moment ``m h a`` of a driven load on a locked (very
stiff) hull.

The reference's series are computed once and stored (``tests/oracle/loads_reference.npz``,
``python -m tests.oracle.generate_loads``; about 20 CPU-s); each test checks that its cases
and sample times are the stored ones, and
:func:`test_the_stored_references_are_what_the_reference_solver_gives` reruns the reference
on one case of each set.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from shipmodel import METRICS, CaseArrays, LoadCases, SolverSettings, paper_ship, solve, solve_batch
from shipmodel.loads import DeckLoad as DL
from shipmodel.solver import DEPARTURES
from tests.oracle import generate_loads

SHIP = paper_ship()
TAU = np.linspace(0.0, 2.0, 161)
SINGLES = [
    ("mass", 10.0, 0.0, 20.0),  # the paper's case
    ("force", 10.0, 0.0, 20.0),
    ("mass", 0.3 * SHIP.a, 0.0, 3.0 * np.sqrt(SHIP.L * SHIP.g0)),  # loses contact
    ("mass", 20.0, 5.0, 3.0),  # slow: a long contact phase
    ("force", 4.0, 12.0, 40.0),
]
# one case of each path: take-off, roll-out that parks, sequence, a force leaving over the
# stern beside a parked mass, a loss of contact beside a catapult, eq. (16)'s term
PATHS = {
    "launch": [DL("mass", 10.0, 2.0, a=20.0, t_start=0.5, h=1.0, driven=True)],
    "landing": [DL("mass", 10.0, 0.5, v0=20.0, a=-25.0, h=1.0, driven=True)],
    "sequence": [
        DL("mass", 10.0, 2.0, a=20.0, t_start=0.5 + 1.5 * k, h=1.0, driven=True) for k in range(3)
    ],
    "mixed": [
        DL("mass", 15.0, 3.0, v0=10.0),
        DL("force", 10.0, 12.0, v0=-6.0),
        DL("mass", 25.0, 9.0),
    ],
    "stern": [DL("mass", 20.0, 10.0, v0=-8.0, a=-3.0)],
    "separation": [
        DL("mass", 50.0, 0.0, v0=60.0),
        DL("mass", 20.0, 6.0, a=30.0, t_start=0.1, h=2.0, driven=True),
    ],
    "free_rolling": [DL("mass", 30.0, 2.0, a=25.0, t_start=0.3, h=3.0)],
}


class _Stored:
    """A stored reference run (:mod:`tests.oracle.generate_loads`) with the attributes of
    :class:`shipmodel.loads.LoadsResult` that the tests read."""

    def __init__(self, arrays: dict[str, np.ndarray]):
        self.t, self.z, self.theta, self.P = (arrays[k] for k in ("t", "z", "theta", "P"))
        self.z_st, self.theta_st = float(arrays["z_st"]), float(arrays["theta_st"])
        self.separated = arrays["separated"].tolist()
        self.t_sep, self.t_leave = arrays["t_sep"], arrays["t_leave"]


def _reference(name: str, case: str, loads: list[DL], metrics, i: int) -> _Stored:
    """The stored reference of ``case`` in set ``name``, sampled where the test samples the
    batch solver's case ``i``: its ``t1`` and ``t_end`` must still be the stored ones (to
    rounding: they are kinematics and the free window, not integrated)."""
    got = generate_loads.stored(f"{name}/{case}", loads)
    for k in ("t1", "t_end"):
        np.testing.assert_allclose(metrics[k][i], got[k], rtol=1e-12, err_msg=(name, case, k))
    return _Stored(got)


def _single_cases(extra: list[list[DL]] | None = None) -> LoadCases:
    return LoadCases.from_cases(SHIP, [[DL(*c)] for c in SINGLES] + (extra or []))


def test_padding_a_one_load_case_to_three_loads_changes_nothing():
    """Padding invariance: the same one-load cases solved alone (through the deprecated
    ``solve_batch``, which calls :func:`shipmodel.solve`) and in a batch padded to three loads
    by a companion case: identical metrics and series."""
    cases = _single_cases([PATHS["sequence"]])
    many = solve(cases, tau=TAU)
    one = solve_batch(CaseArrays.from_cases(SHIP, [_moving(c) for c in SINGLES]), tau=TAU)
    n = len(SINGLES)
    assert not many.metrics["general"][:n].any() and many.metrics["general"][n]
    for k in METRICS:
        np.testing.assert_array_equal(many.metrics[k][:n], one.metrics[k], err_msg=k)
    for k in one.series:
        np.testing.assert_array_equal(many.series[k][:n], one.series[k], err_msg=k)
    lm = many.load_metrics
    np.testing.assert_array_equal(lm["P_min_ratio"][:n, 0], one.metrics["P_min_ratio"])
    np.testing.assert_array_equal(lm["separated"][:n, 0], one.metrics["separated"])
    assert np.isnan(lm["P_min_ratio"][:n, 1:]).all()  # the padding


def _moving(c):
    from shipmodel import MovingLoad

    return MovingLoad(*c)


def test_the_several_loads_calibration_agrees_with_the_paper_models_own():
    """The paper's model with the several-loads step calibration (``general=True``) and with
    its own: two step rules of one driver agree to the accuracy target on every metric (a
    consistency check of the calibrations; the independent oracle is the reference)."""
    cases = _single_cases()
    gen = solve(cases, general=True)
    one = solve(cases)
    for k in METRICS:
        if k in ("n_steps", "v0_norm"):
            continue  # steps are counted differently; v0_norm is the single load's only
        a, b = gen.metrics[k].astype(float), one.metrics[k].astype(float)
        tol = 1e-6 if k.startswith("tau_") else 1e-7
        np.testing.assert_allclose(a, b, rtol=0, atol=tol, equal_nan=True, err_msg=k)
    for k in ("t_leave", "separated", "departure"):
        np.testing.assert_allclose(
            gen.load_metrics[k].astype(float), one.load_metrics[k].astype(float), atol=1e-8
        )


@pytest.mark.parametrize("theta_term", [False, True])
def test_every_path_against_the_reference_solver(theta_term):
    """Series, contact forces, losses of contact and departures of each kind of case against
    DOP853 at rtol 1e-12 (stored), per case: within 1e-8 of their scales."""
    names = list(PATHS)
    res = solve(
        LoadCases.from_cases(SHIP, list(PATHS.values())),
        SolverSettings(theta_term=theta_term),
        tau=TAU,
    )
    seen = set()
    for i, name in enumerate(names):
        loads = PATHS[name]
        n = len(loads)
        ref = _reference(f"paths{int(theta_term)}", name, loads, res.metrics, i)
        t = ref.t
        q = t.size
        z_scale, th_scale = abs(ref.z_st), abs(ref.theta_st)
        np.testing.assert_allclose(res.series["z"][i, :q], ref.z, rtol=0, atol=1e-8 * z_scale)
        np.testing.assert_allclose(res.series["theta"][i, :q], ref.theta, atol=1e-8 * th_scale)
        w = SHIP.g0 * max(ld.m for ld in loads)
        np.testing.assert_allclose(res.load_series["P"][i, :n, :q], ref.P, rtol=0, atol=1e-8 * w)
        np.testing.assert_array_equal(res.load_metrics["separated"][i, :n], ref.separated)
        np.testing.assert_allclose(
            np.nan_to_num(res.load_metrics["t_sep"][i, :n]), np.nan_to_num(ref.t_sep), atol=1e-8
        )
        leave = np.array(ref.t_leave)
        departs = ~np.array(ref.separated)
        leave_or_nan = np.where(np.isfinite(leave), leave, np.nan)  # NaN: it stays on the deck
        np.testing.assert_allclose(
            res.load_metrics["t_leave"][i, :n][departs], leave_or_nan[departs], equal_nan=True
        )
        codes = [DEPARTURES[c] for c in res.load_metrics["departure"][i, :n]]
        seen.update(codes)
        # the refined maximum bounds every reference sample from above (closeness: below)
        contact = t <= np.nanmax(np.where(departs, leave, ref.t_sep))
        z_ref = np.max(ref.z[contact]) / ref.z_st
        assert res.metrics["z_max_norm"][i] >= z_ref - 1e-9
        assert res.metrics["z_max_norm"][i] <= z_ref + 1e-2
    assert seen == set(DEPARTURES)


def test_the_refined_extrema_match_a_dense_reference():
    """z_max_norm, the pitch extremes and each load's P_min/P_max against the extremes of a
    dense (20001-sample) reference series: within the sampling error, 1e-6."""
    loads = PATHS["sequence"]
    res = solve(LoadCases.from_cases(SHIP, [loads]))
    # the stored extremes over the contact phase (tests.oracle.generate_loads.dense_times: the
    # contact forces jump where a catapult starts, sampled both sides, and end where a load
    # departs, that instant sampled, which counts as contact), sampled to the solver's t1 and
    # departures: they must be the stored ones
    ref = generate_loads.stored("dense", loads)
    np.testing.assert_allclose(res.metrics["t1"][0], ref["t1"], rtol=1e-12)
    np.testing.assert_allclose(res.load_metrics["t_leave"][0], ref["t_leave"], rtol=1e-12)
    assert res.metrics["z_max_norm"][0] == pytest.approx(float(ref["z_max_norm"]), abs=1e-6)
    assert res.metrics["theta_min_norm"][0] == pytest.approx(float(ref["theta_min_norm"]), abs=1e-6)
    lm = res.load_metrics
    for i in range(len(loads)):
        assert lm["P_max_ratio"][0, i] == pytest.approx(ref["P_max_ratio"][i], abs=1e-6)
        assert lm["P_min_ratio"][0, i] == pytest.approx(ref["P_min_ratio"][i], abs=1e-6)


def test_two_half_loads_at_one_place_and_speed_are_one_load():
    """Two loads of m/2 moving together give the response of one load of m (every metric
    except the per-load forces, which halve in lbf and keep their ratio)."""
    for kw in (dict(v0=15.0), dict(a=20.0, t_start=0.4, h=1.5, driven=True)):
        one = [DL("mass", 12.0, 2.0, **kw)]
        two = [DL("mass", 6.0, 2.0, **kw)] * 2
        res = solve(LoadCases.from_cases(SHIP, [one, two]), tau=TAU, general=True)
        for k in METRICS:
            if k == "n_steps":
                continue
            np.testing.assert_allclose(
                res.metrics[k][1].astype(float),
                res.metrics[k][0].astype(float),
                rtol=1e-9,
                atol=1e-12,
                equal_nan=True,
                err_msg=k,
            )
        np.testing.assert_allclose(res.series["z"][1], res.series["z"][0], rtol=1e-9)
        np.testing.assert_allclose(res.series["P"][1], res.series["P"][0], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(
            res.load_metrics["P_min_ratio"][1], res.load_metrics["P_min_ratio"][0, 0], rtol=1e-9
        )


def test_a_parked_load_is_a_static_added_mass():
    """A load at rest that nothing pushes never moves: the hull stays in the static
    equilibrium of the loaded hull, and the load's contact force is its weight."""
    res = solve(LoadCases.from_cases(SHIP, [[DL("mass", 25.0, 6.0)]]), tau=TAU)
    m = res.metrics
    for k in ("z_max_norm", "theta_max_norm", "theta_min_norm", "P_min_ratio", "P_max_ratio"):
        assert m[k][0] == pytest.approx(1.0, abs=1e-10), k
    np.testing.assert_allclose(
        res.series["z_norm"][0][np.isfinite(res.series["z"][0])], 1.0, rtol=1e-10
    )
    assert res.load_metrics["departure"][0, 0] == DEPARTURES.index("stays")
    assert np.isnan(m["z_max_norm_free"][0])  # no free phase: the load never leaves


def test_a_landing_roll_out_settles_to_the_static_equilibrium_where_it_parks():
    """A decelerating load parks at ``x0 + v0^2 / (2 |a|)``; the response then decays to the
    static equilibrium of the hull loaded there (the damping of eq. 22)."""
    load = DL("mass", 10.0, 0.5, v0=20.0, a=-25.0)
    settings = SolverSettings(free_periods=40.0)
    res = solve(
        LoadCases.from_cases(SHIP, [[load]]), settings, tau=np.linspace(0, 1, 401)
    )
    x_park = 0.5 + 20.0**2 / (2 * 25.0)
    from shipmodel import static_equilibrium

    z_park, th_park = static_equilibrium(SHIP, 10.0, x_park)
    z_end, th_end = res.series["z"][0, -1], res.series["theta"][0, -1]
    assert z_end == pytest.approx(float(z_park), rel=1e-4)
    assert th_end == pytest.approx(float(th_park), rel=1e-4)
    assert res.load_series["u"][0, 0, -1] == pytest.approx(x_park, rel=1e-12)


def test_the_tangential_push_on_a_locked_hull_is_m_h_a():
    """Hand derivation: on a hull that cannot accelerate (``z'' = theta'' = 0``), a load
    driven along the deck with ``u'' = a`` needs the tangential force ``m a`` from the deck,
    at the height ``h`` above G; its moment ``m h a`` adds to the weight's ``m g0 Lt``, so
    the pitch offset is ``K^-1 [0, m h a]``. A very stiff, overdamped hull is that limit:
    the driven run minus the free-rolling one tends to this offset once the onset has
    decayed."""
    stiff = replace(
        SHIP,
        **{k: getattr(SHIP, k) * 1e2 for k in ("c", "g", "G", "C")},  # 10x the frequencies
        **{k: getattr(SHIP, k) * 2e2 for k in ("b", "e", "E", "B")},  # damping ratios ~1.5
    )
    m, h, a = 10.0, 2.0, 12.0
    loads = [[DL("mass", m, 1.0, a=a, h=h, driven=d)] for d in (True, False)]
    res = solve(LoadCases.from_cases(stiff, loads), tau=np.linspace(0, 1, 101))
    det = stiff.c * stiff.C - stiff.g * stiff.G
    # K = [[c, -g], [-G, C]], so K^-1 [0, M] = [g M, c M] / (c C - g G)
    dz, dth = stiff.g * m * h * a / det, stiff.c * m * h * a / det
    late = slice(50, 100)  # well after the onset, before the departure
    diff_z = res.series["z"][0, late] - res.series["z"][1, late]
    diff_th = res.series["theta"][0, late] - res.series["theta"][1, late]
    np.testing.assert_allclose(diff_th, dth, rtol=1e-3)
    np.testing.assert_allclose(diff_z, dz, rtol=1e-3)


@pytest.mark.parametrize("name", ["launch", "slow"])
def test_a_case_does_not_depend_on_its_batch(name):
    """Alone, or among others padded to more loads: identical metrics (elementwise work only).
    ``slow`` runs longer than the free window, so its run's end (at least twice its last
    instant) must not depend on the padding either."""
    # slow: a gentle take-off run that leaves the bow after 7.5 s, longer than the 5.0 s window
    case = PATHS.get(name, [DL("mass", 10.0, 1.0, v0=2.0, a=0.1)])
    alone = solve(LoadCases.from_cases(SHIP, [case]), tau=TAU)
    others = list(PATHS.values())[::-1]
    together = solve(LoadCases.from_cases(SHIP, others + [case]), tau=TAU)
    i = len(others)
    assert together.metrics["general"][i]
    if name == "slow":
        assert together.metrics["t_end"][i] == 2.0 * together.metrics["t1"][i]
    for k in alone.metrics:
        np.testing.assert_array_equal(together.metrics[k][i], alone.metrics[k][0], err_msg=k)
    for k in alone.load_metrics:
        np.testing.assert_array_equal(together.load_metrics[k][i, :1], alone.load_metrics[k][0])
    np.testing.assert_array_equal(together.series["z"][i], alone.series["z"][0])


def test_every_path_meets_each_accuracy_target():
    """At rtol 1e-6, 1e-8 and 1e-10, the states and the contact forces of every kind of case
    stay within rtol of their scales (the reference: DOP853 at rtol 1e-13, stored). This is the
    calibration of the step rule in shipmodel.loads_batch, held as a test."""
    tau = generate_loads.SETS["targets"][1]
    cases = LoadCases.from_cases(SHIP, list(PATHS.values()))
    for rtol in (1e-6, 1e-8, 1e-10):
        res = solve(cases, SolverSettings(rtol=rtol), tau=tau)
        for i, (name, loads) in enumerate(PATHS.items()):
            ref = _reference("targets", name, loads, res.metrics, i)
            q = ref.t.size
            w = SHIP.g0 * max(ld.m for ld in loads)
            err = max(
                np.max(np.abs(res.series["z"][i, :q] - ref.z)) / abs(ref.z_st),
                np.max(np.abs(res.series["theta"][i, :q] - ref.theta)) / abs(ref.theta_st),
                np.max(np.abs(res.load_series["P"][i, : len(loads), :q] - ref.P)) / w,
            )
            assert err <= rtol, (name, rtol, err)


def _random_cases(n: int, seed: int) -> list[list[DL]]:
    """Random cases of one to three loads: either model, constant speed either way, take-off
    runs, roll-outs that park, parked starts, driven or not, light to heavy."""
    rng = np.random.default_rng(seed)
    cases = []
    for _ in range(n):
        loads = []
        for _ in range(int(rng.integers(1, 4))):
            kind = rng.choice(["constant", "take_off", "roll_out", "parked_start", "parked"])
            x0 = float(rng.uniform(0.0, 0.9 * SHIP.L))
            kw = dict(h=float(rng.uniform(0.0, 3.0)), driven=bool(rng.integers(2)))
            if kind == "constant":
                kw.update(v0=float(rng.choice([-1, 1]) * rng.uniform(2.0, 40.0)))
            elif kind == "take_off":
                kw.update(v0=float(rng.uniform(0.0, 10.0)), a=float(rng.uniform(5.0, 40.0)))
            elif kind == "roll_out":
                kw.update(v0=float(rng.uniform(10.0, 30.0)), a=-float(rng.uniform(20.0, 60.0)))
            elif kind == "parked_start":
                kw.update(t_start=float(rng.uniform(0.1, 2.0)), a=float(rng.uniform(5.0, 40.0)))
            model = "force" if rng.random() < 0.25 else "mass"
            loads.append(DL(model, float(rng.uniform(2.0, 0.25 * SHIP.a)), x0, **kw))
        cases.append(loads)
    return cases


@pytest.mark.parametrize("seed", [1, 2])
def test_random_cases_against_the_reference_solver(seed):
    """Random mixtures in one padded batch, each case against DOP853 at rtol 1e-12 (stored): states
    and contact forces within 1e-7 of their scales, the same losses of contact."""
    cases = _random_cases(10, seed)
    tau = generate_loads.SETS[f"random{seed}"][1]
    res = solve(LoadCases.from_cases(SHIP, cases), tau=tau)
    for i, loads in enumerate(cases):
        ref = _reference(f"random{seed}", str(i), loads, res.metrics, i)
        q, n = ref.t.size, len(loads)
        np.testing.assert_allclose(res.series["z"][i, :q], ref.z, atol=1e-7 * abs(ref.z_st))
        np.testing.assert_allclose(
            res.series["theta"][i, :q], ref.theta, atol=1e-7 * abs(ref.theta_st)
        )
        w = SHIP.g0 * max(ld.m for ld in loads)
        np.testing.assert_allclose(res.load_series["P"][i, :n, :q], ref.P, atol=1e-7 * w)
        np.testing.assert_array_equal(res.load_metrics["separated"][i, :n], ref.separated)


def test_normalised_results_do_not_depend_on_the_unit_system():
    """The launch sequence and the mixed case in SI units (m, kg, s): every normalised metric
    equal to its US value within 1e-9 (docs/model.md, "Units and unit systems")."""
    from shipmodel import to_si
    from shipmodel.units import FT, SLUG

    def si(ld: DL) -> DL:
        return replace(ld, m=ld.m * SLUG, x0=ld.x0 * FT, v0=ld.v0 * FT, a=ld.a * FT, h=ld.h * FT)

    cases = [PATHS["sequence"], PATHS["mixed"], PATHS["separation"]]
    us = solve(LoadCases.from_cases(SHIP, cases))
    metric = solve(
        LoadCases.from_cases(to_si(SHIP), [[si(x) for x in c] for c in cases])
    )
    for k in ("z_max_norm", "z_max_norm_free", "theta_absmax_norm", "P_min_ratio",
              "P_max_ratio", "tau_sep", "mass_ratio", "z_qs_max_norm"):  # fmt: skip
        np.testing.assert_allclose(metric.metrics[k], us.metrics[k], rtol=1e-9, err_msg=k)
    # where a flat peak lies is known only to about the square root of the rounding
    np.testing.assert_allclose(metric.metrics["tau_z_max"], us.metrics["tau_z_max"], rtol=1e-6)
    np.testing.assert_allclose(metric.metrics["t1"], us.metrics["t1"], rtol=1e-12)
    np.testing.assert_allclose(metric.metrics["z_st"], us.metrics["z_st"] * FT, rtol=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "case"), [("paths1", "launch"), ("targets", "landing"), ("random1", "3")]
)
def test_the_stored_references_are_what_the_reference_solver_gives(name, case):
    """A case of the stored sets (each kind: 1e-12 with eq. 16's term, 1e-13, a random
    mixture) rerun by the reference solver as the generator runs it
    (tests/oracle/generate_loads.py): every array equal to the stored one within 1e-11 of its
    scale (the same code on the same inputs: bit for bit on one machine; 1e-11 leaves room for
    another BLAS or libm's rounding, a thousandth of the 1e-8 the tests hold the solver to)."""
    fresh = generate_loads.compute_set(name, only=case)
    loads = generate_loads.cases(name)[case]
    kept = generate_loads.stored(f"{name}/{case}", loads)
    assert {k[len(case) + 1 :] for k in fresh} == set(kept)
    for k, v in fresh.items():
        k = k[len(case) + 1 :]
        v, w = np.asarray(v, float), np.asarray(kept[k], float)
        finite = np.abs(w[np.isfinite(w)])
        scale = finite.max() if finite.size else 0.0
        np.testing.assert_allclose(v, w, rtol=0, atol=1e-11 * scale, equal_nan=True, err_msg=k)
