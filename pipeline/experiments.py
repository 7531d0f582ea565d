"""The load cases of an experiment, checked against its ship: one load at constant speed (the
paper's model, a cartesian product of sweep axes) or several loads (every case's
:class:`shipmodel.loads.DeckLoad` tuple built here, so that a bad value fails before
anything runs)."""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from shipmodel import MODELS, ParameterError, ShipParameters
from shipmodel.loads import DeckLoad

from .errors import ConfigError
from .spec import ExperimentSpec, LoadSpec
from .values import axis, finite, model_list

__all__ = [
    "AXES", "GEAR_KEYS", "LOAD_AXES", "SPRUNG_AXES", "TOUCHDOWN_KEYS", "is_several",
    "one_load_experiment", "several_experiment"
]  # fmt: skip

#: Sweep axes, in the order of the cartesian product (outermost first; speed innermost).
AXES: tuple[str, ...] = ("model", "m", "mass_ratio", "x0", "v0", "v0_norm")
#: The keys of a load's gear and touch-down (``load.gear.<key>``, ``load.touchdown.<key>``).
GEAR_KEYS: tuple[str, ...] = ("k", "c", "m_unsprung", "lift")
TOUCHDOWN_KEYS: tuple[str, ...] = ("t", "sink_rate")
#: Sweep axes of the sprung loads (``sweep.gear.k``, ...), dotted: nested nodes of the sweep.
SPRUNG_AXES: tuple[str, ...] = tuple(f"gear.{k}" for k in GEAR_KEYS) + tuple(
    f"touchdown.{k}" for k in TOUCHDOWN_KEYS
)
#: Sweep axes of a several-loads experiment; each sets its value for every load.
LOAD_AXES: tuple[str, ...] = AXES + ("a", "interval") + SPRUNG_AXES


def _get(node, name: str):
    """``node[name]`` for a dotted ``name`` (``gear.k``) of a mapping, None where absent."""
    for part in name.split("."):
        if node is None or part not in node:
            return None
        node = node[part]
    return node


def _sprung_set(node) -> bool:
    """Whether a load node (or sweep) sets any gear or touch-down key."""
    return any(_get(node, a) is not None for a in SPRUNG_AXES)


def one_load_experiment(
    name: str, key: str, load: DictConfig, sweep: DictConfig, timeseries: Any, ship: ShipParameters
) -> ExperimentSpec:
    """A one-load experiment on ``ship``: the axes of its cartesian product (model, mass or
    mass ratio, start, speed or normalised speed), each checked; ``key`` is the experiment's
    config path (``study.experiments.<name>.``, or "" at the top level)."""
    lk = f"{key}load" if key else "load"
    sk = f"{key}sweep" if key else "sweep"
    # the load case's own values are checked even where a sweep axis replaces them
    for name_ in ("m", "mass_ratio", "v0", "v0_norm"):
        if load[name_] is not None:
            finite(f"{lk}.{name_}", load[name_], positive=True)
    x0_load = finite(f"{lk}.x0", load.x0)
    if not 0 <= x0_load < ship.L:
        raise ConfigError(
            f"{lk}.x0", x0_load, f"the start must be on the deck, 0 <= x0 < L = {ship.L}"
        )
    axes_raw = {a: axis(f"{sk}.{a}", sweep[a]) for a in AXES if a != "model"}
    for a, b in (("v0", "v0_norm"), ("m", "mass_ratio")):
        if axes_raw[a] is not None and axes_raw[b] is not None:
            raise ConfigError(f"{sk}.{b}", sweep[b], f"sweep either {a} or {b}, not both")
    if sweep.model is None:
        models = model_list(f"{lk}.model", load.model)
    else:
        models = model_list(f"{sk}.model", sweep.model)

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


def sets_sprung(load: DictConfig, sweep: DictConfig) -> bool:
    """Whether a load case (its node, any entry of its ``loads``) or its sweep sets a gear or
    a touch-down key: read from the config alone, before any ship or case is built."""
    entries = list(load.loads) if load.loads else []
    return _sprung_set(load) or _sprung_set(sweep) or any(_sprung_set(e) for e in entries)


def is_several(load: DictConfig, sweep: DictConfig) -> bool:
    """Several-loads mode: a ``loads`` list, or a key only the extension knows."""
    return (
        bool(load.loads)
        or any(
            v is not None for v in (load.a, load.t_start, load.interval, sweep.a, sweep.interval)
        )
        or _sprung_set(load)
        or _sprung_set(sweep)
    )


def several_experiment(
    name: str,
    key: str,
    load: DictConfig,
    sweep: DictConfig,
    timeseries: Any,
    ship: ShipParameters,
    mass_ref: float,
) -> ExperimentSpec:
    """A several-loads experiment on ``ship``: every case's loads built and checked here, so
    that a bad value fails before anything runs (its number of cases was bounded by
    ``runner.max_cases`` before: :func:`pipeline.config.load_study`). Precedence per load and
    key: the sweep axis, then the entry of ``load.loads``, then the load case's key of the
    same name; ``mass_ref`` [mass] turns a ``mass_ratio`` into a mass."""
    lk = f"{key}load" if key else "load"
    sk = f"{key}sweep" if key else "sweep"
    for k in ("m", "mass_ratio", "v0_norm"):
        if load[k] is not None:
            finite(f"{lk}.{k}", load[k], positive=True)
    for k in ("v0", "a", "t_start", "interval"):
        if load[k] is not None:
            finite(f"{lk}.{k}", load[k])
    finite(f"{lk}.h", load.h)
    finite(f"{lk}.x0", load.x0)
    for a in SPRUNG_AXES:
        if _get(load, a) is not None:
            finite(f"{lk}.{a}", _get(load, a))
    for k in ("t_start", "interval"):
        if load[k] is not None and load[k] < 0:
            raise ConfigError(f"{lk}.{k}", load[k], "expected a time >= 0")
    entries = list(load.loads) or [None]
    for k, entry in [(None, load)] + list(enumerate(load.loads)):
        where = lk if k is None else f"{lk}.loads.{k}"
        for a, b in (("m", "mass_ratio"), ("v0", "v0_norm")):
            if entry[a] is not None and entry[b] is not None:
                raise ConfigError(f"{where}.{b}", entry[b], f"set either {where}.{a} or {b}")
    raw = {a: axis(f"{sk}.{a}", _get(sweep, a)) for a in LOAD_AXES if a != "model"}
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
        models = model_list(f"{sk}.model", sweep.model)
    elif load.model is not None:
        models = model_list(f"{lk}.model", load.model)
    else:
        models = (None,)
    axes: dict[str, np.ndarray] = {"model": np.array(models, dtype=object)}
    axes.update({a: v for a, v in raw.items() if v is not None})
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
            (ek, lambda n: None if entry is None else _get(entry, n)),
            (lk, lambda n: case_model if n == "model" else _get(load, n)),
        ):
            for n in names:
                v = get(n)
                if v is not None:
                    src[names[0]] = f"{where}.{n}"
                    return n, v
        src[names[0]] = f"{ek}.{names[0]}"
        return None, default

    if entry is not None:
        for n in ("m", "mass_ratio", "v0", "v0_norm", "x0", "a", "t_start", "h", *SPRUNG_AXES):
            if _get(entry, n) is not None:
                finite(f"{ek}.{n}", _get(entry, n), positive=n in ("m", "mass_ratio", "v0_norm"))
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
    gear = {k: pick(f"gear.{k}")[1] for k in GEAR_KEYS}
    touchdown = {k: pick(f"touchdown.{k}")[1] for k in TOUCHDOWN_KEYS}
    if any(v is not None for v in gear.values()) and gear["k"] is None:
        given = next(k for k, v in gear.items() if v is not None)
        raise ConfigError(
            src[f"gear.{given}"], gear[given], f"a gear needs its stiffness: set {lk}.gear.k"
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
            gear=None if gear["k"] is None
            else {k: float(v) for k, v in gear.items() if v is not None},
            touchdown=None if all(v is None for v in touchdown.values())
            else {k: float(v) for k, v in touchdown.items() if v is not None},
        )  # fmt: skip
    except ParameterError as err:
        if err.key == "v0" and t_start > 0 and v0 != 0:
            raise ConfigError(
                src["v0"], v0, f"a load parked until t_start = {t_start} s starts from rest"
            ) from None
        where = src.get(err.key, f"{ek}.{err.key}")
        if err.key in ("gear", "touchdown"):  # the combination: the node that set it
            keys = GEAR_KEYS if err.key == "gear" else TOUCHDOWN_KEYS
            parts = gear if err.key == "gear" else touchdown
            given = [k for k in keys if parts[k] is not None]
            where = src[f"{err.key}.{given[0]}"].rsplit(".", 1)[0] if given else where
            value = {k: parts[k] for k in given}
            raise ConfigError(where, value, err.allowed) from None
        raise ConfigError(where, err.value, err.allowed) from None


