"""A chunk on its way to a worker and back, made small: so that the parent of a large run
does not spend its time pickling what the workers solve.

- The chunk solver goes to the workers pickled once per run (:func:`by_value`), not once per
  chunk: cloudpickle pickles :mod:`pipeline`'s functions by value (so that a worker does not
  import pandas and pyarrow), which cost about 2 ms of the parent's CPU a chunk.
- The inputs of a chunk (:func:`pipeline.solve.chunk_inputs`) are packed (:func:`pack`): an
  array whose every element has the same bits (the ship's columns of a speed sweep, most of
  the loads') travels as that one element and its shape; the case ids as fixed-width bytes,
  taken from the run's Arrow ids without a Python string per case.
- The worker (:func:`solve_packed`) unpacks them into exactly the arrays
  :func:`~pipeline.solve.solve_chunk` is given in the parent, and returns its result without
  the per-case ids of the metrics: the parent knows them (the chunk's ``key``), and builds
  the metrics' Arrow table from its own ids (:func:`metrics_table`).

No process is started here: :mod:`pipeline.runner` does that.
"""

from __future__ import annotations

import pickle
from collections.abc import Callable
from typing import Any

import cloudpickle  # loky's and Dask's pickler
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc

from shipmodel import PHASES, TIMESERIES

from .solve import LOAD_COLUMNS, LOAD_SERIES_COLUMNS, SERIES_COLUMNS
from .tables import load_series_schema, loads_schema, timeseries_schema
from .windows import METRICS_SCHEMA

__all__ = [
    "LOADS_SCHEMA",
    "LOAD_SERIES_SCHEMA",
    "SERIES_SCHEMA",
    "by_value",
    "case_id_bytes",
    "metrics_table",
    "pack",
    "series_frame",
    "solve_packed",
    "unpack",
]

_TIMESERIES = timeseries_schema("US")
#: The series cache's rows.
SERIES_SCHEMA = pa.schema(
    [_TIMESERIES.field("case_id")] + [_TIMESERIES.field(k) for k in SERIES_COLUMNS]
)


def _load_cache_schemas() -> tuple[pa.Schema, pa.Schema]:
    loads, series = loads_schema("US"), load_series_schema("US")
    return (
        pa.schema([loads.field(k) for k in ("case_id",) + LOAD_COLUMNS + ("status",)]),
        pa.schema([series.field(k) for k in ("case_id",) + LOAD_SERIES_COLUMNS]),
    )


#: The per-load caches' rows.
LOADS_SCHEMA, LOAD_SERIES_SCHEMA = _load_cache_schemas()


def by_value(fn: Callable) -> bytes:
    """``fn`` pickled with cloudpickle (by value, as the workers receive the package's
    functions: see :func:`pipeline.run._light_workers`), once; :func:`solve_packed` loads
    it in the worker."""
    return cloudpickle.dumps(fn)


def case_id_bytes(ids: pa.Array) -> np.ndarray:
    """The case ids as a fixed-width bytes array (``S16``: every id is 16 hex digits), read
    from the Arrow array's buffers (no Python string per id); an object array of ``str``
    when they are not all of one length (a hand-made table)."""
    ids = ids.combine_chunks() if isinstance(ids, pa.ChunkedArray) else ids
    n = len(ids)
    lengths = pc.utf8_length(ids)
    width = lengths[0].as_py() if n else 0
    if not n or ids.null_count or pc.min_max(lengths)["max"].as_py() != width or not width:
        return np.asarray(ids.to_pylist(), dtype=object)
    offsets = np.frombuffer(ids.buffers()[1], np.int32, n + 1, ids.offset * 4)
    data = np.frombuffer(ids.buffers()[2], np.uint8)[offsets[0] : offsets[0] + n * width]
    return data.view(f"S{width}").copy()


def _uniform(a: np.ndarray) -> bool:
    """Every element of ``a`` has the same bits (so -0.0 and 0.0 differ, and NaNs count as
    one value only when their bits are the same: restored bit for bit either way)."""
    flat = a.reshape(-1)
    if flat.dtype.kind not in "biuf" or flat.dtype.itemsize not in (1, 2, 4, 8):
        return False
    bits = flat.view(f"u{flat.dtype.itemsize}")
    return bool((bits == bits[0]).all())


def pack(inputs: dict[str, Any], key: int, ids: np.ndarray | None = None) -> dict[str, Any]:
    """A chunk's inputs for a worker: ``key`` (the chunk's number), the arrays of more than
    one element that hold one value (``same``: the value as a 0-d array, the shape), the
    others as they are (``arrays``), the case ids as ``ids`` (:func:`case_id_bytes`) if
    given; :func:`unpack` makes the inputs again."""
    same, arrays = {}, {}
    for k, v in inputs.items():
        if k == "case_id" and ids is not None:
            continue
        if isinstance(v, np.ndarray) and v.size > 1 and _uniform(v):
            same[k] = (v.reshape(-1)[:1].reshape(()).copy(), v.shape)
        else:
            arrays[k] = v
    if ids is not None:
        arrays["case_id"] = ids
    return {"key": key, "same": same, "arrays": arrays}


def unpack(packed: dict[str, Any]) -> dict[str, Any]:
    """The inputs :func:`pack` was given (new writable arrays, bit for bit; the case ids as
    ``str``)."""
    inputs = dict(packed["arrays"])
    for k, (value, shape) in packed["same"].items():
        inputs[k] = np.full(shape, value, value.dtype)
    ids = inputs["case_id"]
    if ids.dtype.kind == "S":
        inputs["case_id"] = np.char.decode(ids, "ascii").astype(object)
    return inputs


#: The most cases the batch solver is given at once (several-loads cases: half of it, as
#: their solver keeps every step of a case): its working memory, whatever the chunk's size.
#: A chunk of more is solved in batches of it one after another, and its results (a few
#: hundred bytes a case) joined: a case's result does not depend on its batch, so they are
#: the same bit for bit. The runner keeps the chunks of time-series, Cummins and
#: several-loads cases at most this size (:meth:`pipeline.runner.Solving._groups`).
SOLVE_ROWS = 2048


#: The chunk inputs that are not one row per case (the Cummins models: one per model).
_SHARED = frozenset({"radiation_models"})


def _batches(inputs: dict[str, Any]) -> list[dict[str, Any]]:
    """``inputs`` cut into consecutive batches of at most :data:`SOLVE_ROWS` cases (every
    per-case array sliced along its first axis; the Cummins models, per model, shared)."""
    n = len(inputs["case_id"])
    size = SOLVE_ROWS // 2 if np.asarray(inputs["several"]).any() else SOLVE_ROWS
    if n <= size:
        return [inputs]
    for k, v in inputs.items():
        if k not in _SHARED and not (isinstance(v, np.ndarray) and v.ndim and len(v) == n):
            raise ValueError(f"chunk input {k!r} is not one row per case")
    return [
        {k: v if k in _SHARED else v[lo : lo + size] for k, v in inputs.items()}
        for lo in range(0, n, size)
    ]


def _joined(parts: list[dict[str, Any]]) -> dict[str, Any]:
    """The results of consecutive batches as one chunk's: every array of each table joined
    along its first axis (cases, or the long tables' rows, which follow the cases; a batch
    without several-loads cases has no per-load rows: None)."""
    if len(parts) == 1:
        return parts[0]
    out: dict[str, Any] = {}
    for name in parts[0]:
        have = [p[name] for p in parts if p[name] is not None]
        out[name] = {k: np.concatenate([t[k] for t in have]) for k in have[0]} if have else None
    return out


def solve_packed(
    fn: Callable | bytes, packed: dict[str, Any], settings: dict[str, Any], tau
) -> dict[str, Any]:
    """In the worker: ``fn`` (the chunk solver, or it pickled by :func:`by_value`) on the
    unpacked inputs, :data:`SOLVE_ROWS` cases at a time; its result with ``key`` added and
    the metrics' ``case_id`` left out (the parent has them)."""
    if isinstance(fn, bytes):
        fn = pickle.loads(fn)  # noqa: S301 - the parent's own pickle of its own function
    res = _joined([fn(part, settings, tau) for part in _batches(unpack(packed))])
    res["metrics"].pop("case_id", None)
    res["key"] = packed["key"]
    return res


def metrics_table(arrays: dict[str, np.ndarray], ids: pa.Array) -> pa.Table:
    """A chunk's metrics (the solver's arrays, ``ids`` its cases' ids) as an Arrow table of
    :data:`pipeline.windows.METRICS_SCHEMA` (straight from numpy: no DataFrame between)."""
    cols = [ids.cast(pa.string())] + [
        pa.array(arrays[f.name], type=f.type) for f in METRICS_SCHEMA if f.name != "case_id"
    ]
    return pa.Table.from_arrays(cols, schema=METRICS_SCHEMA)


def series_frame(
    case_id: np.ndarray, tau: np.ndarray, series: dict[str, np.ndarray]
) -> pd.DataFrame:
    """A chunk's time series as long rows (per case, ``tau`` innermost)."""
    n, q = series["z"].shape
    df = {"case_id": np.repeat(case_id, q), "tau": np.tile(tau, n)}
    for k in TIMESERIES:
        df[k] = series[k].ravel()
    df["phase"] = pd.Categorical.from_codes(series["phase"].ravel(), categories=list(PHASES))
    return pd.DataFrame(df)
