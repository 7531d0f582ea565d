"""The report from a small paper-like run: every figure present and not blank, the tables and
conclusions hold values recomputed here from the Parquet data, the report records the summary
it was built from. (A multirun's report: tests/pipeline/test_results_folders.py, which runs the
README's multirun once for its tests.)"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from matplotlib import image

from pipeline.config import PROJECT_ROOT
from pipeline.report import EXT_FIGURES, FIGURES, build_report
from pipeline.report.conclusions import THRESHOLD_CLAIM
from pipeline.report.data import summary_digest
from pipeline.report.figures import LANDING_FIGURES
from pipeline.run import run_study
from tests.pipeline.conftest import cli, spec_for

SMALL_PAPER = [
    "study=paper",
    "study.experiments.speed_sweep.sweep.v0_norm.num=80",
    "study.experiments.mass_ratio_sweep.sweep.v0_norm.num=80",
    "study.experiments.speed_mass_ratio_map.sweep.v0_norm.num=12",
    "study.experiments.speed_mass_ratio_map.sweep.mass_ratio.num=10",
    "solver.tau_num=101",
]


@pytest.fixture(scope="module")
def paper_report(tmp_path_factory):
    results = tmp_path_factory.mktemp("report")
    spec = spec_for([f"results_dir={results}", *SMALL_PAPER])
    run_study(spec)
    return spec.folder, build_report(spec.folder)


@pytest.mark.slow
def test_every_figure_is_drawn_and_not_blank(paper_report):
    folder, rep = paper_report
    assert set(rep.figures) == set(FIGURES)
    # only the several-loads and the landing figures are skipped, and the report says why
    assert rep.skipped == {**dict.fromkeys(EXT_FIGURES, "no several-loads experiment"),
                           **dict.fromkeys(LANDING_FIGURES, "no load with a gear")}  # fmt: skip
    md = (folder / "report.md").read_text()
    assert f"- {', '.join(EXT_FIGURES)}: skipped, no several-loads experiment" in md
    for name in FIGURES:
        png, pdf = folder / "figures" / f"{name}.png", folder / "figures" / f"{name}.pdf"
        assert png.stat().st_size > 10_000 and pdf.stat().st_size > 5_000, name
        pixels = image.imread(png)
        assert pixels.shape[0] >= 500 and pixels[..., :3].std() > 0.05, name  # 150 dpi, not blank


@pytest.mark.slow
def test_the_paper_figures_come_from_the_experiments_that_fit_them(paper_report):
    _, rep = paper_report
    where = {name: caption.rsplit("(experiment ", 1)[-1] for name, caption in rep.captions.items()}
    assert where["fig05_heave_history"].startswith("time_histories")
    assert where["fig08_max_heave_vs_speed"].startswith("speed_sweep")
    assert where["fig09_max_heave_mass_ratios"].startswith("mass_ratio_sweep")
    assert where["fig10_contact_force_mass_ratios"].startswith("contact_force_histories")
    assert where["cmp_max_heave_map"].startswith("speed_mass_ratio_map")


@pytest.mark.slow
def test_report_files(paper_report):
    folder, _ = paper_report
    html = (folder / "report.html").read_text()
    assert html.count("data:image/png;base64,") == len(FIGURES)  # self-contained
    assert 'src="figures/' not in html and "threshold speed" in html and "z_st" in html
    md = (folder / "report.md").read_text()
    assert "The paper's conclusions, tested" in md and "```yaml" in md
    assert "Peaks of the paper's case" not in md
    for t in ("critical_speeds", "paper_case_peaks", "conclusions"):
        assert (folder / "tables" / f"{t}.csv").is_file()
    # the report names the summary it was built from, in both renderings
    digest = summary_digest(folder / "summary.parquet")
    assert digest in md and digest in html
    # every numeric header carries its unit
    assert "| v_crit_norm [-] |" in md and "| x0 [ft] |" in md and "moving_mass [-]" in md
    assert not list(folder.glob(".report-*"))  # the staging folder is gone


def _overall(df):
    return np.fmax(df["z_max_norm"], df["z_max_norm_free"])


@pytest.mark.slow
def test_critical_speeds_follow_the_data(paper_report):
    folder, rep = paper_report
    summary = pd.read_parquet(folder / "summary.parquet")
    crit = pd.read_csv(folder / "tables" / "critical_speeds.csv")
    assert {"speed_sweep", "mass_ratio_sweep", "speed_mass_ratio_map"} <= set(crit["experiment"])
    for _, row in crit.iterrows():
        g = summary[
            (summary["experiment"] == row["experiment"])
            & (summary["model"] == row["model"])
            & np.isclose(summary["mass_ratio"], row["mass_ratio"])
        ].sort_values("v0_norm")
        v, z = g["v0_norm"].to_numpy(), _overall(g).to_numpy()
        i = int(np.argmax(z))
        step = v[1] - v[0]
        assert abs(row["v_crit_norm"] - v[i]) <= step  # refined within a grid step
        assert row["z_peak_at_v_crit"] >= z[i] - 1e-12  # the parabola's top is not below it
        thr = row["v_threshold_quasi_static_norm"]
        if np.isfinite(thr):
            env = g["z_qs_max_norm"].to_numpy()
            after = v > thr + step
            assert np.all(z[after] <= env[after] * (1 + 1e-6))
            assert np.any(z[(v < thr) & (v > row["v_crit_norm"])] > env[0])


@pytest.mark.slow
def test_paper_case_peaks_are_the_summary_values(paper_report):
    folder, _ = paper_report
    summary = pd.read_parquet(folder / "summary.parquet")
    peaks = pd.read_csv(folder / "tables" / "paper_case_peaks.csv").set_index("metric")
    th = summary[summary["experiment"] == "time_histories"].set_index("model")
    for metric in ("z_max_norm", "theta_absmax_norm", "P_min_ratio"):
        # the CSV holds the summary's floats, written by pandas to 17 digits
        assert peaks.loc[metric, "moving_mass"] == pytest.approx(th.loc["mass", metric], rel=1e-12)
        assert peaks.loc[metric, "moving_force"] == pytest.approx(
            th.loc["force", metric], rel=1e-12
        )
        assert peaks.loc[metric, "mass_over_force"] == pytest.approx(
            th.loc["mass", metric] / th.loc["force", metric], rel=1e-12
        )


@pytest.mark.slow
def test_conclusions_are_computed_from_the_data(paper_report):
    folder, _ = paper_report
    summary = pd.read_parquet(folder / "summary.parquet")
    concl = pd.read_csv(folder / "tables" / "conclusions.csv")
    assert len(concl) == 7 and set(concl["verdict"]) <= {"holds", "does not hold"}
    by = concl.set_index("conclusion")
    mass = summary[summary["model"] == "mass"]
    pmax = mass["P_max_ratio"].max()
    row = by.loc["The contact force stays below the load's weight"]
    assert f"{pmax:.4f}" in row["value"]
    assert row["verdict"] == ("holds" if pmax <= 1 + 1e-9 else "does not hold")
    cf = mass[mass["experiment"] == "contact_force_histories"].sort_values("mass_ratio")
    drop = 1 - cf["P_min_ratio"].to_numpy()
    row = by.loc["A larger mass ratio gives a larger relative drop of the contact force"]
    assert row["verdict"] == ("holds" if np.all(np.diff(drop) > 0) else "does not hold")
    sw = summary[summary["experiment"].isin(["speed_sweep", "mass_ratio_sweep"])]
    pairs = sw[sw.model == "mass"].merge(
        sw[sw.model == "force"], on=["experiment", "mass_ratio", "v0_norm"]
    )
    share = np.mean(
        _overall(pairs.rename(columns=lambda c: c[:-2] if c.endswith("_y") else c))
        > _overall(pairs.rename(columns=lambda c: c[:-2] if c.endswith("_x") else c))
    )
    row = by.loc["Moving-force maxima exceed moving-mass maxima"]
    assert f"heave {share:.1%}" in row["value"]


@pytest.mark.slow
def test_the_threshold_conclusion_says_against_which_static_value(paper_report):
    """The paper's threshold claim: the row gives the peak at the critical speed and both
    threshold speeds of critical_speeds.csv, and says in words when the maximum never comes
    back to z/z_st = 1 (the hull starts there, so it cannot fall below it)."""
    folder, _ = paper_report
    crit = pd.read_csv(folder / "tables" / "critical_speeds.csv")
    first = crit[crit["model"] == "mass"].iloc[0]
    concl = pd.read_csv(folder / "tables" / "conclusions.csv").set_index("conclusion")
    row = concl.loc[THRESHOLD_CLAIM]
    assert "static value" in THRESHOLD_CLAIM and "quasi-static envelope" in row["quantity"]
    assert f"max z/z_st {first['z_peak_at_v_crit']:.4f} at v_crit = {first['v_crit_norm']:.4f}" in (
        row["value"]
    )
    qs, st = first["v_threshold_quasi_static_norm"], first["v_threshold_static_norm"]
    assert np.isfinite(qs)
    assert f"quasi-static envelope from v0/sqrt(L g0) = {qs:.4f}" in row["value"]
    if np.isfinite(st):
        assert f"at or below z/z_st = 1 from {st:.4f}" in row["value"]
    else:  # on the paper's hull the maximum heave stays above 1 to v0/sqrt(L g0) = 4
        assert "never back to z/z_st = 1 up to 4" in row["value"]
    assert "nan" not in row["value"]
    assert row["verdict"] == ("holds" if first["z_peak_at_v_crit"] > 1 else "does not hold")


@pytest.mark.slow
def test_a_sweep_that_ends_before_its_critical_speed_tests_no_threshold(tmp_path):
    """The README's own study (myconf/study/mine.yaml): five speeds up to 0.5, where the
    maximum heave is still the largest: the sweep's end, no critical speed; the claim n/a."""
    spec = spec_for([f"results_dir={tmp_path}", "load=moving_mass", "load.v0=null",
                     "sweep=speed", "sweep.v0_norm={start:0.1,stop:0.5,num:5}"])  # fmt: skip
    run_study(spec)
    rep = build_report(spec.folder)
    summary = pd.read_parquet(spec.folder / "summary.parquet").sort_values("v0_norm")
    assert int(np.argmax(_overall(summary).to_numpy())) == len(summary) - 1  # still rising
    row = rep.tables["conclusions"].set_index("conclusion").loc[THRESHOLD_CLAIM]
    assert row["verdict"] == "n/a (the sweep does not bracket the critical speed)"
    assert "the sweep's end (0.1 to 0.5)" in row["value"]
    # the moving mass alone: no mass/force peaks to compare, said so, and no blank CSV
    assert not (spec.folder / "tables" / "paper_case_peaks.csv").exists()
    assert "No case of both models" in (spec.folder / "report.md").read_text()
    assert (spec.folder / "tables" / "critical_speeds.csv").stat().st_size > 100


@pytest.mark.slow
def test_a_run_without_the_paper_experiments_skips_figures_with_a_note(tmp_path):
    spec = spec_for(
        [f"results_dir={tmp_path}", "name=plain", "load=moving_mass", "sweep=mass_ratio"]
    )
    run_study(spec)
    rep = build_report(spec.folder)
    assert "fig05_heave_history" in rep.skipped and "fig08_max_heave_vs_speed" in rep.skipped
    assert "skipped" in (spec.folder / "report.md").read_text()


@pytest.mark.slow
def test_a_users_speed_sweep_gets_the_sweep_figures(tmp_path):
    """Not the paper's experiment names: a plain speed sweep of both models gets Fig. 8 and
    the comparisons that need one speed sweep."""
    spec = spec_for([f"results_dir={tmp_path}", "sweep=speed", "sweep.v0_norm.num=30"])
    run_study(spec)
    rep = build_report(spec.folder)
    for name in ("fig08_max_heave_vs_speed", "cmp_max_pitch_vs_speed", "cmp_mass_over_force",
                 "cmp_min_contact_force_vs_speed", "cmp_dynamic_amplification"):  # fmt: skip
        assert name in rep.figures, (name, rep.skipped.get(name))
    assert "cmp_max_heave_map" in rep.skipped  # one mass ratio is no map


@pytest.mark.slow
def test_report_cli_and_it_never_imports_the_solver(tmp_path):
    """``python -m pipeline.report`` in a process of its own (the report's command line as a
    user runs it) with the run's overrides (and a report key, which does not change the
    folder) finds the folder of the run made in process; the report stage never imports the
    solver: no module of ``shipmodel`` among those the interpreter lists as it imports them
    (``-X importtime``), over the whole report."""
    args = [f"results_dir={tmp_path}", "solver.tau_num=21"]
    spec = spec_for(args)
    run_study(spec)
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    proc = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "pipeline.report", *args,
         "report.peak_window=contact"],
        capture_output=True, text=True, cwd=PROJECT_ROOT, env=env, timeout=600,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert str(spec.folder / "report.html") in proc.stderr  # the same folder as the run's
    imported = [ln.rsplit("|", 1)[1].strip() for ln in proc.stderr.splitlines()
                if ln.startswith("import time:") and "|" in ln]  # fmt: skip
    assert "pipeline.report.build" in imported and "matplotlib" in imported  # the list is whole
    assert not [m for m in imported if m.split(".")[0] == "shipmodel"]


@pytest.mark.slow
def test_the_console_script_finds_the_config_from_any_folder(tmp_path):
    """A missing study, from a folder outside the checkout: exit 2 and one line that says to
    run the study first, with the command that does. (The console script's ``main()`` in this
    process, :func:`tests.pipeline.conftest.cli`; the console scripts in a process of their
    own, from a folder outside the checkout: tests/test_install.py.)"""
    proc = cli([f"results_dir={tmp_path}", "name=nothing"], "pipeline.report", cwd=tmp_path)
    assert "Traceback" not in proc.stderr
    assert proc.returncode == 2 and proc.stderr.strip().splitlines() == [
        f"shipstudy: {tmp_path / 'nothing' / 'summary.parquet'} does not exist: run the study "
        f"first; regenerate it with: python -m pipeline.run results_dir={tmp_path} name=nothing"
    ]
