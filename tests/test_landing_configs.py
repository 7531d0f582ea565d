"""The landing configs of issue #24 (``conf/load/carrier_landing.yaml``,
``conf/sweep/landing.yaml``, ``conf/sweep/landing_map.yaml``) build valid loads, and their
values follow from the derivations written in their comments.

Oracles: the Froude scaling and the gear sizing rule stated in
``conf/load/carrier_landing.yaml``, recomputed here (the damped oscillator's peak
factor from its closed form), and the load factor the sizing aims at, on a rigid deck with the
design lift, from the sprung reference.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml
from numpy.testing import assert_allclose
from scipy.optimize import minimize_scalar

from shipmodel import COEFFICIENTS, paper_ship
from shipmodel.loads import DeckLoad
from shipmodel.reference_sprung import solve_reference_sprung

PROJECT_ROOT = Path(__file__).resolve().parents[1]
CONF = PROJECT_ROOT / "conf"
SHIP = paper_ship()
LOAD_KEYS = ("model", "m", "x0", "v0", "a", "h", "driven", "gear", "touchdown")


def _config(name: str) -> dict:
    return yaml.safe_load((CONF / name).read_text())


def _landing(**changes) -> DeckLoad:
    cfg = _config("load/carrier_landing.yaml")
    kwargs = {k: cfg[k] for k in LOAD_KEYS}
    for key, value in changes.items():  # dotted keys, as a sweep names them
        part, _, field = key.rpartition(".")
        if part:
            kwargs[part] = dict(kwargs[part], **{field: value})
        else:
            kwargs[field] = value
    return DeckLoad(**kwargs)


def _peak_factor(zeta: float) -> tuple[float, float]:
    """``P_max / (Vs sqrt(k m))`` and ``s_max wg / Vs`` of a linear gear dropped at ``Vs``
    without weight: ``s = exp(-zeta t) sin(wd t) / wd`` in units of ``Vs / wg``, ``1 / wg``."""
    wd = math.sqrt(1 - zeta**2)

    def s(t):
        return math.exp(-zeta * t) * math.sin(wd * t) / wd

    def p(t):
        return s(t) + 2 * zeta * (math.exp(-zeta * t) * math.cos(wd * t) - zeta * s(t))

    opts = dict(method="bounded", options={"xatol": 1e-12})
    p_max = -minimize_scalar(lambda t: -p(t), bounds=(0.0, 1.5), **opts).fun
    s_max = -minimize_scalar(lambda t: -s(t), bounds=(0.5, 2.5), **opts).fun
    return p_max, s_max


def test_the_carrier_landing_is_a_valid_load_on_the_papers_hull():
    ld = _landing()
    ld.check_on(SHIP)
    assert ld.gear is not None and ld.touchdown is not None
    rigid = _config("load/arrested_landing.yaml")  # its rigid counterpart
    for key in ("m", "x0", "v0", "a", "h", "driven"):
        assert getattr(ld, key) == rigid[key]


def test_the_carrier_landings_values_follow_from_its_derivation():
    """Froude scale of a 1,092 ft deck, 25 ft/s sink rate, load factor 4 at lift = 1, damping
    ratio 0.4 (the comments' rounded values within 1.5 %: 3.3 for 3.315 ft/s, 2.0e4 for
    2.02e4 lbf/ft)."""
    ld = _landing()
    lam = 1092.0 / SHIP.L
    vs = 25.0 / math.sqrt(lam)
    p_factor, s_factor = _peak_factor(0.4)
    assert_allclose([p_factor, s_factor], [0.8635, 0.6029], rtol=1e-4)
    assert_allclose(0.5 / (p_factor * s_factor), 0.96, rtol=1e-3)  # the efficiency
    k = ld.m * (4.0 * SHIP.g0 / (p_factor * vs)) ** 2
    assert_allclose(ld.touchdown.sink_rate, vs, rtol=0.015)
    assert_allclose(ld.gear.k, k, rtol=0.015)
    assert_allclose(ld.gear.c, 2 * 0.4 * math.sqrt(ld.gear.k * ld.m), rtol=0.01)
    wg = math.sqrt(ld.gear.k / ld.m)
    assert_allclose(wg / math.sqrt(lam) / (2 * math.pi), 0.95, rtol=0.01)  # Hz, full scale
    assert_allclose(s_factor * vs / wg * lam * 12.0, 30.0, rtol=0.02)  # in, full scale
    assert_allclose(2 * math.pi / math.sqrt(SHIP.c / SHIP.a) * math.sqrt(lam), 11.9, rtol=0.01)


def test_on_a_rigid_deck_at_the_design_lift_the_gear_reaches_its_load_factor():
    """The sizing's aim, through the model: ``P_max / (m g0) = 4`` at ``lift = 1`` on a deck
    that does not move (hull x 1e12), within the 1.5 % of the rounded values."""
    rigid = replace(
        SHIP, **{k: getattr(SHIP, k) * 1e12 for k in COEFFICIENTS}, displacement=1e12
    )
    ld = _landing(**{"gear.lift": 1.0})
    res = solve_reference_sprung(rigid, [ld], t_end=0.2, samples=3)
    assert_allclose(res.metrics["gear_force_max"][0] / (ld.m * SHIP.g0), 4.0, rtol=0.015)


def _axes(name: str) -> dict[str, np.ndarray]:
    """A sweep file's axes by dotted key (``gear.k``), in the file's order."""
    axes = {}

    def walk(node, prefix=""):
        for key, spec in node.items():
            if key == "label":
                continue
            if isinstance(spec, dict) and "start" not in spec:
                walk(spec, f"{prefix}{key}.")
            else:
                axes[prefix + key] = (
                    np.linspace(**spec) if isinstance(spec, dict) else np.array(spec, float)
                )

    walk(_config(name))
    return axes


def test_every_point_of_the_landing_sweep_is_a_valid_load():
    axes = _axes("sweep/landing.yaml")
    assert [len(v) for v in axes.values()] == [3, 5, 7]
    assert 3.3 in np.round(axes["touchdown.sink_rate"], 12)
    assert 2.0e4 in axes["gear.k"] and 10.0 in axes["m"]
    for vs in axes["touchdown.sink_rate"]:
        for k in axes["gear.k"]:
            for m in axes["m"]:
                _landing(**{"touchdown.sink_rate": vs, "gear.k": k, "m": m}).check_on(SHIP)
    plane = _axes("sweep/landing_map.yaml")  # the study's map: the plane at m = 10 slug
    assert list(plane) == ["gear.k", "touchdown.sink_rate"]
    for key, values in plane.items():
        assert_allclose(values, axes[key], rtol=1e-15)
