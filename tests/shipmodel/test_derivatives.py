"""The higher time derivatives of q and P from the equations (which the Hermite refinement
uses) against central differences along a tight-tolerance solve_ivp trajectory."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from shipmodel import paper_ship
from shipmodel.model import (
    accelerations,
    contact_force,
    contact_force_derivatives,
    lever_arm,
    state_derivatives,
)

SHIP = paper_ship()
M, X0, V0 = 30.0, 1.0, 35.0  # a heavy, fast load: the coefficient terms in v0 matter


def _trajectory():
    def rhs(t, y):
        z2, th2 = accelerations(
            SHIP, M, M, V0, lever_arm(SHIP, X0, V0, t), (y[0], y[1]), (y[2], y[3])
        )
        return [y[2], y[3], float(z2), float(th2)]

    y0 = [0.02, 0.03, 0.1, -0.2]  # any state: the identities hold along every solution
    return solve_ivp(
        rhs, (0.0, 0.5), y0, method="DOP853", rtol=1e-13, atol=1e-15, dense_output=True
    ).sol


def _derivs_at(sol, t):
    y = sol(t)
    Lt = lever_arm(SHIP, X0, V0, t)
    q = state_derivatives(SHIP, M, M, V0, Lt, (y[0], y[1]), (y[2], y[3]))
    P = contact_force(M, SHIP.g0, V0, Lt, y[3], q[0][0], q[0][1])
    dP = contact_force_derivatives(M, V0, Lt, q[0][1], *q[1], *q[2], *q[3])
    return q, (P, *dP)


def test_each_derivative_is_the_time_derivative_of_the_previous():
    sol = _trajectory()
    # fourth-order central differences, h = 1e-4 s: truncation ~ (rate h)^4 / 30 ~ 1e-11,
    # rounding of the 1e-13 dense output ~ 1e-9 relative
    t, h = 0.25, 1e-4
    (q2m, p2m), (q1m, p1m), (q_0, p_0), (q1p, p1p), (q2p, p2p) = (
        _derivs_at(sol, t + s * h) for s in (-2, -1, 0, 1, 2)
    )

    def fd(a2, a1, b1, b2):
        return (a2 - 8 * a1 + 8 * b1 - b2) / (12 * h)

    for k in range(3):  # from the 2nd to the 5th derivative of q
        for comp in range(2):
            got = fd(q2m[k][comp], q1m[k][comp], q1p[k][comp], q2p[k][comp])
            np.testing.assert_allclose(q_0[k + 1][comp], got, rtol=1e-7)
    for k in range(3):  # from P to its 3rd derivative
        np.testing.assert_allclose(p_0[k + 1], fd(p2m[k], p1m[k], p1p[k], p2p[k]), rtol=1e-7)
