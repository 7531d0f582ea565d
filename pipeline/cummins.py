"""The Cummins equation in a study (``ship.radiation: cummins``, or the sweep axis
``sweep.radiation``): the ship's frequency-dependent radiation data, its fitted model, once per
distinct hull or table, and what the results record of it.

The data come from the ship's hull by its method (``ship.hull.method``: strip theory over
:func:`shipmodel.radiation.default_frequencies`, or the panel code over a grid of as many
frequencies around the ship's natural frequencies), or from a table ``ship.hydro.file`` (Parquet
or CSV with the columns of ``hull_frequencies.parquet``: ``omega, a, b, d, e, A, B, D, E``, a row
at ``omega = inf``). The fit's settings are ``ship.hydro.fit``. Every fault of the data or the
fit is a :class:`pipeline.errors.ConfigError` naming the key (exit 2, before anything is
written).

Per case the summary records :data:`RADIATION_COLUMNS`; the run writes
``radiation_models.parquet`` (:func:`radiation_models_table`): per model its diagnostics and its
poles, and the realisation itself (``M_inf``, ``Ar``, ``Br``, ``Cr`` flattened, row-major), so
that a reader can solve again without refitting.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq
from omegaconf import ListConfig

from shipmodel import ParameterError
from shipmodel.hydro import HydroStore, hydrodynamics, panel_mesh
from shipmodel.model import natural_frequencies
from shipmodel.radiation import (
    COLUMNS,
    DEFAULT_FIT,
    RadiationDataError,
    RadiationFitError,
    RadiationModel,
    default_frequencies,
    kernel_time_grid,
    radiation_data,
    radiation_data_from_table,
    radiation_model,
    retardation,
)

from .errors import ConfigError
from .layout import RADIATION_FILES
from .ships import Mapper, serial
from .spec import ShipPoint, StudySpec
from .tables import radiation_curves_schema, radiation_models_schema

__all__ = [
    "FIT_KEYS",
    "RADIATION",
    "RADIATION_COLUMNS",
    "RadiationRun",
    "Radiations",
    "case_radiation_ids",
    "radiation_columns",
    "radiation_for",
    "radiation_curves_table",
    "radiation_models_table",
    "radiation_outputs",
]

#: The radiation models of ``ship.radiation`` and ``sweep.radiation``.
RADIATION: tuple[str, ...] = ("constant", "cummins")
#: The fit's settings under ``ship.hydro.fit`` (:func:`shipmodel.radiation.fit_state_space`).
FIT_KEYS: tuple[str, ...] = ("tol_damping", "tol_added_mass", "max_order")
#: The summary's radiation columns (NaN, 0, False or "" for the constant model).
RADIATION_COLUMNS: tuple[str, ...] = (
    "radiation", "radiation_id", "radiation_source", "radiation_order", "radiation_r2",
    "radiation_err_damping", "radiation_err_added_mass", "radiation_stable",
    "radiation_passive", "radiation_passivity_margin",
)  # fmt: skip
#: The panel code's grid for a radiation model: as many frequencies as strip theory's, from a
#: fifth of the lower natural frequency to eight times the higher (or the mesh's limit).
_BEM_LOW, _BEM_HIGH, _BEM_FREQUENCIES = 0.2, 8.0, 40
_ID_PERSON = b"shipstudy-rad-1"
_CASE_PERSON = b"shipstudy-case-r"


@dataclass(frozen=True)
class RadiationRun:
    """A fitted radiation model of a study: ``id`` (16 hex digits, the digest of ``M_inf``,
    ``Ar``, ``Br``, ``Cr``), ``source`` (``strip``, ``bem`` or the table's path) and the
    model."""

    id: str
    source: str
    model: RadiationModel


def model_id(model: RadiationModel) -> str:
    """BLAKE2b of the realisation's and ``M_inf``'s little-endian bytes: 16 hex digits."""
    h = hashlib.blake2b(digest_size=8, person=_ID_PERSON)
    for a in (model.M_inf, model.Ar, model.Br, model.Cr):
        arr = np.ascontiguousarray(np.asarray(a, "<f8") + 0.0)
        h.update(np.array(arr.shape, "<i8").tobytes())
        h.update(arr.tobytes())
    return h.hexdigest()


def _fit_settings(hydro: dict[str, Any]) -> dict[str, Any]:
    fit = dict(hydro.get("fit") or {})
    out: dict[str, Any] = {}
    for k in FIT_KEYS:
        v = fit.get(k)
        if v is None:
            continue
        if k == "max_order":
            if isinstance(v, bool) or not isinstance(v, int) or not 2 <= v <= 60:
                raise ConfigError(f"ship.hydro.fit.{k}", v, "expected an even integer 2..60")
            out[k] = int(v)
        else:
            if isinstance(v, bool) or not isinstance(v, int | float) or not 0 < v < 1:
                raise ConfigError(f"ship.hydro.fit.{k}", v, "expected a number in (0, 1)")
            out[k] = float(v)
    return out


def _read_table(text: str) -> dict[str, np.ndarray]:
    """The columns of a Parquet or CSV file (``inf`` in CSV read as a number)."""
    path = Path(text).expanduser()
    if not path.is_file():
        raise ConfigError("ship.hydro.file", text, "no such file (a relative path is taken "
                          "from the current directory)")  # fmt: skip
    try:
        if path.suffix.lower() == ".csv":
            table = pacsv.read_csv(path)
        else:
            table = pq.read_table(path)
    except (pa.ArrowException, OSError) as err:
        reason = " ".join(str(err).split()) or type(err).__name__
        raise ConfigError("ship.hydro.file", text, f"cannot read it as Parquet or CSV: "
                          f"{reason}") from None  # fmt: skip
    out = {}
    for k in COLUMNS:
        if k not in table.column_names:
            raise ConfigError("ship.hydro.file", text, f"no column {k!r} (expected "
                              f"{', '.join(COLUMNS)})")  # fmt: skip
        col = table.column(k)
        try:
            out[k] = np.asarray(col.to_numpy(zero_copy_only=False), dtype=float)
        except (TypeError, ValueError):
            raise ConfigError("ship.hydro.file", text, f"column {k!r} is not numeric") from None
    return out


def _body(point: ShipPoint, hydro: dict[str, Any]) -> tuple[float, float]:
    """The body's mass [mass] and pitch inertia [mass length^2]: the hull's, else the ship's
    displacement / g0 and ``ship.hydro.k_yy``."""
    hull = point.hull
    if hull is not None and getattr(hull, "k_yy", None) is not None:
        mass = float(hull.rho_w * hull.volume)
        return mass, float(hull.k_yy) ** 2 * mass
    k_yy = hydro.get("k_yy")
    if k_yy is None or isinstance(k_yy, bool) or not float(k_yy) > 0:
        raise ConfigError("ship.hydro.k_yy", k_yy, "a ship given by its coefficients needs "
                          "the body's pitch radius of gyration [length] > 0 with a table")
    mass = float(point.ship.displacement) / float(point.ship.g0)
    return mass, float(k_yy) ** 2 * mass


def _bem_options(point: ShipPoint) -> dict[str, Any]:
    """The panel code's mesh options of a hull's ``ship.hull.bem`` node (those set)."""
    bem = dict(point.hull_config.get("bem") or {})
    return {k: bem[k] for k in ("panels", "panel_size", "lid") if bem.get(k) is not None}


def _hull_data(point: ShipPoint, store: HydroStore | None = None):
    """The radiation data of a ship's hull by its method: strip theory on its default grid,
    or the panel code on 40 frequencies from ``0.2`` times the lower natural frequency to
    ``8`` times the higher one or the highest the mesh resolves, whichever is lower (above it
    a panel solution is noise, and :func:`shipmodel.radiation.retardation`'s tail takes over),
    and at infinity; ``store`` keeps the panel code's solutions (a rerun solves nothing)."""
    hull, cfg = point.hull, point.hull_config
    method = str(cfg.get("method") or "strip")
    if method == "strip":
        return radiation_data(hydrodynamics(hull, default_frequencies(hull)))
    mesh = panel_mesh(hull, **_bem_options(point))
    w_lo, w_hi = natural_frequencies(point.ship)
    top = min(_BEM_HIGH * float(w_hi), mesh.max_frequency(float(hull.g0)))
    grid = np.r_[np.geomspace(_BEM_LOW * float(w_lo), top, _BEM_FREQUENCIES), math.inf]
    return radiation_data(hydrodynamics(hull, grid, method="bem", mesh=mesh, store=store))


def radiation_for(
    point: ShipPoint, hydro: dict[str, Any], store: HydroStore | None = None
) -> RadiationRun:
    """The fitted model of a ship (``hydro``: the ``ship.hydro`` node as plain containers):
    from ``ship.hydro.file`` when set, else from its hull (``store``: where the panel code
    keeps its solutions, None: in memory).

    Raises
    ------
    ConfigError
        no frequency data (a ship given by its coefficients and no file), a table that cannot
        be read or fails the data checks (naming ``ship.hydro.file`` and the column), a fit
        that cannot meet its accuracy (``ship.hydro.fit.max_order``).
    """
    fit = _fit_settings(hydro)
    text = hydro.get("file")
    source = ""
    try:
        if text:
            table = _read_table(str(text))
            mass, inertia = _body(point, hydro)
            data = radiation_data_from_table(table, body_mass=mass, body_inertia=inertia,
                                             source=str(text))  # fmt: skip
            source = str(text)
        elif point.hull is not None:
            source = str(point.hull_config.get("method") or "strip")
            data = _hull_data(point, store)
        else:
            raise ConfigError("ship.radiation", "cummins", "the Cummins equation needs "
                              "frequency data: a ship given by its hull (ship.hull) or a table "
                              "(ship.hydro.file)")  # fmt: skip
        model = radiation_model(data, **fit)
    except RadiationFitError as err:
        key = err.key if err.key in FIT_KEYS else "max_order"
        raise ConfigError(f"ship.hydro.fit.{key}", err.value, str(err)) from None
    except RadiationDataError as err:
        if not text and source == "bem" and "not decayed" in str(err):  # the mesh's limit
            panels = panel_mesh(point.hull, **_bem_options(point)).panels
            given = _bem_options(point).get("panels", panels)  # the default mesh: its count
            raise ConfigError("ship.hull.bem.panels", given,
                              f"{err}; the panel code's data end at the highest frequency the "
                              f"mesh ({panels} panels) resolves: a finer mesh (more panels) "
                              "reaches higher") from None  # fmt: skip
        where = "ship.hydro.file" if text else "ship.hull"
        raise ConfigError(where, text or err.value, str(err)) from None
    except ParameterError as err:
        raise ConfigError("ship.hull", err.value, str(err)) from None
    return RadiationRun(model_id(model), source, model)


#: The fitted models of this process, by hull or table and fit settings (a hull's strip table
#: takes seconds; the model of a config node is the same however often it is loaded).
_MEMO: dict[str, RadiationRun] = {}
_MEMO_SIZE = 32


def _file_stamp(text: str) -> str:
    """The table's content digest (empty for a missing file, which then fails its check)."""
    path = Path(text).expanduser()
    if not path.is_file():
        return ""
    return hashlib.blake2b(path.read_bytes(), digest_size=8).hexdigest()


class Radiations:
    """The radiation models of a study's experiments: the axis of each (``sweep.radiation``,
    else ``ship.radiation``), and the Cummins model of each ship, fitted once per distinct hull
    or table (``ship``: the ``ship`` node as plain containers; ``store``: where the panel code
    keeps its solutions, as for the hull's coefficients)."""

    def __init__(
        self, ship: dict[str, Any], store: HydroStore | None = None, mapper: Mapper = serial
    ) -> None:
        self.default = str(ship.get("radiation") or "constant")
        self.hydro = dict(ship.get("hydro") or {})
        self.memo = _MEMO
        self.store = store
        self.mapper = mapper

    def axis(self, value: Any, sk: str) -> tuple[str, ...]:
        """The radiation models of an experiment: ``sweep.radiation`` (a name or a list of
        distinct names of :data:`RADIATION`), else the ship's."""
        if value is None:
            return (self.default,)
        items = list(value) if isinstance(value, list | tuple | ListConfig) else [value]
        if not items or len(set(map(str, items))) != len(items) or any(
            str(v) not in RADIATION for v in items
        ):
            allowed = f"expected one or a list of distinct {', '.join(RADIATION)}"
            raise ConfigError(f"{sk}.radiation", value, allowed)
        return tuple(str(v) for v in items)

    def _key(self, p: ShipPoint) -> str:
        node = p.hull_config if p.hull is not None else {
            k: v for k, v in vars(p.ship).items() if isinstance(v, int | float | str)
        }  # fmt: skip
        key = json.dumps([node, p.ship.units, self.hydro], sort_keys=True, default=repr)
        if self.hydro.get("file"):  # a table: its bytes, not its name
            key += _file_stamp(str(self.hydro["file"]))
        return key

    def attach(self, points: tuple[ShipPoint, ...]) -> tuple[ShipPoint, ...]:
        """The ships with their Cummins models (:func:`radiation_for`), each fitted once: the
        models not fitted yet in this process through the mapper (a hull sweep's over the
        run's workers); the first that fails, in the ships' order, raises its ConfigError."""
        keys = [self._key(p) for p in points]
        fitted = {k: self.memo[k] for k in keys if k in self.memo}
        todo = {k: p for k, p in zip(keys, points, strict=True) if k not in fitted}
        if todo:
            jobs = [(p, self.hydro, self.store) for p in todo.values()]
            results = self.mapper(fits_or_errors, jobs)
            for result in results:
                if not isinstance(result, RadiationRun):
                    raise ConfigError(*result)
            fitted.update(zip(todo, results, strict=True))
            for k in todo:
                if len(self.memo) >= _MEMO_SIZE:
                    self.memo.pop(next(iter(self.memo)))
                self.memo[k] = fitted[k]
        return tuple(replace(p, radiation=fitted[k]) for k, p in zip(keys, points, strict=True))


def fits_or_errors(
    jobs: list[tuple[ShipPoint, dict[str, Any], HydroStore | None]],
) -> list[RadiationRun | tuple[str, Any, str]]:
    """:func:`radiation_for` of each ``(point, hydro, store)`` (in any process): the model, or
    the ConfigError's ``(key, value, allowed)`` (returned, not raised, so that it crosses a
    process boundary intact)."""
    out: list[RadiationRun | tuple[str, Any, str]] = []
    for point, hydro, store in jobs:
        try:
            out.append(radiation_for(point, hydro, store))
        except ConfigError as err:
            out.append((err.key, err.value, err.allowed))
    return out


def radiation_columns(run: RadiationRun | None, n: int) -> dict[str, np.ndarray]:
    """The summary's :data:`RADIATION_COLUMNS` of ``n`` cases of one model (None: constant)."""
    if run is None:
        values: dict[str, Any] = {
            "radiation": "constant", "radiation_id": "", "radiation_source": "",
            "radiation_order": 0, "radiation_r2": math.nan, "radiation_err_damping": math.nan,
            "radiation_err_added_mass": math.nan, "radiation_stable": False,
            "radiation_passive": False, "radiation_passivity_margin": math.nan,
        }  # fmt: skip
    else:
        d = run.model.diagnostics
        values = {
            "radiation": "cummins", "radiation_id": run.id, "radiation_source": run.source,
            "radiation_order": run.model.order,
            "radiation_r2": math.nan if d is None else float(d.r2),
            "radiation_err_damping": math.nan if d is None else float(d.err_damping),
            "radiation_err_added_mass": math.nan if d is None else float(d.err_added_mass),
            "radiation_stable": bool(d is None or d.stable),
            "radiation_passive": bool(d is None or d.passive),
            "radiation_passivity_margin": math.nan if d is None else float(d.passivity_margin),
        }  # fmt: skip
    dtypes = {str: object, int: np.int64, float: float, bool: bool}
    return {
        k: np.broadcast_to(np.asarray(v, dtype=dtypes[type(v)]), (n,)) for k, v in values.items()
    }


def case_radiation_ids(ids: np.ndarray, radiation_id: np.ndarray) -> np.ndarray:
    """The case ids of the Cummins cases: BLAKE2b of the constant model's id and the radiation
    model's (another domain), so that the same load on the same ship has one id per model;
    the constant model's ids are unchanged."""
    out = np.asarray(ids, dtype=object).copy()
    for i in np.flatnonzero(np.asarray(radiation_id, dtype=object) != ""):
        text = f"{out[i]}:{radiation_id[i]}".encode()
        out[i] = hashlib.blake2b(text, digest_size=8, person=_CASE_PERSON).hexdigest()
    return out


def radiation_models_table(runs: list[RadiationRun]) -> pd.DataFrame:
    """``radiation_models.parquet``: one row per model and pole (``pole``: its index;
    ``pole_real``, ``pole_imag`` [1/s]), each with the model's id, source, order, diagnostics
    and realisation (``M_inf`` [mass; mass length; mass length^2], ``Ar`` [1/s], ``Br``,
    ``Cr``, flattened row-major)."""
    rows: list[dict[str, Any]] = []
    for run in runs:
        m = run.model
        d = m.diagnostics.as_dict() if m.diagnostics is not None else {}
        base = {
            "radiation_id": run.id, "source": run.source, "order": m.order,
            "r2": float(d.get("r2", math.nan)),
            "err_damping": float(d.get("err_damping", math.nan)),
            "omega_err_damping": float(d.get("omega_err_damping", math.nan)),
            "err_added_mass": float(d.get("err_added_mass", math.nan)),
            "omega_err_added_mass": float(d.get("omega_err_added_mass", math.nan)),
            "stable": bool(d.get("stable", True)), "passive": bool(d.get("passive", True)),
            "passivity_margin": float(d.get("passivity_margin", math.nan)),
            "tol_damping": float(d.get("tol_damping", DEFAULT_FIT["tol_damping"])),
            "tol_added_mass": float(d.get("tol_added_mass", DEFAULT_FIT["tol_added_mass"])),
            "M_inf": m.M_inf.ravel().tolist(), "Mb": np.asarray(m.Mb).ravel().tolist(),
            "Ar": np.asarray(m.Ar).ravel().tolist(),
            "Br": np.asarray(m.Br).ravel().tolist(), "Cr": np.asarray(m.Cr).ravel().tolist(),
        }  # fmt: skip
        poles = np.asarray(m.realisation.poles)
        for j, p in enumerate(poles):
            rows.append({**base, "pole": j, "pole_real": float(p.real), "pole_imag": float(p.imag)})
    return pd.DataFrame(rows)


_ENTRIES = ("11", "12", "21", "22")


def radiation_curves_table(runs: list[RadiationRun]) -> pd.DataFrame:
    """``radiation_curves.parquet``: per model, the data and the fit of ``Bh(w)`` and
    ``Ah(w)`` (``quantity`` ``Bh``, ``Ah``; on the data's frequencies and 200 frequencies
    log-spaced over them: ``data`` NaN there) and of ``Kr(t)`` (``Kr``: the data's retardation
    function, :func:`shipmodel.radiation.retardation`, and the fit's, on 201 times), per entry
    ``11, 12, 21, 22`` (heave-heave, heave-pitch, ...; the paper's signs: ``Bh_12 = -e``)."""
    frames = []
    for run in runs:
        m, data = run.model, run.model.data
        if data is None:
            continue
        w = np.unique(np.r_[data.omega, np.geomspace(data.omega[0], data.omega[-1], 200)])
        on = np.isin(w, data.omega)
        at = np.searchsorted(data.omega, w[on])
        t = kernel_time_grid(data)
        parts = [
            ("Bh", w, math.nan, data.Bh, on, at, m.damping(w)),
            ("Ah", w, math.nan, data.Ah, on, at, m.added_mass(w)),
            ("Kr", math.nan, t, retardation(data.omega, data.Bh, t), None, None, m.kernel(t)),
        ]
        for qty, omega, tt, have, on_, at_, fit in parts:
            n = fit.shape[0]
            for e, (i, j) in zip(_ENTRIES, ((0, 0), (0, 1), (1, 0), (1, 1)), strict=True):
                col = np.full(n, math.nan)
                if on_ is None:
                    col = have[:, i, j]
                else:
                    col[on_] = have[at_, i, j]
                frames.append(pd.DataFrame({
                    "radiation_id": run.id, "quantity": qty, "entry": e,
                    "omega": np.broadcast_to(omega, (n,)).astype(float),
                    "t": np.broadcast_to(tt, (n,)).astype(float),
                    "data": col, "fit": fit[:, i, j],
                }))  # fmt: skip
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def radiation_outputs(spec: StudySpec) -> list[tuple[str, pd.DataFrame, pa.Schema]]:
    """``(file name, table, schema)`` of ``radiation_models.parquet`` and
    ``radiation_curves.parquet`` for a study with Cummins cases; empty otherwise."""
    runs = list(spec.radiation_runs.values())
    if not runs:
        return []
    units = spec.ship.units
    return [
        (RADIATION_FILES[0], radiation_models_table(runs), radiation_models_schema(units)),
        (RADIATION_FILES[1], radiation_curves_table(runs), radiation_curves_schema(units)),
    ]
