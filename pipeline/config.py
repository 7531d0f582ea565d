"""Compose -> check -> plain dataclasses: the one place where a DictConfig is read.

:func:`load_study` converts the composed Hydra config into a :class:`StudySpec` of plain,
validated values (``shipmodel`` objects, numpy axes), so that no DictConfig reaches hot code.
Every value error is a :class:`ConfigError` naming the key and the value and saying what is
allowed.
"""

from __future__ import annotations

import copy
import itertools
import json
import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, ListConfig, OmegaConf

from shipmodel import COEFFICIENTS, MODELS, ParameterError, ShipParameters, SolverSettings
from shipmodel.loads import DeckLoad

from .entry import initialize
from .paths import PROJECT_ROOT, resolve_name, results_dir, study_name
from .schema import SweepHullConf, unknown_key

__all__ = [
    "AXES",
    "LOAD_AXES",
    "ConfigError",
    "ExperimentSpec",
    "LoadSpec",
    "RunnerSpec",
    "SHIP_AXES",
    "ShipPoint",
    "StudySpec",
    "PROJECT_ROOT",
    "compose",
    "compose_study",
    "load_study",
]

#: Sweep axes, in the order of the cartesian product (outermost first; speed innermost).
AXES: tuple[str, ...] = ("model", "m", "mass_ratio", "x0", "v0", "v0_norm")
#: Sweep axes of a several-loads experiment; each sets its value for every load.
LOAD_AXES: tuple[str, ...] = AXES + ("a", "interval")
#: Ship sweep axes (``sweep.ship.<key>``) of a ship given by its coefficients; they are the
#: outermost axes of the cartesian product, in this order.
SHIP_AXES: tuple[str, ...] = COEFFICIENTS + ("L", "Lg", "g0", "displacement")
#: Hull sweep axes (``sweep.ship.hull.<key>``) of a ship given by its hull, after SHIP_AXES.
HULL_AXES: tuple[str, ...] = tuple(f.name for f in fields(SweepHullConf))
#: At most this many hulls per experiment's ship sweep (strip theory costs about a second each).
MAX_HULLS = 1000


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
class ShipPoint:
    """One ship of an experiment: its parameters, and the swept values that made it.

    ``values`` maps each swept key, as written under ``ship`` (``"b"``, ``"hull.beam"``), to
    its value at this point; empty when the ship is not swept. A ship given by its hull also
    holds the hull (``hull``) and what strip theory returned for it (``strip``)."""

    ship: ShipParameters
    values: dict[str, float] = field(default_factory=dict)
    hull: Any = None
    strip: Any = None
    hull_config: dict[str, Any] = field(default_factory=dict)  # the ship.hull node used


@dataclass(frozen=True)
class ExperimentSpec:
    """One experiment: its name, load case, sweep axes (key -> 1-D values) and series flag.

    A several-loads experiment also holds its cases, checked: ``load_sets`` (one tuple of
    :class:`shipmodel.loads.DeckLoad` per case, in the order of the cartesian product of
    ``axes``) and ``case_values`` (per case: ``model``, ``a`` and ``interval``, NaN where the
    loads differ or no interval is set)."""

    name: str
    load: LoadSpec
    axes: dict[str, np.ndarray]
    timeseries: bool
    key: str  # config path of the experiment, for error messages ("" at the top level)
    load_sets: tuple[tuple[DeckLoad, ...], ...] = ()
    case_values: dict[str, np.ndarray] = field(default_factory=dict)
    ships: tuple[ShipPoint, ...] = ()
    ship_axes: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def several(self) -> bool:
        return bool(self.load_sets)

    @property
    def n_cases(self) -> int:
        if self.several:
            return len(self.load_sets)
        return max(1, len(self.ships)) * int(np.prod([len(v) for v in self.axes.values()]))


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
    hull: ShipPoint | None = None  # the study's own ship when it is given by its hull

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


def _axis_len(value: Any) -> int:
    """Points of a sweep axis, counted without building it (1 for null, or for a malformed
    axis, which :func:`_axis` then reports)."""
    if isinstance(value, DictConfig | dict):
        num = value.get("num")
        return num if isinstance(num, int) and not isinstance(num, bool) and num > 1 else 1
    if isinstance(value, ListConfig | list | tuple):
        return max(len(value), 1)
    return 1


def _count_cases(cfg: DictConfig) -> int:
    """The study's number of cases from the lengths of its sweep axes, before any axis is
    built, so that a grid too large for ``runner.max_cases`` is refused in constant memory."""
    if cfg.study is not None and cfg.study.experiments:
        pairs = [(e.load, e.sweep) for e in cfg.study.experiments.values()]
    else:
        pairs = [(cfg.load, cfg.sweep)]
    total = 0
    for load, sweep in pairs:
        n = _axis_len(sweep.model if sweep.model is not None else load.model)
        for a in LOAD_AXES[1:]:
            n *= _axis_len(sweep.get(a))
        total += n
    return total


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
    return ExperimentSpec(
        name=name,
        load=_load_spec(load, models),
        axes=axes,
        timeseries=_keeps_series(sweep, axes_raw, timeseries),
        key=key,
    )


def _load_spec(load: DictConfig, models: tuple) -> LoadSpec:
    return LoadSpec(
        models=tuple(m for m in models if m is not None),
        m=load.m,
        mass_ratio=load.mass_ratio,
        x0=float(load.x0),
        v0=load.v0,
        v0_norm=load.v0_norm,
        label=str(load.label),
    )


def _keeps_series(sweep: DictConfig, axes_raw: dict, timeseries: Any) -> bool:
    """``timeseries`` if set, else whether the sweep has no axis."""
    swept = sweep.model is not None or any(v is not None for v in axes_raw.values())
    return (not swept) if timeseries is None else bool(timeseries)


def _is_several(load: DictConfig, sweep: DictConfig) -> bool:
    """Several-loads mode: a ``loads`` list, or a key only the extension knows."""
    return bool(load.loads) or any(
        v is not None for v in (load.a, load.t_start, load.interval, sweep.a, sweep.interval)
    )


def _several_experiment(
    name: str,
    key: str,
    load: DictConfig,
    sweep: DictConfig,
    timeseries: Any,
    ship: ShipParameters,
    mass_ref: float,
    max_cases: int,
) -> ExperimentSpec:
    """A several-loads experiment: every case's loads built and checked here, so that a bad
    value fails before anything runs. Precedence per load and key: the sweep axis, then the
    entry of ``load.loads``, then the load case's key of the same name."""
    lk = f"{key}load" if key else "load"
    sk = f"{key}sweep" if key else "sweep"
    for k in ("m", "mass_ratio", "v0_norm"):
        if load[k] is not None:
            _finite(f"{lk}.{k}", load[k], positive=True)
    for k in ("v0", "a", "t_start", "interval"):
        if load[k] is not None:
            _finite(f"{lk}.{k}", load[k])
    _finite(f"{lk}.h", load.h)
    _finite(f"{lk}.x0", load.x0)
    for k in ("t_start", "interval"):
        if load[k] is not None and load[k] < 0:
            raise ConfigError(f"{lk}.{k}", load[k], "expected a time >= 0")
    entries = list(load.loads) or [None]
    for k, entry in [(None, load)] + list(enumerate(load.loads)):
        where = lk if k is None else f"{lk}.loads.{k}"
        for a, b in (("m", "mass_ratio"), ("v0", "v0_norm")):
            if entry[a] is not None and entry[b] is not None:
                raise ConfigError(f"{where}.{b}", entry[b], f"set either {where}.{a} or {b}")
    raw = {a: _axis(f"{sk}.{a}", sweep[a]) for a in LOAD_AXES if a != "model"}
    for a, b in (("v0", "v0_norm"), ("m", "mass_ratio")):
        if raw[a] is not None and raw[b] is not None:
            raise ConfigError(f"{sk}.{b}", sweep[b], f"sweep either {a} or {b}, not both")
    for a in ("m", "mass_ratio", "v0_norm"):
        if raw[a] is not None and (raw[a] <= 0).any():
            raise ConfigError(f"{sk}.{a}", float(raw[a][raw[a] <= 0][0]), "expected values > 0")
    if raw["interval"] is not None and (raw["interval"] < 0).any():
        bad = float(raw["interval"][raw["interval"] < 0][0])
        raise ConfigError(f"{sk}.interval", bad, "expected times >= 0")
    if sweep.model is not None:
        models = _models(f"{sk}.model", sweep.model)
    elif load.model is not None:
        models = _models(f"{lk}.model", load.model)
    else:
        models = (None,)
    axes: dict[str, np.ndarray] = {"model": np.array(models, dtype=object)}
    axes.update({a: v for a, v in raw.items() if v is not None})
    n_cases = int(np.prod([len(v) for v in axes.values()]))
    if n_cases > max_cases:
        raise ConfigError(
            "runner.max_cases", max_cases, f"the study has {n_cases} cases; raise it to run them"
        )
    v_ref = float(np.sqrt(ship.L * ship.g0))
    load_sets: list[tuple[DeckLoad, ...]] = []
    values: dict[str, list] = {"model": [], "a": [], "interval": []}
    names = list(axes)
    # plain containers for the loop over the cases: OmegaConf's node access costs about 40 us
    # a key, which made a 10^4-case launch sweep (3 loads, 8 keys each) compose in 12 s
    plain = OmegaConf.to_container(load, resolve=True)
    plain_entries = [
        None if e is None else OmegaConf.to_container(e, resolve=True) for e in entries
    ]
    with_model = sweep.model is None
    for combo in itertools.product(*(axes[n] for n in names)):
        point = dict(zip(names, combo, strict=True))
        # the load case's own model (or list of them) comes after an entry's; sweep.model first
        case_model = point.pop("model") if with_model else None
        built = []
        for k, entry in enumerate(plain_entries):
            built.append(
                _deck_load(k, entry, point, case_model, plain, lk, sk, ship, mass_ref, v_ref)
            )
        load_sets.append(tuple(built))
        mods = {b.model for b in built}
        accs = {b.a for b in built}
        values["model"].append(mods.pop() if len(mods) == 1 else "mixed")
        values["a"].append(accs.pop() if len(accs) == 1 else np.nan)
        interval = point.get("interval", plain["interval"])
        values["interval"].append(np.nan if interval is None else float(interval))
    return ExperimentSpec(
        name=name,
        load=_load_spec(load, models),
        axes=axes,
        timeseries=_keeps_series(sweep, raw, timeseries),
        key=key,
        load_sets=tuple(load_sets),
        case_values={
            "model": np.array(values["model"], dtype=object),
            "a": np.array(values["a"], float),
            "interval": np.array(values["interval"], float),
        },
    )


def _deck_load(k, entry, point, case_model, load, lk, sk, ship, mass_ref, v_ref) -> DeckLoad:
    """Load ``k`` of one case: each key from the sweep point, the entry or the load case."""
    ek = f"{lk}.loads.{k}"
    src: dict[str, str] = {}

    def pick(*names: str, default: Any = None) -> tuple[str | None, Any]:
        """The first of ``names`` set on the sweep point, the entry, the load case."""
        for where, get in (
            (sk, lambda n: point.get(n)),
            (ek, lambda n: None if entry is None else entry[n]),
            (lk, lambda n: case_model if n == "model" else load[n] if n in load else None),
        ):
            for n in names:
                v = get(n)
                if v is not None:
                    src[names[0]] = f"{where}.{n}"
                    return n, v
        src[names[0]] = f"{ek}.{names[0]}"
        return None, default

    if entry is not None:
        for n in ("m", "mass_ratio", "v0", "v0_norm", "x0", "a", "t_start", "h"):
            if entry[n] is not None:
                _finite(f"{ek}.{n}", entry[n], positive=n in ("m", "mass_ratio", "v0_norm"))
    _, model = pick("model")
    if model is None:
        raise ConfigError(f"{ek}.model", None, f"set {ek}.model or {lk}.model")
    if model not in MODELS:
        raise ConfigError(src["model"], model, f"expected one of {list(MODELS)}")
    which, mv = pick("m", "mass_ratio")
    if which is None:
        raise ConfigError(f"{ek}.m", None, f"set {ek}.m or {ek}.mass_ratio (or {lk}.m)")
    m = float(mv) * (mass_ref if which == "mass_ratio" else 1.0)
    which, vv = pick("v0", "v0_norm", default=0.0)
    v0 = float(vv) * (v_ref if which == "v0_norm" else 1.0)
    _, x0 = pick("x0")
    _, acc = pick("a", default=0.0)
    _, t0 = pick("t_start", default=0.0)
    _, h = pick("h", default=0.0)
    _, driven = pick("driven", default=False)
    interval = point.get("interval", load["interval"])
    t_start = float(t0) + (k * float(interval) if interval is not None else 0.0)
    if not 0 <= float(x0) < ship.L:
        raise ConfigError(
            src["x0"], float(x0), f"the start must be on the deck, 0 <= x0 < L = {ship.L}"
        )
    try:
        return DeckLoad(
            model=str(model),
            m=m,
            x0=float(x0),
            v0=v0,
            a=float(acc),
            t_start=t_start,
            h=float(h),
            driven=bool(driven),
        )
    except ParameterError as err:
        if err.key == "v0" and t_start > 0 and v0 != 0:
            raise ConfigError(
                src["v0"], v0, f"a load parked until t_start = {t_start} s starts from rest"
            ) from None
        raise ConfigError(src.get(err.key, f"{ek}.{err.key}"), err.value, err.allowed) from None


def _named(key: str, value: object, allowed: str, values: dict[str, float], sk: str) -> ConfigError:
    """An error of the ship's ``key`` (as written under ``ship``, e.g. ``"A"``,
    ``"hull.draft"``) as a ConfigError naming the config key: the sweep key when the ship is a
    point of a ship sweep (the swept key itself if it is the offending one)."""
    if not values:
        return ConfigError(f"ship.{key}", value, allowed)
    if key in values:
        return ConfigError(f"{sk}.ship.{key}", values[key], allowed)
    (first, v), *rest = values.items()
    others = "".join(f", {sk}.ship.{k}={x!r}" for k, x in rest)
    return ConfigError(f"{sk}.ship.{first}", v, f"gives ship.{key}={value!r}{others}: {allowed}")


def _ship_error(err: ParameterError, values: dict[str, float], sk: str) -> ConfigError:
    """A ship's ParameterError as a ConfigError (see :func:`_named`)."""
    return _named(err.key, err.value, err.allowed, values, sk)


def _coefficient_ship(raw: dict[str, Any]) -> ShipParameters:
    """The ship of a ``ship`` node given by its coefficients (raises ParameterError)."""
    for k in SHIP_AXES:
        if raw.get(k) is None:
            raise ParameterError(
                k, None, "set the twelve coefficients, L, Lg, g0 and displacement, or ship.hull"
            )
    return ShipParameters(**{k: raw[k] for k in SHIP_AXES}, units=str(raw["units"]))


def _check_ship_node(raw: dict[str, Any]) -> None:
    if raw.get("units") not in ("US", "SI"):
        raise ConfigError("ship.units", raw.get("units"), "expected 'US' or 'SI'")
    if raw.get("hull") is not None:
        for k in SHIP_AXES:
            if raw.get(k) is not None:
                raise ConfigError(
                    f"ship.{k}",
                    raw[k],
                    "a ship given by its hull (ship.hull) takes its coefficients from strip "
                    "theory: set this key to null, or give no hull",
                )


class _Ships:
    """Builds the ships of a study, once per distinct ``ship`` node (a hull's strip integrals
    are computed once, however many experiments and cases use it)."""

    def __init__(self, raw: dict[str, Any], n_jobs: int = 2) -> None:
        _check_ship_node(raw)
        self.raw = raw
        self.n_jobs = n_jobs
        self.memo: dict[str, ShipPoint] = {}

    @property
    def from_hull(self) -> bool:
        return self.raw.get("hull") is not None

    def _raw(self, values: dict[str, float]) -> tuple[dict[str, Any], str]:
        """The ``ship`` node with ``values`` set, and its memo key."""
        raw = copy.deepcopy(self.raw)
        for key, value in values.items():
            node = raw
            *parents, last = key.split(".")
            for p in parents:
                node = node[p]
            node[last] = float(value)
        return raw, json.dumps(raw, sort_keys=True, default=repr)

    def prefetch(self, combos: list[dict[str, float]], sk: str) -> None:
        """Compute the hulls of ``combos`` not computed yet, over ``runner.n_jobs`` worker
        processes when there are several (joblib, loky, one BLAS thread each; a hull's result
        does not depend on where it is computed); the first invalid one, in ``combos`` order,
        raises its ConfigError."""
        if not self.from_hull:
            return
        todo: dict[str, tuple[dict[str, Any], dict[str, float]]] = {}
        for values in combos:
            raw, key = self._raw(values)
            if key not in self.memo and key not in todo:
                todo[key] = (raw, values)
        if not todo:
            return
        jobs = list(todo.values())
        workers = max(1, min(self.n_jobs, len(jobs)))
        if workers == 1:  # one hull, or runner.n_jobs=1: here
            results = _hull_points_or_errors(jobs, sk)
        else:  # one batch per worker process (joblib, loky), each its hulls in turn
            import joblib

            batches = [jobs[i::workers] for i in range(workers)]
            with joblib.parallel_config(backend="loky", inner_max_num_threads=1):
                done = joblib.Parallel(n_jobs=workers)(
                    joblib.delayed(_hull_points_or_errors)(batch, sk) for batch in batches
                )
            by_job = {id(job): r for batch, rs in zip(batches, done, strict=True)
                      for job, r in zip(batch, rs, strict=True)}  # fmt: skip
            results = [by_job[id(job)] for job in jobs]
        for key, result in zip(todo, results, strict=True):
            if isinstance(result, ShipPoint):
                self.memo[key] = result
        for result in results:
            if not isinstance(result, ShipPoint):
                raise ConfigError(*result)

    def point(self, values: dict[str, float], sk: str) -> ShipPoint:
        """The ship with ``values`` (key under ``ship`` -> value) replacing the node's own."""
        raw, memo_key = self._raw(values)
        if memo_key not in self.memo and raw.get("hull") is not None:
            self.prefetch([values], sk)
        if memo_key in self.memo:
            return replace(self.memo[memo_key], values=dict(values))
        try:
            point = ShipPoint(_coefficient_ship(raw), dict(values))
        except ParameterError as err:
            raise _ship_error(err, values, sk) from None
        self.memo[memo_key] = point
        return point

    def axes(self, sweep_ship: Any, sk: str) -> dict[str, np.ndarray]:
        """The ship sweep axes of ``sweep.ship`` (key under ``ship`` -> values), checked."""
        axes: dict[str, np.ndarray] = {}
        if sweep_ship is None:
            return axes
        for k in SHIP_AXES:
            vals = _axis(f"{sk}.ship.{k}", sweep_ship[k])
            if vals is None:
                continue
            if self.from_hull:
                raise ConfigError(
                    f"{sk}.ship.{k}",
                    sweep_ship[k],
                    "the ship comes from its hull, which fixes its coefficients: sweep a hull "
                    f"key instead ({sk}.ship.hull.<key>)",
                )
            axes[k] = vals
        for k in HULL_AXES:
            vals = _axis(f"{sk}.ship.hull.{k}", sweep_ship.hull[k])
            if vals is None:
                continue
            if not self.from_hull:
                raise ConfigError(
                    f"{sk}.ship.hull.{k}",
                    sweep_ship.hull[k],
                    "the ship is given by its coefficients, not by a hull (choose a ship "
                    "option with a hull, e.g. ship=table1_hull)",
                )
            axes[f"hull.{k}"] = vals
        return axes

    def points(self, axes: dict[str, np.ndarray], sk: str, max_cases: int) -> tuple:
        """Every ship of the cartesian product of ``axes`` (first axis outermost)."""
        n = int(np.prod([len(v) for v in axes.values()])) if axes else 1
        if n > max_cases:
            raise ConfigError(
                "runner.max_cases", max_cases, f"the ship sweep alone has {n} ships; raise it"
            )
        names = list(axes)
        combos = [
            dict(zip(names, (float(v) for v in combo), strict=True))
            for combo in itertools.product(*(axes[k] for k in names))
        ]
        self.prefetch(combos, sk)
        return tuple(self.point(values, sk) for values in combos)


#: Hull forms of ``ship.hull.form`` and the config keys each takes besides the common ones.
HULL_FORMS: dict[str, tuple[str, ...]] = {
    "table": ("L", "table"),
    "box": ("L", "beam", "draft", "n"),
    "wigley": ("L", "beam", "draft", "n"),
    "parametric": ("L", "beam", "draft", "Cb", "Cwp", "LCB", "LCF", "n"),
}
_HULL_COMMON = ("Lg", "k_yy", "rho_w", "g0", "KG")
_HULL_FORM_KEYS = ("L", "beam", "draft", "Cb", "Cwp", "LCB", "LCF", "n", "table")
_HULL_REQUIRED = {"table": ("L", "table"), "parametric": ("L", "beam", "draft", "Cb", "Cwp", "LCB")}


def _frequency_rule(value: Any) -> str | float:
    """``ship.hull.frequency``: ``natural``, ``inf`` or a frequency > 0 [rad/s]."""
    if isinstance(value, str) and value in ("natural", "inf"):
        return value
    if isinstance(value, int | float) and not isinstance(value, bool) and value > 0:
        return float(value)
    raise ConfigError(
        "ship.hull.frequency", value, "expected natural, inf or a frequency > 0 [rad/s]"
    )


def build_hull(hull: dict[str, Any], units: str) -> Any:
    """The :class:`shipmodel.strip.Hull` of a ``ship.hull`` node (plain dict).

    Raises
    ------
    ConfigError
        An unknown form, a key the form needs left null, or one it does not take set.
    ParameterError
        A value the hull rejects (raised by ``shipmodel.strip.Hull``).
    """
    from shipmodel.strip import Hull

    form = hull.get("form")
    if form not in HULL_FORMS:
        raise ConfigError("ship.hull.form", form, f"expected one of {list(HULL_FORMS)}")
    table = hull.get("table") or {}
    given = {k: hull.get(k) for k in _HULL_FORM_KEYS}
    given["table"] = table if any(table.get(k) for k in ("x", "beam", "draft", "sigma")) else None
    for k, v in given.items():
        if v is not None and k not in HULL_FORMS[form]:
            raise ConfigError(f"ship.hull.{k}", v, f"the {form} form does not take it")
    for k in _HULL_REQUIRED.get(form, ("L", "beam", "draft")):
        if given[k] is None:
            need = "ship.hull.table.x, beam, draft and sigma" if k == "table" else "it"
            raise ConfigError(f"ship.hull.{k}", None, f"the {form} form needs {need}")
    fields_ = {k: hull[k] for k in _HULL_COMMON if hull.get(k) is not None}
    fields_["units"] = units
    n = {} if hull.get("n") is None else {"n": int(hull["n"])}
    if form == "table":
        t = table
        for k in ("beam", "draft", "sigma"):
            if len(t[k]) != len(t["x"]):
                raise ConfigError(
                    f"ship.hull.table.{k}",
                    t[k],
                    f"expected one value per station of ship.hull.table.x ({len(t['x'])})",
                )
        return Hull(
            x=tuple(t["x"]),
            beam=tuple(t["beam"]),
            draft=tuple(t["draft"]),
            sigma=tuple(t["sigma"]),
            L=hull["L"],
            form="table",
            **fields_,
        )
    if form == "box":
        return Hull.box(hull["L"], hull["beam"], hull["draft"], **n, **fields_)
    if form == "wigley":
        return Hull.wigley(hull["L"], hull["beam"], hull["draft"], **n, **fields_)
    if hull.get("LCF") is not None:
        fields_["LCF"] = hull["LCF"]
    return Hull.parametric(
        hull["L"], hull["beam"], hull["draft"], hull["Cb"], hull["Cwp"], hull["LCB"], **n, **fields_
    )


def _hull_key(err_key: str, form: str) -> str:
    """The config key (under ``ship``) of a hull's ParameterError key."""
    if form == "table" and err_key in ("x", "beam", "draft", "sigma"):
        return f"hull.table.{err_key}"
    if err_key in ("omega", "frequency"):
        return "hull.frequency"
    if form != "table" and err_key in ("B", "T"):
        return {"B": "hull.beam", "T": "hull.draft"}[err_key]
    if err_key == "units":
        return "units"
    if err_key == "LCB" or err_key in _HULL_COMMON or err_key in HULL_FORMS.get(form, ()):
        return f"hull.{err_key}"
    return "hull.form"  # a station the form generated (e.g. a section no Lewis form fits)


def _hull_point(raw: dict[str, Any], values: dict[str, float], sk: str) -> ShipPoint:
    """The ship of a hull: eq. (3) by strip theory at the hull's frequency rule."""
    from shipmodel.strip import StripError, strip_coefficients

    hull_raw = raw["hull"]
    form = str(hull_raw.get("form"))
    try:
        rule = _frequency_rule(hull_raw.get("frequency"))
    except ConfigError as err:
        raise _named("hull.frequency", err.value, err.allowed, values, sk) from None
    try:
        hull = build_hull(hull_raw, str(raw["units"]))
        strip = strip_coefficients(hull, frequency=rule)
    except ParameterError as err:
        key = _hull_key(err.key, form)
        if key == "hull.form":
            raise _named(key, form, str(err), values, sk) from None
        raise _named(key, err.value, err.allowed, values, sk) from None
    except StripError as err:
        raise _named("hull.frequency", rule, str(err), values, sk) from None
    return ShipPoint(strip.ship, dict(values), hull, strip, copy.deepcopy(hull_raw))


def _hull_points_or_errors(
    jobs: list[tuple[dict[str, Any], dict[str, float]]], sk: str
) -> list[ShipPoint | tuple[str, Any, str]]:
    """:func:`_hull_point` of each ``(raw, values)`` in a worker: the point, or the
    ConfigError's ``(key, value, allowed)`` (returned, not raised, so that it crosses the
    process boundary intact)."""
    out: list[ShipPoint | tuple[str, Any, str]] = []
    for raw, values in jobs:
        try:
            out.append(_hull_point(raw, values, sk))
        except ConfigError as err:
            out.append((err.key, err.value, err.allowed))
    return out


def _n_jobs(cfg: DictConfig) -> int:
    n = cfg.runner.n_jobs
    return n if isinstance(n, int) and n >= 1 else 1


def _ship(cfg: DictConfig) -> ShipParameters:
    """The study's ship (unswept), checked."""
    return _Ships(OmegaConf.to_container(cfg.ship, resolve=True)).point({}, "sweep").ship


def compose(
    overrides: list[str] | tuple[str, ...] = (), config_dir: str | Path | None = None
) -> DictConfig:
    """The config tree composed with Hydra's compose API (as the command line would, without
    running anything: ``pkg://shipstudy_conf``, with ``config_dir`` searched first when
    given), with ``name`` resolved as the command line resolves it
    (:func:`pipeline.paths.study_name`)."""
    from hydra import compose as hydra_compose
    from omegaconf import open_dict

    from . import schema  # noqa: F401  (registers the structured-config schema)

    overrides = list(overrides)
    if config_dir is not None:
        overrides.append(f"hydra.searchpath=[file://{Path(config_dir).expanduser().resolve()}]")
    with initialize():
        cfg = hydra_compose(config_name="config", overrides=overrides, return_hydra_config=True)
        choices = dict(cfg.hydra.runtime.choices)
        with open_dict(cfg):
            del cfg["hydra"]
        return resolve_name(cfg, choices, multirun=False)


def compose_study(overrides: list[str] | tuple[str, ...] = ()) -> StudySpec:
    """:func:`compose` then :func:`load_study`: the study the command line would run."""
    return load_study(compose(overrides))


def load_study(cfg: DictConfig, project_root: Path | None = None) -> StudySpec:
    """Check the composed config and convert it to a :class:`StudySpec`: the one place where
    values are range-checked (types and enumerations are checked at composition, against
    :mod:`pipeline.schema`). A relative ``results_dir`` is taken relative to ``project_root``,
    by default :func:`pipeline.paths.base_dir`.

    Raises
    ------
    ConfigError
        The first invalid value, naming its key (e.g. ``sweep.v0``), or a key the schema does
        not know (added with Hydra's ``+``).
    """
    extra = unknown_key(cfg)
    if extra is not None:
        key, value, allowed = extra
        raise ConfigError(key, value, f"not a key of the schema; expected one of {allowed}")
    ships = _Ships(OmegaConf.to_container(cfg.ship, resolve=True), _n_jobs(cfg))
    base = ships.point({}, "sweep")
    ship = base.ship
    s = cfg.solver
    try:
        solver = SolverSettings(
            rtol=float(s.rtol),
            free_periods=float(s.free_periods),
            min_steps=int(s.min_steps),
            max_entries=int(s.max_entries),
            max_steps=int(s.max_steps),
            theta_term=bool(s.theta_term),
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
    counted = _count_cases(cfg)
    if counted > runner.max_cases:
        raise ConfigError(
            "runner.max_cases",
            runner.max_cases,
            f"the study has {counted} cases; raise runner.max_cases to run it",
        )
    if cfg.report.dpi < 150:
        raise ConfigError("report.dpi", cfg.report.dpi, "expected at least 150")

    def experiment(name: str, key: str, load, sweep, timeseries) -> ExperimentSpec:
        def build(p: ShipPoint) -> ExperimentSpec:
            """The experiment's load cases on the ship of ``p``, checked against it."""
            if _is_several(load, sweep):
                mass_ref = p.ship.reference_mass(str(cfg.mass_reference))
                return _several_experiment(
                    name, key, load, sweep, timeseries, p.ship, mass_ref, runner.max_cases
                )
            return _experiment(name, key, load, sweep, timeseries, p.ship)

        sk = f"{key}sweep" if key else "sweep"
        ship_axes = ships.axes(sweep.ship, sk)
        points: tuple[ShipPoint, ...] = (base,)
        if ship_axes:
            # count the cases before any hull is computed: the load cases on the study's own
            # ship times the ships
            n_ships = int(np.prod([len(v) for v in ship_axes.values()]))
            first = build(base)
            if n_ships * first.n_cases > runner.max_cases:
                raise ConfigError(
                    "runner.max_cases",
                    runner.max_cases,
                    f"the experiment {name} has {n_ships} ships x {first.n_cases} load cases; "
                    "raise it to run them",
                )
            if ships.from_hull and n_ships > MAX_HULLS:
                raise ConfigError(
                    f"{sk}.ship.hull",
                    {k: len(v) for k, v in ship_axes.items()},
                    f"{n_ships} hulls: at most {MAX_HULLS} per experiment (each costs about a "
                    "second of strip theory)",
                )
            points = ships.points(ship_axes, sk, runner.max_cases)
        parts = []
        for p in points:
            parts.append(build(p))
        first = parts[0]
        if first.several:  # the ships outermost: every ship's cases in the load axes' order
            values = {
                k: np.concatenate([e.case_values[k] for e in parts]) for k in first.case_values
            }
            load_sets = tuple(s for e in parts for s in e.load_sets)
            first = replace(first, load_sets=load_sets, case_values=values)
        return replace(first, ships=points, ship_axes=ship_axes)

    if cfg.study is not None:
        if not cfg.study.experiments:
            raise ConfigError("study.experiments", {}, "a study needs at least one experiment")
        experiments = tuple(
            experiment(n, f"study.experiments.{n}.", e.load, e.sweep, e.timeseries)
            for n, e in cfg.study.experiments.items()
        )
    else:
        experiments = (experiment("main", "", cfg.load, cfg.sweep, cfg.timeseries),)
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
    return StudySpec(
        name=name,
        results_dir=results_dir(cfg, project_root),
        ship=ship,
        mass_reference=str(cfg.mass_reference),
        solver=solver,
        tau=tau,
        runner=runner,
        experiments=experiments,
        peak_window=str(cfg.report.peak_window),
        dpi=int(cfg.report.dpi),
        config_yaml=OmegaConf.to_yaml(cfg, resolve=True),
        hull=base if base.hull is not None else None,
    )
