"""What a run needs, as plain checked values: the study, its experiments, ships and runner.

:func:`pipeline.config.load_study` builds a :class:`StudySpec` from the composed config; every
stage after it (expand, solve, the hull tables, run) reads these frozen dataclasses and never a
DictConfig.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from shipmodel import ShipParameters, SolverSettings
from shipmodel.loads import DeckLoad

__all__ = ["ExperimentSpec", "LoadSpec", "RunnerSpec", "ShipPoint", "StudySpec"]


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
    holds the hull (``hull``) and what strip theory returned for it (``strip``; None for a
    hull given by its mesh), and, solved by the panel code, what that returned (``bem``: its
    coefficients are ``ship``'s) and, computed in a worker, the solutions for the parent to keep
    (``solutions``, store key -> entry); with Cummins cases, its fitted radiation model
    (``radiation``, a :class:`pipeline.cummins.RadiationRun`)."""

    ship: ShipParameters
    values: dict[str, float] = field(default_factory=dict)
    hull: Any = None  # shipmodel.strip.Hull or shipmodel.hydro.MeshHull
    strip: Any = None  # shipmodel.strip.StripCoefficients
    hull_config: dict[str, Any] = field(default_factory=dict)  # the ship.hull node used
    bem: Any = None  # shipmodel.hydro.PanelCoefficients
    solutions: dict[str, Any] = field(default_factory=dict)
    radiation: Any = None  # pipeline.cummins.RadiationRun: its Cummins model, when one runs


@dataclass(frozen=True)
class ExperimentSpec:
    """One experiment: its name, load case, sweep axes (key -> 1-D values) and series flag.

    A several-loads experiment also holds its cases, checked: ``load_sets`` (one tuple of
    :class:`shipmodel.loads.DeckLoad` per case, in the order of the cartesian product of
    ``axes``) and ``case_values`` (per case: ``model``, ``a`` and ``interval``, NaN where the
    loads differ or no interval is set). ``radiation``: the radiation models of its cases
    (``ship.radiation``, or the axis ``sweep.radiation``: each case run with each, outermost
    after the ship)."""

    name: str
    load: LoadSpec
    axes: dict[str, np.ndarray]
    timeseries: bool
    key: str  # config path of the experiment, for error messages ("" at the top level)
    load_sets: tuple[tuple[DeckLoad, ...], ...] = ()
    case_values: dict[str, np.ndarray] = field(default_factory=dict)
    ships: tuple[ShipPoint, ...] = ()
    ship_axes: dict[str, np.ndarray] = field(default_factory=dict)
    radiation: tuple[str, ...] = ("constant",)  # the radiation models run, each on every case

    @property
    def several(self) -> bool:
        return bool(self.load_sets)

    @property
    def n_cases(self) -> int:
        if self.several:
            return len(self.load_sets) * len(self.radiation)
        n = max(1, len(self.ships)) * int(np.prod([len(v) for v in self.axes.values()]))
        return n * len(self.radiation)


@dataclass(frozen=True)
class RunnerSpec:
    """``runner.*``: the joblib backend, workers, chunk size [cases], cache and progress
    flags, the case limit and a Dask scheduler's address."""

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
    def radiation_runs(self) -> dict[str, Any]:
        """The Cummins models of the study's cases, by id (:class:`pipeline.cummins.
        RadiationRun`), each once."""
        out: dict[str, Any] = {}
        for e in self.experiments:
            if "cummins" in e.radiation:
                for p in e.ships:
                    if p.radiation is not None:
                        out.setdefault(p.radiation.id, p.radiation)
        return out

    @property
    def folder(self) -> Path:
        """``<results_dir>/<name>``: where this study's files land."""
        return self.results_dir / self.name

    @property
    def n_cases(self) -> int:
        return sum(e.n_cases for e in self.experiments)
