"""Several loads through the pipeline: config precedence and errors, the carrier study end to
end (CLI run and report), its tables against the per-case reference solver, the reduction of
one constant-speed load to the paper's model, and reproducibility across runners."""

from __future__ import annotations

import json
import shutil
import signal

import numpy as np
import pandas as pd
import pytest

from pipeline.expand import SPRUNG_LOAD_FIELDS
from pipeline.report import EXT_FIGURES, FIGURES
from pipeline.report.figures import LANDING_FIGURES
from pipeline.run import run_study
from shipmodel import paper_ship
from shipmodel.loads import DeckLoad, solve_reference_loads
from tests.pipeline.conftest import cli, config_error, spec_for

SHIP = paper_ship()
# the carrier study with short sweeps
SMALL_CARRIER = [
    "study=carrier",
    "name=carrier",  # the overrides below change results: a name keeps the folder
    "study.experiments.launch_acceleration.sweep.a.num=4",
    "study.experiments.launch_mass.sweep.m.num=3",
    "study.experiments.sequence_interval.sweep.interval.num=4",
    "study.experiments.touchdown_map.sweep.touchdown.sink_rate.num=3",
    "study.experiments.touchdown_map.sweep.gear.k=[1.0e4,2.0e4]",
    "solver.tau_num=81",
]


@pytest.mark.slow
def test_a_key_comes_from_the_sweep_then_the_entry_then_the_load_case():
    spec = spec_for(
        [
            "load=launch_sequence",
            "load.loads.1.m=20",
            "load.loads.2.x0=5",
            "sweep.a=[10,30]",
        ]
    )
    exp = spec.experiments[0]
    assert exp.several and exp.n_cases == 2
    first = exp.load_sets[0]
    assert [ld.m for ld in first] == [10.0, 20.0, 10.0]
    assert [ld.x0 for ld in first] == [2.0, 2.0, 5.0]
    assert [ld.a for ld in first] == [10.0, 10.0, 10.0]
    assert [ld.a for ld in exp.load_sets[1]] == [30.0] * 3
    assert [ld.t_start for ld in first] == [0.5, 2.0, 3.5]  # t_start + k interval
    assert all(ld.driven and ld.h == 1.0 for ld in first)


@pytest.mark.slow
def test_the_load_case_model_list_runs_every_load_as_each_model():
    exp = spec_for(["load=carrier_launch"]).experiments[0]
    assert [s[0].model for s in exp.load_sets] == ["mass", "force"]
    exp = spec_for(["load=carrier_launch", "load.loads.0.model=force"]).experiments[0]
    assert {s[0].model for s in exp.load_sets} == {"force"}


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        (["load=carrier_launch", "load.loads.0.x0=30"], "load.loads.0.x0"),
        (["load=carrier_launch", "load.loads.0.m=-2"], "load.loads.0.m"),
        (["load=carrier_launch", "load.v0=5"], "load.v0"),
        (["load=launch_sequence", "sweep.interval=[1,-1]"], "sweep.interval"),
        (["load=launch_sequence", "load.interval=-1"], "load.interval"),
        (["load=carrier_launch", "load.t_start=-1"], "load.t_start"),
        (["load=carrier_launch", "sweep.a=[1,nan]"], "sweep.a"),
        (["load=carrier_launch", "load.loads.0.model=car"], "load.loads.0.model"),
        (["load=carrier_launch", "sweep.v0=[3]"], "sweep.v0"),
        (["load=carrier_launch", "load.mass_ratio=0.1"], "load.mass_ratio"),
        (
            ["load=carrier_launch", "load.loads.0.m=3", "load.loads.0.mass_ratio=0.1"],
            "load.loads.0.mass_ratio",
        ),
    ],
)
def test_bad_several_loads_values_name_their_key(overrides, key):
    line = config_error(overrides)  # a value, or an enumeration (model) at composition
    assert line is not None and line.startswith(f"{key}="), line


@pytest.mark.slow
def test_a_bad_load_on_the_command_line_exits_2_and_writes_nothing(results):
    """The command line's ``main()`` in this process (:func:`tests.pipeline.conftest.cli`; a
    bad value in a process of its own: tests/pipeline/test_reliability.py)."""
    proc = cli(["load=carrier_launch", "load.loads.0.x0=30", f"results_dir={results}"])
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "shipstudy: invalid configuration: load.loads.0.x0=30.0: "
        "the start must be on the deck, 0 <= x0 < L = 19.2"
    ]
    assert not results.exists()


@pytest.fixture(scope="module")
def carrier(tmp_path_factory):
    """The small carrier study, run in process by the command line's own path
    (:func:`pipeline.run.execute`; the run's command line is tested by the README's and the
    reliability tests), and its report by the report's command line (``make report
    ARGS='study=carrier'``: its lines are tested below) run in this process
    (:func:`tests.pipeline.conftest.cli`; the report's command line in a process of its own:
    tests/pipeline/test_report.py), once for the tests below."""
    from pipeline.run import execute

    results = tmp_path_factory.mktemp("carrier")
    assert execute(spec_for([*SMALL_CARRIER, f"results_dir={results}"])) == 0
    report = cli([*SMALL_CARRIER, f"results_dir={results}"], module="pipeline.report")
    assert report.returncode == 0, report.stderr
    return results / "carrier", report


@pytest.mark.slow
def test_the_carrier_study_writes_its_tables(carrier):
    folder, proc = carrier
    for name in ("summary", "timeseries", "loads", "load_timeseries"):
        assert (folder / f"{name}.parquet").is_file(), name
    summary = pd.read_parquet(folder / "summary.parquet")
    assert set(summary["experiment"]) == {
        "launch_histories",
        "landing_histories",
        "sequence_histories",
        "launch_acceleration",
        "launch_mass",
        "sequence_interval",
        "touchdown_histories",
        "touchdown_map",
    }
    assert (summary["status"] == "ok").all()
    loads = pd.read_parquet(folder / "loads.parquet")
    per_case = loads.groupby(["experiment", "case_id"]).size()
    assert set(per_case["sequence_histories"]) == {3} and set(per_case["launch_histories"]) == {1}
    landing = loads[loads["experiment"] == "landing_histories"]
    assert (landing["departure"] == "stays").all() and landing["t_leave"].isna().all()
    launch = loads[loads["experiment"] == "launch_histories"]
    assert (launch["departure"] == "bow").all()
    # the summary's extremes are those over the loads
    seq = summary[summary["experiment"] == "sequence_histories"].iloc[0]
    rows = loads[loads["case_id"] == seq["case_id"]]
    assert seq["P_min_ratio"] == rows["P_min_ratio"].min()
    assert seq["P_max_ratio"] == rows["P_max_ratio"].max()
    assert seq["n_loads"] == 3 and seq["m"] == pytest.approx(30.0)


@pytest.mark.slow
def test_the_carrier_series_match_the_reference_solver(carrier):
    """The pipeline's launch-sequence series against DOP853 at rtol 1e-12 (an independent
    route through shipmodel.loads), per load."""
    folder, _ = carrier
    summary = pd.read_parquet(folder / "summary.parquet")
    row = summary[summary["experiment"] == "sequence_histories"].iloc[0]
    ts = pd.read_parquet(folder / "timeseries.parquet")
    ts = ts[ts["case_id"] == row["case_id"]].sort_values("tau")
    lts = pd.read_parquet(folder / "load_timeseries.parquet")
    lts = lts[lts["case_id"] == row["case_id"]]
    loads = [
        DeckLoad("mass", 10.0, 2.0, a=20.0, t_start=0.5 + 1.5 * k, h=1.0, driven=True)
        for k in range(3)
    ]
    ref = solve_reference_loads(SHIP, loads, rtol=1e-12, times=ts["t"].to_numpy())
    np.testing.assert_allclose(ts["z"], ref.z, rtol=0, atol=1e-8 * ref.z_st)
    np.testing.assert_allclose(ts["theta"], ref.theta, rtol=0, atol=1e-8 * abs(ref.theta_st))
    for k in range(3):
        p = lts[lts["load"] == k].sort_values("tau")["P"].to_numpy()
        np.testing.assert_allclose(p, ref.P[k], rtol=0, atol=1e-8 * 10.0 * SHIP.g0)


@pytest.mark.slow
def test_the_carrier_report_shows_the_histories_and_the_interval_sweep(carrier):
    folder, _ = carrier
    # no case of the paper's model: only the several-loads figures; the paper's and the
    # comparisons are listed as skipped, with why, in the report and on the command line
    # (the skipped figures and their reason: the next test, on the command line's lines)
    drawn = {p.stem for p in (folder / "figures").glob("*.png")}
    assert drawn == set(EXT_FIGURES) | set(LANDING_FIGURES)
    for name in EXT_FIGURES + LANDING_FIGURES:
        assert (folder / "figures" / f"{name}.png").stat().st_size > 10_000, name
    table = pd.read_csv(folder / "tables" / "several_loads.csv")
    assert set(table["experiment"]) == {
        "launch_histories",
        "landing_histories",
        "sequence_histories",
        "touchdown_histories",
    }
    # the landings on a gear: the history and the map
    sprung = pd.read_csv(folder / "tables" / "sprung_loads.csv")
    assert set(sprung["experiment"]) == {"touchdown_histories", "touchdown_map"}
    assert len(sprung) == 1 + 3 * 2 and (sprung["load_factor"] > 1.0).all()
    md = (folder / "report.md").read_text()
    caption = md.split("![landing_histories](", 1)[1].split("\n\n", 2)[1]  # below its image
    assert "rigid case" in caption  # the arrested landing beside it
    assert "## Several loads (beyond the paper)" in md and "ext_peak_vs_interval" in md
    assert "The paper's conclusions" not in md and "several loads: t1" in md
    assert "- fig05_heave_history, fig06_pitch_history, fig07_contact_force, " in md
    reason = "no case of the paper's model (one load at constant speed from t = 0)"
    skipped = [ln for ln in md.splitlines() if ln.startswith("- ") and ": skipped, " in ln]
    listed = {n for ln in skipped for n in ln[2:].split(": skipped, ")[0].split(", ")}
    assert listed == set(FIGURES) and {ln.split(": skipped, ")[1] for ln in skipped} == {reason}


@pytest.mark.slow
def test_the_carrier_report_command_names_the_skipped_figures_once_per_reason(carrier):
    """``make report ARGS='study=carrier'``'s command: the figures it cannot draw on one line
    per reason (the paper's and the comparisons share one), after the count."""
    _, proc = carrier
    lines = proc.stderr.strip().splitlines()
    n_figures = len(EXT_FIGURES) + len(LANDING_FIGURES)
    assert lines[0].startswith(f"[shipstudy] report: {n_figures} figures, "
                               f"{len(FIGURES)} skipped -> ")  # fmt: skip
    assert lines[1:] == [
        f"[shipstudy]   skipped {', '.join(FIGURES)}: no case of the paper's model (one load "
        "at constant speed from t = 0)"
    ]


@pytest.mark.slow
def test_a_rerun_of_the_carrier_study_solves_nothing(carrier, tmp_path):
    """The command line's run again, in process on a copy (the compose API finds the folder
    and the cache of the command line's run)."""
    from pipeline.run import execute

    folder, _ = carrier
    shutil.copytree(folder.parent, tmp_path, dirs_exist_ok=True)
    spec = spec_for([*SMALL_CARRIER, f"results_dir={tmp_path}"])
    assert spec.folder == tmp_path / folder.name and execute(spec) == 0
    last = (spec.folder / "run.log").read_text().strip().splitlines()[-1]
    assert "(0 solved, " in last, last
    loads = pd.read_parquet(spec.folder / "loads.parquet")
    assert (loads["status"] == "ok").all()


@pytest.mark.slow
def test_one_constant_speed_load_gives_the_single_load_row(results):
    """The paper's case through the single-load keys and as a one-entry ``loads`` list: the
    same metrics value for value (the several-loads path hands it to the same solver)."""
    base = ["load.model=mass", f"results_dir={results}"]
    one = run_study(spec_for([*base, "name=single"])).summary
    many = run_study(spec_for([*base, "name=listed", "load.loads=[{}]"])).summary
    assert one["loads"].iloc[0] == "" and many["loads"].iloc[0] != ""
    assert one["case_id"].iloc[0] != many["case_id"].iloc[0]
    for k in ("z_max_norm", "z_max_norm_free", "theta_absmax_norm", "P_min_ratio", "tau_z_max"):
        assert many[k].iloc[0] == one[k].iloc[0], k


@pytest.mark.slow
def test_several_loads_runs_are_identical_across_runners(results):
    common = [
        "load=launch_sequence",
        "sweep=launch_interval",
        "sweep.interval.num=5",
        "runner.cache=false",
    ]
    a = run_study(spec_for([*common, f"results_dir={results}/a", "runner.n_jobs=1"]))
    b = run_study(
        spec_for([*common, f"results_dir={results}/b", "runner.n_jobs=2", "runner.chunk_size=16"])
    )
    pd.testing.assert_frame_equal(a.summary, b.summary)
    pd.testing.assert_frame_equal(
        a.loads.sort_values(["case_id", "load"]).reset_index(drop=True),
        b.loads.sort_values(["case_id", "load"]).reset_index(drop=True),
    )


# --- property-based: random several-loads configs through config loading ----------------------

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from pipeline.expand import expand_cases, parse_loads  # noqa: E402


def _flow(entry: dict) -> str:
    """One entry as a YAML flow mapping for a Hydra override (booleans lower case)."""
    items = (f"{k}: {str(v).lower() if isinstance(v, bool) else repr(v)}" for k, v in entry.items())
    return "{" + ", ".join(items) + "}"


@st.composite
def load_entries(draw):
    """A ``load.loads`` override of one to three valid entries, and what each should become."""
    entries, expected = [], []
    for _ in range(draw(st.integers(1, 3))):
        m = draw(st.floats(0.5, 40.0))
        x0 = draw(st.floats(0.1, 19.0))  # x0 = 0 heading aft would leave at once (invalid)
        kind = draw(st.sampled_from(["constant", "take_off", "roll_out", "parked_start"]))
        e = {"m": m, "x0": x0, "h": draw(st.floats(0.0, 3.0)), "driven": draw(st.booleans())}
        if kind == "constant":
            e["v0"] = draw(st.floats(-30.0, 30.0).filter(lambda v: abs(v) > 0.1))
        elif kind == "take_off":
            e.update(v0=draw(st.floats(0.0, 10.0)), a=draw(st.floats(1.0, 40.0)))
        elif kind == "roll_out":
            e.update(v0=draw(st.floats(5.0, 30.0)), a=-draw(st.floats(5.0, 60.0)))
        else:
            e.update(v0=0.0, t_start=draw(st.floats(0.1, 3.0)), a=draw(st.floats(1.0, 40.0)))
        entries.append(e)
        expected.append(e)
    text = "[" + ",".join(_flow(e) for e in entries) + "]"
    return [f"load.loads={text}", "load.v0=null", "load.model=mass"], expected


#: 20 draws (a composition each, ~0.2 CPU-s): each entry's kind (one of four) and each
#: boolean is drawn with a chance of 1/4 or more an entry, one to three entries a draw.
SEVERAL_SETTINGS = settings(
    max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)


@pytest.mark.slow
@SEVERAL_SETTINGS
@given(load_entries())
def test_random_valid_load_lists_load_and_expand(drawn):
    overrides, expected = drawn
    spec = spec_for(overrides)
    (loads,) = spec.experiments[0].load_sets
    for ld, e in zip(loads, expected, strict=True):
        for k, v in e.items():
            assert getattr(ld, k) == v, k
    table, load_table = expand_cases(spec)
    assert parse_loads(table["loads"].iloc[0]) == list(loads)  # the JSON round-trips exactly
    assert load_table[list(SPRUNG_LOAD_FIELDS)].isna().all().all()  # rigid loads: no gear
    rows = load_table.drop(columns=["case_id", "experiment", "load", *SPRUNG_LOAD_FIELDS])
    assert [DeckLoad(**r) for r in rows.to_dict("records")] == list(loads)  # and the table


#: Each bad value is tried (a parameter each), in a drawn entry of a drawn valid list.
BAD_LOAD_VALUES = [
    ("m", "-1.0"), ("m", "nan"), ("x0", "19.2"), ("x0", "-0.1"), ("a", "inf"), ("h", "nan"),
    ("t_start", "-1.0"), ("model", "boat"), ("mass_ratio", "0.0"),
]  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("bad", BAD_LOAD_VALUES, ids=["=".join(b) for b in BAD_LOAD_VALUES])
@settings(max_examples=2, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(drawn=load_entries(), which=st.integers(0, 2))
def test_a_bad_value_in_any_entry_names_that_entry(bad, drawn, which):
    overrides, expected = drawn
    k = which % len(expected)
    key, value = bad
    extra = [f"load.loads.{k}.{key}={value}"]
    if key == "mass_ratio":  # one of m, mass_ratio per entry
        extra.append(f"load.loads.{k}.m=null")
    line = config_error(overrides + extra)  # a value, or an enumeration (model) at composition
    assert line is not None, extra
    assert line.split("=")[0] in (f"load.loads.{k}.{key}", f"load.loads.{k}.v0"), line


@pytest.mark.slow
def test_a_several_loads_case_that_cannot_be_solved_fails_alone(results):
    """A launch interval of 3000 s leaves the later aircraft parked while the hull's transient
    decays (about 2,200 steps in all; the parked rest is one exact step), more than
    solver.max_steps=1000 allows: that case fails with its message, the other (64 steps)
    completes, the run exits 3 and the failed case is not cached. (The command line's
    ``main()`` in this process, :func:`tests.pipeline.conftest.cli`; exit 3 from a process of
    its own: tests/pipeline/test_reliability.py.)"""
    args = [
        "load=launch_sequence",
        "sweep.interval=[1.0,3000.0]",
        "solver.max_steps=1000",
        f"results_dir={results}",
        "name=failing",
    ]
    proc = cli(args)
    assert proc.returncode == 3, proc.stderr
    assert "1 failed" in proc.stderr.splitlines()[-1]
    summary = pd.read_parquet(results / "failing" / "summary.parquet")
    bad = summary[summary["status"] == "failed"]
    assert list(bad["interval"]) == [3000.0]
    assert "max_steps=1000" in bad["message"].iloc[0] and np.isnan(bad["z_max_norm"].iloc[0])
    loads = pd.read_parquet(results / "failing" / "loads.parquet")
    assert set(loads.loc[loads["case_id"] == bad["case_id"].iloc[0], "status"]) == {"failed"}
    # the rerun in process (the command line's own path, pipeline.run.execute): the failed
    # case is tried again, the other comes from the cache
    from pipeline.run import execute

    again = spec_for(args)
    assert execute(again) == 3
    last = (again.folder / "run.log").read_text().strip().splitlines()[-1]
    assert "(1 solved, 1 cached, 1 failed)" in last, last


@pytest.mark.slow
def test_a_case_beyond_the_step_budget_fails_alone_within_seconds(results):
    """Issue #13: a gentle catapult (a = 1e-4 ft/s^2, leaving after about 590 s) needs more
    steps over its run than solver.max_steps=10000: it fails alone with its message, exit 3,
    and the run does not wait for it (the budget is checked before any step). The command
    line's ``main()`` in this process (:func:`tests.pipeline.conftest.cli`), stopped by an
    alarm after 120 s (the time a process of its own was given)."""

    def too_long(signum, frame):
        raise TimeoutError("the run took over 120 s: the step budget was not checked first")

    args = ["load=carrier_launch", "load.model=mass", "sweep.a=[20.0,0.0001]",
            "solver.max_steps=10000", f"results_dir={results}", "name=budget"]  # fmt: skip
    before = signal.signal(signal.SIGALRM, too_long)
    signal.alarm(120)
    try:
        proc = cli(args)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, before)
    assert proc.returncode == 3, proc.stderr
    summary = pd.read_parquet(results / "budget" / "summary.parquet")
    accel = summary["loads"].map(lambda text: json.loads(text)[0]["a"])  # the load's a
    assert list(accel[summary["status"] == "failed"]) == [0.0001]
    assert "max_steps=10000" in summary.loc[accel == 0.0001, "message"].iloc[0]
    assert list(summary.loc[accel == 20.0, "status"]) == ["ok"]
