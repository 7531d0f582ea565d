"""Hypothesis strategies and shared generators for valid ships and loads."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from hypothesis import strategies as st

from shipmodel import COEFFICIENTS, MovingLoad, ShipParameters, paper_ship

PAPER = paper_ship()
#: sqrt(L g0) of the paper's ship [ft/s]
V_REF = float(np.sqrt(PAPER.L * PAPER.g0))


def perturbed_ship(factors: dict[str, float]) -> ShipParameters:
    """The paper's ship with coefficients multiplied by ``factors`` (keeping their signs)."""
    return replace(PAPER, **{k: getattr(PAPER, k) * f for k, f in factors.items()})


@st.composite
def ships(draw, spread: float = 0.3) -> ShipParameters:
    """The paper's hull with every coefficient perturbed by up to +-``spread``."""
    factors = {k: draw(st.floats(1 - spread, 1 + spread, allow_nan=False)) for k in COEFFICIENTS}
    return perturbed_ship(factors)


@st.composite
def loads(draw, ship: ShipParameters, model: str | None = None) -> MovingLoad:
    """A load with ``v0/sqrt(L g0)`` in [0.05, 4] (log-uniform), ``m/a`` in [0.01, 0.3] and
    ``x0`` in [0, 0.8 L]."""
    v_norm = 10 ** draw(st.floats(np.log10(0.05), np.log10(4.0)))
    ratio = draw(st.floats(0.01, 0.3))
    x_frac = draw(st.floats(0.0, 0.8))
    return MovingLoad(
        model=model or draw(st.sampled_from(["mass", "force"])),
        m=ratio * ship.a,
        x0=x_frac * ship.L,
        v0=v_norm * float(np.sqrt(ship.L * ship.g0)),
    )


def random_cases(n: int, seed: int, v_range=(0.02, 5.0)) -> list[tuple[ShipParameters, MovingLoad]]:
    """``n`` cases spread over the issue's ranges: ``v0/sqrt(L g0)`` log-uniform in
    ``v_range``, ``m/a`` in [0.01, 0.3], ``x0`` in [0, 0.8 L], both models, ships perturbed
    by up to +-30 %. Speeds are stratified so that both ends of the range are present."""
    rng = np.random.default_rng(seed)
    out = []
    lo, hi = np.log10(v_range[0]), np.log10(v_range[1])
    strata = (np.arange(n) + rng.uniform(size=n)) / n
    rng.shuffle(strata)
    for i in range(n):
        ship = perturbed_ship({k: rng.uniform(0.7, 1.3) for k in COEFFICIENTS})
        v = 10 ** (lo + (hi - lo) * strata[i])
        load = MovingLoad(
            model="mass" if i % 2 == 0 else "force",
            m=rng.uniform(0.01, 0.3) * ship.a,
            x0=rng.uniform(0.0, 0.8) * ship.L,
            v0=v * float(np.sqrt(ship.L * ship.g0)),
        )
        out.append((ship, load))
    return out
