"""Ships from their hull: the summary's hull columns and the hull tables of a run.

For a study whose ship is given by its hull (``ship.hull``), every case row carries the hull's
inputs and what its method (strip theory or the panel code) made of them
(:data:`pipeline.tables.HULL_SUMMARY_COLUMNS`), and the run writes, beside
``summary.parquet``:

- ``hull_sections.parquet``: per distinct hull of stations and per station,
  ``x, x', B1, T, sigma, S`` and strip theory's sectional ``m'``, ``N'`` at the frequencies
  its coefficients were taken at (a hull given by its mesh has no stations, no rows);
- ``hull_frequencies.parquet``: for the study's own hull (the unswept one), ``a, b, d, e, A,
  B, D, E`` over a grid of frequencies around those used (marked by ``omega_heave``,
  ``omega_pitch``), per method (``method``: strip theory's rows for a hull of stations, and
  the panel code's when it solves the hull, with a row at ``omega = inf``);
- ``hull_coefficients.parquet``: per hull and method, the twelve coefficients at the method's
  frequency rule (the report's eq. 22 table compares them),

so that the report needs neither the solver nor ``shipmodel``.
"""

from __future__ import annotations

import hashlib
import json
import math
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa

from shipmodel.hydro import MemoryStore, MeshHull, hydrodynamics, panel_mesh
from shipmodel.strip import added_mass_damping

from .bem_store import DiskStore
from .layout import HULL_FILES
from .spec import ShipPoint, StudySpec
from .tables import hull_coefficients_schema, hull_frequencies_schema, hull_sections_schema

__all__ = [
    "BEM_GRID",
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
#: The panel code's grid: ``num`` frequencies, geometric, from ``low`` times the lowest used
#: to ``high`` times the highest or the highest the mesh resolves (a deep-water wavelength of
#: at least 8 panel radii), whichever is lower; plus the frequencies used and ``inf``.
BEM_GRID = {"low": 0.2, "high": 5.0, "num": 30}
_INPUTS = ("L", "beam", "draft", "Cb", "Cwp", "LCB", "LCF", "KG")
#: Hull keys added after hull ids were first defined, left out of the id at their defaults
#: (so that a hull's id is the same as before they existed).
_NEW_KEYS = {"method": "strip", "mesh": None, "bem": {"panels": None, "panel_size": None,
                                                       "lid": True}}  # fmt: skip


def hull_id(point: ShipPoint) -> str:
    """Content hash of the hull's config node and units: 16 hex digits (BLAKE2b). The keys
    ``method``, ``mesh`` and ``bem`` count only when they differ from their defaults."""
    node = {k: v for k, v in point.hull_config.items() if k not in _NEW_KEYS or
            (str(v) if k == "method" else v) != _NEW_KEYS[k]}  # fmt: skip
    text = json.dumps({"hull": node, "units": point.ship.units}, sort_keys=True, default=repr)
    return hashlib.blake2b(text.encode(), digest_size=8, person=b"shipstudy-hull-1").hexdigest()


def _num(value: Any) -> float:
    return math.nan if value is None else float(value)


def _used(point: ShipPoint) -> Any:
    """What the ship's coefficients came from: the panel code's result, or strip theory's."""
    return point.bem if point.bem is not None else point.strip


def hull_columns(point: ShipPoint) -> dict[str, Any]:
    """The summary's hull columns of one ship (scalars)."""
    hull, used, cfg = point.hull, _used(point), point.hull_config
    out: dict[str, Any] = {"hull_id": hull_id(point), "hull_form": str(cfg["form"])}
    for k in _INPUTS:
        out[f"hull_{k}"] = _num(cfg.get(k))
    out["hull_k_yy"] = float(used.k_yy)
    out["hull_rho_w"] = float(hull.rho_w)
    out["hull_n_stations"] = 0 if isinstance(hull, MeshHull) else len(hull.x)
    out["hull_volume"] = float(used.volume)
    out["hull_lcb"] = float(hull.lcb)
    out["hull_Lg_from_lcb"] = bool(used.Lg_from_lcb)
    out["frequency"] = str(used.frequency)
    out["omega_heave"] = float(used.omega_heave)
    out["omega_pitch"] = float(used.omega_pitch)
    out["strip_iterations"] = int(used.iterations)
    out["hull_method"] = "bem" if point.bem is not None else "strip"
    out["hull_panels"] = int(point.bem.panels) if point.bem is not None else 0
    out["hull_lid_panels"] = int(point.bem.lid_panels) if point.bem is not None else 0
    out["hull_mesh"] = str(cfg.get("mesh") or "")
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


def _grid(point: ShipPoint, coeffs: Any = None) -> np.ndarray:
    """Strip theory's grid of ``hull_frequencies.parquet`` around the frequencies used."""
    s, used_by = point.ship, coeffs if coeffs is not None else point.strip
    used = [w for w in (used_by.omega_heave, used_by.omega_pitch) if math.isfinite(w)]
    if not used:
        used = [math.sqrt(s.c / s.a), math.sqrt(s.C / s.A)]
    g = FREQUENCY_GRID
    grid = np.geomspace(g["low"] * min(used), g["high"] * max(used), g["num"])
    # the frequencies used are points of the grid, so that the figure marks exact values
    used = [w for w in (used_by.omega_heave, used_by.omega_pitch) if math.isfinite(w)]
    return np.unique(np.concatenate([grid, used]))


def bem_grid(point: ShipPoint, max_frequency: float) -> np.ndarray:
    """The panel code's grid (:data:`BEM_GRID`) for a hull, ``inf`` last; ``max_frequency``
    [rad/s]: the highest its mesh resolves."""
    s, bem = point.ship, point.bem
    used = [w for w in (bem.omega_heave, bem.omega_pitch) if math.isfinite(w)]
    low = used or [math.sqrt(s.c / s.a), math.sqrt(s.C / s.A)]
    g = BEM_GRID
    top = min(g["high"] * max(low), max_frequency)
    bottom = min(g["low"] * min(low), 0.5 * top)
    grid = np.geomspace(bottom, top, g["num"])
    return np.concatenate([np.unique(np.concatenate([grid, used])), [math.inf]])


def _frame(point: ShipPoint, hd: Any, coeffs: Any, method: str) -> pd.DataFrame:
    frame: dict[str, Any] = {"hull_id": hull_id(point), "method": method,
                             "omega": np.asarray(hd.omega, float)}  # fmt: skip
    for k in ("a", "b", "d", "e", "A", "B", "D", "E"):
        frame[k] = np.asarray(getattr(hd, k), float)
    frame["omega_heave"] = float(coeffs.omega_heave)
    frame["omega_pitch"] = float(coeffs.omega_pitch)
    return pd.DataFrame(frame)


#: Strip theory's frequency tables computed in this process, by hull id: a table is a
#: function of the hull's config node and units alone, which the id hashes (strip theory on
#: the grid costs seconds; a table is a few kB). At most :data:`_MAX_TABLES`, the oldest
#: dropped first. (The panel code's solutions are kept by its store.)
_TABLES: dict[str, pd.DataFrame] = {}
_MAX_TABLES = 32


def _strip_table(point: ShipPoint) -> pd.DataFrame:
    """Strip theory's eq. (3) coefficients over :func:`_grid` (computed once per hull and
    process; a copy each time)."""
    key = hull_id(point)
    if key not in _TABLES:
        hd = added_mass_damping(point.hull, _grid(point))
        if len(_TABLES) >= _MAX_TABLES:
            del _TABLES[next(iter(_TABLES))]
        _TABLES[key] = _frame(point, hd, point.strip, "strip")
    return _TABLES[key].copy()


def _frequency_table(
    point: ShipPoint, store: DiskStore | None = None, mapper: Any = None
) -> pd.DataFrame:
    """The grid rows of the study's own hull: strip theory's (a hull of stations) and, solved
    by the panel code, its own (through ``store``, so that what was solved is not solved
    again, its frequencies spread by ``mapper``)."""
    parts = []
    if point.strip is not None:
        parts.append(_strip_table(point))
    if point.bem is not None:
        opts = {k: v for k, v in (point.hull_config.get("bem") or {}).items() if v is not None}
        mesh = panel_mesh(point.hull, **opts)
        grid = bem_grid(point, mesh.max_frequency(float(point.hull.g0)))
        hd = hydrodynamics(point.hull, grid, method="bem", mesh=mesh,
                           store=store or MemoryStore(), mapper=mapper)  # fmt: skip
        parts.append(_frame(point, hd, point.bem, "bem"))
    return pd.concat(parts, ignore_index=True)


def _coefficient_rows(points: list[ShipPoint]) -> pd.DataFrame:
    """Per hull and method, the twelve coefficients at the method's rule."""
    rows = []
    for p in points:
        for method, c in (("strip", p.strip), ("bem", p.bem)):
            if c is None:
                continue
            row: dict[str, Any] = {"hull_id": hull_id(p), "method": method}
            row.update({k: float(getattr(c.ship, k)) for k in "abcdegABCDEG"})
            row.update(frequency=str(c.frequency), omega_heave=float(c.omega_heave),
                       omega_pitch=float(c.omega_pitch), iterations=int(c.iterations),
                       panels=int(getattr(c, "panels", 0)),
                       lid_panels=int(getattr(c, "lid_panels", 0)))  # fmt: skip
            rows.append(row)
    return pd.DataFrame(rows)


def hull_tables(
    points: list[ShipPoint], grid: ShipPoint, store: DiskStore | None = None, mapper: Any = None
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``(sections, frequencies)``: the sections of every hull of stations of ``points``, and
    the frequency grid of ``grid`` (the panel code's through ``store`` and ``mapper``)."""
    sections = []
    for p in points:
        hull, strip = p.hull, p.strip
        if strip is None:  # a hull given by its mesh: no stations
            continue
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
    empty = pd.DataFrame({k: pd.Series(dtype=t) for k, t in _SECTION_DTYPES.items()})
    sections_table = pd.concat(sections, ignore_index=True) if sections else empty
    return sections_table, _frequency_table(grid, store, mapper)


_SECTION_DTYPES = {"hull_id": object, "station": np.int64, **dict.fromkeys(
    ("x", "x_prime", "B1", "T", "sigma", "S", "m_prime_heave", "N_prime_heave", "m_prime_pitch",
     "N_prime_pitch", "omega_heave", "omega_pitch"), float)}  # fmt: skip


def hull_outputs(
    spec: StudySpec, store: DiskStore | None = None, mapper: Any = None
) -> list[tuple[str, pd.DataFrame, pa.Schema]]:
    """``(file name, table, schema)`` of ``hull_sections.parquet``,
    ``hull_frequencies.parquet`` and ``hull_coefficients.parquet`` for a study whose ship
    comes from its hull; empty otherwise (the run stage writes them with the other outputs,
    all or none). ``store`` and ``mapper``: the panel code's solutions and workers."""
    points = hull_points(spec)
    if not points:
        return []
    sections, freqs = hull_tables(points, spec.hull or points[0], store, mapper)
    units = spec.ship.units
    return [
        (HULL_FILES[0], sections, hull_sections_schema(units)),
        (HULL_FILES[1], freqs, hull_frequencies_schema(units)),
        (HULL_FILES[2], _coefficient_rows(points), hull_coefficients_schema(units)),
    ]
