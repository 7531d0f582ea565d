"""The two ``solve_ivp`` references agree on the paper's model (issue #12: "one solve_ivp
reference for any number of loads (the single-load reference becomes its special case, or
stays as a second independent oracle named as such in the tests)").

They stay two independent oracles, and this file holds them to each other:

- **the single-load oracle**, :func:`shipmodel.reference.solve_reference`: one load at
  constant speed, eqs. (18)-(19) through ``shipmodel.model.accelerations`` with the lever arm
  ``Lt = Lg - x0 - v0 t``, a terminal event on eq. (17), extrema refined on its dense output
  by Brent's method (its own metrics);
- **the several-loads oracle**, :func:`shipmodel.loads.solve_reference_loads`: any loads,
  ``M(t) q'' + Cd(t) q' + K q = F(t)`` assembled by ``shipmodel.loads.system_matrices`` from
  each load's kinematics, integrated in segments between kinematic instants, one terminal
  event per mass; it returns samples only, and its metrics are derived from them by
  ``tests/shipmodel/reference_metrics.py`` (fine per-piece grid, interpolant maximised with
  scipy.optimize).

Both run DOP853 at rtol 1e-12. They share the hull's coefficient matrices (``mass_entries``
and friends of ``shipmodel.model``) and one generic search of a sampled function for its first
fall below zero (:func:`shipmodel.reference.first_loss_of_contact`, tested on its own against
functions with known dips, and through both oracles against a brute-force run with short steps
in ``test_shallow_loss_of_contact.py``), and nothing else: not the assembly of the load terms,
the kinematics, the contact force, the event, the free phase or the extremum search.
``test_several_loads.py`` holds their series together for the paper's case; here every metric
and the full state, on cases that differ in ship, start, speed and model, two of them losing
contact (``shallow_dip`` by a dip of the contact force below zero inside one integration step,
which the events alone step over), one keeping it by a small margin (``just_attached``).
"""

from __future__ import annotations

import numpy as np
import pytest

from shipmodel import MovingLoad, paper_ship, solve_reference
from shipmodel.loads import DeckLoad
from shipmodel.model import free_duration
from tests.shipmodel.reference_metrics import reference_metrics
from tests.strategies import V_REF, perturbed_ship

SHIP = paper_ship()
RTOL = 1e-12  # both oracles' tolerance (atol: rtol times the static response in each)
# Each oracle is within ~1e-11 of the truth (DOP853's global error at rtol 1e-12 over a few
# hundred steps); they are held to 100 times that, 1e-9 of the scale. Measured while writing
# this: states within 4e-11 and metrics within 2e-11 of their scales on these cases.
STATE_TOL = 1e-9
METRIC_TOL = 1e-9
TAU = np.linspace(0.0, 2.0, 161)

# ship, model, m [slug], x0 [ft], v0 [ft/s]
CASES = {
    "paper_mass": (SHIP, "mass", 10.0, 0.0, 20.0),
    "paper_force": (SHIP, "force", 10.0, 0.0, 20.0),
    "heavy_fast": (SHIP, "mass", 0.3 * SHIP.a, 0.0, 3.0 * V_REF),  # loses contact
    # P dips to -2.7e-4 m g0 within one step: lost inside a step (test_shallow_loss_of_contact)
    "shallow_dip": (SHIP, "mass", 0.1 * SHIP.a, 0.0, 1.784 * V_REF),
    "just_attached": (SHIP, "mass", 0.1 * SHIP.a, 0.0, 1.78 * V_REF),  # P_min = 1.2e-3 m g0
    "slow_midship": (SHIP, "mass", 20.0, 9.0, 0.3 * V_REF),
    "other_ship": (
        perturbed_ship({"a": 1.2, "b": 0.75, "C": 1.25, "d": 0.8, "E": 1.3, "G": 0.9}),
        "mass", 25.0, 4.0, 1.2 * V_REF,
    ),
}  # fmt: skip
COMPARED = (
    "z_max_norm", "z_max_norm_free", "theta_max_norm", "theta_min_norm", "theta_absmax_norm",
    "theta_absmax_norm_free", "P_min_ratio", "P_max_ratio", "z_st", "theta_st", "t1",
)  # fmt: skip


@pytest.fixture(scope="module", params=list(CASES))
def both(request):
    ship, model, m, x0, v0 = CASES[request.param]
    one = solve_reference(ship, MovingLoad(model, m, x0, v0), rtol=RTOL, tau=TAU)
    t1 = one.metrics["t1"]
    # the several-loads oracle runs to the end of the single one's free window or tau = 2
    t_end = max(2.0 * t1, t1 + float(free_duration(ship, 3.0)))
    many = reference_metrics(
        ship, [DeckLoad(model, m, x0, v0)], t_end, times=TAU * t1, rtol=RTOL
    )  # fmt: skip
    return request.param, one, many


@pytest.mark.slow
def test_the_two_oracles_give_the_same_states(both):
    """z, theta, z', theta' and the contact force on tau in [0, 2] (contact and free phase):
    within 1e-9 of their scales, the largest magnitude of each over the run (the static
    response up to the dynamic amplification; not theta_st itself, which is small for a load
    starting near G: 0.007 z_st for ``slow_midship``), and the load's weight."""
    name, one, many = both
    s, r = one.series, many.series
    for key in ("z", "theta", "zdot", "thetadot"):
        scale = np.max(np.abs(s[key]))
        np.testing.assert_allclose(
            getattr(r, key), s[key], rtol=0, atol=STATE_TOL * scale, err_msg=f"{name} {key}"
        )
    weight = s["P"][0]  # the static start: P(0) = m g0 for either model
    np.testing.assert_allclose(r.P[0], s["P"], rtol=0, atol=STATE_TOL * weight, err_msg=name)


@pytest.mark.slow
def test_the_two_oracles_give_the_same_metrics(both):
    """Every metric both compute: within 1e-9 of its scale (the value, at least 1: the
    normalised extrema start from 1 or -1 at the static start; contact forces in weights)."""
    name, one, many = both
    a, b = one.metrics, many.metrics
    assert a["separated"] == b["separated"], name
    for k in COMPARED:
        scale = max(1.0, abs(a[k])) if k not in ("z_st", "theta_st", "t1") else abs(a[k])
        assert abs(b[k] - a[k]) <= METRIC_TOL * scale, (name, k, a[k], b[k])
    if a["separated"]:  # the instant of the loss of contact: each oracle's own terminal event
        assert abs(many.load_metrics["t_sep"][0] / a["t1"] - a["tau_sep"]) <= METRIC_TOL
    # the case list holds losses of contact, one of them inside a step, and a near miss
    assert a["separated"] == (name in ("heavy_fast", "shallow_dip")), name
