"""A small sweep through the real command line: files, schema, metadata, and values against
the reference solver."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
import yaml

import shipmodel
from shipmodel import MovingLoad, ShipParameters, solve_reference
from tests.pipeline.conftest import run_cli

#: Every test here starts Python processes or solves tight-tolerance references: make test
#: runs them, make check does not.
pytestmark = pytest.mark.slow

SUMMARY_COLUMNS = [
    "case_id", "experiment", "model", "m", "mass_ratio", "v0", "v0_norm", "x0",
    "z_st", "theta_st", "t1", "z_max_norm", "z_max_norm_free", "theta_max_norm",
    "theta_min_norm", "theta_absmax_norm", "theta_absmax_norm_free", "P_min_ratio",
    "P_max_ratio", "separated", "tau_sep", "status",
    "a", "b", "c", "d", "e", "g", "A", "B", "C", "D", "E", "G", "L", "Lg", "g0",
]  # fmt: skip
TIMESERIES_COLUMNS = [
    "case_id",
    "tau",
    "t",
    "phase",
    "z",
    "theta",
    "zdot",
    "thetadot",
    "P",
    "z_norm",
    "theta_norm",
    "P_norm",
    "P_ratio",
]


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    results = tmp_path_factory.mktemp("e2e") / "results"
    proc = run_cli(
        [
            f"results_dir={results}",
            "name=small",
            "sweep.v0=[5,20,60]",
            "sweep.x0=[0,4.5]",
            "ship.b=150",
            "timeseries=true",
            "solver.tau_num=41",
        ]
    )
    assert proc.returncode == 0, proc.stderr
    return results / "small", proc


def test_files_and_logs(small_run):
    folder, proc = small_run
    for f in ("summary.parquet", "timeseries.parquet", "config.yaml", "run.log"):
        assert (folder / f).is_file(), f
    assert "12 cases (12 solved, 0 cached, 0 failed)" in proc.stderr
    assert "cases/s" in (folder / "run.log").read_text()
    cfg = yaml.safe_load((folder / "config.yaml").read_text())
    assert cfg["ship"]["b"] == 150 and cfg["sweep"]["v0"] == [5, 20, 60]


def test_summary_schema_and_metadata(small_run):
    folder, _ = small_run
    table = pq.read_table(folder / "summary.parquet")
    assert all(c in table.column_names for c in SUMMARY_COLUMNS)
    assert table.num_rows == 12
    meta = table.schema.metadata
    assert meta[b"shipstudy.version"].decode() == shipmodel.__version__
    assert meta[b"shipstudy.units"] == b"US"
    assert yaml.safe_load(meta[b"shipstudy.config"])["ship"]["b"] == 150
    assert meta[b"shipstudy.git_commit"]
    for name in SUMMARY_COLUMNS:
        fm = table.schema.field(name).metadata
        assert b"unit" in fm and fm[b"description"], name
    assert table.schema.field("z_st").metadata[b"unit"] == b"ft"
    assert table.schema.field("v0").metadata[b"unit"] == b"ft/s"


def test_timeseries_schema(small_run):
    folder, _ = small_run
    table = pq.read_table(folder / "timeseries.parquet")
    assert set(TIMESERIES_COLUMNS) <= set(table.column_names)
    assert table.num_rows == 12 * 41
    df = table.to_pandas()
    assert set(df["phase"].astype(str)) == {"contact", "free"}
    assert table.schema.field("P").metadata[b"unit"] == b"lbf"


def test_values_against_reference_solver(small_run):
    folder, _ = small_run
    df = pd.read_parquet(folder / "summary.parquet")
    assert (df["status"] == "ok").all()
    ship_cols = ["a", "b", "c", "d", "e", "g", "A", "B", "C", "D", "E", "G", "L", "Lg", "g0"]
    for _, row in df.iterrows():
        ship = ShipParameters(**{k: row[k] for k in ship_cols}, displacement=2837.76)
        assert ship.b == 150
        ref = solve_reference(ship, MovingLoad(row["model"], row["m"], row["x0"], row["v0"]))
        for k in (
            "z_max_norm",
            "z_max_norm_free",
            "theta_absmax_norm",
            "P_min_ratio",
            "theta_absmax_norm_free",
        ):
            np.testing.assert_allclose(row[k], ref.metrics[k], rtol=1e-6, err_msg=k)
    ts = pd.read_parquet(folder / "timeseries.parquet")
    one = df.iloc[0]
    ref = solve_reference(
        ship, MovingLoad(one["model"], one["m"], one["x0"], one["v0"]), tau=np.linspace(0, 2, 41)
    ).series
    mine = ts[ts["case_id"] == one["case_id"]]
    np.testing.assert_allclose(mine["z_norm"], ref["z_norm"], rtol=1e-6, atol=1e-8)
