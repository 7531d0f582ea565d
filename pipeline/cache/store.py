"""The cache's keyed store: solved rows in Parquet chunk files, found through an SQLite index.

One namespace of the cache is one folder::

    <namespace>/
      <uuid>.parquet     a chunk: the rows one store() was given, each case's rows consecutive,
                         in row groups of at most ROW_GROUP rows; written atomically
      index.sqlite       (and -wal, -shm) the index: case id -> (chunk, first row, row count),
                         the chunks (name, rows, bytes, when written) and the namespace's meta
      .lock              held shared by every process that uses the namespace (prune takes it
                         exclusively, so it never removes what a run is reading)
      .corrupt/          chunks found unreadable, moved aside

Looking up ``n`` cases costs ``n`` primary-key searches of the index (SQLite's B-tree: O(n log
N) for N cases held, in C) and reads only the row groups that hold them (``ParquetFile
.read_row_groups``), whatever else the namespace holds. Writing a chunk writes its file (a
temporary name, fsync, rename) and queues its index rows; they are committed in one
transaction per :data:`FLUSH_ROWS` rows or :data:`FLUSH_S` seconds (and before any lookup, and
on :meth:`ChunkStore.close`): one transaction per chunk would rewrite a page of the index per
row (random keys), 50 us a row where batches of 65,536 keys, sorted, cost 2 us.

A chunk file that the index does not list (the index rows of a run killed before its commit,
a concurrent run's not yet committed, or a cache written before the index existed) is read
(its ``case_id`` column) and added to the index when a store opens the namespace, so nothing
that reached the disk is lost. Several processes may write one namespace at once: SQLite's
locking serialises their commits (WAL journal: readers never wait for a writer), a case stored
twice keeps one index row (the last committed; both rows are the same numbers, the solver is
deterministic), and each chunk is a file of its own, never rewritten. The index needs a local
file system (SQLite's WAL mode uses shared memory).

Case ids are the pipeline's: 16 hex digits (8 bytes of BLAKE2b), kept in the index as a
signed 64-bit integer.
"""

from __future__ import annotations

import fcntl
import json
import logging
import os
import sqlite3
import threading
import time
import uuid
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from ..fsio import arrow_reason, write_arrow
from .keys import Located, case_keys, id_array, ranges, runs

__all__ = [
    "ChunkStore",
    "INDEX_NAME",
    "ROW_GROUP",
    "FLUSH_ROWS",
    "FLUSH_S",
]

log = logging.getLogger("shipstudy")

#: The index's file name in a namespace folder.
INDEX_NAME = "index.sqlite"
#: Rows per row group of a chunk file: what a lookup of one case reads at most, besides its own.
ROW_GROUP = 4096
#: Index rows queued before they are committed (one transaction)...
FLUSH_ROWS = 65536
#: ... or seconds since the last commit, whichever comes first.
FLUSH_S = 5.0
#: Ids per query of the index (one JSON array bound to one parameter).
QUERY_IDS = 65536
_FORMAT = "1"

_SCHEMA = """
create table if not exists meta(key text primary key, value text not null);
create table if not exists chunks(
    id integer primary key, name text not null unique, rows integer not null,
    bytes integer not null, created real not null);
create table if not exists cases(
    id integer primary key, chunk integer not null, first integer not null, n integer not null);
"""


@dataclass
class _Pending:
    name: str
    rows: int
    size: int
    keys: np.ndarray
    first: np.ndarray
    n: np.ndarray


class ChunkStore:
    """One namespace of the cache (see the module's docstring).

    Parameters
    ----------
    folder : the namespace's folder (created by the first :meth:`store`)
    meta : what the namespace is (kind, key, solver settings...), recorded once in its index
        for ``shipstudy-cache info``
    flush_rows, flush_s : when queued index rows are committed
    row_group : rows per row group of the chunk files written

    The store is safe to use from several threads of one process (one lock) and from several
    processes at once.
    """

    def __init__(
        self,
        folder: Path,
        meta: dict[str, str] | None = None,
        *,
        flush_rows: int = FLUSH_ROWS,
        flush_s: float = FLUSH_S,
        row_group: int = ROW_GROUP,
    ) -> None:
        self.folder = Path(folder)
        self.meta = dict(meta or {})
        self.flush_rows, self.flush_s, self.row_group = flush_rows, flush_s, row_group
        self._lock = threading.RLock()
        self._con: sqlite3.Connection | None = None
        self._lock_fh = None
        self._pending: list[_Pending] = []
        self._pending_rows = 0
        self._last_flush = time.monotonic()
        self._names: dict[int, str] = {}  # chunk id -> file name
        self._footers: dict[int, pq.FileMetaData] = {}  # chunks found readable
        #: rows and row groups decoded by :meth:`read`, chunk files opened (for tests)
        self.stats = {"rows_read": 0, "groups_read": 0, "files_read": 0, "adopted": 0}

    # --- opening ----------------------------------------------------------------------------

    def _hold(self) -> None:
        """Take the namespace's lock, shared (``prune`` takes it exclusively); retried if a
        prune removed the folder between the open and the lock."""
        while True:
            self.folder.mkdir(parents=True, exist_ok=True)
            path = self.folder / ".lock"
            fh = open(path, "a+")  # noqa: SIM115 - held until close()
            fcntl.flock(fh, fcntl.LOCK_SH)
            try:
                same = os.fstat(fh.fileno()).st_ino == os.stat(path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                self._lock_fh = fh
                return
            fh.close()

    def _open(self, create: bool) -> sqlite3.Connection | None:
        """The index, opened once (None when the namespace does not exist and ``create`` is
        false); on opening, chunk files the index does not list are added to it."""
        if self._con is not None:
            return self._con
        if not create and not self.folder.is_dir():
            return None
        self._hold()
        con = sqlite3.connect(
            self.folder / INDEX_NAME, timeout=120, isolation_level=None, check_same_thread=False
        )
        con.execute("pragma journal_mode=wal")
        con.execute("pragma synchronous=normal")
        con.execute("pragma cache_size=-16000")
        con.execute("pragma mmap_size=268435456")  # pages read in place, not copied
        con.executescript(_SCHEMA)
        now = repr(time.time())
        with _write(con):
            rows = [("format", _FORMAT), ("created", now), *self.meta.items()]
            con.executemany("insert or ignore into meta values (?, ?)", rows)
            con.execute("insert or replace into meta values ('last_used', ?)", (now,))
        self._con = con
        self._adopt()
        return con

    def _adopt(self) -> None:
        """Index the chunk files the index does not list (read their ``case_id`` column)."""
        con = self._con
        assert con is not None
        listed = {name for (name,) in con.execute("select name from chunks")}
        orphans = sorted(
            p
            for p in self.folder.glob("*.parquet")
            if not p.name.startswith(".") and p.name not in listed
        )
        if not orphans:
            return
        if len(orphans) > 8:
            log.info("indexing %d cache chunks of %s (once)", len(orphans), self.folder)
        for path in orphans:
            try:
                ids = pq.read_table(path, columns=["case_id"])["case_id"]
                keys = case_keys(ids)
            except (OSError, pa.ArrowException, ValueError) as err:
                if path.exists():
                    self._quarantine(path, err, None)
                continue
            first, n = runs(keys)
            if first is None:  # a case's rows apart (not written by this store): rewrite it
                self._rewrite(path)
                continue
            size = path.stat().st_size
            self._commit(
                [_Pending(path.name, len(keys), size, keys[first], first, n)], replace=False
            )
            self.stats["adopted"] += 1

    def _rewrite(self, path: Path) -> None:
        """Store a chunk file whose cases' rows are apart anew (grouped), and remove it."""
        table = pq.read_table(path)
        self.store(table)
        self.flush()
        path.unlink(missing_ok=True)

    # --- writing ----------------------------------------------------------------------------

    def store(self, table: pa.Table) -> Path:
        """Write ``table`` (with a ``case_id`` column) as a new chunk file, atomically, and
        queue its index rows. A case's rows are kept together and in their order.

        Returns the chunk's path.
        """
        with self._lock:
            self._open(create=True)
            keys = case_keys(table["case_id"])
            first, n = runs(keys)
            if first is None:  # group each case's rows, in their order (a stable sort)
                order = np.argsort(keys, kind="stable")
                table, keys = table.take(pa.array(order)), keys[order]
                first, n = runs(keys)
                assert first is not None
            path = self.folder / f"{uuid.uuid4().hex}.parquet"
            write_arrow(table, path, self.row_group)
            size = path.stat().st_size
            self._pending.append(_Pending(path.name, len(keys), size, keys[first], first, n))
            self._pending_rows += int(first.size)
            if (
                self._pending_rows >= self.flush_rows
                or time.monotonic() - self._last_flush >= self.flush_s
            ):
                self.flush()
            return path

    def flush(self) -> None:
        """Commit the queued index rows (one transaction)."""
        with self._lock:
            if self._pending:
                self._commit(self._pending, replace=True)
                self._pending, self._pending_rows = [], 0
            self._last_flush = time.monotonic()

    def _commit(self, pending: list[_Pending], replace: bool) -> None:
        """Add chunks and their cases to the index in one transaction; a case already listed
        points to the new chunk (``replace``) or stays where it is."""
        con = self._con
        assert con is not None
        with _write(con):
            keys, chunk, first, n = [], [], [], []
            for p in pending:
                con.execute(
                    "insert or ignore into chunks(name, rows, bytes, created) values (?,?,?,?)",
                    (p.name, p.rows, p.size, time.time()),
                )
                (cid,) = con.execute("select id from chunks where name = ?", (p.name,)).fetchone()
                self._names[cid] = p.name
                keys.append(p.keys)
                chunk.append(np.full(p.keys.size, cid, np.int64))
                first.append(p.first)
                n.append(p.n)
            k = np.concatenate(keys)
            order = np.argsort(k, kind="stable")  # in key order: the B-tree's pages in turn
            cols = [np.concatenate(c)[order].tolist() for c in (chunk, first, n)]
            verb = "insert or replace" if replace else "insert or ignore"
            con.executemany(
                f"{verb} into cases values (?,?,?,?)", zip(k[order].tolist(), *cols, strict=True)
            )

    # --- reading ----------------------------------------------------------------------------

    def locate(self, case_ids: Iterable[str] | pa.Array | pa.ChunkedArray) -> Located:
        """Where the held ones of ``case_ids`` are (a query of the index, in batches of
        :data:`QUERY_IDS` ids); an id asked twice is found at both positions. The chunks are
        not checked here (see :meth:`check`)."""
        ids = id_array(case_ids)
        with self._lock:
            con = self._open(create=False)
            if con is None or not len(ids):
                return Located.empty()
            self.flush()
            keys = case_keys(ids)
            by_key = np.argsort(keys, kind="stable")  # the B-tree searched in key order
            keys = keys[by_key]
            parts = []
            for lo in range(0, keys.size, QUERY_IDS):
                batch = json.dumps(keys[lo : lo + QUERY_IDS].tolist())
                rows = con.execute(
                    "select j.key, c.chunk, c.first, c.n from json_each(?) j "
                    "join cases c on c.id = j.value",
                    (batch,),
                ).fetchall()
                if rows:
                    got = np.array(rows, np.int64)
                    got[:, 0] = by_key[got[:, 0] + lo]
                    parts.append(got)
        if not parts:
            return Located.empty()
        got = np.concatenate(parts)
        got = got[np.argsort(got[:, 0], kind="stable")]
        return Located(got[:, 0], got[:, 1], got[:, 2], got[:, 3])

    def check(self, located: Located) -> Located:
        """``located`` less the entries in chunks that cannot be read: each chunk's file must
        exist with the size the index recorded and a readable Parquet footer; one that fails
        is moved aside into ``.corrupt/`` (one warning line) and dropped from the index."""
        if not len(located):
            return located
        with self._lock:
            bad = [c for c in np.unique(located.chunk).tolist() if not self._readable(c)]
        if not bad:
            return located
        return located.take(~np.isin(located.chunk, bad))

    def _readable(self, chunk: int) -> bool:
        if chunk in self._footers:
            return True
        con = self._con
        assert con is not None
        row = con.execute("select name, bytes from chunks where id = ?", (chunk,)).fetchone()
        if row is None:  # dropped meanwhile (by another process)
            return False
        name, size = row
        self._names[chunk] = name
        path = self.folder / name
        try:
            if path.stat().st_size != size:
                raise OSError(f"{path.stat().st_size} bytes where {size} were written")
            self._footers[chunk] = pq.read_metadata(path)
        except (OSError, pa.ArrowException) as err:
            self._quarantine(path, err, chunk)
            return False
        return True

    def read(
        self,
        located: Located,
        columns: list[str] | None = None,
    ) -> pa.Table | None:
        """The rows of the located cases (each case's rows in their stored order), reading
        only the row groups that hold them; None when there are none. A chunk that fails to
        read is moved aside (one warning line) and its cases are left out."""
        located = self.check(located)
        if not len(located):
            return None
        parts = []
        order = np.argsort(located.chunk, kind="stable")
        chunks = located.chunk[order]
        bounds = np.flatnonzero(np.r_[True, chunks[1:] != chunks[:-1], True])
        with self._lock:
            for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
                sel = order[lo:hi]
                cid = int(chunks[lo])
                part = self._read_chunk(cid, located.first[sel], located.n[sel], columns)
                if part is not None:
                    parts.append(part)
        if not parts:
            return None
        return pa.concat_tables(parts)

    def _read_chunk(
        self, cid: int, first: np.ndarray, n: np.ndarray, columns: list[str] | None
    ) -> pa.Table | None:
        md = self._footers[cid]
        path = self.folder / self._names[cid]
        sizes = np.array([md.row_group(i).num_rows for i in range(md.num_row_groups)], np.int64)
        starts = np.concatenate([[0], np.cumsum(sizes)])
        rows = ranges(first, n)
        of_row = np.searchsorted(starts, rows, side="right") - 1  # each row's row group
        groups = np.unique(of_row)
        try:
            table = pq.ParquetFile(path, metadata=md).read_row_groups(
                groups.tolist(), columns=columns
            )
        except (OSError, pa.ArrowException) as err:
            self._quarantine(path, err, cid)
            return None
        # the groups read, one after another: row r of group g is at r - starts[g] + offset
        offset = np.cumsum(sizes[groups]) - sizes[groups]
        at = np.searchsorted(groups, of_row)
        local = rows - starts[of_row] + offset[at]
        self.stats["rows_read"] += table.num_rows
        self.stats["groups_read"] += int(groups.size)
        self.stats["files_read"] += 1
        return table.take(pa.array(local))

    def _quarantine(self, path: Path, err: BaseException, chunk: int | None) -> None:
        """Move an unreadable chunk aside into ``.corrupt/`` (one warning line) and drop it
        from the index."""
        target = path.parent / ".corrupt" / path.name
        try:
            target.parent.mkdir(exist_ok=True)
            os.replace(path, target)
            where = f"moved to {target}"
        except OSError:
            where = "could not be moved aside"
        con = self._con
        if con is not None:
            with _write(con):
                if chunk is None:
                    got = con.execute("select id from chunks where name = ?", (path.name,))
                    row = got.fetchone()
                    chunk = None if row is None else row[0]
                if chunk is not None:
                    con.execute("delete from cases where chunk = ?", (chunk,))
                    con.execute("delete from chunks where id = ?", (chunk,))
        self._footers.pop(chunk, None)
        log.warning(
            "unreadable cache chunk %s (%s): %s; its cases are solved again",
            path,
            arrow_reason(err),
            where,
        )

    def chunk_files(self) -> list[Path]:
        """The chunk files (hidden and temporary files excluded), in name order."""
        if not self.folder.is_dir():
            return []
        return sorted(p for p in self.folder.glob("*.parquet") if not p.name.startswith("."))

    def close(self) -> None:
        """Commit what is queued, close the index and release the namespace's lock."""
        with self._lock:
            if self._con is not None:
                try:
                    self.flush()
                finally:
                    self._con.close()
                    self._con = None
            if self._lock_fh is not None:
                self._lock_fh.close()
                self._lock_fh = None

    def __enter__(self) -> ChunkStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class _write:
    """One write transaction (``begin immediate``: the write lock at once, waiting for other
    writers up to the connection's timeout); rolled back if the block raises."""

    def __init__(self, con: sqlite3.Connection) -> None:
        self.con = con

    def __enter__(self) -> sqlite3.Connection:
        self.con.execute("begin immediate")
        return self.con

    def __exit__(self, kind, value, tb) -> None:
        self.con.execute("commit" if kind is None else "rollback")
