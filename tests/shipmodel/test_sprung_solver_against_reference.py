"""The production solver's sprung loads (:mod:`shipmodel.sprung`, the driver's state block)
against the reference solver with events, :func:`shipmodel.reference_sprung.
solve_reference_sprung` (DOP853, rtol 1e-11, its own equations): the stored oracle of
``tests/oracle/sprung_oracle.npz`` (``python -m tests.oracle.sprung_generate``), one case of
each kind (:mod:`tests.oracle.sprung_cases`): touch-down, one bounce, two bounces, an
undamped gear bouncing four times, several loads, a driven launch, a rigid mass's loss of
contact beside a gear, an unsprung mass's impact.

Tolerances: the solver's target is rtol 1e-8 of the response's scale; its events (lift-offs,
re-contacts) are Hermite roots of the samples, each shifting the rest of the run by the
root's error, so the series are held to 2e-7 of their scales (z, theta, w, compression:
their largest magnitudes; measured at most 1.5e-8), the contact and gear forces to 5e-7 of
the load's weight (the gear force is k times a difference of states: measured 1.3e-7 where
the hull moves most, beside the heavy mass that loses contact; 1.5e-8 elsewhere), the peak
values to 1e-7 relative (measured 3e-9), the airborne times to 1e-7 s (measured 5e-11), the
times of the peaks to how well their values define them, the counts of bounces exactly.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from shipmodel import LoadCases, SolverSettings, paper_ship, solve
from tests.oracle.sprung_cases import CASES, RTOL, TAU

SHIP = paper_ship()
ORACLE = np.load(Path(__file__).parents[1] / "oracle" / "sprung_oracle.npz")
SERIES_TOL = 2e-7
FORCE_TOL = 5e-7
PEAK_RTOL = 1e-7
TIME_TOL = 1e-7  # [s]


@pytest.fixture(scope="module")
def solved():
    """Every case in one batch (mixed numbers of loads and slots: each case's numbers are
    those it gets alone)."""
    names = list(CASES)
    lc = LoadCases.from_cases(SHIP, [CASES[n] for n in names])
    return names, solve(lc, SolverSettings(rtol=RTOL), TAU)


@pytest.mark.parametrize("name", list(CASES))
@pytest.mark.slow
def test_series_follow_the_reference(solved, name):
    names, res = solved
    i = names.index(name)
    o = {k.split("/")[1]: ORACLE[k] for k in ORACLE if k.startswith(name + "/")}
    assert_allclose(res.metrics["t1"][i], o["t1"], rtol=1e-12)
    assert_allclose(res.series["t"][i], o["t"], rtol=1e-12)
    for key, ref in (("z", o["z"]), ("theta", o["theta"])):
        scale = np.abs(ref).max()
        assert_allclose(res.series[key][i], ref, rtol=0, atol=SERIES_TOL * scale, err_msg=key)
    loads = CASES[name]
    for j, ld in enumerate(loads):
        weight = ld.m * SHIP.g0
        # the wheel's contact force (a rigid load's own), on the deck
        on = res.load_series["on_deck"][i, j]
        assert_allclose(res.load_series["P"][i, j][on], o["N"][j][on], rtol=0,
                        atol=FORCE_TOL * weight, err_msg=f"N {j}")  # fmt: skip
        if ld.gear is None:
            assert np.isnan(res.load_series["gear_force"][i, j]).all()
            continue
        flying = (o["mode"][j] == 1) | (o["mode"][j] == 2)  # the reference's deck and air
        ls = res.load_series
        assert_allclose(ls["gear_force"][i, j][flying], o["P"][j][flying], rtol=0,
                        atol=FORCE_TOL * weight, err_msg=f"gear force {j}")  # fmt: skip
        s_scale = np.nanmax(np.abs(o["s"][j]))
        assert_allclose(ls["compression"][i, j][flying], o["s"][j][flying], rtol=0,
                        atol=SERIES_TOL * s_scale, err_msg=f"compression {j}")  # fmt: skip
        w_scale = np.nanmax(np.abs(o["w"][j]))
        assert_allclose(ls["w"][i, j][flying], o["w"][j][flying], rtol=0,
                        atol=SERIES_TOL * w_scale, err_msg=f"w {j}")  # fmt: skip


@pytest.mark.parametrize("name", list(CASES))
def test_metrics_match_the_reference(solved, name):
    names, res = solved
    i = names.index(name)
    o = {k.split("/")[1]: ORACLE[k] for k in ORACLE if k.startswith(name + "/")}
    lm = res.load_metrics
    geared = np.array([ld.gear is not None for ld in CASES[name]])
    n = geared.size
    assert_allclose(lm["gear_force_max"][i, :n][geared], o["gear_force_max"][geared],
                    rtol=PEAK_RTOL)  # fmt: skip
    assert_allclose(lm["compression_max"][i, :n][geared], o["compression_max"][geared],
                    rtol=PEAK_RTOL)  # fmt: skip
    # a peak's time is defined by its value to sqrt(2 dP / |P''|) (a launch's broad one to
    # 4e-4 s, a touch-down's sharp one to 1e-5 s)
    curv = np.abs(o["gear_force_curvature"][geared])
    t_tol = TIME_TOL + np.sqrt(2.0 * PEAK_RTOL * o["gear_force_max"][geared] / curv)
    err = np.abs(lm["t_gear_force_max"][i, :n][geared] - o["t_gear_force_max"][geared])
    assert (err <= t_tol).all(), (err, t_tol)
    assert_allclose(lm["airborne_time"][i, :n][geared], o["airborne_time"][geared],
                    rtol=0, atol=TIME_TOL)  # fmt: skip
    assert lm["bounces"][i, :n][geared].tolist() == o["bounces"][geared].tolist()
    assert np.isnan(lm["gear_force_max"][i, :n][~geared]).all()


def test_the_rigid_loss_of_contact_is_where_the_reference_puts_it(solved):
    """The rigid mass beside the gear loses contact at the reference's instant, for good;
    the geared load does not."""
    names, res = solved
    i = names.index("loss_of_contact")
    ev = ORACLE["loss_of_contact/events"]
    t_sep = ev[(ev[:, 2] == 3) & (ev[:, 1] == 0), 0]
    assert res.load_metrics["separated"][i, :2].tolist() == [True, False]
    assert_allclose(res.load_metrics["t_sep"][i, 0], t_sep[0], rtol=0, atol=TIME_TOL)
