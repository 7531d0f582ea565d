"""Ships from their hull: the summary's hull columns and the hull tables of a run.

For a study whose ship is given by its hull (``ship.hull``), every case row carries the hull's
inputs and what strip theory made of them (:data:`pipeline.tables.HULL_SUMMARY_COLUMNS`), and
the run writes, beside ``summary.parquet``:

- ``hull_sections.parquet``: per distinct hull and station, ``x, x', B1, T, sigma, S`` and the
  sectional ``m'``, ``N'`` at the frequencies the coefficients were taken at;
- ``hull_frequencies.parquet``: for the study's own hull (the unswept one), the eq. (3)
  coefficients ``a, b, d, e, A, B, D, E`` over a grid of frequencies around those used (marked
  by ``omega_heave``, ``omega_pitch``),

so that the report needs neither the solver nor ``shipmodel.strip``.
"""

from __future__ import annotations

import hashlib
import json
import math
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa

from shipmodel.strip import added_mass_damping

from .layout import HULL_FILES
from .spec import ShipPoint, StudySpec
from .tables import hull_frequencies_schema, hull_sections_schema

__all__ = [
    "FREQUENCY_GRID",
    "hull_columns",
    "hull_id",
    "hull_points",
    "hull_tables",
    "HULL_FILES",
    "hull_outputs",
]

#: The grid of hull_frequencies.parquet: ``num`` frequencies, geometric, from ``low`` times the
#: lowest frequency used to ``high`` times the highest (the natural frequencies sqrt(c/a),
#: sqrt(C/A) of the ship when the rule is ``inf``), plus the frequencies used themselves.
FREQUENCY_GRID = {"low": 0.2, "high": 5.0, "num": 32}
_INPUTS = ("L", "beam", "draft", "Cb", "Cwp", "LCB", "LCF", "KG")


def hull_id(point: ShipPoint) -> str:
    """Content hash of the hull's config node and units: 16 hex digits (BLAKE2b)."""
    text = json.dumps(
        {"hull": point.hull_config, "units": point.ship.units}, sort_keys=True, default=repr
    )
    return hashlib.blake2b(text.encode(), digest_size=8, person=b"shipstudy-hull-1").hexdigest()


def _num(value: Any) -> float:
    return math.nan if value is None else float(value)


def hull_columns(point: ShipPoint) -> dict[str, Any]:
    """The summary's hull columns of one ship (scalars)."""
    hull, strip, cfg = point.hull, point.strip, point.hull_config
    out: dict[str, Any] = {"hull_id": hull_id(point), "hull_form": str(cfg["form"])}
    for k in _INPUTS:
        out[f"hull_{k}"] = _num(cfg.get(k))
    out["hull_k_yy"] = float(strip.k_yy)
    out["hull_rho_w"] = float(hull.rho_w)
    out["hull_n_stations"] = len(hull.x)
    out["hull_volume"] = float(strip.volume)
    out["hull_lcb"] = float(hull.lcb)
    out["hull_Lg_from_lcb"] = bool(strip.Lg_from_lcb)
    out["frequency"] = str(strip.frequency)
    out["omega_heave"] = float(strip.omega_heave)
    out["omega_pitch"] = float(strip.omega_pitch)
    out["strip_iterations"] = int(strip.iterations)
    return out


def hull_points(spec: StudySpec) -> list[ShipPoint]:
    """The study's distinct hulls (its own first, then its ship sweeps'), once each."""
    seen: dict[str, ShipPoint] = {}
    if spec.hull is not None:
        seen[hull_id(spec.hull)] = spec.hull
    for exp in spec.experiments:
        for p in exp.ships:
            if p.hull is not None:
                seen.setdefault(hull_id(p), p)
    return list(seen.values())


def _grid(point: ShipPoint) -> np.ndarray:
    s, strip = point.ship, point.strip
    used = [w for w in (strip.omega_heave, strip.omega_pitch) if math.isfinite(w)]
    if not used:
        used = [math.sqrt(s.c / s.a), math.sqrt(s.C / s.A)]
    g = FREQUENCY_GRID
    grid = np.geomspace(g["low"] * min(used), g["high"] * max(used), g["num"])
    # the frequencies used are points of the grid, so that the figure marks exact values
    used = [w for w in (strip.omega_heave, strip.omega_pitch) if math.isfinite(w)]
    return np.unique(np.concatenate([grid, used]))


#: The frequency tables computed in this process, by hull id: a table is a function of the
#: hull's config node and units alone, which the id hashes (strip theory on the grid costs
#: seconds; a table is a few kB). At most :data:`_MAX_TABLES`, the oldest dropped first.
_TABLES: dict[str, pd.DataFrame] = {}
_MAX_TABLES = 32


def _frequency_table(point: ShipPoint) -> pd.DataFrame:
    """The hull's eq. (3) coefficients over :func:`_grid` (computed once per hull and
    process)."""
    key = hull_id(point)
    if key not in _TABLES:
        hd = added_mass_damping(point.hull, _grid(point))
        frame: dict[str, Any] = {"hull_id": key, "omega": np.asarray(hd.omega, float)}
        for k in ("a", "b", "d", "e", "A", "B", "D", "E"):
            frame[k] = np.asarray(getattr(hd, k), float)
        frame["omega_heave"] = float(point.strip.omega_heave)
        frame["omega_pitch"] = float(point.strip.omega_pitch)
        if len(_TABLES) >= _MAX_TABLES:
            del _TABLES[next(iter(_TABLES))]
        _TABLES[key] = pd.DataFrame(frame)
    return _TABLES[key].copy()


def hull_tables(points: list[ShipPoint], grid: ShipPoint) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``(sections, frequencies)``: the sections of every hull of ``points``, and the
    frequency grid of ``grid``."""
    sections = []
    for p in points:
        hull, strip = p.hull, p.strip
        n = len(hull.x)
        sections.append(
            pd.DataFrame(
                {
                    "hull_id": hull_id(p),
                    "station": np.arange(n, dtype=np.int64),
                    "x": np.asarray(hull.stations, float),
                    "x_prime": np.asarray(strip.x_prime, float),
                    "B1": np.asarray(strip.B1, float),
                    "T": np.asarray(hull.drafts, float),
                    "sigma": np.asarray(hull.sigmas, float),
                    "S": np.asarray(hull.area, float),
                    "m_prime_heave": np.asarray(strip.m_prime_heave, float),
                    "N_prime_heave": np.asarray(strip.N_prime_heave, float),
                    "m_prime_pitch": np.asarray(strip.m_prime_pitch, float),
                    "N_prime_pitch": np.asarray(strip.N_prime_pitch, float),
                    "omega_heave": float(strip.omega_heave),
                    "omega_pitch": float(strip.omega_pitch),
                }
            )
        )
    return pd.concat(sections, ignore_index=True), _frequency_table(grid)


def hull_outputs(spec: StudySpec) -> list[tuple[str, pd.DataFrame, pa.Schema]]:
    """``(file name, table, schema)`` of ``hull_sections.parquet`` and
    ``hull_frequencies.parquet`` for a study whose ship comes from its hull; empty otherwise
    (the run stage writes them with the other outputs, all or none)."""
    points = hull_points(spec)
    if not points:
        return []
    sections, freqs = hull_tables(points, spec.hull or points[0])
    units = spec.ship.units
    return [
        (HULL_FILES[0], sections, hull_sections_schema(units)),
        (HULL_FILES[1], freqs, hull_frequencies_schema(units)),
    ]
