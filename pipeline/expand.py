"""Study config -> case table: the cartesian product of every experiment's sweep axes."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pandas as pd

from shipmodel import COEFFICIENTS
from shipmodel.loads import DeckLoad

from .config import ExperimentSpec, StudySpec

__all__ = ["SHIP_COLUMNS", "DECK_LOAD_FIELDS", "expand_cases", "case_ids", "parse_loads"]

#: Ship parameters carried by every case row.
SHIP_COLUMNS: tuple[str, ...] = COEFFICIENTS + ("L", "Lg", "g0")
#: The fields of one load in the ``loads`` column (JSON), in order.
DECK_LOAD_FIELDS: tuple[str, ...] = ("model", "m", "x0", "v0", "a", "t_start", "h", "driven")
_HASH_VERSION = b"shipstudy-case-v1"
_HASH_LOADS = b"shipstudy-load-1"  # several loads: another domain, so no id can collide


def _digest(row: np.ndarray, person: bytes) -> str:
    data = np.ascontiguousarray(row.astype("<f8") + 0.0)  # -0.0 folded into 0.0
    return hashlib.blake2b(data.tobytes(), digest_size=8, person=person[:16]).hexdigest()


def case_ids(table: pd.DataFrame) -> np.ndarray:
    """Stable content hash of each case's inputs: model, the ship's coefficients and ``L, Lg,
    g0``, and ``m, x0, v0``. BLAKE2b of the little-endian IEEE bytes (``-0.0`` folded into
    ``0.0``), so the id is the same across runs and machines; 16 hex digits.

    A several-loads row (non-empty ``loads``) hashes the ship and, per load in order, its
    model, ``m, x0, v0, a, t_start, h`` and ``driven``, in a separate domain."""
    cols = [np.where(table["model"].to_numpy() == "mass", 1.0, 2.0)]
    cols += [table[k].to_numpy(float) for k in SHIP_COLUMNS + ("m", "x0", "v0")]
    rows = np.column_stack(cols)
    several = table["loads"].to_numpy(object) if "loads" in table else np.full(len(table), "")
    ship = table[list(SHIP_COLUMNS)].to_numpy(float)
    out = []
    for i, row in enumerate(rows):
        if not several[i]:
            out.append(_digest(row, _HASH_VERSION))
            continue
        values = [ship[i]]
        for ld in parse_loads(several[i]):
            values.append(
                [1.0 if ld.model == "mass" else 2.0, ld.m, ld.x0, ld.v0, ld.a, ld.t_start, ld.h]
                + [float(ld.driven)]
            )
        out.append(_digest(np.concatenate([np.ravel(v) for v in values]), _HASH_LOADS))
    return np.array(out, dtype=object)


def loads_json(loads: tuple[DeckLoad, ...]) -> str:
    """The ``loads`` column: a JSON list of objects with :data:`DECK_LOAD_FIELDS` (floats
    written exactly, as ``repr``)."""
    return json.dumps([{k: getattr(ld, k) for k in DECK_LOAD_FIELDS} for ld in loads])


def parse_loads(text: str) -> list[DeckLoad]:
    """The loads of a ``loads`` cell."""
    return [DeckLoad(**d) for d in json.loads(text)]


def _several_table(exp: ExperimentSpec, spec: StudySpec) -> dict[str, np.ndarray]:
    """Rows of a several-loads experiment: ``m`` is the total mass; ``x0, v0`` are the load's
    when there is one, else NaN; ``loads`` describes every load."""
    ship = spec.ship
    M = ship.reference_mass(spec.mass_reference)
    v_ref = float(np.sqrt(ship.L * ship.g0))
    sets = exp.load_sets
    n = len(sets)
    total = np.array([sum(ld.m for ld in s) for s in sets])
    one = np.array([len(s) == 1 for s in sets])
    x0 = np.array([s[0].x0 if len(s) == 1 else np.nan for s in sets])
    v0 = np.array([s[0].v0 if len(s) == 1 else np.nan for s in sets])
    return {
        "experiment": np.full(n, exp.name, dtype=object),
        "model": exp.case_values["model"].astype(object),
        "m": total,
        "mass_ratio": total / M,
        "v0": np.where(one, v0, np.nan),
        "v0_norm": v0 / v_ref,
        "x0": x0,
        "timeseries": np.full(n, exp.timeseries),
        "n_loads": np.array([len(s) for s in sets], np.int64),
        "acceleration": exp.case_values["a"],
        "interval": exp.case_values["interval"],
        "loads": np.array([loads_json(s) for s in sets], dtype=object),
    }


def _experiment_table(exp: ExperimentSpec, spec: StudySpec) -> dict[str, np.ndarray]:
    if exp.several:
        return _several_table(exp, spec)
    ship = spec.ship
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


def expand_cases(spec: StudySpec) -> pd.DataFrame:
    """One row per (experiment, case), in the order of the experiments and, within one, of the
    cartesian product (model outermost, speed innermost).

    Columns: ``case_id, experiment, model, m, mass_ratio, v0, v0_norm, x0, timeseries,
    n_loads, acceleration, interval, loads`` and the ship's parameters ``a ... G, L, Lg, g0``
    (``a`` is the hull's heave inertia; the loads' acceleration is ``acceleration``).
    """
    parts = [_experiment_table(e, spec) for e in spec.experiments]
    table = pd.DataFrame({k: np.concatenate([p[k] for p in parts]) for k in parts[0]})
    for k in SHIP_COLUMNS:
        table[k] = float(getattr(spec.ship, k))
    table.insert(0, "case_id", case_ids(table))
    return table
