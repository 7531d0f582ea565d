"""The batch of cases the solver takes: per case a hull, ``n_loads`` load rows (cases with
fewer loads padded with absent ones) and the extra state blocks of its physics.

:class:`LoadCases` is the solver's one input (:func:`shipmodel.solver.solve`);
:class:`CaseArrays`, one load per case, is the input of the deprecated one-load entry point
``solve_batch`` and converts to it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .loads import DeckLoad
from .parameters import COEFFICIENTS, MovingLoad, ParameterError, ShipParameters

__all__ = ["HULL_FIELDS", "CaseArrays", "HullArrays", "LoadCases", "validate_loads"]

Array = NDArray[np.float64]

#: The fields that make a hull (its coefficients, length, centre of gravity, gravity).
HULL_FIELDS: tuple[str, ...] = COEFFICIENTS + ("L", "Lg", "g0")


@dataclass(frozen=True)
class HullArrays:
    """The hull of N cases: the coefficients of eq. (22) and ``L``, ``Lg``, ``g0``, each a 1-D
    array of length N (units as in :class:`shipmodel.parameters.ShipParameters`)."""

    a: Array
    b: Array
    c: Array
    d: Array
    e: Array
    g: Array
    A: Array
    B: Array
    C: Array
    D: Array
    E: Array
    G: Array
    L: Array
    Lg: Array
    g0: Array


def _hull_columns(ships: list[ShipParameters]) -> dict[str, Array]:
    return {k: np.array([getattr(s, k) for s in ships], float) for k in HULL_FIELDS}


@dataclass(frozen=True)
class LoadCases(HullArrays):
    """N cases: the hull per case, the loads as ``(N, n_loads)`` arrays, the state blocks.

    The hull's fields of :class:`HullArrays`; ``M_ref`` the reference mass [slug]; per load
    ``is_mass``, ``m`` [slug], ``x0`` [ft], ``v0`` [ft/s], ``acc`` (the acceleration ``a`` of
    :class:`shipmodel.loads.DeckLoad`) [ft/s^2], ``t_start`` [s], ``h`` [ft], ``driven`` and
    ``present`` (False for the padding of cases with fewer loads); ``blocks``: the extra
    first-order states of the cases' physics (:class:`shipmodel.solver.blocks.StateBlock`,
    none for the paper's model), each holding its own per-case parameters.
    """

    M_ref: Array
    is_mass: NDArray[np.bool_]
    m: Array
    x0: Array
    v0: Array
    acc: Array
    t_start: Array
    h: Array
    driven: NDArray[np.bool_]
    present: NDArray[np.bool_]
    blocks: tuple = field(default=())

    def __len__(self) -> int:
        return int(self.M_ref.shape[0])

    @property
    def n_loads(self) -> int:
        return int(self.m.shape[1])

    @property
    def n_extra(self) -> int:
        """The extra states per case, over all blocks."""
        return sum(b.size for b in self.blocks)

    def take(self, idx: ArrayLike) -> LoadCases:
        """The cases at ``idx`` (an index array: ``np.take`` along the case axis, twice as fast
        as fancy indexing on long gathers)."""
        idx = np.asarray(idx)
        cols = {k: np.take(getattr(self, k), idx, axis=0) for k in _ARRAY_FIELDS}
        return LoadCases(**cols, blocks=tuple(b.take(idx) for b in self.blocks))

    @classmethod
    def from_cases(
        cls,
        ships: list[ShipParameters] | ShipParameters,
        cases: list[list[DeckLoad]],
        mass_reference: str = "virtual",
        blocks: tuple = (),
    ) -> LoadCases:
        """Cases from validated objects: one list of loads per case; one ship for all cases or
        one per case. Each load must start on its ship's deck."""
        if isinstance(ships, ShipParameters):
            ships = [ships] * len(cases)
        if len(ships) != len(cases):
            raise ValueError(f"{len(ships)} ships for {len(cases)} cases")
        n_loads = max([len(c) for c in cases] + [1])
        shape = (len(cases), n_loads)
        arr = {k: np.zeros(shape) for k in ("m", "x0", "v0", "acc", "t_start", "h")}
        flags = {k: np.zeros(shape, bool) for k in ("is_mass", "driven", "present")}
        for i, (ship, loads) in enumerate(zip(ships, cases, strict=True)):
            if not loads:
                raise ParameterError("loads", [], "a case needs at least one load")
            for j, ld in enumerate(loads):
                if not ld.x0 < ship.L:
                    raise ParameterError(
                        "x0", ld.x0, f"the start must be on the deck, x0 < L = {ship.L}"
                    )
                for k, v in (("m", ld.m), ("x0", ld.x0), ("v0", ld.v0), ("acc", ld.a)):
                    arr[k][i, j] = v
                arr["t_start"][i, j], arr["h"][i, j] = ld.t_start, ld.h
                flags["is_mass"][i, j] = ld.model == "mass"
                flags["driven"][i, j] = ld.driven
                flags["present"][i, j] = True
        refs = np.array([s.reference_mass(mass_reference) for s in ships], float)
        out = cls(**_hull_columns(ships), M_ref=refs, **arr, **flags, blocks=tuple(blocks))
        if any(ld.gear is not None or ld.touchdown is not None for c in cases for ld in c):
            from .sprung import sprung_arrays, with_sprung  # it imports the solver

            out = with_sprung(out, *sprung_arrays(cases, shape))
        return out

    @classmethod
    def from_arrays(
        cls, hull: dict[str, ArrayLike], M_ref: ArrayLike, cases: list[list[DeckLoad]]
    ) -> LoadCases:
        """Cases from per-case hull arrays (the fields of :data:`HULL_FIELDS`, e.g. a table's
        columns), reference masses [slug] and the loads of each case."""
        ships = [
            ShipParameters(
                **{k: float(np.asarray(hull[k])[i]) for k in HULL_FIELDS}, displacement=1.0
            )
            for i in range(len(cases))
        ]
        out = cls.from_cases(ships, cases)
        return replace(out, M_ref=np.asarray(M_ref, float).copy())


_ARRAY_FIELDS = tuple(f.name for f in fields(LoadCases) if f.name != "blocks")


@dataclass(frozen=True)
class CaseArrays(HullArrays):
    """N cases of one load each (the paper's model) as per-case arrays: the ship's coefficients
    (eq. 22) and the load's parameters; the input of the deprecated ``solve_batch``.

    Every field is a 1-D array of length N (``is_mass`` bool, the rest float). ``M_ref`` is the
    reference mass of the mass ratio [slug]. Build it with :meth:`from_cases` or
    :meth:`broadcast`; :meth:`to_load_cases` gives the solver's input.
    """

    m: Array
    x0: Array
    v0: Array
    is_mass: NDArray[np.bool_]
    M_ref: Array

    def __len__(self) -> int:
        return int(self.m.shape[0])

    def take(self, idx: ArrayLike) -> CaseArrays:
        """The cases at ``idx``."""
        return CaseArrays(**{f.name: getattr(self, f.name)[idx] for f in fields(self)})

    def to_load_cases(self) -> LoadCases:
        """The same cases as :class:`LoadCases` of one load each, moving from ``t = 0``."""
        col = {k: np.asarray(getattr(self, k), float)[:, None] for k in ("m", "x0", "v0")}
        zero = np.zeros_like(col["m"])
        return LoadCases(
            **{k: np.asarray(getattr(self, k), float) for k in HULL_FIELDS},
            M_ref=np.asarray(self.M_ref, float),
            is_mass=np.asarray(self.is_mass, bool)[:, None],
            **col,
            acc=zero,
            t_start=zero.copy(),
            h=zero.copy(),
            driven=np.zeros(zero.shape, bool),
            present=np.ones(zero.shape, bool),
        )

    @classmethod
    def from_cases(
        cls,
        ships: list[ShipParameters] | ShipParameters,
        loads: list[MovingLoad],
        mass_reference: str = "virtual",
    ) -> CaseArrays:
        """Cases from validated objects; one ship for all loads, or one ship per load."""
        if isinstance(ships, ShipParameters):
            ships = [ships] * len(loads)
        if len(ships) != len(loads):
            raise ValueError(f"{len(ships)} ships for {len(loads)} loads")
        for s, ld in zip(ships, loads, strict=True):
            ld.check_on(s)
        return cls(
            **_hull_columns(ships),
            m=np.array([ld.m for ld in loads], float),
            x0=np.array([ld.x0 for ld in loads], float),
            v0=np.array([ld.v0 for ld in loads], float),
            is_mass=np.array([ld.model == "mass" for ld in loads], bool),
            M_ref=np.array([s.reference_mass(mass_reference) for s in ships], float),
        )

    @classmethod
    def broadcast(
        cls,
        ship: ShipParameters,
        model: ArrayLike,
        m: ArrayLike,
        x0: ArrayLike,
        v0: ArrayLike,
        mass_reference: str = "virtual",
    ) -> CaseArrays:
        """Cases of one ship with load parameters broadcast against each other (no validation
        of the loads: use :func:`validate_loads`)."""
        model_arr, m, x0, v0 = np.broadcast_arrays(np.asarray(model), m, x0, v0)
        n = m.size
        return cls(
            **{k: np.full(n, float(getattr(ship, k))) for k in HULL_FIELDS},
            m=np.asarray(m, float).ravel().copy(),
            x0=np.asarray(x0, float).ravel().copy(),
            v0=np.asarray(v0, float).ravel().copy(),
            is_mass=(model_arr.ravel() == "mass").copy(),
            M_ref=np.full(n, ship.reference_mass(mass_reference)),
        )


def validate_loads(cases: CaseArrays) -> None:
    """Raise :class:`ParameterError` for the first case whose load (eq. 23) is out of range:
    ``m > 0`` [slug], ``v0 > 0`` [ft/s], ``0 <= x0 < L`` [ft]."""
    for key, bad, allowed in (
        ("m", ~(cases.m > 0) | ~np.isfinite(cases.m), "the load mass must be finite and > 0"),
        ("v0", ~(cases.v0 > 0) | ~np.isfinite(cases.v0), "the speed must be finite and > 0"),
        (
            "x0",
            ~((cases.x0 >= 0) & (cases.x0 < cases.L)),
            "the start must be on the deck, 0 <= x0 < L",
        ),
    ):
        if bad.any():
            i = int(np.argmax(bad))
            raise ParameterError(key, float(getattr(cases, key)[i]), allowed)
