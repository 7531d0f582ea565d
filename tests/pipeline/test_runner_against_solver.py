"""The run stage's summary against the solver called directly: a run on two worker processes,
in small chunks and many row groups (chunks packed for the workers, their metrics joined to
the case table in Arrow, window by window, out of order), equals column by column what
:func:`shipmodel.solve` gives on every case at once in this process, next to the case table
of :func:`pipeline.expand.expand_cases`.

The oracle does not go through the pipeline's chunking, packing, workers, windows or Arrow
assembly: the cases are built here from the case table's columns (one load a case, at
constant speed from ``t = 0``, M the virtual mass ``a``), as the README defines them.

The second test does the same for what the paper's sweep does not hold: a case of several
experiments (its rows equal, solved once), a case that fails (its status and message those of
the solver's error on it), several-loads cases (``loads.parquet`` per load, against
:meth:`shipmodel.LoadCases.from_cases` on the case's loads as the case table describes them)
and Cummins cases (against :func:`shipmodel.radiation_block.with_radiation` with the model
fitted here from the same table). Bit for bit throughout (rtol = 0): the same solver on the
same inputs, and a case's result does not depend on the cases beside it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

import pipeline.run
import pipeline.runner
from pipeline.expand import expand_cases
from pipeline.run import run_study
from pipeline.solve import LOAD_COLUMNS, METRIC_COLUMNS
from pipeline.tables import summary_schema
from shipmodel import COEFFICIENTS, LoadCases, SolverSettings, solve
from shipmodel.loads import DeckLoad
from shipmodel.radiation import COLUMNS, radiation_data_from_table, radiation_model
from shipmodel.radiation_block import with_radiation
from shipmodel.solver import DEPARTURES, LOAD_METRICS
from shipmodel.solver.settings import SolverError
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


TABLE = Path(__file__).parents[1] / "oracle" / "radiation_table1.npz"  # the Table 1 hull's
K_YY = 4.8  # [ft]: the Table 1 hull's pitch radius of gyration (body_inertia / body_mass)
#: The carrier study, small: 25 case rows, 20 distinct cases. The launch at a = 20 ft/s^2
#: and m = 10 slug is in three experiments (both models), the sequence at 1.5 s in two; the
#: launch of a mass at a = 1e-4 ft/s^2 needs 16,384 steps, more than max_steps allows (it
#: fails before any step; the force's pieces are exact: it does not); the mass sweep runs
#: with the constant and the Cummins radiation (the Table 1 strip table on the paper's ship).
MIXED = [
    "study=carrier",
    "name=mixed",
    "~study.experiments.landing_histories",
    "~study.experiments.touchdown_histories",
    "~study.experiments.touchdown_map",
    "study.experiments.launch_acceleration.sweep.a={start:0.0001,stop:20.0,num:2}",
    "study.experiments.launch_mass.sweep.m={start:5.0,stop:20.0,num:4}",
    "study.experiments.launch_mass.sweep.radiation=[constant,cummins]",
    "study.experiments.sequence_interval.sweep.interval={start:1.0,stop:1.5,num:2}",
    f"ship.hydro.k_yy={K_YY}",
    "solver.max_steps=10000",
    "runner.n_jobs=2",
    "runner.chunk_size=4",  # several-loads chunks of at most 2 cases
    "runner.cache=false",
    "runner.progress=false",
]


def _several_direct(table: pd.DataFrame, ship, settings: SolverSettings, model):
    """Each case of ``table`` (distinct ids) by :func:`shipmodel.solve` on its loads as the
    case table's ``loads`` column describes them (DeckLoad's fields), the constant ones at once
    and the Cummins ones at once with ``model``. Returns the metrics and the per-load metrics
    by row, the error message of each case the solver refuses (found alone; the others solved
    at once without it) by row, and the cases' loads."""
    loads = [[DeckLoad(**d) for d in json.loads(text)] for text in table["loads"]]
    n, n_loads = len(table), max(len(x) for x in loads)
    # a failed case: NaN metrics (README, summary.parquet), its flag and count (which hold no
    # NaN) False and 0
    metrics = {k: np.full(n, np.nan) for k in METRIC_COLUMNS}
    metrics["separated"], metrics["n_steps"] = np.zeros(n, bool), np.zeros(n, np.int64)
    lm = {k: np.full((n, n_loads), np.nan) for k in LOAD_METRICS}
    lm["separated"] = np.zeros((n, n_loads), bool)  # a failed case's loads: not separated
    errors: dict[int, str] = {}
    for cummins in (False, True):
        rows = np.flatnonzero((table["radiation"] == "cummins").to_numpy() == cummins)
        good = []
        for i in rows:  # the one the solver refuses: its message, as the solver gives it
            try:
                solve(LoadCases.from_cases(ship, [loads[i]]), settings)
                good.append(i)
            except SolverError as err:
                errors[int(i)] = f"{type(err).__name__}: {err}"
        lc = LoadCases.from_cases(ship, [loads[i] for i in good])
        res = solve(with_radiation(lc, model) if cummins else lc, settings)
        for k in METRIC_COLUMNS:
            metrics[k][good] = res.metrics[k]
        for k in LOAD_METRICS:
            lm[k][good, : res.load_metrics[k].shape[1]] = res.load_metrics[k]
    return metrics, lm, errors, loads


@pytest.mark.slow  # two worker processes
def test_shared_failing_several_load_and_cummins_cases_equal_the_solver_called_directly(
    tmp_path, monkeypatch
):
    with np.load(TABLE) as z:
        tab = {k: z[k] for k in COLUMNS}
    csv = tmp_path / "table1.csv"
    pd.DataFrame(tab).to_csv(csv, index=False)  # the strip table as a user's file
    # windows (row groups) of 10 rows: the first holds the failing case and three others to
    # solve without series, two chunks of two, so the failure's chunk falls back to solving
    # its other case alone too
    monkeypatch.setattr(pipeline.run, "SUMMARY_ROWS", 10)
    monkeypatch.setattr(pipeline.runner, "PARENT_CASES", 0)  # to the workers, however few
    spec = spec_for([f"results_dir={tmp_path}", *MIXED, f"ship.hydro.file={csv}"])
    result = run_study(spec)
    table, _ = expand_cases(spec)
    first = ~table["case_id"].duplicated().to_numpy()
    assert len(table) == 25 and first.sum() == 20
    assert result.counts == {"solved": 20, "cached": 0, "failed": 1}  # each case once
    assert pq.ParquetFile(result.folder / "summary.parquet").num_row_groups == 3
    got = result.summary
    assert list(got.columns) == summary_schema(spec.ship.units, radiation=True).names
    assert got["case_id"].tolist() == table["case_id"].tolist()
    for k in table.columns.drop("timeseries"):
        np.testing.assert_array_equal(got[k].to_numpy(), table[k].to_numpy(), err_msg=k)

    ship = spec.ship
    mass = ship.displacement / ship.g0
    model = radiation_model(radiation_data_from_table(tab, body_mass=mass,
                                                      body_inertia=K_YY**2 * mass))  # fmt: skip
    uniq = table[first].reset_index(drop=True)
    assert set(uniq["radiation"]) == {"constant", "cummins"}
    metrics, lm, errors, deck = _several_direct(
        uniq, ship, SolverSettings(**vars(spec.solver)), model
    )
    assert len(errors) == 1 and "max_steps=10000" in next(iter(errors.values()))
    counts = [len(x) for x in deck]
    assert max(counts) == 3  # the sequence's three aircraft
    at = pd.Index(uniq["case_id"]).get_indexer(got["case_id"])  # each row's distinct case
    # the summary: every row its case's, duplicates included (rtol = 0)
    for k in METRIC_COLUMNS:
        np.testing.assert_array_equal(got[k].to_numpy(), metrics[k][at], err_msg=k)
    want_status = np.array(["failed" if j in errors else "ok" for j in at], object)
    np.testing.assert_array_equal(got["status"].to_numpy(object), want_status)
    np.testing.assert_array_equal(got["message"].to_numpy(object),
                                  np.array([errors.get(j, "") for j in at], object))  # fmt: skip
    # loads.parquet: a row per load of every case row, its load's metrics (rigid loads: the
    # sprung ones NaN), the case's status
    loads = pd.read_parquet(result.folder / "loads.parquet")
    assert len(loads) == sum(counts[j] for j in at)
    li = pd.Index(uniq["case_id"]).get_indexer(loads["case_id"])
    j = loads["load"].to_numpy()
    assert (j < np.array(counts)[li]).all()
    assert not loads.duplicated(["case_id", "experiment", "load"]).any()
    for k in ("model", "m", "x0", "v0", "a", "t_start", "h", "driven"):  # the load described
        want = [getattr(deck[c][i], k) for c, i in zip(li, j, strict=True)]
        np.testing.assert_array_equal(loads[k].to_numpy(), np.array(want), err_msg=k)
    for k in LOAD_COLUMNS[1:]:
        if k == "departure":
            want = np.array([DEPARTURES[int(c)] if np.isfinite(c) else None for c in lm[k][li, j]],
                            object)  # fmt: skip
            ok = np.array([c is not None for c in want])  # (a failed case's: not compared)
            np.testing.assert_array_equal(loads[k].to_numpy(object)[ok], want[ok], err_msg=k)
        elif k in lm:
            np.testing.assert_array_equal(loads[k].to_numpy(float), lm[k][li, j], err_msg=k)
        else:  # a gear's or a touch-down's: no rigid load has one
            assert loads[k].isna().all(), k
    assert loads["status"].tolist() == ["failed" if c in errors else "ok" for c in li]
