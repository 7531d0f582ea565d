"""A run's case table in windows: what each window needs solved, and its summary rows once its
chunks are in.

A window is :data:`pipeline.run.SUMMARY_ROWS` consecutive rows of the case table, and becomes
one row group of ``summary.parquet``. Planning a window (:func:`plan`) looks its cases up in
the cache (the first occurrence of each case: a case of several experiments is solved once)
and splits those to solve into chunks: a window's chunks are dispatched together, so that
windows complete nearly in order, and each window's summary is written as soon as it and
those before it are complete (:meth:`Window.frame`, in Arrow, in the summary's schema). Memory
therefore follows the windows in flight, not the study; the cached rows of a window are read
only when it is written.

No process is started here, and nothing is solved: :mod:`pipeline.runner` does that.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc

from .cache import ResultCache
from .cache.keys import Located, case_keys
from .fsio import check_columns
from .solve import METRIC_COLUMNS
from .tables import summary_schema

__all__ = ["METRICS_SCHEMA", "Window", "first_occurrences", "order_keys", "plan", "chunk_slices"]

# The cache's summary rows: the summary's own fields (units do not matter there: the cache
# holds the solver's numbers, whatever the unit system).
_SUMMARY = summary_schema("US")
METRICS_SCHEMA = pa.schema(
    [_SUMMARY.field(k) for k in ("case_id",) + METRIC_COLUMNS + ("status", "message")]
)


def chunk_slices(n: int, size: int, workers: int = 1) -> Iterator[slice]:
    """Slices of ``range(n)`` of at most ``size``, as many as the fewest multiple of
    ``workers`` that allows, of equal sizes (within one): the workers then take the same number
    of chunks of about the same cost, and none waits for a last short or long one (2,400
    cases in chunks of 512 on 2 workers were 3 chunks against 2)."""
    if n <= 0:
        return
    count = -(-n // max(1, size))
    count = min(n, -(-count // workers) * workers)
    base, extra = divmod(n, count)
    lo = 0
    for i in range(count):
        hi = lo + base + (i < extra)
        yield slice(lo, hi)
        lo = hi


def order_keys(ids: pa.Array) -> np.ndarray | None:
    """The ids' 64-bit keys, unsigned: sorted as the ids are as text (16 hex digits each), and
    sorted or counted much faster; None for ids that are not case ids (a hand-made table)."""
    try:
        return case_keys(ids).view(np.uint64)
    except ValueError:
        return None


def first_occurrences(ids: pa.Array, keys: np.ndarray | None = None) -> np.ndarray:
    """Which rows hold the first occurrence of their case id (a case of two experiments is in
    the table twice), as a boolean array; counted on the ids' 64-bit keys (``keys``:
    :func:`order_keys`), not as strings."""
    keys = order_keys(ids) if keys is None else keys
    if keys is None:  # not case ids: as text
        _, first = np.unique(np.asarray(ids.to_pylist(), dtype=object), return_index=True)
    else:
        _, first = np.unique(keys, return_index=True)
    if first.size == len(ids):
        return np.ones(len(ids), bool)
    out = np.zeros(len(ids), bool)
    out[first] = True
    return out


@dataclass
class Window:
    """Rows ``lo:hi`` of the case table: the cached rows of its cases (``cached``, located in
    the summary cache), the chunks to solve (``tasks``: table rows, the time grid or None,
    several loads), those not yet in (``remaining``), and the solved metrics arrived."""

    lo: int
    hi: int
    cached: Located
    cached_ids: pa.Array
    tasks: list[tuple[np.ndarray, np.ndarray | None, bool]]
    remaining: int = 0
    arrived: list[pa.Table] = field(default_factory=list)
    ids: pa.Array = field(default_factory=lambda: pa.array([], pa.string()))  # its rows' ids

    @property
    def complete(self) -> bool:
        return self.remaining == 0

    def frame(
        self,
        table: pd.DataFrame,
        cache: ResultCache,
        earlier: pa.Table | None,
        mass_reference: str,
        schema: pa.Schema,
    ) -> tuple[pa.Table, pa.Table]:
        """The window's summary rows as an Arrow table of ``schema`` (the case table's columns
        and every case's metrics, in the table's order; a float NaN as a null, as pandas
        writes it) and its metrics; ``earlier`` holds the metrics of cases whose first
        occurrence was in an earlier window. Each row's metrics are found by ``case_id`` in
        Arrow, the last of a case's rows if it has several (no DataFrame between). Frees
        what the window held.

        Raises
        ------
        RuntimeError
            A case's metrics are nowhere (a cached chunk became unreadable during the run).
        ValueError
            The columns do not match ``schema``.
        """
        parts = [t.select(METRICS_SCHEMA.names) for t in self.arrived]
        if len(self.cached):
            got = cache.read(self.cached)
            if got is not None:
                parts.insert(0, got.select(METRICS_SCHEMA.names).cast(METRICS_SCHEMA))
        if earlier is not None and earlier.num_rows:
            parts.insert(0, earlier)
        self.arrived, self.cached = [], Located.empty()
        metrics = (
            pa.concat_tables(parts) if parts else METRICS_SCHEMA.empty_table()
        ).combine_chunks()
        n, ids = metrics.num_rows, self.ids
        last = metrics["case_id"].take(pa.array(np.arange(n - 1, -1, -1)))  # the last wins
        at = pc.index_in(ids, value_set=last)
        if at.null_count:
            lost = ids.filter(pc.is_null(at))[0].as_py()
            raise RuntimeError(f"the result of case {lost} went missing during the run")
        found = metrics.take(pa.array((n - 1) - at.to_numpy(zero_copy_only=False)))
        names = [c for c in table.columns if c not in ("timeseries", "case_id")]
        check_columns({"case_id", "mass_reference", *names, *METRICS_SCHEMA.names}, schema)
        head = pa.Table.from_pandas(
            table.iloc[self.lo : self.hi][names],
            schema=pa.schema([schema.field(c) for c in names]),
            preserve_index=False,
        )
        cols = {c: head.column(c) for c in names}
        cols["case_id"] = pa.chunked_array([ids], pa.string())
        for name in METRICS_SCHEMA.names[1:]:
            cols[name] = _nan_as_null(found.column(name))
        cols["mass_reference"] = pa.chunked_array(
            [pa.nulls(len(ids), pa.string()).fill_null(mass_reference)]
        )
        out = pa.Table.from_arrays([cols[c] for c in schema.names], schema=schema)
        return out, metrics


def _nan_as_null(column: pa.ChunkedArray) -> pa.ChunkedArray:
    """A float column's NaN as nulls (what ``pa.Table.from_pandas`` makes of them)."""
    if not pa.types.is_floating(column.type):
        return column
    nan = pc.is_nan(column)
    return pc.if_else(nan, pa.scalar(None, column.type), column) if pc.any(nan).as_py() else column


def plan(
    table: pd.DataFrame,
    ids: pa.Array,
    first: np.ndarray,
    force: np.ndarray,
    cache: ResultCache,
    rows: int,
    groups_of,
) -> list[Window]:
    """The windows of ``table`` (``rows`` table rows each): per window, its cases' first
    occurrences looked up in the summary ``cache`` (one index query), those held and not
    ``force``-d (their series or per-load rows are missing) to be read when it is written, the
    others split into chunks by ``groups_of(todo_rows)`` (which returns ``(rows, tau,
    several)`` per chunk)."""
    out = []
    for lo in range(0, len(table), rows):
        hi = min(len(table), lo + rows)
        fw = lo + np.flatnonzero(first[lo:hi])
        held = np.zeros(fw.size, bool)
        located = Located.empty()
        if cache.enabled and fw.size:
            located = cache.locate(ids.take(pa.array(fw)))
            held[located.positions] = True
        use = held & ~force[fw]
        cached = located.take(use[located.positions])
        todo = fw[~use]
        tasks = groups_of(todo) if todo.size else []
        held_ids = ids.take(pa.array(fw[use]))
        window = Window(lo, hi, cached, held_ids, tasks, len(tasks), ids=ids.slice(lo, hi - lo))
        out.append(window)
    return out
