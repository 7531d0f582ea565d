"""Case table -> solved metrics and time series: the batch solver in joblib workers.

The parent splits the cases that the cache does not hold into chunks, workers run
:func:`shipmodel.solve_batch` on a chunk each and return plain arrays (failures as values, with
a status and a message), and the parent stores every chunk in the cache as it arrives.
"""

from __future__ import annotations

import contextlib
import logging
import sys
from collections.abc import Iterator
from dataclasses import asdict
from typing import Any

import joblib
import numpy as np
import pandas as pd
import pyarrow as pa
from tqdm import tqdm

from shipmodel import METRICS, PHASES, TIMESERIES, CaseArrays, SolverSettings, solve_batch

from .cache import ResultCache
from .config import StudySpec
from .expand import SHIP_COLUMNS
from .tables import summary_schema, timeseries_schema

__all__ = ["METRIC_COLUMNS", "SERIES_COLUMNS", "solve_cases", "solve_chunk"]

log = logging.getLogger("shipstudy")

#: Solver outputs of the summary (mass_ratio and v0_norm come from the case table).
METRIC_COLUMNS: tuple[str, ...] = tuple(k for k in METRICS if k not in ("mass_ratio", "v0_norm"))
SERIES_COLUMNS: tuple[str, ...] = ("tau",) + TIMESERIES + ("phase",)


def _case_arrays(inputs: dict[str, np.ndarray]) -> CaseArrays:
    return CaseArrays(
        **{k: inputs[k] for k in SHIP_COLUMNS},
        m=inputs["m"],
        x0=inputs["x0"],
        v0=inputs["v0"],
        is_mass=inputs["is_mass"],
        M_ref=inputs["M_ref"],
    )


def _metrics_ok(metrics: dict[str, np.ndarray]) -> np.ndarray:
    """Cases whose metrics are all finite (``tau_sep`` is NaN by definition when attached)."""
    ok = np.ones(metrics["z_st"].shape, bool)
    for k in METRIC_COLUMNS:
        if k in ("separated", "tau_sep", "n_steps"):
            continue
        ok &= np.isfinite(metrics[k])
    return ok


def solve_chunk(
    inputs: dict[str, np.ndarray], settings: dict[str, Any], tau: np.ndarray | None
) -> dict[str, Any]:
    """Solve one chunk in a worker: metrics and status per case, and time series if ``tau``.

    A failure of the whole batch falls back to one case at a time, so that only the cases
    that really fail are marked ``failed`` (with the error's message); a case's result does
    not depend on the others in its batch, so the fallback changes nothing for the rest.
    """
    cases = _case_arrays(inputs)
    solver = SolverSettings(**settings)
    n = len(cases)
    status = np.full(n, "ok", dtype=object)
    message = np.full(n, "", dtype=object)
    try:
        res = solve_batch(cases, solver, tau)
        metrics, series = res.metrics, res.series
    except Exception:  # noqa: BLE001 - isolated below, case by case
        metrics = {k: np.full(n, np.nan) for k in METRIC_COLUMNS}
        metrics["separated"] = np.zeros(n, bool)
        metrics["n_steps"] = np.zeros(n, np.int64)
        series = None
        if tau is not None:
            series = {k: np.full((n, tau.size), np.nan) for k in TIMESERIES}
            series["phase"] = np.zeros((n, tau.size), np.int8)
        for i in range(n):
            try:
                one = solve_batch(cases.take([i]), solver, tau)
            except Exception as err:  # noqa: BLE001 - recorded as the case's status
                status[i], message[i] = "failed", f"{type(err).__name__}: {err}"
                continue
            for k in METRIC_COLUMNS:
                metrics[k][i] = one.metrics[k][0]
            if series is not None:
                for k in series:
                    series[k][i] = one.series[k][0]
    bad = (status == "ok") & ~_metrics_ok(metrics)
    status[bad], message[bad] = "failed", "non-finite result"
    out = {k: metrics[k] for k in METRIC_COLUMNS}
    out.update(case_id=inputs["case_id"], status=status, message=message)
    return {"metrics": out, "series": series}


def _chunks(n: int, size: int) -> Iterator[slice]:
    for lo in range(0, n, size):
        yield slice(lo, min(n, lo + size))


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


def _series_frame(
    case_id: np.ndarray, tau: np.ndarray, series: dict[str, np.ndarray]
) -> pd.DataFrame:
    n, q = series["z"].shape
    df = {"case_id": np.repeat(case_id, q), "tau": np.tile(tau, n)}
    for k in TIMESERIES:
        df[k] = series[k].ravel()
    df["phase"] = pd.Categorical.from_codes(series["phase"].ravel(), categories=list(PHASES))
    return pd.DataFrame(df)


def solve_cases(
    cases: pd.DataFrame, spec: StudySpec, series_ids: set[str]
) -> tuple[pd.DataFrame, pd.DataFrame | None, dict[str, int]]:
    """Solve the unique cases of ``cases`` (one row per ``case_id``).

    Parameters
    ----------
    cases : case rows with the inputs (``case_id, model, m, x0, v0`` and the ship columns)
    spec : the study (solver, runner, cache location)
    series_ids : case ids whose time series on ``spec.tau`` are wanted

    Returns
    -------
    metrics : one row per case id: the solver's metrics, ``status`` and ``message``
    series : long table ``case_id, tau, t, ...`` for ``series_ids``, or None
    counts : ``solved``, ``cached`` and ``failed`` case counts
    """
    cache_root = spec.results_dir / ".cache"
    settings = asdict(spec.solver)
    enabled = spec.runner.cache
    m_cache = ResultCache(cache_root, "summary", spec.solver, enabled=enabled)
    s_cache = ResultCache(cache_root, "series", spec.solver, spec.tau, enabled=enabled)
    ids = cases["case_id"].to_numpy(object)
    cached_m = m_cache.load(ids)
    cached_s = s_cache.load(np.array(sorted(series_ids), dtype=object)) if series_ids else None
    have_m = set() if cached_m is None else set(cached_m["case_id"])
    have_s = set() if cached_s is None else set(cached_s["case_id"])
    wants_s = np.array([c in series_ids for c in ids])
    todo = np.array(
        [(c not in have_m) or (w and c not in have_s) for c, w in zip(ids, wants_s, strict=True)],
        bool,
    )

    M = spec.ship.reference_mass(spec.mass_reference)
    # chunks mix models and speeds (ordered by the hash), so that they cost about the same and
    # the workers stay balanced; a case's result does not depend on its chunk
    work = cases[todo].assign(_series=wants_s[todo]).sort_values("case_id", kind="stable")
    # time-series cases in their own chunks (they also return series)
    groups = [(work[~work["_series"]], None), (work[work["_series"]], spec.tau)]
    tasks = []
    for df, tau in groups:
        for sl in _chunks(len(df), spec.runner.chunk_size):
            part = df.iloc[sl]
            inputs = {k: part[k].to_numpy(float) for k in SHIP_COLUMNS + ("m", "x0", "v0")}
            inputs.update(
                is_mass=(part["model"].to_numpy() == "mass"),
                M_ref=np.full(len(part), M),
                case_id=part["case_id"].to_numpy(object),
            )
            tasks.append((inputs, tau))
    metrics_parts = [] if cached_m is None else [cached_m]
    series_parts = [] if cached_s is None else [cached_s]
    failed = 0
    n_todo = int(todo.sum())
    if tasks:
        show = spec.runner.progress and sys.stderr.isatty()
        with (
            _backend(spec),
            tqdm(
                total=n_todo,
                unit="case",
                disable=not show,
                file=sys.stderr,
                delay=1.0,
                mininterval=0.5,
            ) as bar,
        ):
            results = joblib.Parallel(return_as="generator_unordered")(
                joblib.delayed(solve_chunk)(inputs, settings, tau) for inputs, tau in tasks
            )
            for res in results:
                mdf = pd.DataFrame(res["metrics"])
                ok = mdf["status"] == "ok"
                failed += int((~ok).sum())
                m_cache.store(mdf[ok], METRICS_SCHEMA)
                metrics_parts.append(mdf)
                if res["series"] is not None:
                    sdf = _series_frame(res["metrics"]["case_id"], spec.tau, res["series"])
                    ok_ids = set(mdf.loc[ok, "case_id"])
                    s_cache.store(sdf[sdf["case_id"].isin(ok_ids)], SERIES_SCHEMA)
                    series_parts.append(sdf)
                bar.update(len(mdf))
    metrics = pd.concat(metrics_parts, ignore_index=True).drop_duplicates("case_id", keep="last")
    series = None
    if series_ids:
        series = pd.concat(series_parts, ignore_index=True)
        series = series[series["case_id"].isin(series_ids)].drop_duplicates(
            ["case_id", "tau"], keep="last"
        )
    counts = {"solved": n_todo, "cached": len(ids) - n_todo, "failed": failed}
    return metrics, series, counts
