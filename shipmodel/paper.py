"""The paper's case study: Example 9-1 of its reference [7], eqs. (22)-(23) and Table 1."""

from __future__ import annotations

from .parameters import MovingLoad, ShipParameters

__all__ = ["paper_ship", "paper_load"]


def paper_ship() -> ShipParameters:
    """The hull of eq. (22) in US customary units (units per field in
    :class:`ShipParameters`), ``L = 19.2 ft, Lg = 9.6 ft, g0 = 32.2 ft/s^2`` of eq. (23) and the
    displacement of Table 1 (2837.76 lbf). Signs kept as printed (docs/model.md)."""
    return ShipParameters(
        a=164.4, b=106.7, c=2588.5, d=-14.27, e=-112.73, g=-1242.5,
        A=3148.7, B=2105.9, C=48306.24, D=-14.27, E=-112.73, G=-1242.5,
        L=19.2, Lg=9.6, g0=32.2, displacement=2837.76, units="US",
    )  # fmt: skip


def paper_load(model: str = "mass") -> MovingLoad:
    """The load of eq. (23): ``m = 10 slug``, ``x0 = 0 ft``, ``v0 = 20 ft/s``, as a moving
    ``model`` (``"mass"``, eqs. 18-19, or ``"force"``, eqs. 1-2)."""
    return MovingLoad(model=model, m=10.0, x0=0.0, v0=20.0)
