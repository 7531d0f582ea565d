"""Property-based tests of the model's invariances over random valid ships and loads."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from shipmodel import (
    METRICS,
    CaseArrays,
    MovingLoad,
    load_to_si,
    paper_ship,
    rescale_load,
    rescale_ship,
    solve_batch,
    to_si,
)
from tests.strategies import loads, ships

# Normalised metrics. The instants of the extrema (tau_z_max, ...) are left out: at a flat peak
# a location is conditioned like the square root of rounding, and two near-equal peaks may swap.
NORMALISED = [
    k
    for k in METRICS
    if k not in ("z_st", "theta_st", "t1", "n_steps", "separated")
    and not (k.startswith("tau_") and k != "tau_sep")
]
SLOW = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _solve(ship, load):
    return solve_batch(CaseArrays.from_cases(ship, [load])).metrics


def test_paper_ship_in_si_gives_the_same_normalised_metrics():
    ship, si = paper_ship(), to_si(paper_ship())
    for model in ("mass", "force"):
        load = MovingLoad(model, 10.0, 0.0, 20.0)
        us, m_si = _solve(ship, load), _solve(si, load_to_si(load))
        for k in NORMALISED:
            np.testing.assert_allclose(m_si[k], us[k], rtol=1e-10, atol=1e-12, err_msg=k)
        np.testing.assert_allclose(m_si["t1"], us["t1"], rtol=1e-13)


@SLOW
@given(
    data=st.data(),
    length=st.floats(0.01, 100.0),
    mass=st.floats(0.01, 100.0),
    time=st.floats(0.1, 10.0),
)
@pytest.mark.slow
def test_consistent_rescaling_leaves_normalised_outputs_unchanged(data, length, mass, time):
    ship = data.draw(ships())
    load = data.draw(loads(ship))
    ref = _solve(ship, load)
    new = _solve(rescale_ship(ship, length, mass, time), rescale_load(load, length, mass, time))
    for k in NORMALISED:
        if k == "tau_sep" and not ref["separated"][0]:
            assert np.isnan(new[k][0])
            continue
        np.testing.assert_allclose(new[k], ref[k], rtol=1e-9, atol=1e-11, err_msg=k)
    np.testing.assert_allclose(new["t1"], ref["t1"] * time, rtol=1e-12)


@SLOW
@given(data=st.data(), factor=st.floats(0.1, 10.0))
@pytest.mark.slow
def test_moving_force_response_is_linear_in_the_load(data, factor):
    """Eqs. (1)-(2) with P = m g0 are linear: the normalised response does not depend on m."""
    ship = data.draw(ships())
    load = data.draw(loads(ship, model="force"))
    a, b = _solve(ship, load), _solve(ship, MovingLoad("force", load.m * factor, load.x0, load.v0))
    # exact in exact arithmetic; numerically a rounding can move a refined peak from one sample
    # interval to the next, which changes it by at most the interpolation error (rtol = 1e-8)
    for k in ("z_max_norm", "z_max_norm_free", "theta_absmax_norm", "theta_absmax_norm_free"):
        np.testing.assert_allclose(b[k], a[k], rtol=1e-8, err_msg=k)


@SLOW
@given(data=st.data())
@pytest.mark.slow
def test_batch_results_do_not_depend_on_the_company_a_case_keeps(data):
    """A case solved alone or inside a batch of other ships and loads gives the same metrics."""
    ship = data.draw(ships())
    load = data.draw(loads(ship))
    other_ship = data.draw(ships())
    others = [data.draw(loads(other_ship)) for _ in range(3)]
    alone = _solve(ship, load)
    mixed = solve_batch(
        CaseArrays.from_cases(
            [other_ship, ship, other_ship, other_ship], [others[0], load, others[1], others[2]]
        )
    ).metrics
    for k in NORMALISED:
        np.testing.assert_array_equal(mixed[k][1], alone[k][0], err_msg=k)
