"""Solve a run's cases: what the cache holds is looked up, the rest goes in chunks to joblib
workers (loky, threads, or Dask), and every chunk is stored, and its cases' summary rows
written, as it arrives.

The parent splits the case table into windows (:mod:`pipeline.windows`, one row group of
``summary.parquet`` each), looks each window's cases up in the cache, and hands those it does
not hold to the workers in chunks of plain arrays (:func:`pipeline.solve.chunk_inputs`);
workers run :func:`pipeline.solve.solve_chunk` on a chunk each and return plain arrays. Each
chunk is stored in the cache as it arrives, so that a run that is stopped at any moment keeps
every chunk that had arrived, and a window's summary rows are handed on (to be written) as
soon as it and the windows before it are complete: the summary is written while the workers
solve, never after them. With ``runner.*`` this is the run stage's pool; :func:`hull_pool`
lends the same kind of pool to the config's hull computations (:mod:`pipeline.ships`).
"""

from __future__ import annotations

import contextlib
import logging
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict
from typing import Any

import joblib
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc

from . import solve
from .cache import ResultCache
from .chunks import (
    LOAD_SERIES_SCHEMA,
    LOADS_SCHEMA,
    SERIES_SCHEMA,
    SOLVE_ROWS,
    by_value,
    case_id_bytes,
    metrics_table,
    pack,
    series_frame,
    solve_packed,
)
from .progress import Progress
from .ships import Mapper
from .solve import LoadIndex, chunk_inputs
from .spec import StudySpec
from .windows import METRICS_SCHEMA, Window, chunk_slices, first_occurrences, order_keys, plan

__all__ = [
    "Interrupted",
    "SchedulerUnreachable",
    "Solving",
    "hull_pool",
    "solve_cases",
    "stop_workers",
]

log = logging.getLogger("shipstudy")


class SchedulerUnreachable(ConnectionError):
    """The Dask scheduler of ``runner.address`` could not be reached (nothing was solved)."""

    def __init__(self, address: str, reason: str) -> None:
        self.address, self.reason = address, reason
        super().__init__(f"cannot reach the Dask scheduler at {address}: {reason}")


@contextlib.contextmanager
def _backend(spec: StudySpec):
    """joblib's backend for the run: loky/threading as configured, or Dask (a local cluster
    when ``runner.address`` is null, else the given scheduler).

    Raises
    ------
    SchedulerUnreachable
        ``runner.address`` names a scheduler that does not answer (within Dask's connect
        timeout, ``distributed.comm.timeouts.connect``).
    """
    r = spec.runner
    if r.backend != "dask":
        with joblib.parallel_config(backend=r.backend, n_jobs=r.n_jobs):
            yield
        return
    from dask.distributed import Client, LocalCluster

    if r.address:
        try:
            client = Client(r.address)
        except (OSError, TimeoutError) as err:
            reason = str(err).splitlines()[0] if str(err) else type(err).__name__
            raise SchedulerUnreachable(r.address, reason) from None
        cluster = None
        log.info("solving on the Dask scheduler at %s", r.address)
    else:
        cluster = LocalCluster(
            n_workers=r.n_jobs,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            host="127.0.0.1",
        )
        client = Client(cluster)
    try:
        with joblib.parallel_config(backend="dask", n_jobs=-1):
            yield
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


#: A run with at most this many cases to solve solves them in this process: starting the
#: workers (seconds, when they are not running yet) or even handing a warm worker a chunk
#: and collecting it (tens of ms) would cost more than the second core saves.
PARENT_CASES = 32


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during the run: ``kept`` of the ``total`` cases are in the cache (``stored`` of
    them by this run, every chunk that had arrived); the workers have been stopped."""

    def __init__(self, kept: int, total: int, cache: bool, stored: int = 0) -> None:
        super().__init__(kept, total)
        self.kept, self.total, self.cache, self.stored = kept, total, cache, stored


def stop_workers() -> None:
    """Terminate loky's worker processes (after Ctrl-C a worker would otherwise finish, or
    never finish, its chunk after the parent has gone)."""
    from joblib.externals.loky import reusable_executor

    executor = getattr(reusable_executor, "_executor", None)  # the one joblib reuses
    if executor is not None:
        executor.shutdown(wait=True, kill_workers=True)


class Solving:
    """A run's solve, driven by iterating :meth:`summary_parts`: the summary's windows, in the
    case table's order, each as soon as it is complete. Once they are all out, the counts
    (``solved``, ``cached``, ``failed``), the failed cases' metrics, the long time series and
    the per-load rows (or None) are set. :meth:`close` commits the caches' index and releases
    them; :meth:`interrupted` is what to raise on Ctrl-C.

    Parameters
    ----------
    table : the case table (every row, a case of two experiments twice, with ``timeseries``)
    spec : the study (solver, runner, cache location)
    series_ids : case ids whose time series on ``spec.tau`` are wanted
    loads : the load table (:func:`pipeline.expand.expand_cases`): the loads of the
        several-loads cases, keyed by ``case_id``; a case without rows there is the paper's
        model (one load at constant speed from ``t = 0``, from its row)
    rows : table rows per window (a row group of the summary)
    """

    def __init__(
        self,
        table: pd.DataFrame,
        spec: StudySpec,
        series_ids: set[str],
        loads: pd.DataFrame | None,
        rows: int,
    ) -> None:
        self.table, self.spec, self.rows = table, spec, rows
        self.series_ids = series_ids
        root, solver = spec.results_dir / ".cache", spec.solver
        self.enabled = on = spec.runner.cache
        self.m_cache = ResultCache(root, "summary", solver, enabled=on)
        self.s_cache = ResultCache(root, "series", solver, spec.tau, enabled=on)
        self.l_cache = ResultCache(root, "loads", solver, enabled=on)
        self.ls_cache = ResultCache(root, "load_series", solver, spec.tau, enabled=on)
        # the ids as one Arrow array (no Python object per case: 10^6 cases stay small)
        self.ids = pa.array(table["case_id"], pa.string())
        self.keys = order_keys(self.ids)  # sorted as the ids
        self.first = first_occurrences(self.ids, self.keys)
        self.load_index = LoadIndex(table, loads)
        rid = table.get("radiation_id")
        self.cummins = np.zeros(len(table), bool) if rid is None else rid.to_numpy(object) != ""
        self.windows: list[Window] = []
        self.planned = False
        self.no_scheduler: str | None = None  # why runner=dask contacted no scheduler
        self.counts = {"solved": 0, "cached": 0, "failed": 0}
        self.failed = METRICS_SCHEMA.empty_table().to_pandas()
        self.series = self.loads = self.load_series = None
        self.n_cases = int(self.first.sum())

    # --- planning ---------------------------------------------------------------------------

    def _among(self, values) -> np.ndarray:
        have = pa.array(np.asarray(values, dtype=object), pa.string())
        return pc.is_in(self.ids, value_set=have).to_numpy(zero_copy_only=False)

    def _plan(self) -> None:
        """Look up the series and per-load rows (all of them: they are few), then each
        window's summary rows, and split what is missing into chunks."""
        ids = self.ids
        several = self.load_index.several
        series_sorted = np.array(sorted(self.series_ids), dtype=object)
        self.wants_s = self._among(series_sorted) if self.series_ids else np.zeros(len(ids), bool)
        several_ids = ids.filter(pa.array(several & self.first)) if several.any() else []
        cached_s = self.s_cache.load(series_sorted) if self.series_ids else None
        cached_l = self.l_cache.load(several_ids) if several.any() else None
        cached_ls = self.ls_cache.load(series_sorted) if self.series_ids and several.any() else None
        force = np.zeros(len(ids), bool)  # a cached summary row, but not its other rows
        if self.series_ids:
            force |= self.wants_s & ~self._among(_ids_of(cached_s))
        if several.any():
            force |= several & ~self._among(_ids_of(cached_l))
            if self.series_ids:
                force |= several & self.wants_s & ~self._among(_ids_of(cached_ls))
        self.series_parts = [] if cached_s is None else [cached_s]
        self.load_parts = [] if cached_l is None else [cached_l]
        self.lseries_parts = [] if cached_ls is None else [cached_ls]
        self.windows = plan(
            self.table, ids, self.first, force, self.m_cache, self.rows, self._groups
        )
        self.n_todo = sum(
            int(r.size) for w in self.windows for r, _, _ in w.tasks
        )  # chunks hold distinct first occurrences
        # which window each chunk belongs to: by its first case's row
        self.owner = {int(r[0]): k for k, w in enumerate(self.windows) for r, _, _ in w.tasks}
        dup = ~self.first
        self.dup_ids = pc.unique(ids.filter(pa.array(dup))) if dup.any() else None
        self.counts = {"solved": self.n_todo, "cached": self.n_cases - self.n_todo, "failed": 0}
        self.planned = True

    def _groups(self, todo: np.ndarray) -> list[tuple[np.ndarray, np.ndarray | None, bool]]:
        """The chunks of a window's rows to solve, mixing models and speeds (in hash order:
        chunks of about the same cost; a case's result does not depend on its chunk), as many
        as a multiple of the workers. The paper's cheap cases (one load, constant radiation,
        no series) in chunks of ``runner.chunk_size`` (the parent's cost is per chunk); the
        time-series (~65 kB of results a case), Cummins (~10 times the cost) and several-loads
        cases (a landing ~40 times) in their own, of at most :data:`~pipeline.chunks.SOLVE_ROWS`
        (several-loads: half): a worker's memory, the progress lines and Ctrl-C as before."""
        spec = self.spec
        if self.keys is not None:
            order = todo[np.argsort(self.keys[todo], kind="stable")]
        else:
            order = todo[pc.sort_indices(self.ids.take(pa.array(todo))).to_numpy()]
        w, sev = self.wants_s[order], self.load_index.several[order]
        dear = w | sev | self.cummins[order]
        groups = [
            (order[~dear], None, False),
            (order[dear & ~w & ~sev], None, False),  # Cummins cases
            (order[w & ~sev], spec.tau, False),
            (order[~w & sev], None, True),
            (order[w & sev], spec.tau, True),
        ]
        workers = max(1, spec.runner.n_jobs)
        out = []
        for k, (rows, tau, is_several) in enumerate(groups):
            size = spec.runner.chunk_size if k == 0 else min(spec.runner.chunk_size, SOLVE_ROWS)
            if is_several:
                size = max(1, size // 2)
            out += [(rows[sl], tau, is_several) for sl in chunk_slices(len(rows), size, workers)]
        return out

    def _tasks(self, here: bool) -> Iterator[tuple]:
        """The chunks to solve, window by window, built one at a time (joblib draws them as
        workers free up), so that the inputs of every chunk are never all in memory; packed
        (:func:`pipeline.chunks.pack`), the chunk solver pickled once for worker processes."""
        radiation = {k: run.model for k, run in self.spec.radiation_runs.items()}
        index, ref = self.load_index, self.spec.mass_reference
        fn = solve.solve_chunk  # looked up here: a test may replace it
        if not here and self.spec.runner.backend != "threading":
            fn = by_value(fn)
        for w in self.windows:
            for rows, tau, _ in w.tasks:
                key = len(self.chunk_rows)
                self.chunk_rows.append(rows)
                ids = case_id_bytes(self.ids.take(pa.array(rows)))
                inputs = chunk_inputs(self.table, index, rows, ref, radiation)
                yield (fn, pack(inputs, key, ids), tau)

    # --- the solve --------------------------------------------------------------------------

    def summary_parts(self, schema: pa.Schema) -> Iterator[pa.Table]:
        """The summary (tables of ``schema``: :func:`pipeline.tables.summary_schema`), window
        by window, in the case table's order, each as soon as it and those before it are
        complete; the cases are solved meanwhile.

        Raises
        ------
        Interrupted
            Ctrl-C, after the workers are stopped (what had arrived is in the cache).
        SchedulerUnreachable
            ``runner=dask`` with a ``runner.address`` that does not answer.
        """
        try:
            if not self.planned:
                self._plan()
            self.schema = schema
            yield from self._solve()
        except KeyboardInterrupt:
            raise self.interrupted() from None

    def _solve(self) -> Iterator[pa.Table]:
        spec, settings = self.spec, asdict(self.spec.solver)
        self.next = 0
        self.earlier: list[pa.Table] = []
        self.failed_parts: list[pd.DataFrame] = []
        self.load_chunks: list[dict[str, np.ndarray]] = []
        self.chunk_rows: list[np.ndarray] = []  # table rows of each chunk dispatched
        self.results = None
        here = self.n_todo <= PARENT_CASES and spec.runner.backend != "dask"
        if not self.n_todo:
            if spec.runner.backend == "dask":  # said in run.log and config.yaml (run.py)
                where = spec.runner.address or "a local cluster"
                self.no_scheduler = f"no Dask scheduler contacted ({where})"
                log.info("every case is in the cache: %s", self.no_scheduler)
            yield from self._ready()
            self._finish()
            return
        say = _say_progress
        with (
            contextlib.nullcontext() if here else _backend(spec),
            Progress(self.n_todo, say, show=spec.runner.progress) as progress,
        ):
            tasks = self._tasks(here)
            if here:
                log.info(
                    "solving the %d case(s) in this process (at most %d: starting workers "
                    "would cost more than they save)",
                    self.n_todo,
                    PARENT_CASES,
                )
                self.results = (solve_packed(fn, p, settings, tau) for fn, p, tau in tasks)
            else:  # dispatching starts here: the cached windows are written meanwhile
                self.results = joblib.Parallel(return_as="generator_unordered")(
                    joblib.delayed(solve_packed)(fn, p, settings, tau) for fn, p, tau in tasks
                )
            yield from self._ready()
            for res in self.results:
                progress.update(self._take(res))
                yield from self._ready()
        self.results = None
        if len(self.table) > self.rows and spec.runner.backend == "loky":
            stop_workers()  # idle while the other tables are written: give their memory back
        self._finish()

    def _take(self, res: dict[str, Any]) -> int:
        """Store one solved chunk and hand its metrics to its window; its number of cases."""
        spec, m = self.spec, res["metrics"]
        rows = self.chunk_rows[res["key"]]
        ids = self.ids.take(pa.array(rows))
        ok = m["status"] == "ok"
        self.counts["failed"] += int((~ok).sum())
        # the per-load rows and the series first: a cached summary row implies them
        if res["loads"] is not None:
            l_ok = res["loads"]["status"] == "ok"
            self.l_cache.store(pd.DataFrame(res["loads"])[l_ok], LOADS_SCHEMA)
            self.load_chunks.append(res["loads"])  # one frame of them all at the end
            if res["load_series"] is not None:
                lsdf = pd.DataFrame(res["load_series"])  # rows per (case, load), tau innermost
                self.ls_cache.store(lsdf[np.repeat(l_ok, spec.tau.size)], LOAD_SERIES_SCHEMA)
                self.lseries_parts.append(lsdf)
        if res["series"] is not None or not ok.all():
            m["case_id"] = ids.to_numpy(zero_copy_only=False)
        if res["series"] is not None:
            sdf = series_frame(m["case_id"], spec.tau, res["series"])
            self.s_cache.store(sdf[np.repeat(ok, spec.tau.size)], SERIES_SCHEMA)
            self.series_parts.append(sdf)
        metrics = metrics_table(m, ids)
        if ok.any():
            self.m_cache.store_table(metrics.filter(pa.array(ok)) if not ok.all() else metrics)
        if not ok.all():
            self.failed_parts.append(pd.DataFrame(m)[~ok])
        w = self.windows[self.owner[int(rows[0])]]
        w.arrived.append(metrics)
        w.remaining -= 1
        return int(ok.size)

    def _ready(self) -> Iterator[pa.Table]:
        """The complete windows next in order, as summary tables."""
        while self.next < len(self.windows) and self.windows[self.next].complete:
            w = self.windows[self.next]
            earlier = pa.concat_tables(self.earlier) if self.earlier else None
            ref = self.spec.mass_reference
            frame, metrics = w.frame(self.table, self.m_cache, earlier, ref, self.schema)
            if self.dup_ids is not None:  # kept for the later rows of the same cases
                keep = pc.is_in(metrics["case_id"], value_set=self.dup_ids)
                if pc.any(keep).as_py():
                    self.earlier.append(metrics.filter(keep))
            self.next += 1
            yield frame

    def _finish(self) -> None:
        """The failed cases, the series and the per-load rows, once every chunk is in."""
        for c in (self.s_cache, self.l_cache, self.ls_cache):  # their rows are all read
            c.close()
        if self.failed_parts:
            self.failed = pd.concat(self.failed_parts, ignore_index=True)
        series_ids = self.series_ids
        if series_ids:
            series = pd.concat(self.series_parts, ignore_index=True)
            self.series = series[series["case_id"].isin(series_ids)].drop_duplicates(
                ["case_id", "tau"], keep="last"
            )
        if self.load_index.several.any():
            # every part holds asked-for cases only (the cache's rows were looked up by id,
            # the chunks solved cases of this run): a row solved now replaces its cached one
            parts = self.load_parts
            if self.load_chunks:
                chunks = self.load_chunks
                parts.append(
                    pd.DataFrame({k: np.concatenate([c[k] for c in chunks]) for k in chunks[0]})
                )
            loads = pd.concat(parts, ignore_index=True)
            if len(parts) > 1:
                loads = loads.drop_duplicates(["case_id", "load"], keep="last", ignore_index=True)
            self.loads = loads
            if series_ids and self.lseries_parts:
                lseries = pd.concat(self.lseries_parts, ignore_index=True)
                self.load_series = lseries[lseries["case_id"].isin(series_ids)].drop_duplicates(
                    ["case_id", "load", "tau"], keep="last"
                )

    # --- stopping ---------------------------------------------------------------------------

    def interrupted(self) -> Interrupted:
        """Stop the workers, commit what arrived, and say how much of the study the cache
        holds now: counted in its index (a chunk written as the signal came is found there
        too), and how many of those cases this run stored."""
        results = getattr(self, "results", None)
        with warnings.catch_warnings():
            # joblib's notice that the chunks in flight were cancelled: they are, on purpose
            warnings.filterwarnings(
                "ignore", r".*tasks which were still being processed", UserWarning
            )
            if results is not None and hasattr(results, "close"):
                results.close()  # its cleanup warns; here, not when it is collected later
            if self.spec.runner.backend == "loky":
                stop_workers()
        stored = self.m_cache.stored
        self.close()
        if not self.enabled:
            return Interrupted(0, self.n_cases, False)
        kept = self.counts["cached"] + stored  # what is known without asking the index
        try:
            root = self.spec.results_dir / ".cache"
            with ResultCache(root, "summary", self.spec.solver) as cache:
                kept = len(cache.ids(self.ids.filter(pa.array(self.first))))
        except KeyboardInterrupt:  # a second Ctrl-C: what is known
            pass
        return Interrupted(kept, self.n_cases, True, stored)

    def close(self) -> None:
        """Commit the caches' queued index rows and release their namespaces."""
        for c in (self.m_cache, self.s_cache, self.l_cache, self.ls_cache):
            c.close()


def _ids_of(df: pd.DataFrame | None) -> np.ndarray:
    return np.array([], dtype=object) if df is None else df["case_id"].unique()


def _say_progress(line: str, to_stderr: bool) -> None:
    """A progress line into the run's log (``run.log``), and on stderr unless ``to_stderr`` is
    false (a terminal shows the bar instead; ``runner.progress=false``)."""
    log.info(line, extra={"file_only": not to_stderr})


def solve_cases(
    table: pd.DataFrame,
    spec: StudySpec,
    series_ids: set[str],
    loads: pd.DataFrame | None = None,
    rows: int = 65536,
) -> Solving:
    """The solve of ``table``'s cases (:class:`Solving`: iterate its ``summary_parts()``)."""
    return Solving(table, spec, series_ids, loads, rows)


def hull_pool(n_jobs: int) -> Mapper:
    """The run stage's :data:`pipeline.ships.Mapper`: the hulls of a study computed over up
    to ``n_jobs`` worker processes (joblib, loky, one BLAS thread each), one batch per
    worker, each its hulls in turn; here when there is one hull or one worker."""

    def mapper(fn: Callable[[list[Any]], list[Any]], jobs: Sequence[Any]) -> list[Any]:
        jobs = list(jobs)
        workers = max(1, min(n_jobs, len(jobs)))
        if workers == 1:
            return fn(jobs)
        batches = [jobs[i::workers] for i in range(workers)]
        with joblib.parallel_config(backend="loky", inner_max_num_threads=1):
            done = joblib.Parallel(n_jobs=workers)(joblib.delayed(fn)(b) for b in batches)
        out: list[Any] = [None] * len(jobs)
        for i, results in enumerate(done):
            out[i::workers] = results
        return out

    return mapper
