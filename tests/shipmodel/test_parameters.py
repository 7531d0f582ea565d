"""Validation of the model's inputs: every invalid value raises an error naming it."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from shipmodel import (
    CaseArrays,
    MovingLoad,
    ParameterError,
    SolverSettings,
    paper_ship,
    solve,
    validate_loads,
)
from shipmodel.cases import LoadCases
from shipmodel.loads import DeckLoad

SHIP = paper_ship()

BAD_SHIPS = [
    ("a", math.nan, "finite"),
    ("b", math.inf, "finite"),
    ("C", "12", "finite"),
    ("L", 0.0, "> 0"),
    ("L", -19.2, "> 0"),
    ("Lg", 0.0, "0 < Lg < L"),
    ("Lg", 19.2, "0 < Lg < L"),
    ("g0", 0.0, "> 0"),
    ("displacement", -1.0, "> 0"),
    ("a", -164.4, "positive definite"),
    ("A", 1.0, "positive definite"),  # a A < ((d + D)/2)^2
]


@pytest.mark.parametrize(("key", "value", "says"), BAD_SHIPS)
def test_invalid_ship_names_field_and_value(key, value, says):
    with pytest.raises(ParameterError) as err:
        replace(SHIP, **{key: value})
    assert err.value.key == key
    assert repr(value) in str(err.value) or str(value) in str(err.value)
    assert says in str(err.value)


def test_singular_stiffness_is_rejected():
    # c C - g G = 0 exactly: C = 0 with g = 0
    with pytest.raises(ParameterError, match="singular"):
        replace(SHIP, C=0.0, g=0.0)


BAD_LOADS = [
    ("model", "rocket", "one of"),
    ("m", 0.0, "> 0"),
    ("m", -1.0, "> 0"),
    ("m", math.nan, "finite"),
    ("v0", 0.0, "> 0"),
    ("v0", -5.0, "> 0"),
    ("x0", -0.1, "x0 >= 0"),
]


@pytest.mark.parametrize(("key", "value", "says"), BAD_LOADS)
def test_invalid_load_names_field_and_value(key, value, says):
    good = dict(model="mass", m=10.0, x0=0.0, v0=20.0)
    with pytest.raises(ParameterError) as err:
        MovingLoad(**{**good, key: value})
    assert err.value.key == key
    assert says in str(err.value)


def test_load_must_start_on_the_deck():
    with pytest.raises(ParameterError, match="x0 < L"):
        MovingLoad("mass", 10.0, SHIP.L, 20.0).check_on(SHIP)


@pytest.mark.parametrize(
    ("key", "m", "x0", "v0"),
    [("m", -1.0, 0.0, 20.0), ("v0", 10.0, 0.0, 0.0), ("x0", 10.0, 19.2, 20.0)],
)
def test_batch_arrays_are_validated(key, m, x0, v0):
    cases = CaseArrays.broadcast(SHIP, ["mass", "mass"], [10.0, m], [0.0, x0], [20.0, v0])
    with pytest.raises(ParameterError) as err:
        validate_loads(cases)
    assert err.value.key == key


@pytest.mark.parametrize(
    ("field", "value"),
    [("rtol", 0.0), ("rtol", 0.5), ("free_periods", 0.0), ("min_steps", 1), ("fixed_steps", 0)],
)
def test_invalid_solver_settings(field, value):
    with pytest.raises(ParameterError, match=field):
        SolverSettings(**{field: value})


def test_unknown_mass_reference():
    with pytest.raises(ParameterError, match="mass_reference"):
        SHIP.reference_mass("hull")


def test_reference_masses():
    assert SHIP.reference_mass() == SHIP.a
    np.testing.assert_allclose(SHIP.reference_mass("displacement"), 2837.76 / 32.2, rtol=1e-15)


@pytest.mark.parametrize("tau", [[], [0.0, -0.5], [0.0, np.nan], [0.0, np.inf]])
def test_a_bad_time_series_grid_names_tau(tau):
    cases = LoadCases.from_cases(SHIP, [[DeckLoad(m=10.0, x0=0.0, v0=20.0, model="mass")]])
    with pytest.raises(ParameterError, match="tau") as err:
        solve(cases, tau=tau)
    assert "finite tau >= 0" in str(err.value)
