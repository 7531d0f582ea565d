"""Study config -> case table: the cartesian product of every experiment's sweep axes."""

from __future__ import annotations

import hashlib

import numpy as np
import pandas as pd

from shipmodel import COEFFICIENTS

from .config import ExperimentSpec, StudySpec

__all__ = ["SHIP_COLUMNS", "expand_cases", "case_ids"]

#: Ship parameters carried by every case row.
SHIP_COLUMNS: tuple[str, ...] = COEFFICIENTS + ("L", "Lg", "g0")
_HASH_VERSION = b"shipstudy-case-v1"


def case_ids(table: pd.DataFrame) -> np.ndarray:
    """Stable content hash of each case's inputs: model, the ship's coefficients and ``L, Lg,
    g0``, and ``m, x0, v0``. BLAKE2b of the little-endian IEEE bytes (``-0.0`` folded into
    ``0.0``), so the id is the same across runs and machines; 16 hex digits."""
    cols = [np.where(table["model"].to_numpy() == "mass", 1.0, 2.0)]
    cols += [table[k].to_numpy(float) for k in SHIP_COLUMNS + ("m", "x0", "v0")]
    rows = np.ascontiguousarray(np.column_stack(cols).astype("<f8") + 0.0)
    return np.array(
        [
            hashlib.blake2b(r.tobytes(), digest_size=8, person=_HASH_VERSION[:16]).hexdigest()
            for r in rows
        ],
        dtype=object,
    )


def _experiment_table(exp: ExperimentSpec, spec: StudySpec) -> dict[str, np.ndarray]:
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
    return out


def expand_cases(spec: StudySpec) -> pd.DataFrame:
    """One row per (experiment, case), in the order of the experiments and, within one, of the
    cartesian product (model outermost, speed innermost).

    Columns: ``case_id, experiment, model, m, mass_ratio, v0, v0_norm, x0, timeseries`` and the
    ship's parameters ``a ... G, L, Lg, g0``.
    """
    parts = [_experiment_table(e, spec) for e in spec.experiments]
    table = pd.DataFrame({k: np.concatenate([p[k] for p in parts]) for k in parts[0]})
    for k in SHIP_COLUMNS:
        table[k] = float(getattr(spec.ship, k))
    table.insert(0, "case_id", case_ids(table))
    return table
