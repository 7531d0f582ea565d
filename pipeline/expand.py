"""Study config -> case table: the cartesian product of every experiment's sweep axes."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pandas as pd

from shipmodel import COEFFICIENTS, ShipParameters
from shipmodel.loads import DeckLoad

from .config import ExperimentSpec, ShipPoint, StudySpec
from .hull import hull_columns

__all__ = [
    "SHIP_COLUMNS",
    "EXTRA_SHIP_COLUMNS",
    "DECK_LOAD_FIELDS",
    "expand_cases",
    "case_ids",
    "parse_loads",
]

#: Ship parameters carried by every case row.
SHIP_COLUMNS: tuple[str, ...] = COEFFICIENTS + ("L", "Lg", "g0")
#: Ship parameters carried by every case row that are not inputs of the solver (nor hashed).
EXTRA_SHIP_COLUMNS: tuple[str, ...] = ("displacement",)
#: The fields of one load in the ``loads`` column (JSON), in order.
DECK_LOAD_FIELDS: tuple[str, ...] = ("model", "m", "x0", "v0", "a", "t_start", "h", "driven")
# BLAKE2b personalisations: at most 16 bytes each, used whole (a longer one would be refused,
# not cut). "shipstudy-case-v" is the 16 bytes that earlier versions used, so the ids stay
# the same; a change of the id's definition takes a new string, e.g. "shipstudy-case-2".
_HASH_VERSION = b"shipstudy-case-v"
_HASH_LOADS = b"shipstudy-load-1"  # several loads: another domain, so no id can collide
_ID_BLOCK = 65536  # rows hashed per block


def _digest(row: np.ndarray, person: bytes) -> str:
    data = np.ascontiguousarray(row.astype("<f8") + 0.0)  # -0.0 folded into 0.0
    return hashlib.blake2b(data.tobytes(), digest_size=8, person=person).hexdigest()


def case_ids(table: pd.DataFrame) -> np.ndarray:
    """Stable content hash of each case's inputs: model, the ship's coefficients and ``L, Lg,
    g0``, and ``m, x0, v0``. BLAKE2b of the little-endian IEEE bytes (``-0.0`` folded into
    ``0.0``), so the id is the same across runs and machines; 16 hex digits.

    A several-loads row (non-empty ``loads``) hashes the ship and, per load in order, its
    model, ``m, x0, v0, a, t_start, h`` and ``driven``, in a separate domain."""
    several = table["loads"].to_numpy(object) if "loads" in table else np.full(len(table), "")
    out = np.empty(len(table), dtype=object)
    for lo in range(0, len(table), _ID_BLOCK):  # in blocks: no copy of the whole table
        block = table.iloc[lo : lo + _ID_BLOCK]
        cols = [np.where(block["model"].to_numpy() == "mass", 1.0, 2.0)]
        cols += [block[k].to_numpy(float) for k in SHIP_COLUMNS + ("m", "x0", "v0")]
        rows = np.column_stack(cols)
        for j, row in enumerate(rows):
            i = lo + j
            if not several[i]:
                out[i] = _digest(row, _HASH_VERSION)
                continue
            values = [row[1 : 1 + len(SHIP_COLUMNS)]]
            for ld in parse_loads(several[i]):
                values.append(
                    [1.0 if ld.model == "mass" else 2.0, ld.m, ld.x0, ld.v0, ld.a, ld.t_start]
                    + [ld.h, float(ld.driven)]
                )
            out[i] = _digest(np.concatenate([np.ravel(v) for v in values]), _HASH_LOADS)
    return out


def loads_json(loads: tuple[DeckLoad, ...]) -> str:
    """The ``loads`` column: a JSON list of objects with :data:`DECK_LOAD_FIELDS` (floats
    written exactly, as ``repr``)."""
    return json.dumps([{k: getattr(ld, k) for k in DECK_LOAD_FIELDS} for ld in loads])


def parse_loads(text: str) -> list[DeckLoad]:
    """The loads of a ``loads`` cell."""
    return [DeckLoad(**d) for d in json.loads(text)]


def _several_table(
    exp: ExperimentSpec, spec: StudySpec, ship: ShipParameters, part: slice
) -> dict[str, np.ndarray]:
    """Rows of a several-loads experiment on one ship (the cases ``part``): ``m`` is the total
    mass; ``x0, v0`` are the load's when there is one, else NaN; ``loads`` describes every
    load."""
    M = ship.reference_mass(spec.mass_reference)
    v_ref = float(np.sqrt(ship.L * ship.g0))
    sets = exp.load_sets[part]
    n = len(sets)
    total = np.array([sum(ld.m for ld in s) for s in sets])
    one = np.array([len(s) == 1 for s in sets])
    x0 = np.array([s[0].x0 if len(s) == 1 else np.nan for s in sets])
    v0 = np.array([s[0].v0 if len(s) == 1 else np.nan for s in sets])
    return {
        "experiment": np.full(n, exp.name, dtype=object),
        "model": exp.case_values["model"][part].astype(object),
        "m": total,
        "mass_ratio": total / M,
        "v0": np.where(one, v0, np.nan),
        "v0_norm": v0 / v_ref,
        "x0": x0,
        "timeseries": np.full(n, exp.timeseries),
        "n_loads": np.array([len(s) for s in sets], np.int64),
        "acceleration": exp.case_values["a"][part],
        "interval": exp.case_values["interval"][part],
        "loads": np.array([loads_json(s) for s in sets], dtype=object),
    }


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
    out = {"experiment": np.full(n, exp.name, dtype=object), "model": cols["model"].astype(object)}
    for k in ("m", "mass_ratio", "v0", "v0_norm", "x0"):
        out[k] = np.asarray(cols[k], float)
    out["timeseries"] = np.full(n, exp.timeseries)
    out["n_loads"] = np.ones(n, np.int64)
    out["acceleration"] = np.zeros(n)  # one load at constant speed
    out["interval"] = np.full(n, np.nan)
    out["loads"] = np.full(n, "", dtype=object)
    return out


def _experiment_table(exp: ExperimentSpec, spec: StudySpec) -> dict[str, np.ndarray]:
    """The experiment's rows: per ship of its ship sweep (outermost, in the order of
    ``exp.ships``), the load axes' cartesian product, with that ship's columns."""
    points = exp.ships or (ShipPoint(spec.ship),)
    per_ship = len(exp.load_sets) // len(points)
    parts = []
    for i, point in enumerate(points):
        if exp.several:
            part = _several_table(exp, spec, point.ship, slice(i * per_ship, (i + 1) * per_ship))
        else:
            part = _one_load_table(exp, spec, point.ship)
        n = len(part["experiment"])
        for k in SHIP_COLUMNS + EXTRA_SHIP_COLUMNS:
            part[k] = np.full(n, float(getattr(point.ship, k)))
        if point.hull is not None:
            for k, v in hull_columns(point).items():
                part[k] = np.full(n, v, dtype=object if isinstance(v, str) else None)
        parts.append(part)
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def expand_cases(spec: StudySpec) -> pd.DataFrame:
    """One row per (experiment, case), in the order of the experiments and, within one, of the
    cartesian product: the ship axes outermost (``sweep.ship.<key>``, in the order of
    :data:`pipeline.config.SHIP_AXES` then the hull's keys), then model, mass, start, speed
    (innermost).

    Columns: ``case_id, experiment, model, m, mass_ratio, v0, v0_norm, x0, timeseries,
    n_loads, acceleration, interval, loads``, the ship's parameters ``a ... G, L, Lg, g0`` and
    ``displacement`` (each row its own ship's; ``a`` is the hull's heave inertia, the loads'
    acceleration is ``acceleration``); for a ship given by its hull, also
    :data:`pipeline.tables.HULL_SUMMARY_COLUMNS`.
    """
    parts = [_experiment_table(e, spec) for e in spec.experiments]
    columns = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    del parts
    table = pd.DataFrame(columns)
    del columns
    table.insert(0, "case_id", case_ids(table))
    return table
