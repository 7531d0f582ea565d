"""``shipstudy-cache`` (``info``, ``prune``) and ``make clean-cache``, against caches whose
content the test made: a real run's namespaces, a namespace of another solver fingerprint, one
made before the cache's index, one in use by another process. Each way in is run once as a
user runs it (``python -m pipeline.cache`` and the make target here, the console script
``shipstudy-cache`` in tests/test_install.py's wheel); ``info`` by the command line's
``main()`` in this process, the selections in process."""

from __future__ import annotations

import json
import os
import sqlite3
import subprocess
import sys
import time

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from pipeline.cache import solver_fingerprint
from pipeline.cache.cli import ArgumentError, namespaces, parse_age, parse_size, run, select
from pipeline.cache.store import INDEX_NAME, ChunkStore
from pipeline.layout import PROJECT_ROOT
from pipeline.run import run_study

from .conftest import cli, spec_for

DAY = 86400.0


def _fake(root, name: str, source: str | None, rows: int = 10, age_days: float = 0.0) -> None:
    """A namespace of ``rows`` cases under ``root`` whose fingerprint is ``source`` (None: made
    before the index, no index at all), last used ``age_days`` ago."""
    folder = root / name
    ids = [f"{x:016x}" for x in np.random.default_rng(len(name)).integers(0, 2**62, rows)]
    table = pa.table({"case_id": ids, "v": np.arange(rows, dtype=np.int64)})
    if source is None:
        folder.mkdir(parents=True)
        pq.write_table(table, folder / "0123.parquet")
        return
    payload = {"source": source, "solver": {"rtol": 1e-8}, "version": "0.1.0"}
    meta = {"kind": name.split("-")[0], "payload": json.dumps(payload)}
    with ChunkStore(folder, meta) as store:
        store.store(table)
    con = sqlite3.connect(folder / INDEX_NAME)
    with con:
        con.execute(
            "update meta set value = ? where key = 'last_used'", (time.time() - age_days * DAY,)
        )
    con.close()
    t = time.time() - age_days * DAY
    for f in folder.glob("*.parquet"):  # the chunk's own time, as old
        os.utime(f, (t, t))


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """A results folder with a real run's namespaces (summary and series of 2 cases) and three
    made here: foreign (another fingerprint, 40 days old), legacy (no index), old (the
    installed fingerprint, 10 days old, 300 cases)."""
    results = tmp_path_factory.mktemp("results")
    run_study(spec_for([f"results_dir={results}", "runner.n_jobs=1", "solver.tau_num=11"]))
    root = results / ".cache"
    _fake(root, "summary-f0f0f0f0f0f0f0f0", "0123456789abcdef", age_days=40)
    _fake(root, "summary-1e9ac11e9ac11e9a", None)
    _fake(root, "summary-0001d0001d0001d0", solver_fingerprint(), rows=300, age_days=10)
    return results


@pytest.mark.slow
def test_info_lists_every_namespace_with_its_fingerprint_and_size(cache):
    # the console script's main() in this process (tests.pipeline.conftest.cli); the console
    # script in a process of its own: tests/test_install.py's wheel (``shipstudy-cache info``)
    out = cli(["info", f"results_dir={cache}"], module="pipeline.cache")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0].startswith(f"cache {cache / '.cache'}: 5 namespace(s), ")
    assert f"installed solver fingerprint {solver_fingerprint()}" in lines[0]
    by = {line.split(":")[0].strip(): line for line in lines[1:]}
    assert len(by) == 5
    real = [v for k, v in by.items() if k.startswith("series-")]
    assert len(real) == 1 and "2 cases" in real[0] and "(installed)" in real[0]
    assert "tau 0 to 2 (11 samples)" in real[0]
    assert "0123456789abcdef (other)" in by["summary-f0f0f0f0f0f0f0f0"]
    assert "not indexed yet" in by["summary-1e9ac11e9ac11e9a"]
    assert "fingerprint unknown" in by["summary-1e9ac11e9ac11e9a"]
    assert "300 cases, 1 chunk(s)" in by["summary-0001d0001d0001d0"]


def test_prune_selects_by_name_age_fingerprint_and_size(cache):
    found = {ns.name: ns for ns in namespaces(cache / ".cache")}
    names = lambda chosen: sorted(ns.name for ns in chosen)  # noqa: E731
    every = list(found.values())
    assert names(select(every, foreign=True)) == [
        "summary-1e9ac11e9ac11e9a",  # no recorded fingerprint: counts as foreign
        "summary-f0f0f0f0f0f0f0f0",
    ]
    assert names(select(every, older_than=5 * DAY)) == [
        "summary-0001d0001d0001d0",
        "summary-f0f0f0f0f0f0f0f0",
    ]
    assert names(select(every, names=["summary-f0f0"])) == ["summary-f0f0f0f0f0f0f0f0"]
    with pytest.raises(ArgumentError, match="--namespace=summary-: 4 namespaces"):
        select(every, names=["summary-"])
    # down to a size: the least recently used first, until the rest fits
    total = sum(ns.info.bytes for ns in every)
    oldest = found["summary-f0f0f0f0f0f0f0f0"]
    assert names(select(every, max_size=total - 1)) == [oldest.name]
    assert names(select(every, max_size=total)) == []
    assert len(select(every, max_size=0)) == 5
    assert len(select(every, everything=True)) == 5


def test_sizes_and_ages_are_read_as_documented():
    assert parse_size("1048576") == 2**20
    assert parse_size("500M") == 500 * 2**20 and parse_size("1.5GiB") == int(1.5 * 2**30)
    assert parse_age("30") == 30 * DAY and parse_age("12h") == 12 * 3600
    assert parse_age("2w") == 14 * DAY
    for bad in ("abc", "-1", "5X"):
        with pytest.raises(ArgumentError):
            parse_size(bad)


@pytest.mark.slow
def test_prune_dry_run_removes_nothing_and_prune_skips_a_namespace_in_use(tmp_path, capsys):
    root = tmp_path / ".cache"
    _fake(root, "summary-f0f0f0f0f0f0f0f0", "0123456789abcdef")
    _fake(root, "summary-0f0f0f0f0f0f0f0f", "fedcba9876543210")
    before = sorted(p.name for p in root.iterdir())
    assert run(["prune", f"results_dir={tmp_path}", "--foreign", "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "would remove 2 namespace(s)" in out
    assert sorted(p.name for p in root.iterdir()) == before
    # a run holds a namespace (its lock, shared) in another process: it is skipped
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys; from pipeline.cache.store import ChunkStore; "
            "s = ChunkStore(sys.argv[1]); s._open(create=False); print('held', flush=True); "
            "sys.stdin.read()",
            str(root / "summary-0f0f0f0f0f0f0f0f"),
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        assert run(["prune", "--results-dir", str(tmp_path), "--foreign"]) == 0
    finally:
        holder.communicate("", timeout=60)
    out = capsys.readouterr().out
    assert "skipped summary-0f0f0f0f0f0f0f0f: in use by a run" in out
    assert "removed summary-f0f0f0f0f0f0f0f0" in out
    assert sorted(p.name for p in root.iterdir()) == ["summary-0f0f0f0f0f0f0f0f"]


@pytest.mark.slow
def test_python_m_pipeline_cache_refuses_a_bad_argument_in_one_line(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "pipeline.cache", "prune", f"results_dir={tmp_path}"],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=PROJECT_ROOT,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "shipstudy-cache: invalid argument: prune: say what to remove: --namespace, "
        "--older-than, --max-size, --foreign or --all"
    ]


@pytest.mark.slow
def test_make_clean_cache_removes_the_cache_and_nothing_else(tmp_path):
    _fake(tmp_path / ".cache", "summary-f0f0f0f0f0f0f0f0", "0123456789abcdef")
    (tmp_path / "mine").mkdir()
    proc = subprocess.run(
        ["make", "clean-cache", f"ARGS=results_dir={tmp_path}"],
        cwd=PROJECT_ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert "removed 1 namespace(s)" in proc.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == [".cache", "mine"]
    assert not list((tmp_path / ".cache").iterdir())
