"""The ships of a study: the ``ship`` node given by its coefficients or by its hull, and the
ship sweeps (``sweep.ship.<key>``, ``sweep.ship.hull.<key>``), each ship built once.

A hull's strip integrals cost about a second, so :class:`Ships` memoises every distinct
``ship`` node and computes the hulls not computed yet through a ``mapper``: serial by
default, worker processes when the run stage passes its pool (:func:`pipeline.run.hull_pool`;
a hull's result does not depend on where it is computed). This module starts no process.
"""

from __future__ import annotations

import copy
import itertools
import json
from collections.abc import Callable, Sequence
from dataclasses import fields, replace
from typing import Any

import numpy as np

from shipmodel import COEFFICIENTS, ParameterError, ShipParameters

from .bem_store import DiskStore
from .errors import ConfigError, ship_config_error
from .hull_config import HydroRun, hull_points_or_errors, keep_solutions
from .schema import SweepHullConf
from .spec import ShipPoint
from .values import axis

__all__ = ["HULL_AXES", "MAX_BEM_HULLS", "MAX_HULLS", "Mapper", "SHIP_AXES", "Ships", "serial"]

#: Ship sweep axes (``sweep.ship.<key>``) of a ship given by its coefficients; they are the
#: outermost axes of the cartesian product, in this order.
SHIP_AXES: tuple[str, ...] = COEFFICIENTS + ("L", "Lg", "g0", "displacement")
#: Hull sweep axes (``sweep.ship.hull.<key>``) of a ship given by its hull, after SHIP_AXES.
HULL_AXES: tuple[str, ...] = tuple(f.name for f in fields(SweepHullConf))
#: At most this many hulls per experiment's ship sweep (strip theory costs about a second each).
MAX_HULLS = 1000
#: At most this many hulls per experiment's ship sweep by the panel code (``method: bem``; a
#: minute or so each on two cores at the default mesh).
MAX_BEM_HULLS = 100

#: How the hulls not computed yet are computed: ``mapper(fn, jobs)`` returns ``fn``'s results
#: for ``jobs`` in their order, where ``fn`` maps a list of jobs to a list of results (one per
#: job) and may be called on any partition of ``jobs``, in any process.
Mapper = Callable[[Callable[[list[Any]], list[Any]], Sequence[Any]], list[Any]]


def serial(fn: Callable[[list[Any]], list[Any]], jobs: Sequence[Any]) -> list[Any]:
    """The default :data:`Mapper`: every job here, in turn."""
    return fn(list(jobs))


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


class Ships:
    """Builds the ships of a study, once per distinct ``ship`` node (a hull's strip integrals
    are computed once, however many experiments and cases use it).

    Hulls solved by the panel code (``ship.hull.method: bem``): one hull here, its frequencies
    spread by the mapper; several, one per worker of the mapper, each worker reading the store
    and handing what it solved back to be saved here (workers write no files).

    Parameters
    ----------
    raw : the ``ship`` node as plain containers (checked here)
    mapper : how hulls not computed yet are computed (:data:`Mapper`; default :func:`serial`)
    store : where the panel code keeps its solutions (None: in memory, per hull)
    """

    def __init__(
        self, raw: dict[str, Any], mapper: Mapper = serial, store: DiskStore | None = None
    ) -> None:
        _check_ship_node(raw)
        self.raw = raw
        self.mapper = mapper
        self.store = store
        self.memo: dict[str, ShipPoint] = {}

    @property
    def from_hull(self) -> bool:
        return self.raw.get("hull") is not None

    @property
    def bem(self) -> bool:
        """Whether the hulls are solved by the panel code."""
        return self.from_hull and str(self.raw["hull"].get("method")) == "bem"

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
        """Compute the hulls of ``combos`` not computed yet, through the mapper; the first
        invalid one, in ``combos`` order, raises its ConfigError."""
        if not self.from_hull:
            return
        todo: dict[str, tuple[dict[str, Any], dict[str, float], str]] = {}
        for values in combos:
            raw, key = self._raw(values)
            if key not in self.memo and key not in todo:
                todo[key] = (raw, values, sk)
        if not todo:
            return
        if self.bem and len(todo) == 1:  # here, its frequencies over the mapper's workers
            hydro = HydroRun(store=self.store, mapper=self.mapper)
            results = hull_points_or_errors([(*job, hydro) for job in todo.values()])
        elif self.bem:  # a hull per worker, its solutions saved here
            hydro = HydroRun(store=self.store, record=True)
            results = self.mapper(hull_points_or_errors, [(*j, hydro) for j in todo.values()])
            results = [keep_solutions(r, self.store) if isinstance(r, ShipPoint) else r
                       for r in results]  # fmt: skip
        else:
            results = self.mapper(hull_points_or_errors, [(*j, None) for j in todo.values()])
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
            raise ship_config_error(err.key, err.value, err.allowed, values, sk) from None
        self.memo[memo_key] = point
        return point

    def axes(self, sweep_ship: Any, sk: str) -> dict[str, np.ndarray]:
        """The ship sweep axes of ``sweep.ship`` (key under ``ship`` -> values), checked."""
        axes: dict[str, np.ndarray] = {}
        if sweep_ship is None:
            return axes
        for k in SHIP_AXES:
            vals = axis(f"{sk}.ship.{k}", sweep_ship[k])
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
            vals = axis(f"{sk}.ship.hull.{k}", sweep_ship.hull[k])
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

    def points(self, axes: dict[str, np.ndarray], sk: str) -> tuple[ShipPoint, ...]:
        """Every ship of the cartesian product of ``axes`` (first axis outermost; their number
        is bounded by :data:`MAX_HULLS` and :data:`MAX_BEM_HULLS` before:
        :func:`pipeline.config.load_study`)."""
        names = list(axes)
        combos = [
            dict(zip(names, (float(v) for v in combo), strict=True))
            for combo in itertools.product(*(axes[k] for k in names))
        ]
        self.prefetch(combos, sk)
        return tuple(self.point(values, sk) for values in combos)
