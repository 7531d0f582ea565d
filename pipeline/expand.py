"""Study config -> case table and load table: the cartesian product of every experiment's
sweep axes.

A case is a row of the case table (its ship, its load count, its settings); the loads of a
several-loads case are rows of the load table, keyed by ``case_id``. Nothing inside the
pipeline passes loads as JSON: the case table's ``loads`` column (JSON) is built here for
``summary.parquet`` only, for analysts, and no stage of the pipeline reads it back.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import operator
from typing import NamedTuple

import numpy as np
import pandas as pd

from shipmodel import COEFFICIENTS, ShipParameters
from shipmodel.loads import DeckLoad

from .cummins import case_radiation_ids, radiation_columns
from .hull import hull_columns
from .spec import ExperimentSpec, ShipPoint, StudySpec

__all__ = [
    "SHIP_COLUMNS",
    "EXTRA_SHIP_COLUMNS",
    "DECK_LOAD_FIELDS",
    "SPRUNG_LOAD_FIELDS",
    "LOAD_TABLE_COLUMNS",
    "Expanded",
    "expand_cases",
    "case_ids",
    "loads_json",
    "parse_loads",
]

#: Ship parameters carried by every case row.
SHIP_COLUMNS: tuple[str, ...] = COEFFICIENTS + ("L", "Lg", "g0")
#: Ship parameters carried by every case row that are not inputs of the solver (nor hashed).
EXTRA_SHIP_COLUMNS: tuple[str, ...] = ("displacement",)
#: The fields of one load in the ``loads`` column (JSON), in order.
DECK_LOAD_FIELDS: tuple[str, ...] = ("model", "m", "x0", "v0", "a", "t_start", "h", "driven")
#: A sprung load's gear and touch-down in the load table (NaN: none; docs/model.md).
SPRUNG_LOAD_FIELDS: tuple[str, ...] = (
    "gear_k", "gear_c", "gear_m_unsprung", "gear_lift", "touchdown_t", "touchdown_sink_rate"
)  # fmt: skip
#: The columns of the load table: one row per load of a several-loads case row.
LOAD_TABLE_COLUMNS: tuple[str, ...] = (
    ("case_id", "experiment", "load") + DECK_LOAD_FIELDS + SPRUNG_LOAD_FIELDS
)
# BLAKE2b personalisations: at most 16 bytes each, used whole (a longer one would be refused,
# not cut). "shipstudy-case-v" is the 16 bytes that earlier versions used, so the ids stay
# the same; a change of the id's definition takes a new string, e.g. "shipstudy-case-2".
_HASH_VERSION = b"shipstudy-case-v"
_HASH_LOADS = b"shipstudy-load-1"  # several loads: another domain, so no id can collide
_HASH_SPRUNG = b"shipstudy-sprg-1"  # several loads, one with a gear or a touch-down
_ID_BLOCK = 65536  # rows hashed per block


def _constant(n: int, value, dtype=None) -> np.ndarray:
    """``n`` copies of ``value`` as a read-only view of one element (no memory per row): the
    columns that do not vary within an experiment (the ship's, most of the load's) cost
    nothing in a large case table."""
    return np.broadcast_to(np.asarray(value, dtype=dtype), (n,))


def _concat(arrays: list[np.ndarray]) -> np.ndarray:
    """``np.concatenate``, except that parts which all repeat one value (the same bytes,
    views made by :func:`_constant`) stay such a view."""
    first = arrays[0]
    if all(a.size and a.strides == (0,) for a in arrays) and all(
        a.dtype == first.dtype and a[:1].tobytes() == first[:1].tobytes() for a in arrays
    ):
        return _constant(sum(a.size for a in arrays), first[0], first.dtype)
    return np.concatenate(arrays)


def _digests(rows: np.ndarray, person: bytes) -> list[str]:
    """The BLAKE2b digest (8 bytes, ``person``, as 16 hex digits) of each row of ``rows`` as
    little-endian doubles, ``-0.0`` folded into ``0.0``: the conversion done once for all of
    them, and each row's hash a copy of one started with the parameters (a third faster than
    a new one a row)."""
    data = np.ascontiguousarray(rows.astype("<f8") + 0.0)  # -0.0 folded into 0.0
    raw, width = data.tobytes(), max(1, data[0].nbytes if len(data) else 1)
    start = hashlib.blake2b(digest_size=8, person=person)
    out = []
    for lo in range(0, len(raw), width):
        h = start.copy()
        h.update(raw[lo : lo + width])
        out.append(h.hexdigest())
    return out


def case_ids(table: pd.DataFrame, loads: pd.DataFrame | None = None) -> np.ndarray:
    """Stable content hash of each case's inputs: model, the ship's coefficients and ``L, Lg,
    g0``, and ``m, x0, v0``. BLAKE2b of the little-endian IEEE bytes (``-0.0`` folded into
    ``0.0``), so the id is the same across runs and machines; 16 hex digits.

    A several-loads row (one with rows in ``loads``, whose column ``row`` is the position of
    their case row in ``table``, in the order of the case rows and, within one, of the loads)
    hashes the ship and, per load in order, its model, ``m, x0, v0, a, t_start, h`` and
    ``driven``, in a separate domain; one with a sprung load also each load's
    :data:`SPRUNG_LOAD_FIELDS`, in a third (so the ids of rigid loads stay as they were)."""
    n = len(table)
    count = np.zeros(n, np.int64)
    sprung_case = np.zeros(n, bool)
    if loads is not None and len(loads):
        rows_of = loads["row"].to_numpy(np.int64)
        per_load = np.column_stack(
            [np.where(loads["model"].to_numpy() == "mass", 1.0, 2.0)]
            + [loads[k].to_numpy(float) for k in ("m", "x0", "v0", "a", "t_start", "h")]
            + [loads["driven"].to_numpy(bool).astype(float)]
        )
        first = np.searchsorted(rows_of, np.arange(n), side="left")
        count = np.searchsorted(rows_of, np.arange(n), side="right") - first
        sprung_cols = [k for k in SPRUNG_LOAD_FIELDS if k in loads]
        sprung_load = np.zeros(len(loads), bool)
        if sprung_cols:  # NaN (no gear, no touch-down) hashed as -1: the values are >= 0
            extra = np.column_stack([loads[k].to_numpy(float) for k in sprung_cols])
            sprung_load = np.isfinite(extra).any(axis=1)
            per_sprung = np.hstack([per_load, np.where(np.isfinite(extra), extra, -1.0)])
        sprung_case = np.zeros(n, bool)
        np.logical_or.at(sprung_case, rows_of, sprung_load)
    n_ship = len(SHIP_COLUMNS)
    out = np.empty(n, dtype=object)
    for lo in range(0, n, _ID_BLOCK):  # in blocks: no copy of the whole table
        block = table.iloc[lo : lo + _ID_BLOCK]
        cols = [np.where(block["model"].to_numpy() == "mass", 1.0, 2.0)]
        cols += [block[k].to_numpy(float) for k in SHIP_COLUMNS + ("m", "x0", "v0")]
        rows = np.column_stack(cols)
        k_of = count[lo : lo + len(block)]
        one = np.flatnonzero(k_of == 0)
        out[lo + one] = _digests(rows[one], _HASH_VERSION)
        for k in np.unique(k_of[k_of > 0]):  # several loads: the rows with k loads at once
            for sprung in (False, True):  # a case with a sprung load: its gear hashed too
                at = np.flatnonzero((k_of == k) & (sprung_case[lo : lo + len(block)] == sprung))
                if not at.size:
                    continue
                take = first[lo + at][:, None] + np.arange(k)
                src, person = (per_sprung, _HASH_SPRUNG) if sprung else (per_load, _HASH_LOADS)
                values = np.hstack([rows[at, 1 : 1 + n_ship], src[take].reshape(at.size, -1)])
                out[lo + at] = _digests(values, person)
    return out


#: One load's JSON object as :func:`json.dumps` writes it: ``%r`` of a finite float or an int is
#: what json writes (``float.__repr__``, ``int.__repr__``).
_LOAD_JSON = (
    '{"model": "%s", '
    + ", ".join(f'"{k}": %r' for k in DECK_LOAD_FIELDS[1:-1])
    + ', "driven": %s}'
)
_PLAIN_NUMBERS = frozenset((float, int))
_LOAD_NUMBERS = operator.attrgetter(*DECK_LOAD_FIELDS[1:-1])


def _json_load(ld: DeckLoad) -> str | None:
    """:func:`json.dumps` of one load's fields, written directly (thirty times faster), or
    None for a load whose values are not all of the plain types that this writes exactly."""
    numbers = _LOAD_NUMBERS(ld)
    if ld.model not in ("mass", "force") or type(ld.driven) is not bool:
        return None
    if not _PLAIN_NUMBERS.issuperset(map(type, numbers)):
        return None
    return _LOAD_JSON % (ld.model, *numbers, "true" if ld.driven else "false")


def _json_fields(ld: DeckLoad) -> dict:
    """One load's JSON object with its ``gear`` and ``touchdown`` objects where it has them."""
    out = {k: getattr(ld, k) for k in DECK_LOAD_FIELDS}
    if ld.gear is not None:
        out["gear"] = dataclasses.asdict(ld.gear)
    if ld.touchdown is not None:
        out["touchdown"] = dataclasses.asdict(ld.touchdown)
    return out


def loads_json(loads: tuple[DeckLoad, ...]) -> str:
    """The summary's ``loads`` column: a JSON list of objects with :data:`DECK_LOAD_FIELDS`
    (floats written exactly, as ``repr``), exactly as :func:`json.dumps` writes it. Built for
    ``summary.parquet`` only."""
    items = [_json_load(ld) for ld in loads]
    if any(ld.gear is not None or ld.touchdown is not None for ld in loads):
        return json.dumps([_json_fields(ld) for ld in loads])
    if any(item is None for item in items):
        return json.dumps([{k: getattr(ld, k) for k in DECK_LOAD_FIELDS} for ld in loads])
    return "[" + ", ".join(items) + "]"


def parse_loads(text: str) -> list[DeckLoad]:
    """The loads of a ``loads`` cell of ``summary.parquet`` (for readers of the results; the
    pipeline itself never parses it: it passes the load table)."""
    return [DeckLoad(**d) for d in json.loads(text)]


def _load_rows(exp: ExperimentSpec, sets: tuple[tuple[DeckLoad, ...], ...]) -> dict:
    """The load table's columns for the cases ``sets`` (``row``: the case's position among
    them), one row per load, in case order and, within a case, in load order."""
    counts = np.array([len(s) for s in sets], np.int64)
    flat = [ld for s in sets for ld in s]
    starts = np.repeat(np.cumsum(counts) - counts, counts)
    out = {
        "row": np.repeat(np.arange(len(sets), dtype=np.int64), counts),
        "experiment": np.full(len(flat), exp.name, dtype=object),
        "load": np.arange(len(flat), dtype=np.int64) - starts,
        "model": np.array([ld.model for ld in flat], dtype=object),
    }
    for k in ("m", "x0", "v0", "a", "t_start", "h"):
        out[k] = np.array([getattr(ld, k) for ld in flat], float)
    out["driven"] = np.array([ld.driven for ld in flat], bool)
    nan = float("nan")
    for k in SPRUNG_LOAD_FIELDS:
        part, name = k.split("_", 1) if not k.startswith("touchdown") else ("touchdown", k[10:])
        out[k] = np.array([nan if getattr(ld, part) is None else getattr(getattr(ld, part), name)
                           for ld in flat], float)  # fmt: skip
    return out


def _several_table(
    exp: ExperimentSpec, spec: StudySpec, ship: ShipParameters, part: slice
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Rows of a several-loads experiment on one ship (the cases ``part``) and their loads:
    ``m`` is the total mass; ``x0, v0`` are the load's when there is one, else NaN; the
    ``loads`` JSON describes every load for the summary."""
    M = ship.reference_mass(spec.mass_reference)
    v_ref = float(np.sqrt(ship.L * ship.g0))
    sets = exp.load_sets[part]
    n = len(sets)
    total = np.array([sum(ld.m for ld in s) for s in sets])
    one = np.array([len(s) == 1 for s in sets])
    x0 = np.array([s[0].x0 if len(s) == 1 else np.nan for s in sets])
    v0 = np.array([s[0].v0 if len(s) == 1 else np.nan for s in sets])
    cases = {
        "experiment": _constant(n, exp.name, object),
        "model": exp.case_values["model"][part].astype(object),
        "m": total,
        "mass_ratio": total / M,
        "v0": np.where(one, v0, np.nan),
        "v0_norm": v0 / v_ref,
        "x0": x0,
        "timeseries": _constant(n, exp.timeseries),
        "n_loads": np.array([len(s) for s in sets], np.int64),
        "acceleration": exp.case_values["a"][part],
        "interval": exp.case_values["interval"][part],
        "loads": np.array([loads_json(s) for s in sets], dtype=object),
    }
    return cases, _load_rows(exp, sets)


def _one_load_table(
    exp: ExperimentSpec, spec: StudySpec, ship: ShipParameters
) -> dict[str, np.ndarray]:
    names = list(exp.axes)
    grids = np.meshgrid(*[np.arange(len(exp.axes[n])) for n in names], indexing="ij")
    cols = {n: np.asarray(exp.axes[n])[g.ravel()] for n, g in zip(names, grids, strict=True)}
    M = ship.reference_mass(spec.mass_reference)
    v_ref = float(np.sqrt(ship.L * ship.g0))
    if "m" in cols:
        cols["mass_ratio"] = cols["m"] / M
    else:
        cols["m"] = cols["mass_ratio"] * M
    if "v0" in cols:
        cols["v0_norm"] = cols["v0"] / v_ref
    else:
        cols["v0"] = cols["v0_norm"] * v_ref
    n = cols["model"].size
    out = {"experiment": _constant(n, exp.name, object), "model": cols["model"].astype(object)}
    for k in ("m", "mass_ratio", "v0", "v0_norm", "x0"):
        out[k] = np.asarray(cols[k], float)
    out["timeseries"] = _constant(n, exp.timeseries)
    out["n_loads"] = _constant(n, 1, np.int64)
    out["acceleration"] = _constant(n, 0.0)  # one load at constant speed
    out["interval"] = _constant(n, np.nan)
    out["loads"] = _constant(n, "", object)
    return out


def _experiment_table(
    exp: ExperimentSpec, spec: StudySpec
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray] | None]:
    """The experiment's rows: per ship of its ship sweep (outermost, in the order of
    ``exp.ships``), the load axes' cartesian product, with that ship's columns; and, for a
    several-loads experiment, their loads (``row`` counted from the experiment's first)."""
    points = exp.ships or (ShipPoint(spec.ship),)
    per_ship = len(exp.load_sets) // len(points)
    parts, load_parts = [], []
    done = 0
    with_radiation = any("cummins" in e.radiation for e in spec.experiments)
    for i, point, radiation in ((i, p, r) for i, p in enumerate(points) for r in exp.radiation):
        if exp.several:
            part, loads = _several_table(
                exp, spec, point.ship, slice(i * per_ship, (i + 1) * per_ship)
            )
            loads["row"] += done
            load_parts.append(loads)
        else:
            part = _one_load_table(exp, spec, point.ship)
        n = len(part["experiment"])
        done += n
        for k in SHIP_COLUMNS + EXTRA_SHIP_COLUMNS:
            part[k] = _constant(n, float(getattr(point.ship, k)))
        if point.hull is not None:
            for k, v in hull_columns(point).items():
                part[k] = _constant(n, v, object if isinstance(v, str) else None)
        if with_radiation:
            run = point.radiation if radiation == "cummins" else None
            part.update(radiation_columns(run, n))
        parts.append(part)
    cases = {k: _concat([p[k] for p in parts]) for k in parts[0]}
    loads = (
        {k: np.concatenate([p[k] for p in load_parts]) for k in load_parts[0]}
        if load_parts
        else None
    )
    return cases, loads


class Expanded(NamedTuple):
    """What :func:`expand_cases` returns: the case table and the load table."""

    cases: pd.DataFrame
    loads: pd.DataFrame


def _empty_load_table() -> pd.DataFrame:
    dtypes = dict.fromkeys(LOAD_TABLE_COLUMNS[1:], float)  # case_id is inserted after
    dtypes.update(experiment=object, model=object, load=np.int64, driven=bool, row=np.int64)
    return pd.DataFrame({k: np.zeros(0, dtype=v) for k, v in dtypes.items()})


def expand_cases(spec: StudySpec) -> Expanded:
    """The case table and the load table of the study.

    The case table has one row per (experiment, case), in the order of the experiments and,
    within one, of the cartesian product: the ship axes outermost (``sweep.ship.<key>``, in
    the order of :data:`pipeline.ships.SHIP_AXES` then the hull's keys), then model, mass,
    start, speed (innermost). Columns: ``case_id, experiment, model, m, mass_ratio, v0,
    v0_norm, x0, timeseries, n_loads, acceleration, interval, loads``, the ship's parameters
    ``a ... G, L, Lg, g0`` and ``displacement`` (each row its own ship's; ``a`` is the hull's
    heave inertia, the loads' acceleration is ``acceleration``); for a ship given by its hull,
    also :data:`pipeline.tables.HULL_SUMMARY_COLUMNS`; in a study with Cummins cases, every
    row :data:`pipeline.cummins.RADIATION_COLUMNS` (each ship's cases once per radiation model
    of its experiment, the constant model first, in the order of ``exp.radiation``; the
    Cummins cases' ids hash their model's id too). ``loads`` is the summary's JSON
    description of a several-loads row's loads (empty for the paper's model); the pipeline
    does not read it.

    The load table has one row per load of every several-loads case row, in the order of the
    case rows and, within one, of its loads: :data:`LOAD_TABLE_COLUMNS` (``case_id`` joins the
    case table, ``load`` counts from 0, the rest as :class:`shipmodel.loads.DeckLoad`). A case
    row without load rows is the paper's model: one load ``model, m, x0, v0`` at constant
    speed from ``t = 0``.
    """
    parts = [_experiment_table(e, spec) for e in spec.experiments]
    columns = {k: _concat([p[0][k] for p in parts]) for k in parts[0][0]}
    load_parts, done = [], 0
    for cases, loads in parts:
        if loads is not None:
            loads["row"] += done
            load_parts.append(loads)
        done += len(cases["experiment"])
    del parts
    table = pd.DataFrame(columns, copy=False)  # the constant columns stay views
    del columns
    if load_parts:
        loads = pd.DataFrame({k: np.concatenate([p[k] for p in load_parts]) for k in load_parts[0]})
    else:
        loads = _empty_load_table()
    ids = case_ids(table, loads)
    if "radiation_id" in table:  # the Cummins cases: one id per model
        ids = case_radiation_ids(ids, table["radiation_id"].to_numpy(object))
    table.insert(0, "case_id", ids)
    loads.insert(0, "case_id", ids[loads["row"].to_numpy()])
    return Expanded(table, loads[list(LOAD_TABLE_COLUMNS)])
