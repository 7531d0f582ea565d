"""The load table and the one chunk solver (issue #12, the pipeline side).

Oracles: the loads that the config built (``StudySpec.experiments[i].load_sets``, checked
``DeckLoad`` objects, read before the pipeline expands anything), and the shipmodel entry
points called directly on objects built their own way (``CaseArrays.from_cases`` for the
paper's model, ``LoadCases.from_cases`` for several loads), not through the pipeline's arrays.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pytest

import pipeline.chunks as chunks
import pipeline.runner as runner_mod
import pipeline.solve as solve_mod
from pipeline.chunks import case_id_bytes, pack, solve_packed
from pipeline.expand import DECK_LOAD_FIELDS, LOAD_TABLE_COLUMNS, expand_cases, loads_json
from pipeline.run import run_study
from pipeline.solve import LOAD_INPUTS, METRIC_COLUMNS, LoadIndex, chunk_inputs, solve_chunk
from shipmodel import (
    CaseArrays,
    LoadCases,
    MovingLoad,
    SolverSettings,
    free_duration,
    paper_ship,
    solve,
    solve_batch,
)
from shipmodel.loads import DeckLoad
from shipmodel.radiation import COLUMNS
from tests.pipeline.conftest import spec_for

TABLE = Path(__file__).parents[1] / "oracle" / "radiation_table1.npz"


def _deck_loads(rows: pd.DataFrame) -> list[DeckLoad]:
    """The rows' loads: the rigid fields, and a gear and a touch-down from the sprung columns
    where they are set (NaN: none)."""
    out = []
    for r in rows.to_dict("records"):
        gear = None if np.isnan(r["gear_k"]) else {
            k: r[f"gear_{k}"] for k in ("k", "c", "m_unsprung", "lift")}  # fmt: skip
        td = None if np.isnan(r["touchdown_t"]) else {
            "t": r["touchdown_t"], "sink_rate": r["touchdown_sink_rate"]}  # fmt: skip
        out.append(DeckLoad(**{k: r[k] for k in DECK_LOAD_FIELDS}, gear=gear, touchdown=td))
    return out


@pytest.mark.slow
@pytest.mark.parametrize(
    "overrides",
    [
        ["study=carrier"],
        ["load=launch_sequence", "sweep=launch_interval", "sweep.ship.b=[80,106.7]"],
        ["study=paper"],
    ],
    ids=["carrier", "ship_sweep", "paper"],
)
def test_the_load_table_holds_the_loads_the_config_asked_for(overrides, tmp_path):
    """One row per load of every several-loads case row, keyed by case_id, loads numbered
    from 0 in their order, equal to the config's DeckLoad objects; the summary's JSON column
    describes the same loads; the paper's model has no load rows (its load is its row)."""
    spec = spec_for([f"results_dir={tmp_path}", *overrides])
    cases, loads = expand_cases(spec)
    assert list(loads.columns) == list(LOAD_TABLE_COLUMNS)
    for exp in spec.experiments:
        mine = cases[cases["experiment"] == exp.name]
        rows = loads[loads["experiment"] == exp.name]
        if not exp.several:
            assert rows.empty and (mine["loads"] == "").all()
            assert not mine["case_id"].isin(loads["case_id"]).any()
            continue
        assert len(mine) == len(exp.load_sets)
        assert len(rows) == sum(len(s) for s in exp.load_sets)
        by_case = dict(tuple(rows.groupby("case_id", sort=False)))
        for (_, case), asked in zip(mine.iterrows(), exp.load_sets, strict=True):
            got = by_case[case["case_id"]]
            assert list(got["load"]) == list(range(len(asked)))
            assert _deck_loads(got) == list(asked)
            assert case["n_loads"] == len(asked)
            fields = [{k: getattr(ld, k) for k in DECK_LOAD_FIELDS} for ld in asked]
            for f, ld in zip(fields, asked, strict=True):  # a sprung load's gear, touch-down
                f.update({k: dataclasses.asdict(getattr(ld, k)) for k in ("gear", "touchdown")
                          if getattr(ld, k) is not None})  # fmt: skip
            assert case["loads"] == json.dumps(fields)  # the summary's column, as json writes it
            assert [DeckLoad(**d) for d in json.loads(case["loads"])] == list(asked)
    several = cases["loads"] != ""
    assert set(loads["case_id"]) == set(cases.loc[several, "case_id"])


def _mixed_cases(tmp_path):
    """The paper's two cases (one load), a launch sequence at two intervals (three driven
    masses) and a catapult launch at two accelerations (one accelerating load): one table."""
    parts = [
        expand_cases(spec_for([f"results_dir={tmp_path}", *o]))
        for o in (
            [],
            ["load=launch_sequence", "sweep.interval=[0.8,1.6]"],
            ["load=carrier_launch", "load.model=mass", "sweep.a=[15.0,30.0]"],
        )
    ]
    cases = pd.concat([p.cases for p in parts], ignore_index=True)
    loads = pd.concat([p.loads for p in parts], ignore_index=True)
    sets = [[] for _ in range(2)]
    for spec_args in (
        ["load=launch_sequence", "sweep.interval=[0.8,1.6]"],
        ["load=carrier_launch", "load.model=mass", "sweep.a=[15.0,30.0]"],
    ):
        sets += [list(s) for s in spec_for(spec_args).experiments[0].load_sets]
    return cases, loads, sets


def _assert_same(a: dict, b: dict, keys) -> None:
    for k in keys:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)  # bit for bit, NaN == NaN


@pytest.mark.parametrize(
    "loads",
    [
        (DeckLoad("mass", 10.0, 2.0, a=20.0, t_start=0.5 + 0.1234567, h=1.0, driven=True),),
        (DeckLoad("force", 10, 2, v0=3), DeckLoad("mass", 1e-300, 0.0, v0=1e20, a=-0.0)),
        (DeckLoad("mass", 1 / 3, 7.25e-7, v0=-0.0, a=-1.5e-310, h=123456789.125),),
        (DeckLoad("mass", 2.0, 1.0, h=True), DeckLoad("force", np.float64(3.0), 1.0)),
    ],
    ids=["launch", "ints_and_extremes", "subnormal", "bool_and_numpy_fall_back"],
)
def test_the_loads_column_is_what_json_dumps_writes(loads):
    """The summary's ``loads`` cell, written without ``json.dumps`` for speed, is ``json.dumps``
    of the fields to the character (ints stay ints, floats round-trip), and a value of another
    type (a bool, a numpy float) goes through ``json.dumps`` itself."""
    expected = json.dumps([{k: getattr(ld, k) for k in DECK_LOAD_FIELDS} for ld in loads])
    assert loads_json(loads) == expected
    assert [DeckLoad(**d) for d in json.loads(loads_json(loads))] == list(loads)


@pytest.mark.slow
def test_one_chunk_solver_on_a_mixed_chunk(tmp_path):
    """One-load and several-loads cases in one chunk give, bit for bit, what each kind gives
    in a chunk of its own and what shipmodel gives called directly: solve_batch for the
    paper's two cases, shipmodel.solve on LoadCases.from_cases for the others (the chunk
    pads the one-load cases to three loads, the single launch too)."""
    cases, loads, sets = _mixed_cases(tmp_path)
    index = LoadIndex(cases, loads)
    assert list(index.several) == [False, False, True, True, True, True]
    settings = SolverSettings()
    tau = np.linspace(0.0, 2.0, 9)
    rows = np.arange(len(cases))
    inputs = chunk_inputs(cases, index, rows, "virtual")
    assert inputs["m"].shape == (6, 3) and list(inputs["present"].sum(axis=1)) == [1, 1, 3, 3, 1, 1]
    mixed = solve_chunk(inputs, vars(settings), tau)
    one = solve_chunk(chunk_inputs(cases, index, rows[:2], "virtual"), vars(settings), tau)
    many = solve_chunk(chunk_inputs(cases, index, rows[2:], "virtual"), vars(settings), tau)
    keys = METRIC_COLUMNS + ("case_id", "status")
    _assert_same({k: v[:2] for k, v in mixed["metrics"].items()}, one["metrics"], keys)
    _assert_same({k: v[2:] for k, v in mixed["metrics"].items()}, many["metrics"], keys)
    _assert_same({k: v[:2] for k, v in mixed["series"].items()}, one["series"], one["series"])
    _assert_same({k: v[2:] for k, v in mixed["series"].items()}, many["series"], many["series"])
    _assert_same(mixed["loads"], many["loads"], many["loads"])
    _assert_same(mixed["load_series"], many["load_series"], many["load_series"])
    assert one["loads"] is None and one["load_series"] is None  # the paper's model: no rows
    assert list(mixed["metrics"]["status"]) == ["ok"] * 6
    # shipmodel called directly, on objects built without the pipeline
    ship = paper_ship()
    direct = solve_batch(
        CaseArrays.from_cases(ship, [MovingLoad(m, 10.0, 0.0, 20.0) for m in ("mass", "force")]),
        settings,
        tau,
    )
    _assert_same(one["metrics"], direct.metrics, [k for k in METRIC_COLUMNS if k != "t_end"])
    _assert_same(one["series"], direct.series, one["series"])
    t1 = direct.metrics["t1"]
    ships = CaseArrays.from_cases(ship, [MovingLoad("mass", 10.0, 0.0, 20.0)] * 2)
    t_end = np.maximum(t1 + free_duration(ships, settings.free_periods), 2.0 * t1)
    np.testing.assert_array_equal(one["metrics"]["t_end"], t_end)  # the README's definition
    res = solve(LoadCases.from_cases(ship, sets[2:]), settings, tau)
    _assert_same(many["metrics"], res.metrics, METRIC_COLUMNS)
    ci, li = np.nonzero(LoadCases.from_cases(ship, sets[2:]).present)
    np.testing.assert_array_equal(
        many["loads"]["P_max_ratio"], res.load_metrics["P_max_ratio"][ci, li]
    )


@pytest.mark.slow
def test_a_failing_case_in_a_mixed_chunk_fails_alone(tmp_path):
    """A case the solver refuses (a step budget it exceeds) fails alone with its message;
    the others of the chunk, of both kinds, keep the results they have on their own."""
    cases, loads, _ = _mixed_cases(tmp_path)
    index = LoadIndex(cases, loads)
    inputs = chunk_inputs(cases, index, np.arange(len(cases)), "virtual")
    inputs["t_start"][3, 2] = 5000.0  # the third launch of a sequence parked for 5000 s
    settings = {**vars(SolverSettings()), "max_steps": 1000}
    res = solve_chunk(inputs, settings, None)
    status, message = res["metrics"]["status"], res["metrics"]["message"]
    assert list(status) == ["ok", "ok", "ok", "failed", "ok", "ok"]
    assert "max_steps" in message[3] and np.isnan(res["metrics"]["z_max_norm"][3])
    keep = [0, 1, 2, 4, 5]
    alone = solve_chunk(chunk_inputs(cases, index, np.array(keep), "virtual"), settings, None)
    _assert_same({k: v[keep] for k, v in res["metrics"].items()}, alone["metrics"], METRIC_COLUMNS)
    assert set(res["loads"]["status"][res["loads"]["case_id"] == inputs["case_id"][3]]) == {
        "failed"
    }


@pytest.mark.slow
def test_no_json_is_parsed_in_the_worker_path(tmp_path, monkeypatch):
    """The chunk solver's inputs are plain numeric arrays (and the ids): no ``loads`` column,
    no string but the case ids; and it never parses JSON while it solves."""
    seen: list[dict] = []
    original = solve_mod.solve_chunk

    def forbidden(*args, **kwargs):
        raise AssertionError("JSON parsed in the worker path")

    def recording(inputs, settings, tau):
        seen.append(inputs)
        with monkeypatch.context() as m:
            m.setattr(json, "loads", forbidden)
            m.setattr("pipeline.expand.parse_loads", forbidden)
            return original(inputs, settings, tau)

    monkeypatch.setattr(solve_mod, "solve_chunk", recording)
    spec = spec_for(
        [
            f"results_dir={tmp_path}",
            "load=launch_sequence",
            "sweep.interval=[0.8,1.6]",
            "timeseries=true",
            "runner.n_jobs=1",
            "runner.cache=false",
            "runner.progress=false",
        ]
    )
    result = run_study(spec)
    assert seen and result.counts == {"solved": 2, "cached": 0, "failed": 0}
    for inputs in seen:
        assert "loads" not in inputs
        for k, v in inputs.items():
            assert isinstance(v, np.ndarray), k
            if k == "case_id":
                assert all(isinstance(x, str) and len(x) == 16 for x in v)
            else:
                assert v.dtype.kind in "fbi", (k, v.dtype)
        for k in LOAD_INPUTS:
            assert inputs[k].shape == (len(inputs["case_id"]), 3), k
    assert len(result.loads) == 6 and result.load_timeseries is not None


@pytest.mark.slow
def test_a_case_gets_the_same_numbers_whatever_sprung_loads_share_its_chunk(tmp_path):
    """Rigid launches and landings on a gear in one chunk: each case bit for bit what it
    gets in a chunk of its own (a sprung block is as large as its
    batch's most sprung case, so the chunk is solved in groups of one number of sprung loads;
    solved together, a rigid launch beside a landing moved by ~1e-16)."""
    parts = [
        expand_cases(spec_for([f"results_dir={tmp_path}", *o]))
        for o in (
            ["load=carrier_launch", "load.model=mass", "sweep.a=[15.0,30.0]"],
            ["load=carrier_landing", "sweep.touchdown.sink_rate=[0.0,3.3]"],
        )
    ]
    cases = pd.concat([p.cases for p in parts], ignore_index=True)
    loads = pd.concat([p.loads for p in parts], ignore_index=True)
    index = LoadIndex(cases, loads)
    settings, tau = vars(SolverSettings()), np.linspace(0.0, 2.0, 9)
    rows = np.arange(len(cases))
    whole = solve_chunk(chunk_inputs(cases, index, rows, "virtual"), settings, tau)
    assert list(whole["metrics"]["status"]) == ["ok"] * len(cases)
    assert np.isfinite(whole["loads"]["gear_force_max"]).sum() == 2  # the landings' gears
    for i in rows:
        alone = solve_chunk(chunk_inputs(cases, index, rows[i : i + 1], "virtual"), settings, tau)
        _assert_same({k: v[i : i + 1] for k, v in whole["metrics"].items()}, alone["metrics"],
                     METRIC_COLUMNS)  # fmt: skip
        _assert_same({k: v[i : i + 1] for k, v in whole["series"].items()}, alone["series"],
                     alone["series"])  # fmt: skip
        for table in ("loads", "load_series"):  # the per-load rows, the gears' among them
            mine = whole[table]["case_id"] == alone[table]["case_id"][0]
            _assert_same({k: v[mine] for k, v in whole[table].items()}, alone[table],
                         alone[table])  # fmt: skip


@pytest.mark.slow
def test_a_chunk_of_more_than_solve_rows_is_solved_in_batches_with_the_same_numbers(
    tmp_path, monkeypatch
):
    """A worker solves a chunk larger than ``chunks.SOLVE_ROWS`` that many cases at a time
    (several-loads chunks half of it), one batch after another: every table it returns (the
    metrics, the series, the per-load rows and series) equals, bit for bit, what the chunk
    solver gives on the whole chunk at once (a case's result does not depend on its batch)."""
    mixed, mixed_loads, _ = _mixed_cases(tmp_path)
    sweep = expand_cases(spec_for([f"results_dir={tmp_path}", "sweep=speed",
                                   "sweep.v0_norm.num=5"]))  # fmt: skip
    settings, tau = vars(SolverSettings()), np.linspace(0.0, 2.0, 9)
    sizes: list[int] = []

    def counting(inputs, s, t):
        sizes.append(len(inputs["case_id"]))
        return solve_chunk(inputs, s, t)

    monkeypatch.setattr(chunks, "SOLVE_ROWS", 4)
    index = {"sweep": LoadIndex(sweep.cases, sweep.loads), "mixed": LoadIndex(mixed, mixed_loads)}
    runs = [  # (cases, inputs, settings, the batches' sizes, the cases that fail)
        (sweep.cases, chunk_inputs(sweep.cases, index["sweep"], np.arange(10), "virtual"),
         settings, [4, 4, 2], []),
        (mixed, chunk_inputs(mixed, index["mixed"], np.arange(6), "virtual"),
         settings, [2, 2, 2], []),
    ]  # fmt: skip
    parked = chunk_inputs(mixed, index["mixed"], np.arange(6), "virtual")
    parked["t_start"][3, 2] = 5000.0  # a step budget it exceeds: it fails alone, in its batch
    runs.append((mixed, parked, {**settings, "max_steps": 1000}, [2, 2, 2], [3]))
    for cases, inputs, run_settings, batches, failing in runs:
        assert len(cases) == sum(batches)
        whole = solve_chunk(inputs, run_settings, tau)
        sizes.clear()
        ids = case_id_bytes(pa.array(cases["case_id"], pa.string()))
        got = solve_packed(counting, pack(inputs, 7, ids), run_settings, tau)
        assert sizes == batches and got["key"] == 7
        for table in ("metrics", "series", "loads", "load_series"):
            if whole[table] is None:
                assert got[table] is None, table
                continue
            keys = [k for k in whole[table] if (table, k) != ("metrics", "case_id")]
            assert sorted(got[table]) == sorted(keys), table
            _assert_same(got[table], whole[table], keys)
        status = got["metrics"]["status"]
        assert [i for i in range(len(cases)) if status[i] != "ok"] == failing


@pytest.mark.slow
def test_cheap_cases_go_in_chunks_of_chunk_size_and_the_dearer_ones_in_batches(
    tmp_path, monkeypatch
):
    """``runner.chunk_size`` sets the chunks of the paper's single-load cases; Cummins,
    time-series and several-loads cases (dearer, or larger results) go in chunks of their
    own of at most ``chunks.SOLVE_ROWS`` (several-loads: half of it), whatever the
    chunk size (here 1,000 against SOLVE_ROWS 2). Oracle: the chunk sizes the runner hands
    to the chunk solver, against the rule counted by hand for each study."""
    sizes: list[tuple[int, bool]] = []
    original = runner_mod.solve_packed

    def recording(fn, packed, settings, tau):
        sizes.append((len(packed["arrays"]["case_id"]), tau is not None))
        return original(fn, packed, settings, tau)

    monkeypatch.setattr(runner_mod, "solve_packed", recording)
    monkeypatch.setattr(runner_mod, "SOLVE_ROWS", 2)
    with np.load(TABLE) as z:  # the Table 1 hull's strip table, as a user's CSV
        table = tmp_path / "table1.csv"
        pd.DataFrame({k: z[k] for k in COLUMNS}).to_csv(table, index=False)
    common = [f"results_dir={tmp_path}", "runner.n_jobs=1", "runner.chunk_size=1000",
              "runner.cache=false", "runner.progress=false"]  # fmt: skip
    studies = {
        # 5 constant cases in one chunk; 5 Cummins cases in chunks of at most 2
        "cummins": (["load.model=mass", "load.v0=null", "sweep.v0_norm=[0.3,0.5,0.6,0.9,1.2]",
                     "sweep.radiation=[constant,cummins]", f"ship.hydro.file={table}",
                     "ship.hydro.k_yy=4.8"], [(5, False), (2, False), (2, False), (1, False)]),
        # five launch sequences: several loads, chunks of at most 2 // 2 = 1
        "several": (["load=launch_sequence", "sweep.interval=[0.8,1.0,1.2,1.4,1.6]"],
                    [(1, False)] * 5),
        # the paper's two cases with their series: chunks of at most 2
        "series": (["timeseries=true"], [(2, True)]),
        # without series, the same two: one chunk of both
        "plain": (["timeseries=false"], [(2, False)]),
    }  # fmt: skip
    for name, (overrides, expected) in studies.items():
        sizes.clear()
        result = run_study(spec_for([*common, f"name={name}", *overrides]))
        assert result.counts["failed"] == 0, name
        assert sorted(sizes, reverse=True) == sorted(expected, reverse=True), name
