"""The run stage's summary against the solver called directly: a run on two worker processes,
in small chunks and many row groups (chunks packed for the workers, their metrics joined to
the case table in Arrow, window by window, out of order), equals column by column what
:func:`shipmodel.solve` gives on every case at once in this process, next to the case table
of :func:`pipeline.expand.expand_cases`.

The oracle does not go through the pipeline's chunking, packing, workers, windows or Arrow
assembly: the cases are built here from the case table's columns (one load a case, at
constant speed from ``t = 0``, M the virtual mass ``a``), as the README defines them.
"""

from __future__ import annotations

import numpy as np
import pyarrow.parquet as pq
import pytest

import pipeline.run
from pipeline.expand import expand_cases
from pipeline.run import run_study
from pipeline.solve import METRIC_COLUMNS
from pipeline.tables import summary_schema
from shipmodel import COEFFICIENTS, LoadCases, solve
from tests.pipeline.conftest import spec_for

GRID = [
    "name=direct",
    "sweep.v0_norm={start:0.05,stop:3.0,num:40}",
    "sweep.mass_ratio=[0.05,0.2]",
    "sweep.x0=[0,3]",
    "load.m=null",  # 320 cases: 2 models x 2 ratios x 2 starts x 40 speeds
    "runner.n_jobs=2",
    "runner.chunk_size=24",
    "runner.cache=false",
    "runner.progress=false",
]


def _direct(table, settings) -> dict[str, np.ndarray]:
    """Every case of ``table`` solved at once by :func:`shipmodel.solve`."""
    n = len(table)
    col = {k: table[k].to_numpy(float) for k in COEFFICIENTS + ("L", "Lg", "g0", "m", "x0", "v0")}
    one = np.ones((n, 1), bool)
    cases = LoadCases(
        **{k: col[k] for k in COEFFICIENTS + ("L", "Lg", "g0")},
        M_ref=col["a"],  # mass_reference=virtual
        is_mass=(table["model"].to_numpy() == "mass")[:, None],
        m=col["m"][:, None],
        x0=col["x0"][:, None],
        v0=col["v0"][:, None],
        acc=table["acceleration"].to_numpy(float)[:, None],  # 0: constant speed
        t_start=np.zeros((n, 1)),
        h=np.zeros((n, 1)),
        driven=~one,
        present=one,
    )
    return solve(cases, settings).metrics


@pytest.mark.slow  # two worker processes
def test_a_two_worker_summary_equals_the_solver_called_directly(tmp_path, monkeypatch):
    monkeypatch.setattr(pipeline.run, "SUMMARY_ROWS", 50)  # 7 row groups, 14 chunks
    spec = spec_for([f"results_dir={tmp_path}", *GRID])
    result = run_study(spec)
    assert result.counts == {"solved": 320, "cached": 0, "failed": 0}
    path = result.folder / "summary.parquet"
    assert pq.ParquetFile(path).num_row_groups == 7
    got = result.summary

    table, _ = expand_cases(spec)
    assert list(got.columns) == summary_schema(spec.ship.units).names  # every column, in order
    assert got["case_id"].tolist() == table["case_id"].tolist()  # the case table's row order
    for k in table.columns.drop("timeseries"):  # the case table's columns, as they were
        np.testing.assert_array_equal(got[k].to_numpy(), table[k].to_numpy(), err_msg=k)
    assert (got["mass_reference"] == "virtual").all()
    # the metrics, bit for bit: the same solver on the same inputs (a case's result does
    # not depend on the others of its batch), so no tolerance (rtol = 0)
    want = _direct(table, spec.solver)
    for k in METRIC_COLUMNS:
        np.testing.assert_array_equal(got[k].to_numpy(), want[k], err_msg=k)
    finite = np.all([np.isfinite(want[k]) for k in ("z_max_norm", "theta_absmax_norm")], axis=0)
    assert finite.all()  # every case solved: status ok, no message
    assert (got["status"] == "ok").all() and (got["message"] == "").all()
