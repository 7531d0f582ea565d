"""The memory of a large run, by construction rather than by measurement (``make bench``
measures it): the case table's constant columns are views of one element, equal to the
materialised table the plain way; the workers import the solver, not the pipeline's pandas,
pyarrow and Hydra."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import pipeline.expand
from pipeline.expand import _concat, _constant, expand_cases
from pipeline.run import run_study
from pipeline.runner import stop_workers
from tests.pipeline.conftest import spec_for

STUDIES = {
    "paper": ["study=paper"],
    "ship-sweep": ["sweep=speed", "sweep.v0_norm.num=7", "sweep.ship.b=[80,106.7,130]"],
    "hull-sweep": [
        "ship=table1_hull",
        "ship.hull.frequency=inf",  # strip theory's closed form: the table is what is checked
        "sweep=speed",
        "sweep.v0_norm.num=5",
        "sweep.ship.hull.beam=[2.2,3.2]",
    ],
    "carrier": ["study=carrier"],
}


@pytest.mark.slow
@pytest.mark.parametrize("overrides", list(STUDIES.values()), ids=list(STUDIES))
def test_the_case_table_equals_the_one_materialised_the_plain_way(tmp_path, monkeypatch, overrides):
    spec = spec_for([f"results_dir={tmp_path}", *overrides])
    got = expand_cases(spec).cases
    # the independent route: every column materialised, np.full and np.concatenate
    with monkeypatch.context() as m:
        m.setattr(pipeline.expand, "_constant", lambda n, v, dtype=None: np.full(n, v, dtype))
        m.setattr(pipeline.expand, "_concat", np.concatenate)
        plain = expand_cases(spec).cases
    pd.testing.assert_frame_equal(got, plain, check_exact=True)
    for k in plain.columns:  # bit for bit, -0.0 and NaN payloads included
        if plain[k].dtype.kind in "fib":
            assert got[k].to_numpy().tobytes() == plain[k].to_numpy().tobytes(), k


def test_a_large_grid_keeps_its_constant_columns_as_views(tmp_path):
    spec = spec_for(
        [f"results_dir={tmp_path}", "sweep=speed", "load.m=null", "sweep.mass_ratio=[0.02,0.1]"]
    )
    table = expand_cases(spec).cases
    for k in ("a", "C", "L", "g0", "displacement", "acceleration", "interval", "n_loads"):
        assert table[k].to_numpy().strides == (0,), k
    for k in ("m", "mass_ratio", "v0", "v0_norm"):  # the swept ones are real columns
        assert table[k].to_numpy().strides != (0,), k


def test_concat_keeps_one_repeated_value_a_view_and_compares_bits():
    a, b = _constant(3, 1.5), _constant(2, 1.5)
    both = _concat([a, b])
    assert both.strides == (0,) and both.tolist() == [1.5] * 5
    nan = _concat([_constant(2, np.nan), _constant(1, np.nan)])
    assert nan.strides == (0,) and np.isnan(nan).all() and nan.size == 3
    # 0.0 and -0.0 are equal numbers but different bytes: they stay apart
    signed = _concat([_constant(1, 0.0), _constant(2, -0.0)])
    assert signed.strides != (0,) and np.signbit(signed).tolist() == [False, True, True]
    mixed = _concat([_constant(2, 1.0), np.array([2.0, 3.0])])
    assert mixed.tolist() == [1.0, 1.0, 2.0, 3.0]
    names = _concat([_constant(1, "x", object), _constant(2, "y", object)])
    assert names.tolist() == ["x", "y", "y"]


@pytest.mark.slow
def test_the_workers_import_the_solver_not_the_pipeline(tmp_path):
    """One load and several loads: the workers solve without pandas or pyarrow."""
    import joblib

    stop_workers()  # fresh workers: none left from earlier tests
    spec_args = [
        f"results_dir={tmp_path}",
        "runner.n_jobs=2",
        "runner.chunk_size=8",
        "runner.cache=false",
    ]
    spec = spec_for([*spec_args, "sweep=speed", "sweep.v0_norm.num=40"])
    run_study(spec)
    several = ["load=carrier_launch", "sweep=acceleration", "sweep.a={start:20,stop:40,num:4}"]
    run_study(spec_for([f"results_dir={tmp_path}", *several, *spec_args[1:]]))

    def modules() -> tuple[int, bool, bool, bool]:
        import os
        import sys
        import time

        time.sleep(0.2)  # let every worker take one
        have = sys.modules
        solver = "shipmodel.batch" in have and "shipmodel.loads_batch" in have
        return os.getpid(), "pandas" in have, "pyarrow" in have, solver

    with joblib.parallel_config(backend="loky", n_jobs=2):
        seen = set(joblib.Parallel()(joblib.delayed(modules)() for _ in range(6)))
    assert len({pid for pid, *_ in seen}) == 2, seen
    assert not any(pandas or arrow for _, pandas, arrow, _ in seen), seen
    assert all(solver for *_, solver in seen), seen  # they were sent chunks
    # left running, as a run leaves them: the next run of this process reuses them (starting
    # two again costs ~2-3 CPU-s)


def test_repeated_cases_are_solved_once_and_written_in_every_row(tmp_path):
    """Distinct ids are counted in Arrow: a sweep that repeats a value solves it once, and the
    summary still has a row per case row, equal to the run without the repeat."""
    common = [f"results_dir={tmp_path}", "runner.n_jobs=1", "runner.cache=false"]
    twice = run_study(spec_for([*common, "name=twice", "sweep.v0=[10,20,10]"]))
    once = run_study(spec_for([*common, "name=once", "sweep.v0=[10,20]"]))
    assert len(twice.summary) == 6 and twice.counts["solved"] == 4 == len(once.summary)
    got = twice.summary.drop_duplicates("case_id", ignore_index=True)
    assert sorted(got["case_id"]) == sorted(once.summary["case_id"])
    by_id = once.summary.set_index("case_id")
    pd.testing.assert_frame_equal(
        twice.summary.set_index("case_id"), by_id.loc[twice.summary["case_id"]], check_exact=True
    )
