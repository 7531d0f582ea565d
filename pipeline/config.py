"""Compose -> check -> plain dataclasses: the one place where a DictConfig is read.

:func:`load_study` converts the composed Hydra config into a :class:`StudySpec` of plain,
validated values (``shipmodel`` objects, numpy axes), so that no DictConfig reaches hot code.
Every value error is a :class:`ConfigError` naming the key and the value and saying what is
allowed. The checks live by concern: single values and axes (:mod:`pipeline.values`), load
cases (:mod:`pipeline.experiments`), ships and ship sweeps (:mod:`pipeline.ships`), hulls
(:mod:`pipeline.hull_config`); this module puts them together.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from omegaconf import DictConfig, OmegaConf

from shipmodel import ParameterError, SolverSettings

from .bem_store import DiskStore
from .cummins import Radiations
from .errors import ConfigError
from .experiments import (
    AXES,
    LOAD_AXES,
    is_several,
    one_load_experiment,
    sets_sprung,
    several_experiment,
)  # fmt: skip
from .layout import PROJECT_ROOT
from .naming import compose_named, results_dir, study_name
from .schema import unknown_key
from .ships import HULL_AXES, MAX_BEM_HULLS, MAX_HULLS, SHIP_AXES, Mapper, Ships, serial
from .spec import ExperimentSpec, LoadSpec, RunnerSpec, ShipPoint, StudySpec
from .values import axis_len

__all__ = [
    "AXES",
    "LOAD_AXES",
    "ConfigError",
    "ExperimentSpec",
    "HULL_AXES",
    "LoadSpec",
    "MAX_HULLS",
    "RunnerSpec",
    "SHIP_AXES",
    "ShipPoint",
    "StudySpec",
    "PROJECT_ROOT",
    "compose",
    "compose_study",
    "load_study",
]

#: The name this module gave :func:`pipeline.naming.compose_named` (kept for callers).
compose = compose_named


def compose_study(
    overrides: list[str] | tuple[str, ...] = (),
    mapper: Mapper = serial,
    store: DiskStore | None = None,
) -> StudySpec:
    """:func:`pipeline.naming.compose_named` then :func:`load_study`: the study the command
    line would run (``mapper``: how hulls are computed, :data:`pipeline.ships.Mapper`;
    ``store``: the panel code's solutions)."""
    return load_study(compose_named(overrides), mapper=mapper, store=store)


class _Node(NamedTuple):
    """An experiment's nodes: its name, config path prefix and its load, sweep, timeseries."""

    name: str
    key: str
    load: DictConfig
    sweep: DictConfig
    timeseries: Any


def _experiment_nodes(cfg: DictConfig) -> list[_Node]:
    """The study's experiments, or the top-level load case and sweep as experiment ``main``."""
    if cfg.study is None:
        return [_Node("main", "", cfg.load, cfg.sweep, cfg.timeseries)]
    if not cfg.study.experiments:
        raise ConfigError("study.experiments", {}, "a study needs at least one experiment")
    return [
        _Node(n, f"study.experiments.{n}.", e.load, e.sweep, e.timeseries)
        for n, e in cfg.study.experiments.items()
    ]


def _solver(s: DictConfig) -> tuple[SolverSettings, np.ndarray]:
    """``solver.*``: the solver's settings and the ``tau`` grid of the kept series [-]."""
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
    return solver, np.linspace(float(s.tau_start), float(s.tau_stop), int(s.tau_num))


def _runner(r: DictConfig) -> RunnerSpec:
    for key in ("n_jobs", "chunk_size", "max_cases"):
        if r[key] < 1:
            raise ConfigError(f"runner.{key}", r[key], "expected an integer >= 1")
    return RunnerSpec(
        backend=str(r.backend),
        n_jobs=int(r.n_jobs),
        chunk_size=int(r.chunk_size),
        cache=bool(r.cache),
        progress=bool(r.progress),
        max_cases=int(r.max_cases),
        address=None if r.address is None else str(r.address),
    )


def _check_theta_term(solver: SolverSettings, nodes: list[_Node]) -> None:
    """Eq. (16)'s ``h theta theta''`` term is derived for loads fixed to the deck only: a
    load on a gear or touching down refuses it (as the solver does), from the config alone,
    before any hull is computed or case built."""
    if not solver.theta_term:
        return
    for n in nodes:
        if sets_sprung(n.load, n.sweep):
            where = f"experiment {n.name!r}" if n.key else "the load case"
            raise ConfigError(
                "solver.theta_term", True,
                f"eq. (16)'s term is not derived for loads on a gear or touching down "
                f"({where} has one); set solver.theta_term=false",
            )  # fmt: skip


def _check_size(nodes: list[_Node], max_cases: int, ships: Ships) -> None:
    """Refuse a study of more than ``max_cases`` cases, or a hull sweep of more than
    :data:`MAX_HULLS` hulls (:data:`MAX_BEM_HULLS` by the panel code), counted from the
    lengths of its axes (ships times load cases, per experiment) before any axis is built or
    any hull computed, so that a grid too large is refused in constant memory and time."""
    total = 0
    for node in nodes:
        sweep, load = node.sweep, node.load
        n_loads = axis_len(sweep.model if sweep.model is not None else load.model)
        for a in (*LOAD_AXES[1:], "radiation"):
            n_loads *= axis_len(OmegaConf.select(sweep, a))
        ship = sweep.get("ship")
        ship_axes = [] if ship is None else [ship.get(k) for k in SHIP_AXES]
        if ship is not None and ship.get("hull") is not None:
            ship_axes += [ship.hull.get(k) for k in HULL_AXES]
        n_ships = math.prod(axis_len(v) for v in ship_axes)
        hulls = {} if ship is None or ship.get("hull") is None else ship.hull
        swept = {f"hull.{k}": axis_len(v) for k, v in hulls.items() if v is not None}
        n_hulls = math.prod(swept.values())
        sk = f"{node.key}sweep" if node.key else "sweep"
        if ships.bem and n_hulls > MAX_BEM_HULLS:
            raise ConfigError(
                f"{sk}.ship.hull",
                swept,
                f"{n_hulls} hulls: at most {MAX_BEM_HULLS} per experiment by the panel code "
                "(each costs about a minute)",
            )
        if ships.from_hull and n_hulls > MAX_HULLS:
            raise ConfigError(
                f"{sk}.ship.hull",
                swept,
                f"{n_hulls} hulls: at most {MAX_HULLS} per experiment (each costs about a "
                "second of strip theory)",
            )
        if any(v is not None for v in ship_axes) and n_ships * n_loads > max_cases:
            raise ConfigError(
                "runner.max_cases",
                max_cases,
                f"the experiment {node.name} has {n_ships} ships x {n_loads} load cases; "
                "raise it to run them",
            )
        total += n_ships * n_loads
    if total > max_cases:
        raise ConfigError(
            "runner.max_cases",
            max_cases,
            f"the study has {total} cases; raise runner.max_cases to run it",
        )


def _experiment(
    node: _Node, ships: Ships, mass_reference: str, radiations: Radiations
) -> ExperimentSpec:
    """The experiment's load cases on each ship of its ship sweep (the ships outermost), or
    on the study's own ship; with its radiation models (and each ship's Cummins model)."""
    sk = f"{node.key}sweep" if node.key else "sweep"
    ship_axes = ships.axes(node.sweep.ship, sk)
    base = ships.point({}, "sweep")
    if ship_axes:
        _on_ship(node, base, mass_reference)  # a bad load case fails before any hull
        points = ships.points(ship_axes, sk)
    else:
        points = (base,)
    parts = [_on_ship(node, p, mass_reference) for p in points]
    first = parts[0]
    if first.several:  # every ship's cases in the load axes' order
        values = {k: np.concatenate([e.case_values[k] for e in parts]) for k in first.case_values}
        load_sets = tuple(s for e in parts for s in e.load_sets)
        first = replace(first, load_sets=load_sets, case_values=values)
    radiation = radiations.axis(node.sweep.radiation, sk)
    if "cummins" in radiation:
        points = radiations.attach(points)
    return replace(first, ships=points, ship_axes=ship_axes, radiation=radiation)


def _on_ship(node: _Node, p: ShipPoint, mass_reference: str) -> ExperimentSpec:
    """The experiment's load cases on the ship of ``p``, checked against it."""
    if is_several(node.load, node.sweep):
        mass_ref = p.ship.reference_mass(mass_reference)
        return several_experiment(*node, p.ship, mass_ref)
    return one_load_experiment(*node, p.ship)


def _name(cfg: DictConfig) -> str:
    name = study_name(cfg)
    if not name or "/" in name or name in (".", "..") or name.startswith("."):
        raise ConfigError("name", name, "expected a folder name (no '/', not starting with '.')")
    return name


def load_study(
    cfg: DictConfig,
    project_root: Path | None = None,
    mapper: Mapper = serial,
    store: DiskStore | None = None,
) -> StudySpec:
    """Check the composed config and convert it to a :class:`StudySpec`: the one place where
    values are range-checked (types and enumerations are checked at composition, against
    :mod:`pipeline.schema`). A relative ``results_dir`` is taken relative to ``project_root``,
    by default :func:`pipeline.layout.base_dir`; ``mapper`` computes the hulls of a ship
    given by its hull (:data:`pipeline.ships.Mapper`, default here, one after another), and
    ``store`` keeps the panel code's solutions (:class:`pipeline.bem_store.DiskStore`).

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
    ships = Ships(OmegaConf.to_container(cfg.ship, resolve=True), mapper, store)
    solver, tau = _solver(cfg.solver)
    runner = _runner(cfg.runner)
    nodes = _experiment_nodes(cfg)
    _check_theta_term(solver, nodes)
    _check_size(nodes, runner.max_cases, ships)
    if cfg.report.dpi < 150:
        raise ConfigError("report.dpi", cfg.report.dpi, "expected at least 150")
    base = ships.point({}, "sweep")  # the study's own ship (a hull: computed here)
    mass_reference = str(cfg.mass_reference)
    radiations = Radiations(ships.raw, ships.store, mapper)
    experiments = tuple(_experiment(n, ships, mass_reference, radiations) for n in nodes)
    return StudySpec(
        name=_name(cfg),
        results_dir=results_dir(cfg, project_root),
        ship=base.ship,
        mass_reference=mass_reference,
        solver=solver,
        tau=tau,
        runner=runner,
        experiments=experiments,
        peak_window=str(cfg.report.peak_window),
        dpi=int(cfg.report.dpi),
        config_yaml=OmegaConf.to_yaml(cfg, resolve=True),
        hull=base if base.hull is not None else None,
    )
