"""Case and load tables -> solved metrics and time series: one chunk solver in joblib workers.

The parent splits the cases that the cache does not hold into chunks of plain arrays (each
case's ship, and its loads padded to the chunk's most; no JSON), workers run
:func:`solve_chunk` (:func:`shipmodel.solve`, for cases with any number of loads) on a chunk
each and return plain arrays (failures as values, with a status and a message), and the parent
stores every chunk in the cache as it arrives. There is no physics here: the solver sets every
metric, ``t_end`` included.
"""

from __future__ import annotations

import contextlib
import logging
import sys
import warnings
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import joblib
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
from tqdm import tqdm

from shipmodel import METRICS, PHASES, TIMESERIES, LoadCases, SolverSettings, solve
from shipmodel.solver import DEPARTURES, LOAD_METRICS, LOAD_TIMESERIES

from .cache import ResultCache
from .config import StudySpec
from .expand import SHIP_COLUMNS
from .tables import load_series_schema, loads_schema, summary_schema, timeseries_schema

__all__ = [
    "LOAD_COLUMNS",
    "LOAD_SERIES_COLUMNS",
    "METRIC_COLUMNS",
    "SERIES_COLUMNS",
    "Interrupted",
    "Solved",
    "solve_cases",
    "stop_workers",
    "solve_chunk",
    "chunk_inputs",
    "LoadIndex",
    "LOAD_INPUTS",
]

log = logging.getLogger("shipstudy")

#: Solver outputs of the summary (mass_ratio and v0_norm come from the case table).
METRIC_COLUMNS: tuple[str, ...] = tuple(
    k for k in METRICS if k not in ("mass_ratio", "v0_norm")
) + ("t_end",)
SERIES_COLUMNS: tuple[str, ...] = ("tau",) + TIMESERIES + ("phase",)
#: Solver outputs per load (``loads.parquet``, besides the loads' description).
LOAD_COLUMNS: tuple[str, ...] = ("load",) + LOAD_METRICS
LOAD_SERIES_COLUMNS: tuple[str, ...] = ("load", "tau", "t") + LOAD_TIMESERIES


#: The per-load inputs of a chunk: ``(N, n_loads)`` arrays, the cases with fewer loads padded
#: (``present`` False, the rest 0), as the fields of :class:`shipmodel.LoadCases`.
LOAD_INPUTS: tuple[str, ...] = (
    "is_mass",
    "m",
    "x0",
    "v0",
    "acc",
    "t_start",
    "h",
    "driven",
    "present",
)


def _load_cases(inputs: dict[str, np.ndarray]) -> LoadCases:
    """The chunk's cases for the solver, built from its arrays by the dataclass itself (the
    loads were checked when the config was loaded: each a valid DeckLoad on its ship)."""
    return LoadCases(
        **{k: inputs[k] for k in SHIP_COLUMNS},
        M_ref=inputs["M_ref"],
        **{k: inputs[k] for k in LOAD_INPUTS},
    )


def _metrics_ok(metrics: dict[str, np.ndarray], several: np.ndarray) -> np.ndarray:
    """Cases whose metrics are all finite (``tau_sep`` is NaN by definition when attached;
    for the ``several`` cases, the free-phase maxima are NaN when a load stays on the
    deck)."""
    ok = np.ones(metrics["z_st"].shape, bool)
    skip = ("separated", "tau_sep", "n_steps", "t_end")
    free = ("z_max_norm_free", "theta_absmax_norm_free")
    for k in METRIC_COLUMNS:
        if k in skip:
            continue
        finite = np.isfinite(metrics[k])
        ok &= (finite | several) if k in free else finite
    return ok


def _empty_results(n: int, n_loads: int, tau: np.ndarray | None):
    """NaN metrics, per-load metrics and, with ``tau``, series of ``n`` cases, to fill case
    by case."""
    metrics = {k: np.full(n, np.nan) for k in METRIC_COLUMNS}
    metrics["separated"] = np.zeros(n, bool)
    metrics["n_steps"] = np.zeros(n, np.int64)
    lm = {k: np.full((n, n_loads), np.nan) for k in LOAD_METRICS}
    lm["separated"] = np.zeros((n, n_loads), bool)
    lm["departure"] = np.full((n, n_loads), DEPARTURES.index("stays"), np.int8)
    series = lseries = None
    if tau is not None:
        series = {k: np.full((n, tau.size), np.nan) for k in TIMESERIES}
        series["phase"] = np.zeros((n, tau.size), np.int8)
        lseries = {k: np.full((n, n_loads, tau.size), np.nan) for k in LOAD_TIMESERIES}
        lseries["on_deck"] = np.zeros((n, n_loads, tau.size), bool)
    return metrics, lm, series, lseries


def _one_by_one(n: int, solve_one, store) -> tuple[np.ndarray, np.ndarray]:
    """After a batch failed: ``store(i, solve_one(i))`` case by case, each failure recorded
    as the case's status and message instead of raised. Returns ``(status, message)``."""
    status = np.full(n, "ok", dtype=object)
    message = np.full(n, "", dtype=object)
    for i in range(n):
        try:
            one = solve_one(i)
        except Exception as err:  # noqa: BLE001 - recorded as the case's status
            status[i], message[i] = "failed", f"{type(err).__name__}: {err}"
            continue
        store(i, one)
    return status, message


def solve_chunk(
    inputs: dict[str, np.ndarray], settings: dict[str, Any], tau: np.ndarray | None
) -> dict[str, Any]:
    """Solve one chunk of cases with any number of loads (in a worker, or in the parent):
    per-case metrics and status, per-load metrics as long rows of the ``several`` cases, and
    the time series if ``tau``.

    ``inputs`` holds plain arrays only: ``case_id``, the ship's columns and ``M_ref`` per
    case, ``several`` (the case comes from a several-loads experiment: its per-load rows are
    kept, its free-phase maxima may be NaN) and the ``(N, n_loads)`` :data:`LOAD_INPUTS`.
    :func:`shipmodel.solve` solves them all (a single load at constant speed with the
    paper's calibration) and sets ``t_end``.

    A failure of the whole batch falls back to one case at a time, so that only the cases
    that really fail are marked ``failed`` (with the error's message); a case's result does
    not depend on the others in its batch, so the fallback changes nothing for the rest.
    """
    cases = _load_cases(inputs)
    several = np.asarray(inputs["several"], bool)
    solver = SolverSettings(**settings)
    n, n_loads = len(cases), cases.n_loads
    status = np.full(n, "ok", dtype=object)
    message = np.full(n, "", dtype=object)
    try:
        res = solve(cases, solver, tau)
        metrics, lm, series, lseries = res.metrics, res.load_metrics, res.series, res.load_series
    except Exception:  # noqa: BLE001 - isolated below, case by case
        metrics, lm, series, lseries = _empty_results(n, n_loads, tau)
        counts = cases.present.sum(axis=1)

        def store(i: int, one) -> None:
            k_i = counts[i]
            for k in METRIC_COLUMNS:
                metrics[k][i] = one.metrics[k][0]
            for k in LOAD_METRICS:
                lm[k][i, :k_i] = one.load_metrics[k][0, :k_i]
            if series is not None:
                for k in series:
                    series[k][i] = one.series[k][0]
                for k in lseries:
                    lseries[k][i, :k_i] = one.load_series[k][0, :k_i]

        status, message = _one_by_one(
            n, lambda i: solve(cases.take([i]), solver, tau), store
        )
    bad = (status == "ok") & ~_metrics_ok(metrics, several)
    status[bad], message[bad] = "failed", "non-finite result"
    out = {k: metrics[k] for k in METRIC_COLUMNS}
    out.update(case_id=inputs["case_id"], status=status, message=message)
    if series is not None:
        series = {k: series[k] for k in TIMESERIES + ("phase",)}
    per_load = long_series = None
    if several.any():  # long tables: one row per present load (and per tau)
        ci, li = np.nonzero(cases.present & several[:, None])
        per_load = {"case_id": inputs["case_id"][ci], "load": li.astype(np.int64)}
        for k in LOAD_METRICS:
            per_load[k] = lm[k][ci, li]
        per_load["departure"] = np.array(DEPARTURES, dtype=object)[per_load["departure"]]
        per_load["status"] = status[ci]
        if series is not None:
            q = tau.size
            long_series = {
                "case_id": np.repeat(inputs["case_id"][ci], q),
                "load": np.repeat(li.astype(np.int64), q),
                "tau": np.tile(tau, ci.size),
                "t": series["t"][ci].ravel(),
            }
            for k in LOAD_TIMESERIES:
                long_series[k] = lseries[k][ci, li].ravel()
    return {"metrics": out, "series": series, "loads": per_load, "load_series": long_series}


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


def _reference_mass(part: pd.DataFrame, mass_reference: str) -> np.ndarray:
    """M of each case from its own ship's columns (a ship sweep changes it): ``a``, or
    ``displacement / g0``, as ShipParameters.reference_mass."""
    if mass_reference == "virtual":
        return part["a"].to_numpy(float)
    return part["displacement"].to_numpy(float) / part["g0"].to_numpy(float)


class LoadIndex:
    """Where each case row's loads are in the load table: ``first`` (the row of its load 0;
    -1 for a case of the paper's model, whose one load is in its case row) and ``count``;
    and the load table's columns as arrays, gathered per chunk into padded arrays."""

    def __init__(self, cases: pd.DataFrame, loads: pd.DataFrame | None) -> None:
        n = len(cases)
        self.first = np.full(n, -1, np.int64)
        self.count = np.zeros(n, np.int64)
        self.cols: dict[str, np.ndarray] = {}
        if loads is None or not len(loads):
            return
        # a case's loads are consecutive rows, load 0 first; a case of two experiments has
        # them twice: the first copy
        start = np.flatnonzero(loads["load"].to_numpy() == 0)
        size = np.diff(np.append(start, len(loads)))
        ids = pd.Index(loads["case_id"].to_numpy(object)[start])
        keep = ~ids.duplicated()
        pos = ids[keep].get_indexer(cases["case_id"].to_numpy(object))
        has = pos >= 0
        self.first[has] = start[keep][pos[has]]
        self.count[has] = size[keep][pos[has]]
        self.cols = {
            "is_mass": loads["model"].to_numpy() == "mass",
            "acc": loads["a"].to_numpy(float),
            "driven": loads["driven"].to_numpy(bool),
        }
        for k in ("m", "x0", "v0", "t_start", "h"):
            self.cols[k] = loads[k].to_numpy(float)

    @property
    def several(self) -> np.ndarray:
        """The case rows with rows in the load table (the several-loads experiments')."""
        return self.count > 0

    def padded(self, rows: np.ndarray, part: pd.DataFrame) -> dict[str, np.ndarray]:
        """:data:`LOAD_INPUTS` of the case rows ``rows`` (``part`` their frame) as
        ``(len(rows), n_loads)`` arrays, ``n_loads`` the most loads of one of them; a case of
        the paper's model has its load in column 0, from its row (constant speed from
        ``t = 0``, not driven)."""
        first, count = self.first[rows], self.count[rows]
        several = count > 0
        j = np.arange(max(1, int(count.max(initial=0))))
        take = j < count[:, None]
        src = np.where(take, first[:, None] + j, 0)
        out = {}
        for k in LOAD_INPUTS[:-1]:
            if k in self.cols:
                col = self.cols[k]
                out[k] = np.where(take, col[src], np.zeros((), col.dtype))
            else:
                out[k] = np.zeros(take.shape, bool if k in ("is_mass", "driven") else float)
        out["present"] = take.copy()
        one = ~several
        if one.any():
            out["is_mass"][one, 0] = part["model"].to_numpy()[one] == "mass"
            for k in ("m", "x0", "v0"):
                out[k][one, 0] = part[k].to_numpy(float)[one]
            out["present"][one, 0] = True
        return out


def chunk_inputs(
    cases: pd.DataFrame, loads: LoadIndex, rows: np.ndarray, mass_reference: str
) -> dict[str, np.ndarray]:
    """The inputs of :func:`solve_chunk` for the case rows ``rows`` (positions in ``cases``,
    ``loads`` its :class:`LoadIndex`): plain arrays only, no JSON and no string but the ids."""
    part = cases.iloc[rows]
    inputs = {k: part[k].to_numpy(float) for k in SHIP_COLUMNS}
    inputs.update(
        M_ref=_reference_mass(part, mass_reference),
        case_id=part["case_id"].to_numpy(object),
        several=loads.several[rows],
        **loads.padded(rows, part),
    )
    return inputs


def _tasks(cases: pd.DataFrame, loads: LoadIndex, spec: StudySpec, groups) -> Iterator[tuple]:
    """The chunks to solve, built one at a time (joblib draws them as workers free up), so
    that the inputs of every chunk are never all in memory."""
    workers = max(1, spec.runner.n_jobs)
    for rows, tau, is_several in groups:
        size = spec.runner.chunk_size
        if is_several:
            size = max(1, size // 2)
        for sl in _chunks(len(rows), size, workers):
            yield (solve_chunk, chunk_inputs(cases, loads, rows[sl], spec.mass_reference), tau)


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
