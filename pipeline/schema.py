"""Structured-config schemas of ``conf/`` (Hydra's ConfigStore).

Every YAML file of the config tree is merged into these dataclasses at composition, so an
unknown or misspelt key, or a value of the wrong type, fails there with Hydra's message. The
values themselves (ranges, physics) are checked afterwards by :func:`pipeline.config.load_study`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING


@dataclass
class HullTableConf:
    """An explicit table of sections (``ship.hull.form: table``): per station its position
    from the stern ``x`` [length], waterline beam ``beam`` [length], draft ``draft`` [length]
    and area coefficient ``sigma`` [-], stations in increasing ``x``."""

    x: list[float] = field(default_factory=list)
    beam: list[float] = field(default_factory=list)
    draft: list[float] = field(default_factory=list)
    sigma: list[float] = field(default_factory=list)


@dataclass
class HullConf:
    """A hull from which strip theory computes the coefficients (eq. 3).

    ``form``: ``box``, ``wigley`` or ``parametric`` (stations generated from the main
    dimensions ``L, beam, draft`` [length] and, parametric, ``Cb, Cwp`` [-], ``LCB`` and
    ``LCF`` [length from the stern]), or ``table`` (``table``'s stations and ``L``).
    ``n``: stations of a form. ``Lg`` [length] (null: above the centre of buoyancy), ``k_yy``
    [length] (null: 0.25 L), ``rho_w`` [mass/length^3], ``g0`` [length/s^2] (null: sea water
    and standard gravity in the ship's units), ``KG`` [length] (null: eq. 3's waterplane
    pitch stiffness only). ``frequency``: ``natural`` (each row at its natural frequency),
    ``inf`` or a frequency [rad/s]."""

    form: str = "parametric"
    L: float | None = None
    beam: float | None = None
    draft: float | None = None
    Cb: float | None = None
    Cwp: float | None = None
    LCB: float | None = None
    LCF: float | None = None
    n: int | None = None
    table: HullTableConf = field(default_factory=HullTableConf)
    Lg: float | None = None
    k_yy: float | None = None
    rho_w: float | None = None
    g0: float | None = None
    KG: float | None = None
    frequency: Any = "natural"


@dataclass
class SweepHullConf:
    """Sweep axes over the hull's numeric keys (``sweep.ship.hull.<key>``); ``frequency``
    takes frequencies [rad/s] (finite numbers)."""

    L: Any = None
    beam: Any = None
    draft: Any = None
    Cb: Any = None
    Cwp: Any = None
    LCB: Any = None
    LCF: Any = None
    Lg: Any = None
    k_yy: Any = None
    rho_w: Any = None
    g0: Any = None
    KG: Any = None
    frequency: Any = None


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
    units: str = "US"
    label: str = "custom"
    hull: HullConf | None = None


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
class DeckLoadConf:
    """One of several loads (``load.loads``); a null value takes the load case's own key of
    the same name (``load.m``, ``load.a``, ...), and a sweep axis replaces it for every load.
    Units: m [mass], x0 [length], v0 [length/s], a [length/s^2], t_start [s], h [length]."""

    model: str | None = None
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


@dataclass
class LoadConf:
    """A load case: ``model`` is ``mass``, ``force`` or a list of both (each is run).

    Exactly one of ``m`` / ``mass_ratio`` and one of ``v0`` / ``v0_norm`` is set (here or by a
    sweep axis). With ``loads`` (several loads), or any of ``a``, ``t_start``, ``interval``,
    these keys are the defaults of every load: ``a`` its acceleration [length/s^2],
    ``t_start`` how long it stays parked [s], ``h`` the deck's height above G [length],
    ``driven`` whether the deck pushes it along, and ``interval`` [s] delays load k
    (from 0) by ``k * interval`` (a launch sequence)."""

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
    label: str = "custom"
    ship: SweepShipConf = field(default_factory=SweepShipConf)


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
    """Batch-solver settings and the time-series sampling (``tau = t / t1``)."""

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
    """Where and how the cases are solved."""

    backend: str = "loky"
    n_jobs: int = 2
    chunk_size: int = 2048
    cache: bool = True
    progress: bool = True
    max_cases: int = 1_000_000
    address: str | None = None


@dataclass
class ReportConf:
    """Report settings (``pipeline.report``)."""

    peak_window: str = "overall"
    dpi: int = 150


@dataclass
class Config:
    ship: ShipConf = MISSING
    load: LoadConf = MISSING
    sweep: SweepConf = MISSING
    study: StudyConf | None = None
    solver: SolverConf = MISSING
    runner: RunnerConf = MISSING
    report: ReportConf = field(default_factory=ReportConf)
    name: str | None = None
    results_dir: str = "results"
    mass_reference: str = "virtual"
    timeseries: bool | None = None


def register() -> None:
    """Store the schema as ``base_config``, the first entry of ``config.yaml``'s defaults: every
    group option is merged into its typed field and validated there."""
    ConfigStore.instance().store(name="base_config", node=Config)


register()
