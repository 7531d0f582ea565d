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


#: The kinds of motion of :func:`deck_loads` (docs/model.md, "A load and its kinematics").
MOTIONS = ("constant", "take_off", "roll_out", "parked_start")


@st.composite
def deck_loads(draw, ship: ShipParameters, motion: str | None = None, model: str | None = None):
    """One :class:`shipmodel.loads.DeckLoad` on ``ship``'s deck: either model, ``m/a`` in
    [0.01, 0.2], ``x0`` in [0.05, 0.85] L, a deck height ``h`` in [0.1, 3] ft (``h > 0``),
    driven or not, and one of :data:`MOTIONS`: constant speed either way (``|v0| / sqrt(L g0)``
    in [0.08, 1.6]); a take-off run (``v0 / sqrt(L g0)`` in [0, 0.4], ``a`` in [5, 40]
    ft/s^2); a roll-out that brakes to a stop on the deck (``v0 / sqrt(L g0)`` in [0.4, 1.2],
    ``a < 0`` such that it parks after 10 % to 95 % of its way to the bow); or parked until
    ``t_start`` in [0.1, 2] s, then accelerating either way (``|a|`` in [5, 40] ft/s^2).
    Lengths and accelerations are the paper hull's (L = 19.2 ft, g0 = 32.2 ft/s^2), scaled by
    ``L / 19.2`` and ``g0 / 32.2`` for another ship."""
    from shipmodel.loads import DeckLoad

    v_ref = float(np.sqrt(ship.L * ship.g0))
    g_scale = ship.g0 / 32.2
    motion = motion or draw(st.sampled_from(MOTIONS))
    model = model or draw(st.sampled_from(["mass", "force"]))
    x0 = draw(st.floats(0.05, 0.85)) * ship.L
    kw: dict = dict(
        h=draw(st.floats(0.1, 3.0)) * ship.L / 19.2, driven=draw(st.booleans())
    )  # fmt: skip
    if motion == "constant":
        kw["v0"] = draw(st.sampled_from([-1.0, 1.0])) * draw(st.floats(0.08, 1.6)) * v_ref
    elif motion == "take_off":
        kw["v0"] = draw(st.floats(0.0, 0.4)) * v_ref
        kw["a"] = draw(st.floats(5.0, 40.0)) * g_scale
    elif motion == "roll_out":
        v0 = draw(st.floats(0.4, 1.2)) * v_ref
        stop = draw(st.floats(0.1, 0.95)) * (ship.L - x0)  # where it parks, from x0 [ft]
        kw.update(v0=v0, a=-(v0 * v0) / (2.0 * stop))
    else:
        kw["t_start"] = draw(st.floats(0.1, 2.0))
        kw["a"] = draw(st.sampled_from([-1.0, 1.0])) * draw(st.floats(5.0, 40.0)) * g_scale
    return DeckLoad(model, draw(st.floats(0.01, 0.2)) * ship.a, x0, **kw)


@st.composite
def mixtures(draw, max_loads: int = 4, spread: float = 0.3, model: str | None = None):
    """A ship within +-``spread`` of the paper's (every coefficient) and 1 to ``max_loads``
    loads of :func:`deck_loads` on it: every kind of motion mixed, masses and forces (only
    ``model`` if given)."""
    ship = draw(ships(spread))
    n = draw(st.integers(1, max_loads))
    return ship, [draw(deck_loads(ship, model=model)) for _ in range(n)]


def random_mixtures(n: int, seed: int, max_loads: int = 4, spread: float = 0.3):
    """``n`` draws of :func:`mixtures` from a seeded generator instead of Hypothesis (for a
    stored oracle: the same draws every run): a ship with every coefficient within
    +-``spread`` of the paper's and 1 to ``max_loads`` loads, each drawn over the ranges of
    :func:`deck_loads` (motions and models uniform), as ``(ship, [DeckLoad, ...])``."""
    from shipmodel.loads import DeckLoad

    rng = np.random.default_rng(seed)

    def u(lo: float, hi: float) -> float:
        return float(rng.uniform(lo, hi))

    def sign() -> float:
        return -1.0 if rng.random() < 0.5 else 1.0

    out = []
    for _ in range(n):
        ship = perturbed_ship({k: u(1 - spread, 1 + spread) for k in COEFFICIENTS})
        v_ref = float(np.sqrt(ship.L * ship.g0))
        g_scale = ship.g0 / 32.2
        loads = []
        for _ in range(int(rng.integers(1, max_loads + 1))):
            motion = MOTIONS[int(rng.integers(len(MOTIONS)))]
            model = "mass" if rng.random() < 0.5 else "force"
            x0 = u(0.05, 0.85) * ship.L
            kw: dict = dict(h=u(0.1, 3.0) * ship.L / 19.2, driven=bool(rng.random() < 0.5))
            if motion == "constant":
                kw["v0"] = sign() * u(0.08, 1.6) * v_ref
            elif motion == "take_off":
                kw.update(v0=u(0.0, 0.4) * v_ref, a=u(5.0, 40.0) * g_scale)
            elif motion == "roll_out":
                v0 = u(0.4, 1.2) * v_ref
                stop = u(0.1, 0.95) * (ship.L - x0)  # where it parks, from x0 [ft]
                kw.update(v0=v0, a=-(v0 * v0) / (2.0 * stop))
            else:
                kw.update(t_start=u(0.1, 2.0), a=sign() * u(5.0, 40.0) * g_scale)
            loads.append(DeckLoad(model, u(0.01, 0.2) * ship.a, x0, **kw))
        out.append((ship, loads))
    return out
