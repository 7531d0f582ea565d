"""The cache's keyed store (``pipeline.cache.store``), checked against what was stored: rows come
back as given, one set per case; a lookup reads the chunks and row groups holding the asked
cases and nothing else, whatever the namespace holds (counted reads, and SQLite's own query
plan); concurrent writers in real processes lose and duplicate nothing; a killed writer's
chunks, and chunks written before the index, are found; damaged chunks are moved aside."""

from __future__ import annotations

import logging
import os
import sqlite3
import subprocess
import sys
import textwrap
import time

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from pipeline.cache.cli import namespace_info
from pipeline.cache.keys import case_keys, ranges
from pipeline.cache.store import INDEX_NAME, ChunkStore
from pipeline.layout import PROJECT_ROOT


def _ids(rng: np.random.Generator, k: int) -> list[str]:
    return [f"{x:016x}" for x in rng.integers(0, 2**63, k, dtype=np.int64)]


def _chunk(ids: list[str], start: int = 0) -> pa.Table:
    return pa.table({"case_id": ids, "v": np.arange(start, start + len(ids), dtype=np.int64)})


def _fill(folder, chunks: int, rows: int, seed: int = 0, **kw) -> tuple[ChunkStore, list[str]]:
    rng = np.random.default_rng(seed)
    store = ChunkStore(folder, {"kind": "summary"}, **kw)
    every: list[str] = []
    for c in range(chunks):
        ids = _ids(rng, rows)
        store.store(_chunk(ids, c * rows))
        every += ids
    return store, every


def _values(table: pa.Table) -> dict[str, list[int]]:
    out: dict[str, list[int]] = {}
    for i, v in zip(table["case_id"].to_pylist(), table["v"].to_pylist(), strict=True):
        out.setdefault(i, []).append(v)
    return out


def test_rows_come_back_as_stored_one_set_per_case(tmp_path):
    store, every = _fill(tmp_path / "ns", chunks=6, rows=50, row_group=16)
    # several rows per case (a time series), kept together and in their order, even when
    # given apart
    rng = np.random.default_rng(1)
    series = _ids(rng, 4)
    apart = pa.table({"case_id": series * 3, "v": np.arange(12, dtype=np.int64)})
    store.store(apart)
    want = [every[3], every[299], "0000000000000000", every[3], series[2]]
    got = _values(store.read(store.locate(want)))
    assert got[every[3]] == [3, 3]  # asked twice: found at both positions
    assert got[every[299]] == [299]
    assert got[series[2]] == [2, 6, 10]
    assert "0000000000000000" not in got
    located = store.locate(want)
    assert located.positions.tolist() == [0, 1, 3, 4]


def test_a_lookup_reads_only_the_chunks_and_row_groups_holding_its_cases(tmp_path):
    """The cost of a lookup follows the lookup: the same reads in a namespace of 8 chunks as in
    one of 80, and the index is searched by its key (SQLite's plan), never scanned."""
    reads = []
    for chunks in (8, 80):
        store, every = _fill(tmp_path / f"ns{chunks}", chunks=chunks, rows=100, row_group=16)
        store.close()
        store = ChunkStore(tmp_path / f"ns{chunks}")
        want = [every[5], every[7], every[150]]  # two in chunk 0 (one row group), one in 1
        table = store.read(store.locate(want))
        assert sorted(table["v"].to_pylist()) == [5, 7, 150]
        reads.append(dict(store.stats))
        store.close()
    assert reads[0] == reads[1]
    assert reads[0]["files_read"] == 2 and reads[0]["groups_read"] == 2
    assert reads[0]["rows_read"] <= 2 * 16
    con = sqlite3.connect(tmp_path / "ns80" / INDEX_NAME)
    plan = con.execute(
        "explain query plan select j.key, c.chunk, c.first, c.n from json_each(?) j "
        "join cases c on c.id = j.value",
        ("[1, 2]",),
    ).fetchall()
    con.close()
    details = " | ".join(row[-1] for row in plan)
    assert "SEARCH c USING INTEGER PRIMARY KEY" in details, details
    assert "SCAN c" not in details, details


def test_a_case_stored_twice_is_found_once_the_later(tmp_path):
    store = ChunkStore(tmp_path / "ns")
    ids = _ids(np.random.default_rng(2), 3)
    store.store(_chunk(ids, 0))
    store.store(_chunk(ids[1:2], 100))
    assert _values(store.read(store.locate(ids))) == {ids[0]: [0], ids[1]: [100], ids[2]: [2]}


def test_ids_that_are_not_case_ids_are_refused(tmp_path):
    with pytest.raises(ValueError, match="16 hex digits"):
        case_keys(pa.array(["0123456789abcdef", "short"]))
    with pytest.raises(ValueError, match="16 hex digits"):
        case_keys(pa.array(["0123456789abcdeg"]))
    # the key is the id's 8 bytes, big-endian, as a signed integer
    assert case_keys(pa.array(["ffffffffffffffff", "0000000000000010"])).tolist() == [-1, 16]


def test_ranges_are_the_concatenated_rowranges():
    rng = np.random.default_rng(3)
    first = rng.integers(0, 1000, 50)
    n = rng.integers(1, 9, 50)
    want = [r for f, k in zip(first, n, strict=True) for r in range(f, f + k)]
    assert ranges(first, n).tolist() == want
    assert ranges(first, np.ones_like(first)).tolist() == first.tolist()


_WRITER = textwrap.dedent(
    """
    import sys, time, pathlib
    import numpy as np, pyarrow as pa
    from pipeline.cache.store import ChunkStore
    folder, k, go = pathlib.Path(sys.argv[1]), int(sys.argv[2]), pathlib.Path(sys.argv[3])
    shared = [f"{x:016x}" for x in range(1, 201)]  # every writer stores these too
    while not go.exists():
        time.sleep(0.01)
    # writers 1 and 2 commit every chunk; 0 and 3 queue them all (3 is killed before it commits,
    # and starts once the others have opened the namespace, so that only a later open finds
    # its chunks)
    per_chunk = k in (1, 2)
    store = ChunkStore(folder, {"kind": "summary"}, flush_rows=1 if per_chunk else 10**9,
                       flush_s=0.0 if per_chunk else 1e9)
    if k == 3:
        while not all((folder.parent / f"opened-{j}").exists() for j in range(3)):
            time.sleep(0.01)
    for c in range(20):
        own = [f"{(k + 1) << 40 | c << 16 | i:016x}" for i in range(30)]
        ids = own + shared[c * 10 : c * 10 + 10]
        # the value of a case is a function of its id: any copy of it is right
        v = [int(i, 16) % 1000003 for i in ids]
        store.store(pa.table({"case_id": ids, "v": np.array(v, np.int64)}))
        if c == 0 and k != 3:
            (folder.parent / f"opened-{k}").touch()
    if k == 3:
        import os
        os._exit(0)  # killed: its index rows never committed, its chunks on disk
    store.close()
    """
)


@pytest.mark.slow
def test_concurrent_writers_in_processes_lose_and_duplicate_nothing(tmp_path):
    """Four processes store into one namespace at once (two committing every chunk, two
    queueing all their chunks' index rows, one of them killed before it commits); afterwards
    every case is found once with its value, every chunk file reads, and SQLite finds its
    index intact."""
    folder, go = tmp_path / "ns", tmp_path / "go"
    env = {**os.environ, "PYTHONPATH": str(PROJECT_ROOT)}
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", _WRITER, str(folder), str(k), str(go)],
            env=env,
            stderr=subprocess.PIPE,
            text=True,
        )
        for k in range(4)
    ]
    time.sleep(0.5)
    go.touch()
    for p in procs:
        assert p.wait(timeout=120) == 0, p.stderr.read()
        p.stderr.close()
    own = [
        f"{(k + 1) << 40 | c << 16 | i:016x}"
        for k in range(4)
        for c in range(20)
        for i in range(30)
    ]
    shared = [f"{x:016x}" for x in range(1, 201)]
    every = own + shared
    store = ChunkStore(folder)
    table = store.read(store.locate(every))
    got = _values(table)
    assert len(got) == len(every) == table.num_rows  # each once, none lost
    assert all(got[i] == [int(i, 16) % 1000003] for i in every)
    assert store.stats["adopted"] == 20  # the killed writer's chunks, found on opening
    files = store.chunk_files()
    assert len(files) == 80 and not list(folder.glob(".*.tmp"))
    assert sum(pq.read_metadata(f).num_rows for f in files) == 80 * 40
    store.close()
    con = sqlite3.connect(folder / INDEX_NAME)
    assert con.execute("pragma integrity_check").fetchone() == ("ok",)
    assert con.execute("select count(*) from cases").fetchone() == (len(every),)
    assert con.execute("select count(*) from chunks").fetchone() == (80,)
    con.close()


def test_chunks_written_before_the_index_are_indexed_once(tmp_path):
    folder = tmp_path / "ns"
    folder.mkdir()
    rng = np.random.default_rng(4)
    grouped, apart = _ids(rng, 10), _ids(rng, 3)
    pq.write_table(_chunk(grouped), folder / "a.parquet")
    # a case's rows apart (a file this store did not write): rewritten grouped
    pq.write_table(
        pa.table({"case_id": apart * 2, "v": np.arange(6, dtype=np.int64)}), folder / "b.parquet"
    )
    assert namespace_info(folder).cases is None  # not indexed yet
    store = ChunkStore(folder)
    got = _values(store.read(store.locate(grouped + apart)))
    assert got[grouped[4]] == [4] and got[apart[1]] == [1, 4]
    assert store.stats["adopted"] == 1
    assert not (folder / "b.parquet").exists() and len(store.chunk_files()) == 2
    store.close()
    again = ChunkStore(folder)
    assert len(again.locate(grouped + apart)) == 13 and again.stats["adopted"] == 0
    again.close()
    info = namespace_info(folder)
    assert info.cases == 13 and info.chunks == 2 and info.meta["format"] == "1"


def test_a_damaged_chunk_is_moved_aside_with_one_warning(tmp_path, caplog):
    store, every = _fill(tmp_path / "ns", chunks=3, rows=20)
    store.close()
    files = {pq.read_table(f)["case_id"][0].as_py(): f for f in store.chunk_files()}
    bad = files[every[20]]  # the second chunk
    bad.write_bytes(bad.read_bytes()[:-9])  # truncated
    store = ChunkStore(tmp_path / "ns")
    with caplog.at_level(logging.WARNING, logger="shipstudy"):
        located = store.check(store.locate(every))
    assert len(located) == 40
    (warning,) = [r.getMessage() for r in caplog.records]
    assert warning.startswith(f"unreadable cache chunk {bad} (") and "\n" not in warning
    assert warning.endswith("; its cases are solved again")
    assert (bad.parent / ".corrupt" / bad.name).exists() and not bad.exists()
    assert len(store.locate(every)) == 40  # dropped from the index
    store.close()
