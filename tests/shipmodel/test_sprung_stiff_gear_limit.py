"""A very stiff gear is the rigid moving mass: the sprung reference against the rigid loads'
reference (:func:`shipmodel.loads.solve_reference_loads`, an independent code path), at the
rates the model predicts (docs/model.md, "Sprung loads").

With ``Vs = 0`` and the load standing in equilibrium at ``t = 0``, the gear force is exactly
``P = ms (g0 - a_n) - ms s''`` (``lift = 0``, no unsprung mass). Quasi-statically ``s`` follows
its load, ``s ~ f / k``, so the hull sees ``ms s'' = O(1/k)``: heave and pitch differ from the
rigid mass's by ``O(1/k)``. The start does not follow it: the static start has ``s' = 0`` where
the quasi-static compression moves at ``P'(0) / k`` (the rigid contact force changes from the
first instant), so the gear rings at the frequency of the sprung mass on the hull's apparent
mass under it, ``w' = sqrt(k / mu_r)``, ``1 / mu_r = 1 / ms + b^T M0^-1 b`` (``b = [1, Lt]``),
with the force amplitude ``|P'(0)| / w'``: ``O(k^-1/2)``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from shipmodel import paper_ship, static_equilibrium
from shipmodel.loads import DeckLoad, solve_reference_loads
from shipmodel.model import contact_force_derivatives, state_derivatives
from shipmodel.reference_sprung import solve_reference_sprung

SHIP = paper_ship()
M = 10.0  # the paper's mass [slug]
# the paper's load, and one that accelerates with its deck's push (the u'' theta term)
KINDS = {"paper": dict(v0=20.0), "driven": dict(v0=5.0, a=15.0, h=1.0, driven=True)}


def _deviation(kind, k, ts):
    rigid = solve_reference_loads(SHIP, [DeckLoad("mass", M, 0.0, **KINDS[kind])], times=ts)
    ld = DeckLoad("mass", M, 0.0, gear=dict(k=k), **KINDS[kind])
    sprung = solve_reference_sprung(SHIP, [ld], t_end=ts[-1], times=ts, rtol=1e-10)
    z_st, th_st = (float(x) for x in static_equilibrium(SHIP, M, 0.0))
    dz = np.abs(sprung.z - rigid.z).max() / z_st
    dth = np.abs(sprung.theta - rigid.theta).max() / th_st
    return dz, dth, sprung.P[0] - rigid.P[0]


@pytest.mark.slow
def test_heave_and_pitch_converge_to_the_rigid_mass_as_one_over_k():
    """Quadrupling ``k`` divides the largest heave and pitch deviations over the first 0.5 s
    by 4: measured 3.98 to 4.03 from 1e5 to 4e5 lbf/ft (4.01 to 4.05 up to 1.6e6; the next
    term is ``k^-1/2`` smaller); held within 5 %."""
    ts = np.linspace(0.0, 0.5, 251)
    for kind in KINDS:
        (z1, th1, _), (z4, th4, _) = (_deviation(kind, k, ts) for k in (1e5, 4e5))
        assert 1e-7 < z4 < 1e-3 and 1e-7 < th4 < 1e-3  # small, and not zero
        assert_allclose([z1 / z4, th1 / th4], 4.0, rtol=0.05)


def test_the_contact_force_rings_at_the_predicted_amplitude():
    """The largest deviation of the contact force over the first rings, times the ringing
    frequency, is ``|P'(0)|`` of the rigid model (its derivatives from
    :func:`shipmodel.model.state_derivatives`): within 2 % at 1.6e6 lbf/ft, where it measured
    0.9 % (2.1 % at 4e5, 0.2 % at 6.4e6: the correction falls with ``k``)."""
    k = 1.6e6
    z_st, th_st = (float(x) for x in static_equilibrium(SHIP, M, 0.0))
    lt = SHIP.Lg
    derivs = state_derivatives(SHIP, M, M, 20.0, lt, (z_st, th_st), (0.0, 0.0))
    (_, th2), (z3, th3), (z4, th4), (z5, th5) = derivs
    dp0 = float(contact_force_derivatives(M, 20.0, lt, th2, z3, th3, z4, th4, z5, th5)[0])
    M0 = np.array([[SHIP.a, -SHIP.d], [-SHIP.D, SHIP.A]])
    b = np.array([1.0, lt])
    mu_r = 1.0 / (1.0 / M + b @ np.linalg.solve(M0, b))
    w_ring = math.sqrt(k / mu_r)
    ts = np.linspace(0.0, 0.05, 1001)  # 3.7 rings, 270 samples each
    _, _, dp = _deviation("paper", k, ts)
    assert_allclose(np.abs(dp).max() * w_ring, abs(dp0), rtol=0.02)
