"""Unit systems: consistent rescaling of a hull and a load, and the US customary -> SI map.

The equations are unit-consistent (docs/model.md, "Units"): rescaling length, mass and time
consistently leaves every normalised output unchanged, which the tests check.
"""

from __future__ import annotations

from dataclasses import replace

from .parameters import MovingLoad, ShipParameters

__all__ = ["FT", "LBF", "SLUG", "DIMENSIONS", "rescale_ship", "rescale_load", "to_si", "load_to_si"]

#: Exact conversion factors: metre per foot, newton per pound-force, kilogram per slug.
FT = 0.3048
LBF = 4.4482216152605
SLUG = LBF / FT  # 1 slug = 1 lbf s^2 / ft = 14.5939... kg

#: Exponents of (length, mass, time) of every dimensional field, from eqs. (1)-(2).
DIMENSIONS: dict[str, tuple[int, int, int]] = {
    "a": (0, 1, 0), "b": (0, 1, -1), "c": (0, 1, -2),
    "d": (1, 1, 0), "e": (1, 1, -1), "g": (1, 1, -2),
    "A": (2, 1, 0), "B": (2, 1, -1), "C": (2, 1, -2),
    "D": (1, 1, 0), "E": (1, 1, -1), "G": (1, 1, -2),
    "L": (1, 0, 0), "Lg": (1, 0, 0), "g0": (1, 0, -2), "displacement": (1, 1, -2),
}  # fmt: skip


def rescale_ship(
    ship: ShipParameters, length: float, mass: float, time: float, units: str | None = None
) -> ShipParameters:
    """The same hull (eq. 22) with lengths, masses and times multiplied by the given factors
    (new unit per old unit), each coefficient scaled by its dimension (:data:`DIMENSIONS`)."""
    values = {
        k: getattr(ship, k) * length**lx * mass**mx * time**tx
        for k, (lx, mx, tx) in DIMENSIONS.items()
    }
    return replace(ship, **values, units=units or ship.units)


def rescale_load(load: MovingLoad, length: float, mass: float, time: float) -> MovingLoad:
    """The same load (eq. 23) with lengths, masses and times multiplied by the given factors
    (new unit per old unit, e.g. ``length=0.3048`` for ft -> m)."""
    return replace(load, m=load.m * mass, x0=load.x0 * length, v0=load.v0 * length / time)


def to_si(ship: ShipParameters) -> ShipParameters:
    """The same hull in SI units (m, kg, N, s), from US customary units (ft, slug, lbf, s)."""
    if ship.units != "US":
        raise ValueError(f"expected a ship in US units, got units={ship.units!r}")
    return rescale_ship(ship, FT, SLUG, 1.0, units="SI")


def load_to_si(load: MovingLoad) -> MovingLoad:
    """The same load (eq. 23) in SI units: ``m`` [kg], ``x0`` [m], ``v0`` [m/s]."""
    return rescale_load(load, FT, SLUG, 1.0)
