"""Ships given by their hull (``ship.hull``): composition, overrides, the frequency rule, bad
hulls named by their key, hull sweeps against one-by-one runs and against the same ship given
by its coefficients, and the hull tables with their units."""

from __future__ import annotations

import re
import shlex
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from pipeline.config import PROJECT_ROOT, SHIP_AXES, ConfigError
from pipeline.report import build_report
from pipeline.run import run_study
from pipeline.tables import hull_frequencies_schema, hull_sections_schema, summary_schema
from shipmodel.strip import Hull
from tests.pipeline.conftest import cli, compose_cfg, spec_for

INF = ["ship.hull.frequency=inf"]  # the high-frequency limit: closed form, fast
SMALL = ["sweep.v0_norm={start:0.1,stop:3.0,num:10}", "runner.cache=false"]
TABLE = [
    "ship=table1_hull",
    *INF,
    "ship.hull.form=table",
    *(f"ship.hull.{k}=null" for k in ("beam", "draft", "Cb", "Cwp", "LCB", "LCF", "n")),
]


def _table(x, beam, draft, sigma) -> list[str]:
    table = {"x": x, "beam": beam, "draft": draft, "sigma": sigma}
    return [*TABLE, *(f"ship.hull.table.{k}={v}" for k, v in table.items())]


@pytest.mark.slow
def test_the_hull_options_compose_with_overrides():
    cfg = compose_cfg(["ship=table1_hull", "ship.hull.beam=3.0", "ship.hull.frequency=inf"])
    assert cfg.ship.hull.beam == 3.0 and cfg.ship.hull.form == "parametric"
    assert cfg.ship.a is None and cfg.ship.hull.frequency == float("inf")
    cfg = compose_cfg(["ship=wigley", "sweep.ship.hull.beam={start:1.5,stop:2.5,num:3}"])
    assert cfg.ship.hull.form == "wigley" and cfg.sweep.ship.hull.beam.num == 3
    assert compose_cfg(["ship=box_barge"]).ship.hull.form == "box"


def test_table1_hull_is_the_table1_hull_of_shipmodel():
    """Oracle: ``Hull.table1()``, written in shipmodel from Table 1 and eq. (22) on its own."""
    spec = spec_for(["ship=table1_hull", *INF])
    got, want = spec.hull.hull, Hull.table1()
    for k in ("x", "beam", "draft", "sigma"):
        np.testing.assert_array_equal(getattr(got, k), getattr(want, k), err_msg=k)
    for k in ("L", "Lg", "k_yy", "rho_w", "g0", "units"):
        assert getattr(got, k) == getattr(want, k), k
    assert spec.ship.L == 19.2 and spec.ship.Lg == 9.6 and spec.ship.units == "US"


@pytest.mark.slow
def test_an_overridden_beam_scales_the_waterplane():
    """Oracle: with Cwp fixed every waterline beam is proportional to B, so c = rho_w g0 int
    B1 dx scales by 3.0/2.592 (up to rounding, 1e-12), and the hull keeps its L."""
    base = spec_for(["ship=table1_hull", *INF]).ship
    wide = spec_for(["ship=table1_hull", *INF, "ship.hull.beam=3.0"]).ship
    np.testing.assert_allclose(wide.c / base.c, 3.0 / 2.592, rtol=1e-12)
    assert wide.L == base.L


@pytest.mark.parametrize(("rule", "omega"), [("inf", np.inf), ("3.5", 3.5)], ids=["inf", "given"])
def test_the_frequency_rule(rule, omega):
    spec = spec_for(["ship=table1_hull", f"ship.hull.frequency={rule}"])
    strip = spec.hull.strip
    assert strip.omega_heave == omega and strip.omega_pitch == omega
    if omega == np.inf:  # no radiation at infinite frequency (eq. 3 with N' = 0)
        assert spec.ship.b == spec.ship.e == spec.ship.B == spec.ship.E == 0.0


@pytest.mark.parametrize(
    ("overrides", "start"),
    [
        (["ship=table1_hull", *INF, "ship.hull.draft=-1.0"], "ship.hull.draft=-1.0: "),
        (["ship=table1_hull", *INF, "ship.hull.Cb=0.99"], "ship.hull.Cb=0.99: "),
        (["ship=table1_hull", *INF, "ship.hull.n=2"], "ship.hull.n=2: "),
        (["ship=table1_hull", "ship.hull.frequency=-1"], "ship.hull.frequency=-1: "),
        (["ship=table1_hull", "ship.hull.frequency=fast"], "ship.hull.frequency='fast': "),
        (["ship=table1_hull", *INF, "ship.hull.form=hexagon"], "ship.hull.form='hexagon': "),
        (["ship=wigley", *INF, "ship.hull.Cb=0.8"], "ship.hull.Cb=0.8: the wigley form"),
        (["ship=table1_hull", *INF, "ship.a=100"], "ship.a=100.0: a ship given by its hull"),
        (
            ["ship=table1_hull", *INF, "sweep.ship.hull.draft=[1.114,-1.0]"],
            "sweep.ship.hull.draft=-1.0: ",
        ),
        (["ship=table1_hull", *INF, "sweep.ship.b=[1,2]"], "sweep.ship.b=[1, 2]: the ship"),
        # bounded before any hull is computed: too many hulls, too many cases
        (
            ["ship=table1_hull", "sweep.ship.hull.beam={start:2,stop:3,num:1001}"],
            "sweep.ship.hull={'hull.beam': 1001}: 1001 hulls: at most 1000",
        ),
        (
            ["ship=table1_hull", "sweep.ship.hull.beam=[2,3]", "runner.max_cases=3"],
            "runner.max_cases=3: the experiment main has 2 ships x 2 load cases",
        ),
        # a table: sigma outside the Lewis range, stations out of order, too few stations
        (_table([0, 9.6, 19.2], [1, 2, 1], [1, 1, 1], [0.9, 0.2, 0.9]), "ship.hull.table.sigma="),
        (_table([0, 12, 9.6, 19.2], [1, 2, 2, 1], [1] * 4, [0.9] * 4), "ship.hull.table.x="),
        (_table([0, 19.2], [1, 1], [1, 1], [0.9, 0.9]), "ship.hull.table.x="),
        (_table([0, 9.6, 19.2], [1, 2], [1, 1, 1], [0.9] * 3), "ship.hull.table.beam="),
    ],
)
@pytest.mark.slow
def test_bad_hulls_are_named_by_their_key(overrides, start):
    with pytest.raises(ConfigError) as info:
        spec_for(overrides)
    msg = str(info.value)
    assert msg.startswith(start) and "\n" not in msg, msg


def test_a_table_hull_runs():
    spec = spec_for(_table([0, 4.8, 9.6, 14.4, 19.2], [1, 2, 2, 2, 1], [1] * 5, [0.9] * 5))
    assert spec.hull.hull.form == "table" and spec.ship.Lg == pytest.approx(9.6, rel=1e-12)


@pytest.mark.slow
def test_a_bad_hull_through_the_cli_exits_2_and_writes_nothing(tmp_path):
    """One through the command line's ``main()`` in this process
    (:func:`tests.pipeline.conftest.cli`; a bad value in a process of its own:
    tests/pipeline/test_reliability.py): every bad hull of
    :func:`test_bad_hulls_are_named_by_their_key` takes the same path in process."""
    proc = cli([f"results_dir={tmp_path}", "ship=table1_hull", *INF, "ship.hull.Cb=0.99"])
    assert proc.returncode == 2, proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith("shipstudy: invalid configuration: ship.hull.Cb=0.99: "), line
    assert not tmp_path.exists() or not any(tmp_path.iterdir())


@pytest.mark.parametrize(
    "override, module",
    [("ship.hull.beam=3", "pipeline.run"), ("ship.hull.form=box", "pipeline.report")],
)
@pytest.mark.slow
def test_a_hull_key_on_a_coefficient_ship_is_one_line_exit_2(tmp_path, override, module):
    """Issue #26: on the default ship (its coefficients, no hull) a hull key was a 33-line
    traceback (OmegaConf's AssertionError, exit 1); the run and the report say it in one line
    and point to a ship with a hull. (Each command line's ``main()`` in this process:
    :func:`tests.pipeline.conftest.cli`.)"""
    want = (
        f"shipstudy: invalid configuration: {override}: the ship is given by its coefficients, "
        "not by a hull (choose a ship option with a hull, e.g. ship=table1_hull)"
    )
    proc = cli([f"results_dir={tmp_path}", override], module=module)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip().splitlines() == [want]
    assert not tmp_path.exists() or not any(tmp_path.iterdir())


@pytest.mark.slow
def test_a_hull_sweep_equals_the_hulls_run_one_by_one(tmp_path):
    over = ["ship=table1_hull", *INF, *SMALL]
    swept = run_study(
        spec_for([f"results_dir={tmp_path}", "name=sw", *over, "sweep.ship.hull.beam=[2.4,2.8]"])
    ).summary
    alone = pd.concat(
        [
            run_study(
                spec_for([f"results_dir={tmp_path}", f"name=b{b}", *over, f"ship.hull.beam={b}"])
            ).summary
            for b in (2.4, 2.8)
        ],
        ignore_index=True,
    )
    pd.testing.assert_frame_equal(swept, alone, check_exact=True)
    assert list(swept["hull_beam"]) == [2.4] * 20 + [2.8] * 20


@pytest.mark.slow
def test_a_hull_sweeps_report_shows_every_hull_or_says_which_one_and_why(tmp_path):
    """Issue #26: the critical speeds carry the swept hull key, one row per hull and model;
    Fig. 8 and the figures drawn from its sweep draw one hull and say which (its beam, of
    how many) and where every hull is; a study without time series gets no "time-history
    case": the peaks' section says which case it shows and why."""
    over = ["ship=table1_hull", *INF, *SMALL, "name=rep", "sweep.ship.hull.beam=[2.4,2.8]"]
    res = run_study(spec_for([f"results_dir={tmp_path}", *over]))
    rep = build_report(res.folder)
    crit = rep.tables["critical_speeds"]
    assert sorted(zip(crit["model"], crit["hull_beam"], strict=True)) == [
        ("force", 2.4), ("force", 2.8), ("mass", 2.4), ("mass", 2.8)
    ]  # fmt: skip
    peaks = pd.read_csv(res.folder / "tables" / "ship_sweep_main.csv")
    assert sorted(peaks["hull_beam"].unique()) == [2.4, 2.8]
    assert set(peaks["model"]) == {"mass", "force"}
    md = (res.folder / "report.md").read_text()
    assert "| experiment | model | mass_ratio [-] | x0 [ft] | hull_beam [ft] |" in md
    one = "the first of its 2 ships (hull_beam = 2.4 ft): the models are compared on one ship"
    for name in ("fig08_max_heave_vs_speed", "cmp_max_pitch_vs_speed"):
        assert one in rep.captions[name], rep.captions[name]
    assert "## Peaks of the time-history case" not in md
    assert "## Peaks of one case, mass and force" in md
    assert "no experiment keeps time series: this is the first case with both models" in md


@pytest.mark.slow
def test_a_fixed_hull_sweep_is_the_ship_given_by_its_coefficients(tmp_path):
    """Oracle: the twelve coefficients strip theory computed, given as a plain ship (exactly,
    as their repr), give the same cases, ids and metrics."""
    over = [f"results_dir={tmp_path}", "ship=table1_hull", *SMALL]
    spec = spec_for([*over, "name=hull", "sweep.ship.hull.beam=[2.592]"])
    hull = run_study(spec).summary
    ship = spec.ship
    plain = [f"ship.{k}={getattr(ship, k)!r}" for k in SHIP_AXES]
    coeff = run_study(spec_for([f"results_dir={tmp_path}", "name=plain", *SMALL, *plain])).summary
    assert hull["strip_iterations"].iloc[0] > 0  # the natural frequencies were iterated
    pd.testing.assert_frame_equal(hull[coeff.columns], coeff, check_exact=True)


@pytest.mark.slow
def test_a_hulls_frequency_table_is_computed_once_per_process(monkeypatch):
    """hull_frequencies.parquet's table is a function of the hull's config node (its id):
    strip theory on the grid runs once per hull; a copy is returned each time."""
    import pipeline.hull as hull_mod

    calls = []
    real = hull_mod.added_mass_damping
    monkeypatch.setattr(hull_mod, "_TABLES", {})
    monkeypatch.setattr(hull_mod, "added_mass_damping", lambda *a: calls.append(a) or real(*a))
    spec = spec_for(["ship=table1_hull", *INF])
    hull_mod.hull_outputs(spec)
    freqs = hull_mod.hull_outputs(spec)[1][1]  # (name, table, schema) of hull_frequencies
    assert len(calls) == 1
    freqs["b"] = -1.0  # the caller's copy
    again = hull_mod.hull_outputs(spec)[1][1]
    assert len(calls) == 1 and (again["b"] >= 0).all()
    other = spec_for(["ship=table1_hull", *INF, "ship.hull.beam=3.0"])
    wide = hull_mod.hull_outputs(other)[1][1]
    assert len(calls) == 2 and wide["hull_id"].iloc[0] != again["hull_id"].iloc[0]
    assert not wide["a"].equals(again["a"])


@pytest.mark.slow
def test_the_hull_tables_carry_units(tmp_path):
    res = run_study(
        spec_for([f"results_dir={tmp_path}", "ship=table1_hull", *INF, *SMALL, "name=t"])
    )
    sections = pq.read_table(res.folder / "hull_sections.parquet")
    assert sections.schema.field("m_prime_heave").metadata[b"unit"] == b"slug/ft"
    assert sections.schema.field("N_prime_heave").metadata[b"unit"] == b"lbf s/ft^2"
    assert sections.num_rows == 41
    freqs = pq.read_table(res.folder / "hull_frequencies.parquet").to_pandas()
    assert freqs["omega"].is_monotonic_increasing and (freqs["b"] > 0).all()
    summary = pq.read_schema(res.folder / "summary.parquet")
    assert summary.field("omega_heave").metadata[b"unit"] == b"rad/s"
    # a ship given by its coefficients in the same folder removes the stale hull tables
    run_study(spec_for([f"results_dir={tmp_path}", *SMALL, "name=t"]))
    assert not (res.folder / "hull_sections.parquet").exists()


def test_the_readme_documents_every_hull_column_with_its_unit():
    readme = (PROJECT_ROOT / "README.md").read_text()
    files = {
        "summary.parquet": summary_schema("US", hull=True),
        "hull_sections.parquet": hull_sections_schema("US"),
        "hull_frequencies.parquet": hull_frequencies_schema("US"),
    }
    for name, schema in files.items():
        table = readme.split(f"\n`{name}`\n\n", 1)[1].split("\n\n", 1)[0]
        for field in schema:
            unit = field.metadata[b"unit"].decode()
            row = re.search(rf"^\| `{re.escape(field.name)}` \| ([^|]+) \|", table, re.M)
            assert row, f"README lacks the column {field.name} of {name}"
            assert row.group(1).strip().startswith(unit), field.name


def _readme_make_lines() -> list[str]:
    readme = (PROJECT_ROOT / "README.md").read_text()
    return [
        ln.strip()
        for ln in readme.splitlines()
        if ln.startswith("make run ARGS=") and "hull" in ln and "bem" not in ln
    ]  # the panel code's example: tests/pipeline/test_hull_bem.py


@pytest.mark.slow
def test_the_readme_hull_examples_run_through_make(tmp_path):
    """The README's two ``make run`` hull examples, as written, on coarse grids (3 speeds:
    what is checked is the hull's way through make, its tables and the report's hull
    sections; the figures of the paper's grids are tests/pipeline/test_report.py's): the
    first through ``make run`` and ``make report`` (the make targets' test with a hull), the
    second, a hull sweep, through the command line's own path in process
    (:func:`pipeline.run.execute`; the make targets are the first's, a hull sweep's report
    is :func:`test_a_hull_sweeps_report_shows_every_hull_or_says_which_one_and_why`'s)."""
    from pipeline.run import execute

    lines = _readme_make_lines()
    assert lines == [
        "make run ARGS='ship=table1_hull study=paper'",
        'make run ARGS="ship=table1_hull sweep=speed '
        "'sweep.ship.hull.beam={start:2.2,stop:3.2,num:21}'\"",
    ]
    make, target, args = shlex.split(lines[0])
    assert (make, target) == ("make", "run")
    args += (
        f" results_dir={tmp_path} study.experiments.speed_sweep.sweep.v0_norm.num=3"
        " study.experiments.mass_ratio_sweep.sweep.v0_norm.num=3"
        " study.experiments.speed_mass_ratio_map.sweep.v0_norm.num=2"
        " study.experiments.speed_mass_ratio_map.sweep.mass_ratio.num=2"
    )  # 32 cases to solve: in the run's process (pipeline.runner.PARENT_CASES), no workers
    proc = subprocess.run(
        [make, target, args], cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=900
    )
    assert proc.returncode == 0, proc.stderr
    paper = Path(re.search(r"cases -> (\S+)", proc.stderr).group(1))
    summary = pd.read_parquet(paper / "summary.parquet")
    assert (summary["hull_form"] == "parametric").all() and summary["hull_beam"].eq(2.592).all()
    proc = subprocess.run(
        ["make", "report", args], cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=900
    )
    assert proc.returncode == 0, proc.stderr
    report = (paper / "report.md").read_text()
    assert "## Eq. (22) against strip theory from Table 1's dimensions" in report
    for name in ("hull_sections", "hull_frequencies"):
        assert (paper / "figures" / f"{name}.png").stat().st_size > 10_000
    eq22 = pd.read_csv(paper / "tables" / "eq22_vs_strip.csv")
    assert list(eq22["coefficient"]) == list("abcdegABCDEG")
    # c, g, G match eq. (22) by construction of table1_hull's waterplane (Cwp, LCF from c, g):
    # to the station quadrature's residual (1e-4 at 41 stations, Hull.parametric)
    cgG = eq22.set_index("coefficient").loc[["c", "g", "G"], "ratio"]
    np.testing.assert_allclose(cgG, 1.0, rtol=1e-3)
    # the second: its overrides as written (ARGS split by the recipe's shell: shlex), 3 beams
    make, target, args = shlex.split(lines[1])
    assert args.startswith("ARGS=")
    over = [*shlex.split(args[5:].replace("num:21", "num:3")), "sweep.v0_norm.num=5"]
    spec = spec_for([*over, f"results_dir={tmp_path}", "runner.progress=false"])
    assert execute(spec) == 0
    beams = pd.read_parquet(spec.folder / "summary.parquet")
    assert sorted(beams["hull_beam"].unique()) == [2.2, 2.7, 3.2]
    assert (beams["status"] == "ok").all() and len(beams) == 3 * 5 * 2
    # a hull sweep's report (its peaks per hull): test_a_hull_sweeps_report_shows_every_hull_...
