"""The runner: identical results whatever n_jobs, chunk size, cache state or backend; an
unchanged rerun solves nothing. (Multirun jobs in their own folders, read as one table:
tests/pipeline/test_results_folders.py.)"""

from __future__ import annotations

import pandas as pd
import pytest

from pipeline.run import run_study
from tests.pipeline.conftest import run_cli, spec_for

SMALL = [
    "name=repro",
    "sweep.v0_norm={start:0.05,stop:3.0,num:40}",
    "sweep.mass_ratio=[0.05,0.2]",
    "sweep.x0=[0,3]",
    "load.m=null",
]


def _summary(results, extra):
    spec = spec_for([f"results_dir={results}", *SMALL, *extra])
    return run_study(spec).summary


@pytest.fixture(scope="module")
def reference_summary(tmp_path_factory):
    results = tmp_path_factory.mktemp("ref")
    return _summary(results, ["runner.n_jobs=1", "runner.cache=false"])


@pytest.mark.slow
@pytest.mark.parametrize(
    "extra",
    [
        ["runner.n_jobs=2", "runner.cache=false"],
        ["runner.n_jobs=2", "runner.chunk_size=7", "runner.cache=false"],
        ["runner.n_jobs=1", "runner.chunk_size=100000", "runner.cache=false"],
        ["runner.backend=threading", "runner.cache=false"],
    ],
    ids=["n_jobs=2", "chunk=7", "one-chunk", "threading"],
)
def test_summary_identical_across_runner_settings(tmp_path, reference_summary, extra):
    got = _summary(tmp_path, extra)
    pd.testing.assert_frame_equal(got, reference_summary, check_exact=True)


@pytest.mark.slow
def test_summary_identical_on_dask(tmp_path, reference_summary):
    got = _summary(tmp_path, ["runner=dask", "runner.cache=false"])
    pd.testing.assert_frame_equal(got, reference_summary, check_exact=True)


@pytest.mark.slow
def test_warm_cache_gives_the_same_and_solves_nothing(tmp_path, reference_summary):
    spec = spec_for([f"results_dir={tmp_path}", *SMALL])
    cold = run_study(spec)
    assert cold.counts["solved"] == len(reference_summary)
    warm = run_study(spec)
    assert warm.counts["solved"] == 0 and warm.counts["cached"] == len(reference_summary)
    pd.testing.assert_frame_equal(warm.summary, reference_summary, check_exact=True)
    # the cache is keyed by the solver settings: a new target solves again
    tighter = run_study(spec_for([f"results_dir={tmp_path}", *SMALL, "solver.rtol=1.0e-9"]))
    assert tighter.counts["solved"] == len(reference_summary)


@pytest.mark.slow
def test_unchanged_rerun_through_the_cli_solves_nothing(tmp_path):
    """A first run in process, its rerun through the command line (a new process finds the
    cache of the first: the same keys), then with the cache off in process."""
    from pipeline.run import execute

    args = [f"results_dir={tmp_path}", "name=rerun", "sweep=speed", "sweep.v0_norm.num=50"]
    log = tmp_path / "rerun" / "run.log"
    assert execute(spec_for(args)) == 0
    assert "(100 solved, 0 cached" in log.read_text()
    second = run_cli(args)
    assert second.returncode == 0 and "(0 solved, 100 cached" in second.stderr
    assert execute(spec_for([*args, "runner.cache=false"])) == 0
    assert "(100 solved, 0 cached" in log.read_text()


@pytest.mark.slow
def test_case_ids_are_stable_content_hashes(tmp_path, reference_summary):
    again = _summary(tmp_path, ["runner.cache=false", "name=other"])
    assert list(again["case_id"]) == list(reference_summary["case_id"])
    assert reference_summary["case_id"].str.fullmatch(r"[0-9a-f]{16}").all()
    # a different ship gives different ids
    other = _summary(tmp_path, ["runner.cache=false", "name=other2", "ship.b=150"])
    assert not set(other["case_id"]) & set(reference_summary["case_id"])
