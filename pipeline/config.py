"""Compose -> check -> plain dataclasses: the one place where a DictConfig is read.

:func:`load_study` converts the composed Hydra config into a :class:`StudySpec` of plain,
validated values (``shipmodel`` objects, numpy axes), so that no DictConfig reaches hot code.
Every value error is a :class:`ConfigError` naming the key and the value and saying what is
allowed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, ListConfig, OmegaConf

from shipmodel import MODELS, ParameterError, ShipParameters, SolverSettings

from .paths import PROJECT_ROOT, study_name

__all__ = [
    "AXES",
    "ConfigError",
    "ExperimentSpec",
    "LoadSpec",
    "RunnerSpec",
    "StudySpec",
    "PROJECT_ROOT",
    "compose",
    "compose_study",
    "load_study",
]

#: Sweep axes, in the order of the cartesian product (outermost first; speed innermost).
AXES: tuple[str, ...] = ("model", "m", "mass_ratio", "x0", "v0", "v0_norm")
_BACKENDS = ("loky", "threading", "multiprocessing", "dask")
_MASS_REFERENCES = ("virtual", "displacement")
_PEAK_WINDOWS = ("overall", "contact")


class ConfigError(ValueError):
    """An invalid configuration value: one line naming the key, the value and what is allowed."""

    def __init__(self, key: str, value: object, allowed: str) -> None:
        self.key, self.value, self.allowed = key, value, allowed
        super().__init__(f"{key}={_show(value)}: {allowed}")


def _show(value: object) -> str:
    if isinstance(value, DictConfig | ListConfig):
        value = OmegaConf.to_container(value)
    return repr(value)


@dataclass(frozen=True)
class LoadSpec:
    """A load case after checking: ``models`` to run, and the values the sweep axes replace."""

    models: tuple[str, ...]
    m: float | None
    mass_ratio: float | None
    x0: float
    v0: float | None
    v0_norm: float | None
    label: str


@dataclass(frozen=True)
class ExperimentSpec:
    """One experiment: its name, load case, sweep axes (key -> 1-D values) and series flag."""

    name: str
    load: LoadSpec
    axes: dict[str, np.ndarray]
    timeseries: bool
    key: str  # config path of the experiment, for error messages ("" at the top level)

    @property
    def n_cases(self) -> int:
        return int(np.prod([len(v) for v in self.axes.values()]))


@dataclass(frozen=True)
class RunnerSpec:
    backend: str
    n_jobs: int
    chunk_size: int
    cache: bool
    progress: bool
    max_cases: int
    address: str | None


@dataclass(frozen=True)
class StudySpec:
    """Everything a run needs, as plain values."""

    name: str
    results_dir: Path
    ship: ShipParameters
    mass_reference: str
    solver: SolverSettings
    tau: np.ndarray
    runner: RunnerSpec
    experiments: tuple[ExperimentSpec, ...]
    peak_window: str = "overall"
    dpi: int = 150
    config_yaml: str = ""
    extras: dict[str, Any] = field(default_factory=dict)

    @property
    def folder(self) -> Path:
        """``<results_dir>/<name>``: where this study's files land."""
        return self.results_dir / self.name

    @property
    def n_cases(self) -> int:
        return sum(e.n_cases for e in self.experiments)


def _finite(key: str, value: Any, *, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(key, value, "expected a finite number")
    if positive and not value > 0:
        raise ConfigError(key, value, "expected a number > 0")
    return float(value)


def _axis(key: str, value: Any) -> np.ndarray | None:
    """A numeric sweep axis: null, a non-empty list of finite numbers, or ``{start, stop, num}``
    with ``num >= 1`` and ``stop >= start``."""
    if value is None:
        return None
    if isinstance(value, DictConfig | dict):
        spec = dict(value)
        if set(spec) != {"start", "stop", "num"}:
            raise ConfigError(key, value, "a range needs exactly the keys start, stop, num")
        start = _finite(f"{key}.start", spec["start"])
        stop = _finite(f"{key}.stop", spec["stop"])
        num = spec["num"]
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise ConfigError(f"{key}.num", num, "expected an integer >= 1")
        if stop < start:
            raise ConfigError(key, value, "expected stop >= start")
        if num == 1 and stop != start:
            raise ConfigError(f"{key}.num", num, "a range of one point needs start == stop")
        return np.linspace(start, stop, num)
    if isinstance(value, ListConfig | list | tuple):
        items = list(value)
        if not items:
            raise ConfigError(
                key, value, "an empty axis gives no cases: use null to keep the load's value"
            )
        return np.array([_finite(key, v) for v in items])
    return np.array([_finite(key, value)])


def _models(key: str, value: Any) -> tuple[str, ...]:
    items = list(value) if isinstance(value, ListConfig | list | tuple) else [value]
    if not items:
        raise ConfigError(key, value, f"expected one or more of {list(MODELS)}")
    for item in items:
        if item not in MODELS:
            raise ConfigError(key, item, f"expected one of {list(MODELS)}")
    if len(set(items)) != len(items):
        raise ConfigError(key, value, "a model is listed twice")
    return tuple(items)


def _experiment(
    name: str, key: str, load: DictConfig, sweep: DictConfig, timeseries: Any, ship: ShipParameters
) -> ExperimentSpec:
    lk = f"{key}load" if key else "load"
    sk = f"{key}sweep" if key else "sweep"
    # the load case's own values are checked even where a sweep axis replaces them
    for name_ in ("m", "mass_ratio", "v0", "v0_norm"):
        if load[name_] is not None:
            _finite(f"{lk}.{name_}", load[name_], positive=True)
    x0_load = _finite(f"{lk}.x0", load.x0)
    if not 0 <= x0_load < ship.L:
        raise ConfigError(
            f"{lk}.x0", x0_load, f"the start must be on the deck, 0 <= x0 < L = {ship.L}"
        )
    axes_raw = {a: _axis(f"{sk}.{a}", sweep[a]) for a in AXES if a != "model"}
    for a, b in (("v0", "v0_norm"), ("m", "mass_ratio")):
        if axes_raw[a] is not None and axes_raw[b] is not None:
            raise ConfigError(f"{sk}.{b}", sweep[b], f"sweep either {a} or {b}, not both")
    if sweep.model is None:
        models = _models(f"{lk}.model", load.model)
    else:
        models = _models(f"{sk}.model", sweep.model)

    def pick(a: str, b: str) -> dict[str, np.ndarray]:
        """The axis of the pair a/b: a sweep axis (values > 0), else the load's one value."""
        for n in (a, b):
            vals = axes_raw[n]
            if vals is not None:
                if (vals <= 0).any():
                    raise ConfigError(f"{sk}.{n}", float(vals[vals <= 0][0]), "expected values > 0")
                return {n: vals}
        given = [n for n in (a, b) if load[n] is not None]
        if len(given) != 1:
            raise ConfigError(
                f"{lk}.{a}", load[a], f"set exactly one of {lk}.{a} and {lk}.{b} (or sweep one)"
            )
        return {given[0]: np.array([float(load[given[0]])])}

    axes: dict[str, np.ndarray] = {"model": np.array(models, dtype=object)}
    axes.update(pick("m", "mass_ratio"))
    x0 = axes_raw["x0"]
    if x0 is None:
        x0 = np.array([x0_load])
    off = ~((x0 >= 0) & (x0 < ship.L))
    if off.any():
        raise ConfigError(
            f"{sk}.x0", float(x0[off][0]), f"the start must be on the deck, 0 <= x0 < L = {ship.L}"
        )
    axes["x0"] = x0
    axes.update(pick("v0", "v0_norm"))
    spec_load = LoadSpec(
        models=models,
        m=load.m,
        mass_ratio=load.mass_ratio,
        x0=float(load.x0),
        v0=load.v0,
        v0_norm=load.v0_norm,
        label=str(load.label),
    )
    swept = sweep.model is not None or any(v is not None for v in axes_raw.values())
    keep = (not swept) if timeseries is None else bool(timeseries)
    return ExperimentSpec(name=name, load=spec_load, axes=axes, timeseries=keep, key=key)


def _ship(cfg: DictConfig) -> ShipParameters:
    values = {
        k: cfg.ship[k]
        for k in (
            "a",
            "b",
            "c",
            "d",
            "e",
            "g",
            "A",
            "B",
            "C",
            "D",
            "E",
            "G",
            "L",
            "Lg",
            "g0",
            "displacement",
        )
    }
    if cfg.ship.units not in ("US", "SI"):
        raise ConfigError("ship.units", cfg.ship.units, "expected 'US' or 'SI'")
    try:
        return ShipParameters(**values, units=str(cfg.ship.units))
    except ParameterError as err:
        raise ConfigError(f"ship.{err.key}", err.value, err.allowed) from None


def compose(overrides: list[str] | tuple[str, ...] = ()) -> DictConfig:
    """The config tree of ``conf/`` composed with Hydra's compose API (as the command line
    would, without running anything)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    from . import schema  # noqa: F401  (registers the structured-config schema)

    with initialize_config_dir(config_dir=str(PROJECT_ROOT / "conf"), version_base="1.3"):
        return hydra_compose(config_name="config", overrides=list(overrides))


def compose_study(overrides: list[str] | tuple[str, ...] = ()) -> StudySpec:
    """:func:`compose` then :func:`load_study`: the study the command line would run."""
    return load_study(compose(overrides))


def load_study(cfg: DictConfig, project_root: Path = PROJECT_ROOT) -> StudySpec:
    """Check the composed config and convert it to a :class:`StudySpec`.

    Raises
    ------
    ConfigError
        The first invalid value, naming its key (e.g. ``sweep.v0``).
    """
    ship = _ship(cfg)
    if cfg.mass_reference not in _MASS_REFERENCES:
        raise ConfigError(
            "mass_reference", cfg.mass_reference, f"expected one of {list(_MASS_REFERENCES)}"
        )
    s = cfg.solver
    try:
        solver = SolverSettings(
            rtol=float(s.rtol),
            free_periods=float(s.free_periods),
            min_steps=int(s.min_steps),
            max_entries=int(s.max_entries),
            max_steps=int(s.max_steps),
        )
    except ParameterError as err:
        raise ConfigError(err.key, err.value, err.allowed) from None
    if not (s.tau_num >= 2):
        raise ConfigError("solver.tau_num", s.tau_num, "expected an integer >= 2")
    if not (0 <= s.tau_start < s.tau_stop) or not math.isfinite(s.tau_stop):
        raise ConfigError(
            "solver.tau_stop",
            s.tau_stop,
            f"expected 0 <= solver.tau_start < tau_stop (tau_start={s.tau_start})",
        )
    tau = np.linspace(float(s.tau_start), float(s.tau_stop), int(s.tau_num))
    r = cfg.runner
    if r.backend not in _BACKENDS:
        raise ConfigError("runner.backend", r.backend, f"expected one of {list(_BACKENDS)}")
    for key in ("n_jobs", "chunk_size", "max_cases"):
        if r[key] < 1:
            raise ConfigError(f"runner.{key}", r[key], "expected an integer >= 1")
    runner = RunnerSpec(
        backend=str(r.backend),
        n_jobs=int(r.n_jobs),
        chunk_size=int(r.chunk_size),
        cache=bool(r.cache),
        progress=bool(r.progress),
        max_cases=int(r.max_cases),
        address=None if r.address is None else str(r.address),
    )
    if cfg.report.peak_window not in _PEAK_WINDOWS:
        raise ConfigError(
            "report.peak_window", cfg.report.peak_window, f"expected one of {list(_PEAK_WINDOWS)}"
        )
    if cfg.report.dpi < 150:
        raise ConfigError("report.dpi", cfg.report.dpi, "expected at least 150")

    if cfg.study is not None:
        if not cfg.study.experiments:
            raise ConfigError("study.experiments", {}, "a study needs at least one experiment")
        experiments = tuple(
            _experiment(n, f"study.experiments.{n}.", e.load, e.sweep, e.timeseries, ship)
            for n, e in cfg.study.experiments.items()
        )
    else:
        experiments = (_experiment("main", "", cfg.load, cfg.sweep, cfg.timeseries, ship),)
    name = study_name(cfg)
    if not name or "/" in name or name in (".", "..") or name.startswith("."):
        raise ConfigError("name", name, "expected a folder name (no '/', not starting with '.')")
    total = sum(e.n_cases for e in experiments)
    if total > runner.max_cases:
        raise ConfigError(
            "runner.max_cases",
            runner.max_cases,
            f"the study has {total} cases; raise runner.max_cases to run it",
        )
    results_dir = Path(str(cfg.results_dir)).expanduser()
    if not results_dir.is_absolute():
        results_dir = project_root / results_dir
    return StudySpec(
        name=name,
        results_dir=results_dir,
        ship=ship,
        mass_reference=str(cfg.mass_reference),
        solver=solver,
        tau=tau,
        runner=runner,
        experiments=experiments,
        peak_window=str(cfg.report.peak_window),
        dpi=int(cfg.report.dpi),
        config_yaml=OmegaConf.to_yaml(cfg, resolve=True),
    )
