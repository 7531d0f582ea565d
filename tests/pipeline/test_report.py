"""The report from a small paper-like run: every figure present and not blank, and the tables
and conclusions hold values recomputed here from the Parquet data."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from matplotlib import image

from pipeline.report import FIGURES, build_report
from pipeline.run import run_study
from tests.pipeline.conftest import run_cli, spec_for

SMALL_PAPER = [
    "study=paper",
    "study.experiments.speed_sweep.sweep.v0_norm.num=80",
    "study.experiments.mass_ratio_sweep.sweep.v0_norm.num=80",
    "solver.tau_num=101",
]


@pytest.fixture(scope="module")
def paper_report(tmp_path_factory):
    results = tmp_path_factory.mktemp("report")
    spec = spec_for([f"results_dir={results}", *SMALL_PAPER])
    run_study(spec)
    return spec.folder, build_report(spec.folder)


def test_every_figure_is_drawn_and_not_blank(paper_report):
    folder, rep = paper_report
    assert set(rep.figures) == set(FIGURES) and not rep.skipped
    for name in FIGURES:
        png, pdf = folder / "figures" / f"{name}.png", folder / "figures" / f"{name}.pdf"
        assert png.stat().st_size > 10_000 and pdf.stat().st_size > 5_000, name
        pixels = image.imread(png)
        assert pixels.shape[0] >= 500 and pixels[..., :3].std() > 0.05, name  # 150 dpi, not blank


def test_report_files(paper_report):
    folder, _ = paper_report
    html = (folder / "report.html").read_text()
    assert html.count("data:image/png;base64,") == len(FIGURES)  # self-contained
    assert 'src="figures/' not in html and "threshold speed" in html and "z_st" in html
    md = (folder / "report.md").read_text()
    assert "The paper's conclusions, tested" in md and "```yaml" in md
    for t in ("critical_speeds", "paper_case_peaks", "conclusions"):
        assert (folder / "tables" / f"{t}.csv").is_file()


def _overall(df):
    return np.fmax(df["z_max_norm"], df["z_max_norm_free"])


def test_critical_speeds_follow_the_data(paper_report):
    folder, rep = paper_report
    summary = pd.read_parquet(folder / "summary.parquet")
    crit = pd.read_csv(folder / "tables" / "critical_speeds.csv")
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


def test_paper_case_peaks_are_the_summary_values(paper_report):
    folder, _ = paper_report
    summary = pd.read_parquet(folder / "summary.parquet")
    peaks = pd.read_csv(folder / "tables" / "paper_case_peaks.csv").set_index("metric")
    th = summary[summary["experiment"] == "time_histories"].set_index("model")
    for metric in ("z_max_norm", "theta_absmax_norm", "P_min_ratio"):
        assert peaks.loc[metric, "moving_mass"] == pytest.approx(th.loc["mass", metric], rel=1e-12)
        assert peaks.loc[metric, "moving_force"] == pytest.approx(
            th.loc["force", metric], rel=1e-12
        )
        assert peaks.loc[metric, "mass_over_force"] == pytest.approx(
            th.loc["mass", metric] / th.loc["force", metric], rel=1e-12
        )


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


def test_a_run_without_the_paper_experiments_skips_figures_with_a_note(tmp_path):
    spec = spec_for(
        [f"results_dir={tmp_path}", "name=plain", "load=moving_mass", "sweep=mass_ratio"]
    )
    run_study(spec)
    rep = build_report(spec.folder)
    assert "fig05_heave_history" in rep.skipped and "fig08_max_heave_vs_speed" in rep.skipped
    assert "skipped" in (spec.folder / "report.md").read_text()


def test_report_cli_and_it_never_imports_the_solver(paper_report):
    folder, _ = paper_report
    proc = run_cli(
        [f"results_dir={folder.parent}", *SMALL_PAPER, "report.peak_window=contact"],
        module="pipeline.report",
    )
    assert proc.returncode == 0, proc.stderr
    code = "import sys, pipeline.report; print(any(m.startswith('shipmodel') for m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_report_of_a_missing_study_fails_cleanly(tmp_path):
    proc = run_cli([f"results_dir={tmp_path}", "name=nothing"], module="pipeline.report")
    assert proc.returncode == 2 and "run the study first" in proc.stderr
    assert "Traceback" not in proc.stderr
