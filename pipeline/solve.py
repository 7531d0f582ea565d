"""The chunk solver: one chunk of cases as plain arrays in, metrics and time series as plain
arrays out (failures as values, with a status and a message), in a worker or in the parent.

Each case's ship, and its loads padded to the chunk's most (no JSON), go to
:func:`shipmodel.solve`, for cases with any number of loads. There is
no physics here: the solver sets every metric, ``t_end`` included. :mod:`pipeline.runner`
splits a run's cases into chunks, hands them to the workers and stores what they return.
This module's source is part of the solver's fingerprint (:mod:`pipeline.cache`): it sets a
case's status.
"""

from __future__ import annotations

import functools
import logging
from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from shipmodel import METRICS, TIMESERIES, LoadCases, SolverSettings, solve
from shipmodel.radiation import RadiationModel, Realisation
from shipmodel.radiation_block import with_radiation
from shipmodel.solver import DEPARTURES, LOAD_METRICS, LOAD_TIMESERIES, SolveResult
from shipmodel.sprung import SPRUNG_LOAD_METRICS, SPRUNG_LOAD_SERIES, with_sprung

from .expand import SHIP_COLUMNS, SPRUNG_LOAD_FIELDS

__all__ = [
    "LOAD_COLUMNS",
    "LOAD_SERIES_COLUMNS",
    "METRIC_COLUMNS",
    "SERIES_COLUMNS",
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
LOAD_COLUMNS: tuple[str, ...] = ("load",) + LOAD_METRICS + SPRUNG_LOAD_METRICS
LOAD_SERIES_COLUMNS: tuple[str, ...] = ("load", "tau", "t") + LOAD_TIMESERIES + SPRUNG_LOAD_SERIES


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
#: The sprung loads' inputs of a chunk, ``(N, n_loads)`` (NaN: no gear, no touch-down): the
#: load table's :data:`pipeline.expand.SPRUNG_LOAD_FIELDS`.
SPRUNG_INPUTS: tuple[str, ...] = SPRUNG_LOAD_FIELDS


def _load_cases(inputs: dict[str, np.ndarray]) -> tuple[LoadCases, tuple | None]:
    """The chunk's cases for the solver, built from its arrays by the dataclass itself (the
    loads were checked when the config was loaded: each a valid DeckLoad on its ship), as
    rigid loads, and their sprung loads' arrays (:data:`SPRUNG_INPUTS`; None without)."""
    lc = LoadCases(
        **{k: inputs[k] for k in SHIP_COLUMNS},
        M_ref=inputs["M_ref"],
        **{k: inputs[k] for k in LOAD_INPUTS},
    )
    if all(k in inputs for k in SPRUNG_INPUTS):
        return lc, tuple(np.asarray(inputs[k]) for k in SPRUNG_INPUTS)
    return lc, None


def _sprung_counts(lc: LoadCases, sprung: tuple | None) -> np.ndarray:
    """Each case's number of sprung loads (a gear or a touch-down): the size of its block."""
    if sprung is None:
        return np.zeros(len(lc), np.int64)
    k, _, _, _, t, sink_rate = sprung
    on = np.isfinite(k) | np.isfinite(t) | np.isfinite(sink_rate)
    return (on & lc.present).sum(axis=1)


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
    lm = {k: np.full((n, n_loads), np.nan) for k in LOAD_METRICS + SPRUNG_LOAD_METRICS}
    lm["separated"] = np.zeros((n, n_loads), bool)
    lm["departure"] = np.full((n, n_loads), DEPARTURES.index("stays"), np.int8)
    series = lseries = None
    if tau is not None:
        series = {k: np.full((n, tau.size), np.nan) for k in TIMESERIES}
        series["phase"] = np.zeros((n, tau.size), np.int8)
        lseries = {k: np.full((n, n_loads, tau.size), np.nan) for k in LOAD_TIMESERIES}
        lseries["on_deck"] = np.zeros((n, n_loads, tau.size), bool)
        for k in SPRUNG_LOAD_SERIES:
            lseries[k] = np.full((n, n_loads, tau.size), np.nan)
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


def _radiation_models(inputs: dict[str, Any]) -> list[RadiationModel]:
    """The chunk's Cummins models from their arrays ``(Ah_inf, Mb, Ar, Br, Cr)``."""
    return [
        RadiationModel(Ah_inf=ah, Mb=mb, realisation=Realisation(ar, br, cr))
        for ah, mb, ar, br, cr in inputs.get("radiation_models", ())
    ]


def _solve(
    cases: LoadCases, which: np.ndarray, models: list, solver, tau, sprung: tuple | None = None
) -> SolveResult:
    """:func:`shipmodel.solve` of the cases (rigid loads, ``sprung`` their sprung loads'
    arrays), the Cummins ones (``which >= 0``: the index of their model in ``models``) with
    their model; each group of one model and one number of sprung loads solved on its own,
    so that a case's state, and with it its result, does not depend on the cases beside it
    (a block's size is its batch's largest)."""

    def one(idx: np.ndarray | None, k: int) -> SolveResult:
        sub = cases if idx is None else cases.take(idx)
        if sprung is not None:
            sub = with_sprung(sub, *(a if idx is None else a[idx] for a in sprung))
        return solve(sub if k < 0 else with_radiation(sub, models[k]), solver, tau)

    keys = np.stack([np.asarray(which, np.int64), _sprung_counts(cases, sprung)], axis=1)
    groups, inverse = np.unique(keys, axis=0, return_inverse=True)
    if len(groups) == 1:
        return one(None, int(groups[0, 0]))
    parts = [(idx, one(idx, int(g[0])))
             for i, g in enumerate(groups) for idx in [np.flatnonzero(inverse.ravel() == i)]]
    n = len(cases)

    def merged(name: str) -> dict[str, np.ndarray] | None:
        first = getattr(parts[0][1], name)
        if first is None:
            return None
        out = {k: np.empty((n, *v.shape[1:]), v.dtype) for k, v in first.items()}
        for idx, res in parts:
            for k, v in getattr(res, name).items():
                out[k][idx] = v
        return out

    return SolveResult(merged("metrics"), merged("load_metrics"), parts[0][1].tau,
                       merged("series"), merged("load_series"))  # fmt: skip


def solve_chunk(
    inputs: dict[str, np.ndarray], settings: dict[str, Any], tau: np.ndarray | None
) -> dict[str, Any]:
    """Solve one chunk of cases with any number of loads (in a worker, or in the parent):
    per-case metrics and status, per-load metrics as long rows of the ``several`` cases, and
    the time series if ``tau``.

    ``inputs`` holds plain arrays only: ``case_id``, the ship's columns and ``M_ref`` per
    case, ``several`` (the case comes from a several-loads experiment: its per-load rows are
    kept, its free-phase maxima may be NaN) and the ``(N, n_loads)`` :data:`LOAD_INPUTS`;
    with Cummins cases, ``radiation`` (per case the index of its model in
    ``radiation_models``, -1 for the constant model) and ``radiation_models`` (per model
    ``(Ah_inf, Mb, Ar, Br, Cr)``). :func:`shipmodel.solve` solves them all (a single load at
    constant speed with the paper's calibration; the Cummins cases with their model's
    radiation states, :func:`shipmodel.radiation_block.with_radiation`) and sets ``t_end``.

    A failure of the whole batch falls back to one case at a time, so that only the cases
    that really fail are marked ``failed`` (with the error's message); a case's result does
    not depend on the others in its batch, so the fallback changes nothing for the rest.
    """
    cases, sprung = _load_cases(inputs)
    several = np.asarray(inputs["several"], bool)
    solver = SolverSettings(**settings)
    n, n_loads = len(cases), cases.n_loads
    which = np.asarray(inputs.get("radiation", np.full(n, -1)), np.int64)
    models = _radiation_models(inputs)
    status = np.full(n, "ok", dtype=object)
    message = np.full(n, "", dtype=object)
    try:
        res = _solve(cases, which, models, solver, tau, sprung)
        metrics, lm, series, lseries = res.metrics, res.load_metrics, res.series, res.load_series
    except Exception:  # noqa: BLE001 - isolated below, case by case
        metrics, lm, series, lseries = _empty_results(n, n_loads, tau)
        counts = cases.present.sum(axis=1)

        def store(i: int, one) -> None:
            k_i = counts[i]
            for k in METRIC_COLUMNS:
                metrics[k][i] = one.metrics[k][0]
            for k in LOAD_METRICS + SPRUNG_LOAD_METRICS:
                if k in one.load_metrics:
                    lm[k][i, :k_i] = one.load_metrics[k][0, :k_i]
            if series is not None:
                for k in series:
                    series[k][i] = one.series[k][0]
                for k in lseries:
                    if k in one.load_series:
                        lseries[k][i, :k_i] = one.load_series[k][0, :k_i]

        status, message = _one_by_one(
            n,
            lambda i: _solve(cases.take([i]), which[i : i + 1], models, solver, tau,
                             None if sprung is None else tuple(a[i : i + 1] for a in sprung)),
            store,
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
        for k in LOAD_METRICS + SPRUNG_LOAD_METRICS:  # NaN for rigid loads
            per_load[k] = lm[k][ci, li] if k in lm else np.full(ci.size, np.nan)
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
            for k in LOAD_TIMESERIES + SPRUNG_LOAD_SERIES:
                long_series[k] = (lseries[k][ci, li].ravel() if k in lseries
                                  else np.full(ci.size * q, np.nan))  # fmt: skip
    return {"metrics": out, "series": series, "loads": per_load, "load_series": long_series}


def _reference_mass(part: Mapping[str, np.ndarray], mass_reference: str) -> np.ndarray:
    """M of each case from its own ship's columns (a ship sweep changes it): ``a``, or
    ``displacement / g0``, as ShipParameters.reference_mass."""
    if mass_reference == "virtual":
        return np.asarray(part["a"], float)
    return np.asarray(part["displacement"], float) / np.asarray(part["g0"], float)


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
        for k in SPRUNG_INPUTS:
            if k in loads and np.isfinite(loads[k].to_numpy(float)).any():
                self.cols[k] = loads[k].to_numpy(float)

    @functools.cached_property
    def several(self) -> np.ndarray:
        """The case rows with rows in the load table (the several-loads experiments'); made
        once (each chunk's inputs take theirs)."""
        return self.count > 0

    def padded(self, rows: np.ndarray, part: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """:data:`LOAD_INPUTS` of the case rows ``rows`` (``part`` their columns) as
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
        if any(k in self.cols for k in SPRUNG_INPUTS):  # the sprung loads' (NaN: none)
            for k in SPRUNG_INPUTS:
                col = self.cols.get(k)
                out[k] = np.full(take.shape, np.nan) if col is None else np.where(
                    take, col[src], np.nan)  # fmt: skip
        one = ~several
        if one.any():
            out["is_mass"][one, 0] = np.asarray(part["model"])[one] == "mass"
            for k in ("m", "x0", "v0"):
                out[k][one, 0] = np.asarray(part[k], float)[one]
            out["present"][one, 0] = True
        return out


#: The case table's columns that :func:`chunk_inputs` reads.
_CHUNK_COLUMNS: tuple[str, ...] = SHIP_COLUMNS + (
    "displacement", "case_id", "model", "m", "x0", "v0", "radiation_id"
)  # fmt: skip


def chunk_inputs(
    cases: pd.DataFrame | Mapping[str, np.ndarray],
    loads: LoadIndex,
    rows: np.ndarray,
    mass_reference: str,
    radiation: dict[str, RadiationModel] | None = None,
) -> dict[str, np.ndarray]:
    """The inputs of :func:`solve_chunk` for the case rows ``rows`` (positions in ``cases``,
    the case table or its columns as arrays; ``loads`` its :class:`LoadIndex`): plain arrays
    only, no JSON and no string but the ids; with Cummins cases (a ``radiation_id`` column),
    their models' arrays from ``radiation`` (id -> model). Only the columns used are taken
    (not the table's rows: a wide table of 10^6 cases costs nothing more)."""
    part = {k: np.asarray(cases[k])[rows] for k in _CHUNK_COLUMNS if k in cases}
    inputs = {k: np.asarray(part[k], float) for k in SHIP_COLUMNS}
    inputs.update(
        M_ref=_reference_mass(part, mass_reference),
        case_id=part["case_id"].astype(object),
        several=loads.several[rows],
        **loads.padded(rows, part),
    )
    if "radiation_id" in part and (part["radiation_id"] != "").any():
        ids = part["radiation_id"].astype(object)
        used = sorted(set(ids) - {""})
        pos = {k: i for i, k in enumerate(used)}
        inputs["radiation"] = np.array([pos.get(k, -1) for k in ids], np.int64)
        models = [(radiation or {})[k] for k in used]
        inputs["radiation_models"] = tuple(  # type: ignore[assignment]
            (m.Ah_inf, m.Mb, m.Ar, m.Br, m.Cr) for m in models
        )
    return inputs
