"""Solve a run's cases: what the cache holds is looked up, the rest goes in chunks to joblib
workers (loky, threads, or Dask), and every chunk is stored as it arrives.

The parent splits the cases that the cache does not hold into chunks of plain arrays
(:func:`pipeline.solve.chunk_inputs`), workers run :func:`pipeline.solve.solve_chunk` on a
chunk each and return plain arrays, and the parent stores every chunk in the cache as it
arrives, so that a run that is stopped keeps what it had finished. With ``runner.*`` this is
the run stage's pool of processes; :func:`hull_pool` lends the same kind of pool to the
config's hull computations (:mod:`pipeline.ships`).
"""

from __future__ import annotations

import contextlib
import logging
import sys
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import joblib
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
from tqdm import tqdm

from shipmodel import PHASES, TIMESERIES

from . import solve
from .cache import ResultCache
from .ships import Mapper
from .solve import (
    LOAD_COLUMNS,
    LOAD_SERIES_COLUMNS,
    METRIC_COLUMNS,
    SERIES_COLUMNS,
    LoadIndex,
    chunk_inputs,
)
from .spec import StudySpec
from .tables import load_series_schema, loads_schema, summary_schema, timeseries_schema

__all__ = ["Interrupted", "Solved", "hull_pool", "solve_cases", "stop_workers"]

log = logging.getLogger("shipstudy")


def _chunks(n: int, size: int, workers: int = 1) -> Iterator[slice]:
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


@contextlib.contextmanager
def _backend(spec: StudySpec):
    """joblib's backend for the run: loky/threading as configured, or Dask (a local cluster
    when ``runner.address`` is null, else the given scheduler)."""
    r = spec.runner
    if r.backend != "dask":
        with joblib.parallel_config(backend=r.backend, n_jobs=r.n_jobs):
            yield
        return
    from dask.distributed import Client, LocalCluster

    if r.address:
        client = Client(r.address)
        cluster = None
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


# The cache's tables: the summary's and the time series' own fields (units do not matter
# there: the cache holds the solver's numbers, whatever the unit system).
_SUMMARY = summary_schema("US")
_TIMESERIES = timeseries_schema("US")
METRICS_SCHEMA = pa.schema(
    [_SUMMARY.field(k) for k in ("case_id",) + METRIC_COLUMNS + ("status", "message")]
)
SERIES_SCHEMA = pa.schema(
    [_TIMESERIES.field("case_id")] + [_TIMESERIES.field(k) for k in SERIES_COLUMNS]
)


#: With the cache off, the metrics of up to this many solved cases stay in memory (about
#: 0.3 kB a case); beyond, they go to the run's scratch store, as the failed cases always do.
HELD_ROWS = 65536
#: A run with at most this many cases to solve solves them in this process: starting the
#: workers (seconds, when they are not running yet) or even handing a warm worker a chunk
#: and collecting it (tens of ms) would cost more than the second core saves.
PARENT_CASES = 32


def _arrow(arrays: dict[str, np.ndarray], schema: pa.Schema, rows: np.ndarray) -> pa.Table:
    """The ``rows`` (a mask) of a chunk's arrays as an Arrow table of ``schema`` (straight
    from numpy: no DataFrame in between)."""
    cols = [pa.array(arrays[f.name][rows], type=f.type) for f in schema]
    return pa.Table.from_arrays(cols, schema=schema)


def _series_frame(
    case_id: np.ndarray, tau: np.ndarray, series: dict[str, np.ndarray]
) -> pd.DataFrame:
    n, q = series["z"].shape
    df = {"case_id": np.repeat(case_id, q), "tau": np.tile(tau, n)}
    for k in TIMESERIES:
        df[k] = series[k].ravel()
    df["phase"] = pd.Categorical.from_codes(series["phase"].ravel(), categories=list(PHASES))
    return pd.DataFrame(df)


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during the solve: ``kept`` of the ``total`` cases are in the cache (solved
    before or stored by this run before the interrupt); the workers have been stopped."""

    def __init__(self, kept: int, total: int, cache: bool) -> None:
        super().__init__(kept, total)
        self.kept, self.total, self.cache = kept, total, cache


@dataclass
class Solved:
    """What :func:`solve_cases` returns: the stores holding every case's metrics row
    (looked up with :meth:`metrics_for`, never all held at once); the metrics of the failed
    cases; the long time series (or None); per-load rows of the several-loads cases and
    their series (or None); the ``solved``, ``cached`` and ``failed`` counts; and, with the
    cache off, the metrics of up to :data:`HELD_ROWS` cases held in memory (Arrow tables)
    instead of written to the run's scratch store and read back."""

    stores: list[ResultCache]
    failed: pd.DataFrame
    series: pd.DataFrame | None
    loads: pd.DataFrame | None
    load_series: pd.DataFrame | None
    counts: dict[str, int]
    held: list[pa.Table] = field(default_factory=list)

    def metrics_for(self, case_ids: np.ndarray) -> pd.DataFrame:
        """One metrics row per id of ``case_ids`` (a dataset scan with a ``case_id`` filter
        over the chunks that hold this run's cases, and the same filter on those held)."""
        parts = [t for store in self.stores for t in store.lookup(case_ids)]
        if self.held:
            want = pa.array(np.asarray(case_ids, dtype=object), pa.string())
            parts += [t.filter(pc.is_in(t["case_id"], value_set=want)) for t in self.held]
        if not parts:
            return METRICS_SCHEMA.empty_table().to_pandas()
        df = pa.concat_tables(parts).to_pandas()
        return df.drop_duplicates("case_id", keep="last", ignore_index=True)


def _load_cache_schemas() -> tuple[pa.Schema, pa.Schema]:
    loads, series = loads_schema("US"), load_series_schema("US")
    return (
        pa.schema([loads.field(k) for k in ("case_id",) + LOAD_COLUMNS + ("status",)]),
        pa.schema([series.field(k) for k in ("case_id",) + LOAD_SERIES_COLUMNS]),
    )


LOADS_SCHEMA, LOAD_SERIES_SCHEMA = _load_cache_schemas()


def _tasks(cases: pd.DataFrame, loads: LoadIndex, spec: StudySpec, groups) -> Iterator[tuple]:
    """The chunks to solve, built one at a time (joblib draws them as workers free up), so
    that the inputs of every chunk are never all in memory."""
    workers = max(1, spec.runner.n_jobs)
    for rows, tau, is_several in groups:
        size = spec.runner.chunk_size
        if is_several:
            size = max(1, size // 2)
        for sl in _chunks(len(rows), size, workers):
            inputs = chunk_inputs(cases, loads, rows[sl], spec.mass_reference)
            yield (solve.solve_chunk, inputs, tau)  # looked up here: a test may replace it


def stop_workers() -> None:
    """Terminate loky's worker processes (after Ctrl-C a worker would otherwise finish, or
    never finish, its chunk after the parent has gone)."""
    from joblib.externals.loky import reusable_executor

    executor = getattr(reusable_executor, "_executor", None)  # the one joblib reuses
    if executor is not None:
        executor.shutdown(wait=True, kill_workers=True)


def solve_cases(
    cases: pd.DataFrame,
    spec: StudySpec,
    series_ids: set[str],
    scratch: Path,
    loads: pd.DataFrame | None = None,
) -> Solved:
    """Solve the unique cases of ``cases`` (one row per ``case_id``).

    Parameters
    ----------
    cases : case rows with the inputs (``case_id, model, m, x0, v0`` and the ship columns)
    spec : the study (solver, runner, cache location)
    series_ids : case ids whose time series on ``spec.tau`` are wanted
    scratch : a folder of this run for the metrics that the cache does not keep (failed
        cases; every case when ``runner.cache=false``); the caller removes it
    loads : the load table (:func:`pipeline.expand.expand_cases`): the loads of the
        several-loads cases, keyed by ``case_id``; a case without rows there is the paper's
        model (one load at constant speed from ``t = 0``, from its row)

    Raises
    ------
    Interrupted
        Ctrl-C while solving, after the workers are stopped.
    """
    cache_root = spec.results_dir / ".cache"
    settings = asdict(spec.solver)
    enabled = spec.runner.cache
    m_cache = ResultCache(cache_root, "summary", spec.solver, enabled=enabled)
    s_cache = ResultCache(cache_root, "series", spec.solver, spec.tau, enabled=enabled)
    l_cache = ResultCache(cache_root, "loads", spec.solver, enabled=enabled)
    ls_cache = ResultCache(cache_root, "load_series", spec.solver, spec.tau, enabled=enabled)
    run_store = ResultCache(cache_root, "summary", spec.solver, folder=scratch)
    # the ids as one Arrow array (no Python object per case: 10^6 cases stay small)
    ids = pa.array(cases["case_id"], pa.string())
    load_index = LoadIndex(cases, loads)
    several = load_index.several
    several_ids = ids.filter(pa.array(several)).to_pylist() if several.any() else []

    def among(values) -> np.ndarray:
        have = pa.array(np.asarray(values, dtype=object), pa.string())
        return pc.is_in(ids, value_set=have).to_numpy(zero_copy_only=False)

    series_sorted = np.array(sorted(series_ids), dtype=object)
    wants_s = among(series_sorted) if series_ids else np.zeros(len(ids), bool)
    cached_s = s_cache.load(series_sorted) if series_ids else None
    cached_l = l_cache.load(several_ids) if several.any() else None
    cached_ls = ls_cache.load(series_sorted) if series_ids and several.any() else None
    todo = ~pc.is_in(ids, value_set=m_cache.ids(ids)).to_numpy(zero_copy_only=False)
    if series_ids:
        todo |= wants_s & ~among([] if cached_s is None else cached_s["case_id"].unique())
    if several.any():
        todo |= several & ~among([] if cached_l is None else cached_l["case_id"].unique())
        if series_ids:
            have = [] if cached_ls is None else cached_ls["case_id"].unique()
            todo |= several & wants_s & ~among(have)

    # chunks mix models and speeds (ordered by the hash), so that they cost about the same and
    # the workers stay balanced; a case's result does not depend on its chunk
    order = np.flatnonzero(todo)
    order = order[pc.sort_indices(ids.take(pa.array(order))).to_numpy()]
    w, sev = wants_s[order], several[order]
    # time-series cases in their own chunks (they also return series); several-loads cases
    # in chunks of half the size (their solver keeps every step of a case in memory, about
    # 0.13 MB: a worker peaks near 215 MB on 1,000 launch cases), yet large enough to amortise
    # the solver's per-group overhead (a launch case costs 578 us in a batch of 500, 550 in
    # one of 1,000, 478 in one of 2,000); as many chunks as a multiple of the workers
    groups = [
        (order[~w & ~sev], None, False),
        (order[w & ~sev], spec.tau, False),
        (order[~w & sev], None, True),
        (order[w & sev], spec.tau, True),
    ]
    series_parts = [] if cached_s is None else [cached_s]
    load_parts = [] if cached_l is None else [cached_l]
    lseries_parts = [] if cached_ls is None else [cached_ls]
    failed_parts: list[pd.DataFrame] = []
    held: list[pa.Table] = []  # cache off: this run's metrics, up to HELD_ROWS rows
    load_chunks: list[dict[str, np.ndarray]] = []  # the per-load rows solved by this run
    n_held = 0
    failed = 0
    n_todo = int(todo.sum())

    def take(res: dict[str, Any]) -> int:
        """Store one solved chunk; returns its number of cases."""
        nonlocal failed, n_held
        m = res["metrics"]
        ok = m["status"] == "ok"
        failed += int((~ok).sum())
        # the per-load rows and the series first: a cached summary row implies them
        if res["loads"] is not None:
            l_ok = res["loads"]["status"] == "ok"
            if enabled:
                l_cache.store(pd.DataFrame(res["loads"])[l_ok], LOADS_SCHEMA)
            load_chunks.append(res["loads"])  # one frame of them all at the end
            if res["load_series"] is not None:
                lsdf = pd.DataFrame(res["load_series"])
                if enabled:  # rows per (case, load), tau innermost
                    ls_cache.store(lsdf[np.repeat(l_ok, spec.tau.size)], LOAD_SERIES_SCHEMA)
                lseries_parts.append(lsdf)
        if res["series"] is not None:
            sdf = _series_frame(m["case_id"], spec.tau, res["series"])
            if enabled:
                s_cache.store(sdf[np.repeat(ok, spec.tau.size)], SERIES_SCHEMA)
            series_parts.append(sdf)
        n_ok = int(ok.sum())
        if enabled:
            m_cache.store(pd.DataFrame(m)[ok], METRICS_SCHEMA)
        elif n_held + n_ok <= HELD_ROWS:  # no file to write and read back
            held.append(_arrow(m, METRICS_SCHEMA, ok))
            n_held += n_ok
        else:
            run_store.store(pd.DataFrame(m)[ok], METRICS_SCHEMA)
        if n_ok < ok.size:
            bad = pd.DataFrame(m)[~ok]
            run_store.store(bad, METRICS_SCHEMA)
            failed_parts.append(bad)
        return int(ok.size)

    if n_todo:
        show = spec.runner.progress and sys.stderr.isatty()
        results = None
        here = n_todo <= PARENT_CASES and spec.runner.backend != "dask"
        try:
            with (
                contextlib.nullcontext() if here else _backend(spec),
                tqdm(
                    total=n_todo,
                    unit="case",
                    disable=not show,
                    file=sys.stderr,
                    delay=1.0,
                    mininterval=0.5,
                ) as bar,
            ):
                tasks = _tasks(cases, load_index, spec, groups)
                if here:
                    log.info(
                        "solving the %d case(s) in this process (at most %d: starting workers "
                        "would cost more than they save)",
                        n_todo,
                        PARENT_CASES,
                    )
                    results = (fn(inputs, settings, tau) for fn, inputs, tau in tasks)
                else:
                    results = joblib.Parallel(return_as="generator_unordered")(
                        joblib.delayed(fn)(inputs, settings, tau) for fn, inputs, tau in tasks
                    )
                for res in results:
                    bar.update(take(res))
        except KeyboardInterrupt:
            with warnings.catch_warnings():
                # joblib's notice that the chunks in flight were cancelled: they are, on purpose
                warnings.filterwarnings(
                    "ignore", r".*tasks which were still being processed", UserWarning
                )
                if results is not None:
                    results.close()  # its cleanup warns; here, not when it is collected later
                if spec.runner.backend == "loky" and not here:
                    stop_workers()
            kept = len(ids) - n_todo + (m_cache.stored if enabled else 0)
            raise Interrupted(kept, len(ids), enabled) from None
    series = None
    if series_ids:
        series = pd.concat(series_parts, ignore_index=True)
        series = series[series["case_id"].isin(series_ids)].drop_duplicates(
            ["case_id", "tau"], keep="last"
        )
    loads = lseries = None
    if several.any():
        # every part holds asked-for cases only (the cache's rows were looked up by id, the
        # chunks solved cases of this run): a row solved now replaces its cached one
        if load_chunks:
            load_parts.append(
                pd.DataFrame(
                    {k: np.concatenate([c[k] for c in load_chunks]) for k in load_chunks[0]}
                )
            )
        loads = pd.concat(load_parts, ignore_index=True)
        if len(load_parts) > 1:
            loads = loads.drop_duplicates(["case_id", "load"], keep="last", ignore_index=True)
        if series_ids and lseries_parts:
            lseries = pd.concat(lseries_parts, ignore_index=True)
            lseries = lseries[lseries["case_id"].isin(series_ids)].drop_duplicates(
                ["case_id", "load", "tau"], keep="last"
            )
    counts = {"solved": n_todo, "cached": len(ids) - n_todo, "failed": failed}
    failed_df = (
        pd.concat(failed_parts, ignore_index=True)
        if failed_parts
        else METRICS_SCHEMA.empty_table().to_pandas()
    )
    stores = [m_cache, run_store] if enabled else [run_store]
    return Solved(stores, failed_df, series, loads, lseries, counts, held)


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
