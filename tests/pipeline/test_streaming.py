"""The run stage streams (issue #26): the summary's row groups are written while the chunks
are solved, not after them; Ctrl-C at any moment keeps every chunk that had arrived, and the
count it gives is the one the cache's own files hold (read here with pyarrow, not through the
index); the progress lines go to ``run.log`` and, off a terminal, to stderr. The solver runs
in this process (``runner.backend=threading``) so that the test sees its calls in order."""

from __future__ import annotations

import io

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import pipeline.progress
import pipeline.run
import pipeline.solve as solve_mod
from pipeline.run import execute, run_study
from pipeline.runner import Interrupted
from tests.pipeline.conftest import spec_for

GRID = [
    "sweep=speed",
    "sweep.v0_norm={start:0.05,stop:3.0,num:60}",
    "load.m=null",
    "sweep.mass_ratio=[0.05,0.2]",  # 240 cases
    "runner.backend=threading",
    "runner.n_jobs=2",
    "runner.chunk_size=20",
]


def _events(monkeypatch) -> list[str]:
    """Record, in order, each chunk solved and each row group written to a summary."""
    events: list[str] = []
    solve = solve_mod.solve_chunk
    write = pq.ParquetWriter.write_table

    def solved(inputs, settings, tau):
        out = solve(inputs, settings, tau)
        events.append("chunk")
        return out

    def written(self, table, *a, **k):
        if ".summary.parquet." in str(self.where):
            events.append("summary")
        return write(self, table, *a, **k)

    monkeypatch.setattr(solve_mod, "solve_chunk", solved)
    monkeypatch.setattr(pq.ParquetWriter, "write_table", written)
    return events


@pytest.mark.slow
def test_the_summary_is_written_while_the_chunks_are_solved(tmp_path, monkeypatch):
    """Row groups of 40 rows (the windows): the first is written before the last chunk is
    solved (on main, every row group came after every chunk), and the file equals the one
    written in one row group."""
    one = run_study(spec_for([f"results_dir={tmp_path / 'one'}", *GRID])).summary
    events = _events(monkeypatch)
    monkeypatch.setattr(pipeline.run, "SUMMARY_ROWS", 40)
    res = run_study(spec_for([f"results_dir={tmp_path / 'many'}", *GRID]))
    assert events.count("summary") == 6 and events.count("chunk") == 12
    assert events.index("summary") < len(events) - 1 - events[::-1].index("chunk")
    pd.testing.assert_frame_equal(res.summary, one, check_exact=True)
    assert pq.ParquetFile(res.folder / "summary.parquet").num_row_groups == 6


def _cached_ids(results) -> set[str]:
    """The case ids in the summary namespace's chunk files, read directly (no index)."""
    ids: set[str] = set()
    for f in (results / ".cache").glob("summary-*/*.parquet"):
        ids |= set(pq.read_table(f, columns=["case_id"])["case_id"].to_pylist())
    return ids


@pytest.mark.parametrize("where", ["after a chunk", "in a summary row group"])
@pytest.mark.slow
def test_ctrl_c_at_any_moment_keeps_every_chunk_that_arrived(tmp_path, monkeypatch, where):
    """Ctrl-C (KeyboardInterrupt in the parent) after the fourth chunk was stored, or while the
    second row group of the summary is written: the cache holds every chunk that had
    arrived, the count said is what its files hold of the study, and a rerun solves exactly
    the rest. Before, Ctrl-C while the summary was written said nothing of what was kept."""
    common = [f"results_dir={tmp_path}", "name=stop", *GRID]
    spec = spec_for(common)
    run_study(spec_for([f"results_dir={tmp_path}", "name=first", *GRID[:2],
                        "sweep.v0_norm={start:0.05,stop:3.0,num:5}", *GRID[2:]]))  # fmt: skip
    events = _events(monkeypatch)
    monkeypatch.setattr(pipeline.run, "SUMMARY_ROWS", 40)
    update = pipeline.progress.Progress.update
    write = pq.ParquetWriter.write_table

    def stop_after_four(self, n):
        update(self, n)
        if events.count("chunk") >= 4:
            raise KeyboardInterrupt

    def stop_in_second(self, table, *a, **k):
        if ".summary.parquet." in str(self.where) and events.count("summary") == 2:
            raise KeyboardInterrupt
        return write(self, table, *a, **k)

    if where == "after a chunk":
        monkeypatch.setattr(pipeline.progress.Progress, "update", stop_after_four)
    else:
        monkeypatch.setattr(pq.ParquetWriter, "write_table", stop_in_second)
    with pytest.raises(Interrupted) as err:
        run_study(spec)
    held = _cached_ids(tmp_path)
    monkeypatch.undo()
    rerun = run_study(spec)
    study = set(rerun.summary["case_id"])
    assert err.value.total == len(study) == 240
    assert err.value.kept == len(held & study) == rerun.counts["cached"]
    assert rerun.counts["solved"] == 240 - err.value.kept
    assert err.value.stored > 0 and err.value.kept > 8  # 8 of the study's were cached before


@pytest.mark.slow
def test_the_interrupted_message_gives_what_the_cache_holds(tmp_path, monkeypatch, capsys):
    common = [f"results_dir={tmp_path}", "name=stop", *GRID]
    events = _events(monkeypatch)
    update = pipeline.progress.Progress.update

    def stop_after_two(self, n):
        update(self, n)
        if events.count("chunk") >= 2:
            raise KeyboardInterrupt

    monkeypatch.setattr(pipeline.progress.Progress, "update", stop_after_two)
    capsys.readouterr()
    assert execute(spec_for(common)) == 130
    (line,) = capsys.readouterr().err.strip().splitlines()[-1:]
    monkeypatch.undo()
    kept = len(_cached_ids(tmp_path))
    assert line.startswith(f"shipstudy: interrupted: {kept} of 240 cases are kept in the cache (")
    assert "run the same command again to resume" in line
    rerun = run_study(spec_for(common))
    assert rerun.counts == {"solved": 240 - kept, "cached": kept, "failed": 0}


@pytest.mark.slow
def test_progress_lines_go_to_run_log_and_off_a_terminal_to_stderr(tmp_path, monkeypatch):
    monkeypatch.setattr(pipeline.progress, "EVERY_S", 0.0)  # a line for every chunk
    monkeypatch.setattr(pipeline.progress, "MIN_GAP_S", 0.0)
    for show in (True, False):
        stream = io.StringIO()
        spec = spec_for(
            [
                f"results_dir={tmp_path}",
                f"name=p{show}",
                *GRID,
                "runner.cache=false",
                f"runner.progress={str(show).lower()}",
            ]  # fmt: skip
        )
        handler = pipeline.run.stderr_handler()  # the run's own line on stderr, here
        old = handler.setStream(stream)
        try:
            res = run_study(spec)
        finally:
            handler.setStream(old)
        log = (res.folder / "run.log").read_text()
        lines = [x for x in log.splitlines() if " solved " in x and " of 240 cases (" in x]
        assert len(lines) == 11, log  # 12 chunks: none after the last
        assert "solved 20 of 240 cases (8.3 %)" in lines[0]
        assert ("solved 20 of 240 cases (8.3 %)" in stream.getvalue()) == show
        assert "cases/s, ETA " in lines[-1]


@pytest.mark.slow
def test_a_case_of_two_experiments_is_solved_once_and_written_twice(tmp_path, monkeypatch):
    """study=paper's experiments share a few cases (the time histories' are the contact-force
    histories' and sweep points); in windows of 300 rows the later rows of such a case, in
    another window, come from its first."""
    over = [
        f"results_dir={tmp_path}",
        "study=paper",
        "runner.cache=false",
        "runner.backend=threading",
        "study.experiments.speed_sweep.sweep.v0_norm.num=100",
        "study.experiments.mass_ratio_sweep.sweep.v0_norm.num=100",
        "study.experiments.speed_mass_ratio_map.sweep.v0_norm.num=4",
        "study.experiments.speed_mass_ratio_map.sweep.mass_ratio.num=2",
    ]
    one = run_study(spec_for([*over, "name=one"]))
    monkeypatch.setattr(pipeline.run, "SUMMARY_ROWS", 300)
    many = run_study(spec_for([*over, "name=many"]))
    s = many.summary
    dup = s[s["case_id"].duplicated(keep=False)]
    windows = dup.index // 300
    assert (dup.assign(w=windows).groupby("case_id")["w"].nunique() > 1).any()
    assert many.counts["solved"] == s["case_id"].nunique()
    pd.testing.assert_frame_equal(s, one.summary, check_exact=True)
    assert pa.types.is_string(pq.read_schema(many.folder / "summary.parquet").field("case_id").type)
