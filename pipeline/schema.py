"""Structured-config schema of ``conf/`` (Hydra's ConfigStore): every default and enumeration
of the configuration, once.

Every YAML file of the config tree is merged into these dataclasses at composition, so a
misspelt key, a value of the wrong type or a value outside an enumeration (:class:`Model`,
:class:`Backend`, :class:`MassReference`, :class:`PeakWindow`, :class:`Units`) fails there. The
YAML files set only what differs from these defaults. Every node is closed: a key added with
Hydra's ``+`` that the schema does not know is refused by :func:`unknown_key` (called by
:func:`pipeline.config.load_study`). The values themselves (ranges, physics) are checked by
:func:`pipeline.config.load_study`, the one place of range checks.

This module imports neither ``shipmodel`` nor the solver: the report stage composes the same
tree. The solver defaults here are those of ``shipmodel.SolverSettings`` (a test keeps them
equal); the pipeline passes every one of them explicitly.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, ListConfig, OmegaConf

from .schema_ship import (
    HullConf,
    HullMethod,
    HydroConf,
    Radiation,
    SweepHullConf,
    Units,
)

__all__ = [
    "Backend",
    "Config",
    "HullMethod",
    "MassReference",
    "Model",
    "PeakWindow",
    "Radiation",
    "Units",
    "register",
    "unknown_key",
]


class Model(StrEnum):
    """How a load acts on the deck: ``mass`` (its inertia couples to the hull's motion) or
    ``force`` (the constant weight m g0 only)."""

    mass = "mass"
    force = "force"


class Backend(StrEnum):
    """joblib backend of the runner (``dask``: joblib's Dask backend, ``runner/dask.yaml``)."""

    loky = "loky"
    threading = "threading"
    multiprocessing = "multiprocessing"
    dask = "dask"


class MassReference(StrEnum):
    """Reference mass M of m/M and P/(M g0): ``virtual`` (M = a, the paper's choice) or
    ``displacement`` (the hull's displaced mass)."""

    virtual = "virtual"
    displacement = "displacement"


class PeakWindow(StrEnum):
    """Which maximum the report's sweep plots use: ``overall`` (contact and free phase) or
    ``contact`` (while the load is on the deck)."""

    overall = "overall"
    contact = "contact"


@dataclass
class ShipConf:
    """The hull: the coefficients of eq. (22) under the paper's symbols, and eq. (23); or a
    ``hull`` from which strip theory computes them (eq. 3), when the coefficients are null."""

    a: float | None = None
    b: float | None = None
    c: float | None = None
    d: float | None = None
    e: float | None = None
    g: float | None = None
    A: float | None = None
    B: float | None = None
    C: float | None = None
    D: float | None = None
    E: float | None = None
    G: float | None = None
    L: float | None = None
    Lg: float | None = None
    g0: float | None = None
    displacement: float | None = None
    units: Units = Units.US
    label: str = "custom"
    hull: HullConf | None = None
    radiation: Radiation = Radiation.constant
    hydro: HydroConf = field(default_factory=HydroConf)


@dataclass
class SweepShipConf:
    """Sweep axes over the ship (``sweep.ship.<key>``): each ``null``, a list or
    ``{start, stop, num}``, as the load axes. The coefficient keys sweep a ship given by its
    coefficients; ``hull.<key>`` sweeps a ship given by its hull."""

    a: Any = None
    b: Any = None
    c: Any = None
    d: Any = None
    e: Any = None
    g: Any = None
    A: Any = None
    B: Any = None
    C: Any = None
    D: Any = None
    E: Any = None
    G: Any = None
    L: Any = None
    Lg: Any = None
    g0: Any = None
    displacement: Any = None
    hull: SweepHullConf = field(default_factory=lambda: SweepHullConf())


@dataclass
class GearConf:
    """A load's gear (docs/model.md, "Sprung loads"), set by ``k`` (here, on an entry or by
    a sweep); a null takes the load case's key, then 0. Units: k [force/length], c
    [force*time/length], m_unsprung [mass], lift [-] (the wing's share of the weight)."""

    k: float | None = None
    c: float | None = None
    m_unsprung: float | None = None
    lift: float | None = None


@dataclass
class TouchdownConf:
    """A load arriving from the air (docs/model.md, "Sprung loads"): it touches down at ``t``
    [s] (default 0) with its sprung mass sinking at ``sink_rate`` [length/s] (default 0)
    relative to the deck; set when either is set (or swept)."""

    t: float | None = None
    sink_rate: float | None = None


@dataclass
class SweepGearConf:
    """Sweep axes of the gear (``sweep.gear.<key>``), as the load axes."""

    k: Any = None
    c: Any = None
    m_unsprung: Any = None
    lift: Any = None


@dataclass
class SweepTouchdownConf:
    """Sweep axes of the touch-down (``sweep.touchdown.<key>``), as the load axes."""

    t: Any = None
    sink_rate: Any = None


@dataclass
class DeckLoadConf:
    """One of several loads (``load.loads``); a null value takes the load case's own key of
    the same name (``load.m``, ``load.a``, ...), and a sweep axis replaces it for every load.
    Units: m [mass], x0 [length], v0 [length/s], a [length/s^2], t_start [s], h [length]."""

    model: Model | None = None
    m: float | None = None
    mass_ratio: float | None = None
    x0: float | None = None
    v0: float | None = None
    v0_norm: float | None = None
    a: float | None = None
    t_start: float | None = None
    h: float | None = None
    driven: bool | None = None
    label: str = ""
    gear: GearConf = field(default_factory=GearConf)
    touchdown: TouchdownConf = field(default_factory=TouchdownConf)


@dataclass
class LoadConf:
    """A load case: ``model`` is ``mass``, ``force`` or a list of both (each is run; a scalar
    or a list, so the field is untyped here and its items are checked against :class:`Model` by
    :func:`pipeline.config.load_study`).

    Exactly one of ``m`` / ``mass_ratio`` and one of ``v0`` / ``v0_norm`` is set (here or by a
    sweep axis). With ``loads`` (several loads), or any of ``a``, ``t_start``, ``interval``,
    these keys are the defaults of every load: ``a`` its acceleration [length/s^2],
    ``t_start`` how long it stays parked [s], ``h`` the deck's height above G [length],
    ``driven`` whether the deck pushes it along, and ``interval`` [s] delays load k
    (from 0) by ``k * interval`` (a launch sequence); ``gear`` and ``touchdown`` make every
    load a sprung one (:class:`GearConf`, :class:`TouchdownConf`)."""

    model: Any = "mass"
    m: float | None = None
    mass_ratio: float | None = None
    x0: float = 0.0
    v0: float | None = None
    v0_norm: float | None = None
    label: str = "custom"
    loads: list[DeckLoadConf] = field(default_factory=list)
    a: float | None = None
    t_start: float | None = None
    h: float = 0.0
    driven: bool = False
    interval: float | None = None
    gear: GearConf = field(default_factory=GearConf)
    touchdown: TouchdownConf = field(default_factory=TouchdownConf)


@dataclass
class SweepConf:
    """Sweep axes: each ``null`` (keep the load case's value), a list, or ``{start, stop, num}``
    (evenly spaced, both ends included). The cases are the cartesian product."""

    model: Any = None
    v0: Any = None
    v0_norm: Any = None
    m: Any = None
    mass_ratio: Any = None
    x0: Any = None
    a: Any = None
    interval: Any = None
    radiation: Any = None
    label: str = "custom"
    ship: SweepShipConf = field(default_factory=SweepShipConf)
    gear: SweepGearConf = field(default_factory=SweepGearConf)
    touchdown: SweepTouchdownConf = field(default_factory=SweepTouchdownConf)


@dataclass
class ExperimentConf:
    """One experiment of a study: a load case, a sweep and whether to keep time series."""

    load: LoadConf = field(default_factory=LoadConf)
    sweep: SweepConf = field(default_factory=SweepConf)
    timeseries: bool = False


@dataclass
class StudyConf:
    name: str = MISSING
    description: str = ""
    experiments: dict[str, ExperimentConf] = field(default_factory=dict)


@dataclass
class SolverConf:
    """Batch-solver settings (``shipmodel.SolverSettings``) and the time-series sampling in
    normalised time ``tau = t / t1``, both ends included.

    Attributes
    ----------
    rtol : accuracy target relative to the static response [-]
    free_periods : free-vibration window after contact, in periods of the slowest mode [-]
    min_steps : fewest contact-phase steps per case [-]
    max_entries : (case, step) pairs evaluated at once by the free phase's maxima (memory) [-]
    max_steps : a case needing more steps (a crawling load) is recorded as failed [-]
    tau_start, tau_stop, tau_num : the sampling of the time series [-]
    theta_term : eq. (16)'s ``h theta theta''`` term in the contact forces of several loads
    """

    rtol: float = 1.0e-8
    free_periods: float = 3.0
    min_steps: int = 8
    max_entries: int = 60_000
    max_steps: int = 2_000_000
    tau_start: float = 0.0
    tau_stop: float = 2.0
    tau_num: int = 401
    theta_term: bool = False


@dataclass
class RunnerConf:
    """Where and how the cases are solved.

    Attributes
    ----------
    backend : joblib backend (:class:`Backend`)
    n_jobs : parallel workers
    chunk_size : cases per task of the paper's single-load cases; a worker runs the batch
        solver on a chunk 2,048 cases at a time (:data:`pipeline.chunks.SOLVE_ROWS`), while
        the run's own process handles fewer, larger chunks (its cost is per chunk, not per
        case); time-series, Cummins and several-loads cases go in chunks of at most 2,048
        (several-loads: half of it, and of ``chunk_size``)
    cache : reuse solved cases (keyed by the case inputs and the solver settings)
    progress : progress bar on stderr (only when it is a terminal)
    max_cases : refuse larger studies unless raised
    address : a Dask scheduler (e.g. ``tcp://host:8786``); null starts a local cluster
    """

    backend: Backend = Backend.loky
    n_jobs: int = 2
    chunk_size: int = 8192
    cache: bool = True
    progress: bool = True
    max_cases: int = 1_000_000
    address: str | None = None


@dataclass
class ReportConf:
    """Report settings (``pipeline.report``): ``peak_window`` (:class:`PeakWindow`) and the
    figures' resolution ``dpi`` (at least 150)."""

    peak_window: PeakWindow = PeakWindow.overall
    dpi: int = 150


@dataclass
class Config:
    """The composed configuration.

    Attributes
    ----------
    name : the results folder's name under ``results_dir``; null derives it from the study, or
        from the load case and the sweep (:func:`pipeline.naming.study_name`)
    results_dir : where results land: absolute, or relative to the project root in a checkout
        and to the current directory for an installed package (:func:`pipeline.layout.base_dir`)
    mass_reference : reference mass M of m/M and P/(M g0) (:class:`MassReference`)
    timeseries : keep time series for the top-level experiment; null keeps them when the sweep
        has no axis
    """

    ship: ShipConf = MISSING
    load: LoadConf = MISSING
    sweep: SweepConf = MISSING
    study: StudyConf | None = None
    solver: SolverConf = MISSING
    runner: RunnerConf = MISSING
    report: ReportConf = field(default_factory=ReportConf)
    name: str | None = None
    results_dir: str = "results"
    mass_reference: MassReference = MassReference.virtual
    timeseries: bool | None = None


def register() -> None:
    """Store the schema as ``base_config``, the first entry of ``config.yaml``'s defaults: every
    group option is merged into its typed field and validated there."""
    ConfigStore.instance().store(name="base_config", node=Config)


def _fields(node_type: type) -> dict[str, Any]:
    return typing.get_type_hints(node_type)


def _children(tp: Any) -> tuple[str, Any] | None:
    """How to walk into a value of declared type ``tp``: ("node", dataclass), ("dict", value
    dataclass), ("list", item dataclass), or None (a leaf or an untyped value)."""
    args = [a for a in typing.get_args(tp) if a is not type(None)]
    if dataclasses.is_dataclass(tp):
        return ("node", tp)
    origin = typing.get_origin(tp)
    if origin is dict and len(args) == 2 and dataclasses.is_dataclass(args[1]):
        return ("dict", args[1])
    if origin is list and args and dataclasses.is_dataclass(args[0]):
        return ("list", args[0])
    if len(args) == 1 and origin is not None and dataclasses.is_dataclass(args[0]):
        return ("node", args[0])  # Optional[dataclass]
    return None


def unknown_key(
    cfg: DictConfig, node_type: type | None = None, prefix: str = ""
) -> tuple[str, Any, str] | None:
    """The first key of ``cfg`` that its schema node does not declare, as ``(full key, value,
    the keys allowed there)``, or None. Hydra refuses such a key at composition unless it is
    added with ``+``; this closes every node against that too (``hydra`` itself excluded)."""
    node_type = Config if node_type is None else node_type
    hints = _fields(node_type)
    for key in cfg.keys():
        key = str(key)
        full = f"{prefix}{key}"
        if not prefix and key == "hydra":
            continue
        if OmegaConf.is_missing(cfg, key):
            continue
        value = cfg[key]
        if key not in hints:
            if isinstance(value, DictConfig | ListConfig):
                value = OmegaConf.to_container(value)
            allowed = ", ".join(f.name for f in dataclasses.fields(node_type))
            return full, value, allowed
        how = _children(hints[key])
        if how is None or value is None:
            continue
        kind, sub = how
        if kind == "node" and isinstance(value, DictConfig):
            items = [(f"{full}.", value)]
        elif kind == "dict" and isinstance(value, DictConfig):
            items = [(f"{full}.{k}.", value[k]) for k in value.keys()]
        elif kind == "list" and isinstance(value, ListConfig):
            items = [(f"{full}.{i}.", item) for i, item in enumerate(value)]
        else:
            items = []
        for where, item in items:
            if isinstance(item, DictConfig) and (found := unknown_key(item, sub, where)):
                return found
    return None


register()
