"""Bad gear and touch-down inputs fail with one-line errors that name the key, and the
defaults leave today's rigid load exactly as it was (the contract of issue #24's ``DeckLoad``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from shipmodel import LoadCases, ParameterError, paper_ship
from shipmodel.loads import DeckLoad, Gear, Touchdown, kinematics, solve_reference_loads
from shipmodel.reference_sprung import solve_reference_sprung
from shipmodel.sprung import SprungBlock

SHIP = paper_ship()
GEAR = dict(k=2.0e4, c=360.0)

# keyword arguments of DeckLoad on top of a 10 slug mass 2 ft from the stern -> the key named
BAD = {
    "negative stiffness": (dict(gear=dict(k=-1.0)), "gear.k"),
    "zero stiffness": (dict(gear=dict(k=0.0)), "gear.k"),
    "negative damping": (dict(gear=dict(k=1.0, c=-1.0)), "gear.c"),
    "lift above one": (dict(gear=dict(k=1.0, lift=1.5)), "gear.lift"),
    "lift below zero": (dict(gear=dict(k=1.0, lift=-0.1)), "gear.lift"),
    "unsprung mass not below m": (dict(gear=dict(k=1.0, m_unsprung=10.0)), "gear.m_unsprung"),
    "negative unsprung mass": (dict(gear=dict(k=1.0, m_unsprung=-1.0)), "gear.m_unsprung"),
    "infinite stiffness": (dict(gear=dict(k=math.inf)), "gear.k"),
    "a string for the damper": (dict(gear=dict(k=1.0, c="soft")), "gear.c"),
    "a misspelt gear key": (dict(gear=dict(k=1.0, damping=3.0)), "gear.damping"),
    "a gear that is not a mapping": (dict(gear=5.0), "gear"),
    "a gear on a force load": (dict(model="force", gear=GEAR), "gear"),
    "a touch-down before t = 0": (dict(gear=GEAR, touchdown=dict(t=-0.1)), "touchdown.t"),
    "negative sink rate": (dict(gear=GEAR, touchdown=dict(sink_rate=-1.0)), "touchdown.sink_rate"),
    "a sink rate without gear": (dict(touchdown=dict(sink_rate=1.0)), "touchdown.sink_rate"),
    "a touch-down with t_start": (dict(touchdown=dict(t=1.0), t_start=0.5), "t_start"),
    "a misspelt touch-down key": (dict(touchdown=dict(time=1.0)), "touchdown.time"),
}  # fmt: skip


@pytest.mark.parametrize("case", list(BAD))
def test_bad_input_is_a_one_line_error_naming_the_key(case):
    kwargs, key = BAD[case]
    args = dict(model="mass", m=10.0, x0=2.0) | kwargs
    with pytest.raises(ParameterError) as err:
        DeckLoad(**args)
    assert err.value.key == key
    assert isinstance(err.value, ValueError)
    message = str(err.value)
    assert message.startswith(f"{key}=") and "\n" not in message


def test_a_touch_down_off_the_deck_is_refused_naming_x0():
    ld = DeckLoad("mass", 10.0, 19.5, v0=-20.0, gear=GEAR, touchdown=dict(t=0.2, sink_rate=3.0))
    with pytest.raises(ParameterError, match=r"^x0=19\.5 is invalid: the touch-down must be on"):
        solve_reference_sprung(SHIP, [ld])


def test_the_rigid_solvers_refuse_sprung_loads_instead_of_solving_them_as_rigid():
    """The rigid reference refuses them; the production solver's cases hold them in the
    sprung block (the load's row carrying the unsprung mass, its motion from the touch-down)."""
    geared = DeckLoad("mass", 10.0, 2.0, v0=20.0, gear=GEAR)
    landing = DeckLoad("mass", 10.0, 2.0, v0=20.0, touchdown=dict(t=0.5))
    for ld, key in ((geared, "gear"), (landing, "touchdown")):
        with pytest.raises(ParameterError) as err:
            solve_reference_loads(SHIP, [ld])
        assert err.value.key == key
        lc = LoadCases.from_cases(SHIP, [[ld], [DeckLoad("mass", 10.0, 2.0, v0=20.0)]])
        (block,) = lc.blocks
        assert isinstance(block, SprungBlock) and block.load.tolist() == [[0], [-1]]
        assert lc.m[0, 0] == (0.0 if ld.gear else 10.0) and lc.m[1, 0] == 10.0
        assert lc.t_start[0, 0] == (0.5 if ld.touchdown else 0.0)


def test_the_defaults_are_todays_rigid_load():
    """No gear, no touch-down: equal to the load built without the new fields, its kinematics
    the same numbers, and a mapping and the dataclass give the same load."""
    old = DeckLoad("mass", 10.0, 2.0, a=20.0, t_start=0.5, h=1.0, driven=True)
    assert old.gear is None and old.touchdown is None and not old.sprung
    assert old == DeckLoad("mass", 10.0, 2.0, 0.0, 20.0, 0.5, 1.0, True, None, None)
    assert old.motion_start == 0.5
    t = np.linspace(0.0, 2.0, 41)
    u, ud, udd = kinematics(old, t)
    tau = np.clip(t - 0.5, 0.0, None)
    assert np.array_equal(u, 2.0 + 0.0 * tau + 0.5 * 20.0 * tau**2)
    assert np.array_equal(ud, np.where(t >= 0.5, 20.0 * tau, 0.0))
    geared = DeckLoad("mass", 10.0, 2.0, gear=GEAR, touchdown=dict(t=1.0, sink_rate=2.0))
    assert geared == DeckLoad(
        "mass", 10.0, 2.0, gear=Gear(**GEAR), touchdown=Touchdown(t=1.0, sink_rate=2.0)
    )
    assert geared.sprung and geared.motion_start == 1.0


def test_a_touch_down_loads_motion_starts_at_the_touch_down():
    """``x0, v0, a`` are the touch-down's: ``u = x0 + v0 (t - t_td) + a (t - t_td)^2 / 2``."""
    ld = DeckLoad("mass", 10.0, 0.5, v0=25.0, a=-30.0, touchdown=dict(t=0.3))
    u, ud, _ = kinematics(ld, [0.3, 0.5])
    assert np.allclose(u, [0.5, 0.5 + 25.0 * 0.2 - 15.0 * 0.04], rtol=1e-15)
    assert np.allclose(ud, [25.0, 25.0 - 30.0 * 0.2], rtol=1e-15)
