"""The Cummins equation through the pipeline (``ship.radiation``, ``sweep.radiation``,
``ship.hydro.*``, ``study=cummins``), against the solver called directly and against the
constant model's run.

Oracles: the constant cases of a study that also runs the Cummins model are bit for bit those
of the same study without it (ids too: the constant model's ids are unchanged); the Cummins
cases are bit for bit :func:`shipmodel.solve` of
:func:`shipmodel.radiation_block.with_radiation` with the model fitted directly from the same
table (:func:`shipmodel.radiation.radiation_model`), and ``radiation_models.parquet`` holds
that model's realisation and diagnostics; bad data: one line naming the key, exit 2, nothing
written. A table (the stored strip table of the Table 1 hull, written as CSV) spares the
tests strip theory's seconds.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_array_equal

from pipeline.report import build_report
from pipeline.run import run_study
from shipmodel import LoadCases, SolverSettings, solve
from shipmodel.loads import DeckLoad
from shipmodel.radiation import COLUMNS, radiation_data_from_table, radiation_model
from shipmodel.radiation_block import with_radiation

from .conftest import CONF, cli, config_error, spec_for

TABLE = Path(__file__).parents[1] / "oracle" / "radiation_table1.npz"
K_YY = 4.8  # [ft]: the Table 1 hull's (its body_inertia / body_mass = k_yy^2)


@pytest.fixture(scope="module")
def table_csv(tmp_path_factory) -> Path:
    """The Table 1 strip table as a user's CSV (the row at inf written ``inf``)."""
    with np.load(TABLE) as z:
        frame = pd.DataFrame({k: z[k] for k in COLUMNS}).sample(frac=1.0, random_state=1)
    path = tmp_path_factory.mktemp("hydro") / "table1.csv"
    frame.to_csv(path, index=False)
    return path


def _common(tmp_path: Path, table: Path) -> list[str]:
    return [f"results_dir={tmp_path}", "load.model=mass", "load.v0=null",
            "sweep.v0_norm=[0.3,0.5,0.6,0.9,1.2]", f"ship.hydro.file={table}",
            f"ship.hydro.k_yy={K_YY}", "runner.n_jobs=1"]  # fmt: skip


@pytest.mark.slow
def test_constant_and_cummins_in_one_study(tmp_path, table_csv):
    both = run_study(spec_for([*_common(tmp_path, table_csv), "name=both",
                               "sweep.radiation=[constant,cummins]"]))  # fmt: skip
    alone = run_study(spec_for([*_common(tmp_path, table_csv), "name=alone"]))
    s = pd.read_parquet(both.folder / "summary.parquet")
    c = pd.read_parquet(alone.folder / "summary.parquet")
    assert "radiation" not in c  # a constant study's summary is as before
    assert s["radiation"].tolist() == ["constant"] * 5 + ["cummins"] * 5
    const, cumm = s[s["radiation"] == "constant"], s[s["radiation"] == "cummins"]
    for k in c.columns:  # the constant cases, ids included, bit for bit
        assert_array_equal(const[k].to_numpy(), c[k].to_numpy(), err_msg=k)
    assert not set(cumm["case_id"]) & set(const["case_id"])
    # the Cummins cases: the solver with the model fitted here from the same table
    with np.load(TABLE) as z:
        tab = {k: z[k] for k in COLUMNS}
    ship = spec_for(_common(tmp_path, table_csv)).ship
    mass = ship.displacement / ship.g0
    model = radiation_model(radiation_data_from_table(tab, body_mass=mass,
                                                      body_inertia=K_YY**2 * mass))  # fmt: skip
    loads = [[DeckLoad("mass", 10.0, 0.0, v0=v)] for v in cumm["v0"]]
    lc = with_radiation(LoadCases.from_cases(ship, loads), model)
    direct = solve(lc, SolverSettings(**vars(spec_for(_common(tmp_path, table_csv)).solver)))
    for k in ("z_max_norm", "theta_absmax_norm", "P_min_ratio", "tau_z_max", "n_steps"):
        assert_array_equal(cumm[k].to_numpy(), direct.metrics[k], err_msg=k)
    d = model.diagnostics
    assert (cumm["radiation_order"] == model.order).all() and cumm["radiation_passive"].all()
    assert cumm["radiation_err_damping"].iloc[0] == d.err_damping
    assert cumm["radiation_source"].iloc[0] == str(table_csv)
    m = pd.read_parquet(both.folder / "radiation_models.parquet")
    assert len(m) == model.order and m["radiation_id"].nunique() == 1  # a row per pole
    assert_array_equal(np.array(m["Ar"].iloc[0]), model.Ar.ravel())
    assert_array_equal(np.sort_complex(m["pole_real"] + 1j * m["pole_imag"]),
                       np.sort_complex(model.realisation.poles))  # fmt: skip
    curves = pd.read_parquet(both.folder / "radiation_curves.parquet")
    assert set(curves["quantity"]) == {"Bh", "Ah", "Kr"}
    assert not (alone.folder / "radiation_models.parquet").exists()
    # the report: the fit against its data, the peaks of both models, and their changes
    rep = build_report(both.folder)
    for name in ("cummins_Kr", "cummins_Bh", "cummins_Ah", "cummins_peaks"):
        assert rep.figures[name][0].stat().st_size > 10_000, name
    changes = pd.read_csv(both.folder / "tables" / "cummins_changes.csv")
    z = changes[changes["peak"] == "z_peak"].iloc[0]
    peak = np.fmax(cumm["z_max_norm"], cumm["z_max_norm_free"]).to_numpy() / np.fmax(
        const["z_max_norm"], const["z_max_norm_free"]).to_numpy() - 1.0  # fmt: skip
    # the CSV keeps 15 significant digits
    assert math.isclose(z["largest_change"], peak[np.argmax(np.abs(peak))], rel_tol=1e-12)


@pytest.mark.slow
def test_a_table_without_the_inf_row_is_refused_and_nothing_is_written(tmp_path, table_csv):
    frame = pd.read_csv(table_csv)
    bad = tmp_path / "no_inf.csv"
    frame[np.isfinite(frame["omega"])].to_csv(bad, index=False)
    out = tmp_path / "results"
    # the command line's main() in this process (tests.pipeline.conftest.cli)
    proc = cli([f"results_dir={out}", "ship.radiation=cummins", f"ship.hydro.file={bad}",
                    f"ship.hydro.k_yy={K_YY}", "sweep=none"])  # fmt: skip
    assert proc.returncode == 2, proc.stderr
    line = proc.stderr.strip().splitlines()[-1]
    assert "ship.hydro.file" in line and "inf" in line and str(bad) in line
    assert not out.exists() or not any(out.rglob("*.parquet"))


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        (["ship.radiation=cummins"], "ship.radiation"),  # coefficients and no table
        (["ship.radiation=cummins", "ship.hydro.file=/nonexistent.parquet"], "ship.hydro.file"),
        (["sweep.radiation=[cummins,cummins]"], "sweep.radiation"),
        (["sweep.radiation=viscous"], "sweep.radiation"),
        (["ship.radiation=viscous"], "ship.radiation"),
    ],
)
def test_config_errors_name_the_key(overrides, key):
    line = config_error(overrides)
    assert line is not None and key in line, line


def test_a_table_on_a_ship_of_coefficients_needs_k_yy(table_csv):
    line = config_error(["ship.radiation=cummins", f"ship.hydro.file={table_csv}"])
    assert line is not None and "ship.hydro.k_yy" in line


def test_a_fit_that_cannot_meet_its_accuracy_names_max_order(table_csv):
    line = config_error(["ship.radiation=cummins", f"ship.hydro.file={table_csv}",
                         f"ship.hydro.k_yy={K_YY}", "ship.hydro.fit.max_order=4",
                         "ship.hydro.fit.tol_damping=1e-4"])  # fmt: skip
    assert line is not None and "ship.hydro.fit.max_order" in line, line


@pytest.mark.slow
def test_the_cummins_study_runs_both_models_on_the_table1_hull():
    """``study=cummins`` as composed (not run: strip theory's table takes seconds; the README's
    example runs it): the Table 1 hull, both radiation models in each experiment."""
    from pipeline.config import compose

    cfg = compose(["study=cummins"])
    assert cfg.ship.hull.form == "parametric" and cfg.ship.label == "table1_hull"
    for name in ("speed_sweep", "time_histories"):
        assert list(cfg.study.experiments[name].sweep.radiation) == ["constant", "cummins"]
    assert (CONF / "study" / "cummins.yaml").is_file()
    assert math.isclose(cfg.study.experiments.speed_sweep.sweep.v0_norm.stop, 4.0)
