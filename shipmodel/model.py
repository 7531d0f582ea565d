"""The equations of motion in matrix form, ``M(t) q'' + Cd(t) q' + K q = F(t)`` (docs/model.md).

``q = [z, theta]``: heave of G [ft], positive downward, and pitch [rad]. Every function here
broadcasts: the ship's coefficients and the load's parameters may be floats or arrays (a leading
case axis, say), and so may the time ``t``. ``m_eff`` is the mass that moves with the deck:
the load mass ``m`` for the moving mass, ``0`` for the moving force and for the free vibration.

The entry-level functions (``*_entries``) return the four entries ``(11, 12, 21, 22)`` of a
2x2 matrix separately, which the vectorised solver uses without stacking; the public matrix
functions stack them into arrays whose last two axes are the 2x2 matrix.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "ShipLike",
    "Load",
    "lever_arm",
    "mass_matrix",
    "damping_matrix",
    "stiffness_matrix",
    "load_vector",
    "static_equilibrium",
    "quasi_static_envelope",
    "accelerations",
    "state_derivatives",
    "contact_force",
    "contact_time",
    "natural_frequencies",
    "free_duration",
    "solve2",
]

Array = NDArray[np.float64]


class ShipLike(Protocol):
    """Anything with the coefficients of eq. (22), ``L``, ``Lg`` and ``g0`` as attributes
    (floats or arrays): a :class:`shipmodel.parameters.ShipParameters`, a batch of cases.
    (Not :class:`shipmodel.hydro.Hull`, the geometry that gives the coefficients, nor
    :class:`shipmodel.hydro.HullCoefficients`, the coefficients it gives.)"""

    a: ArrayLike
    b: ArrayLike
    c: ArrayLike
    d: ArrayLike
    e: ArrayLike
    g: ArrayLike
    A: ArrayLike
    B: ArrayLike
    C: ArrayLike
    D: ArrayLike
    E: ArrayLike
    G: ArrayLike
    L: ArrayLike
    Lg: ArrayLike
    g0: ArrayLike


class Load(Protocol):
    """Anything with a load's ``m`` [slug], ``x0`` [ft] and ``v0`` [ft/s]."""

    m: ArrayLike
    x0: ArrayLike
    v0: ArrayLike


def lever_arm(ship: ShipLike, x0: ArrayLike, v0: ArrayLike, t: ArrayLike) -> Array:
    """Lever arm of the load about G, ``Lt = Lg - x0 - v0 t`` [ft] (text before eq. 18)."""
    return np.asarray(ship.Lg) - np.asarray(x0) - np.asarray(v0) * np.asarray(t)


def _stack(e11: ArrayLike, e12: ArrayLike, e21: ArrayLike, e22: ArrayLike) -> Array:
    e11, e12, e21, e22 = np.broadcast_arrays(
        *(np.asarray(x, dtype=float) for x in (e11, e12, e21, e22))
    )
    return np.stack([np.stack([e11, e12], -1), np.stack([e21, e22], -1)], -2)


def mass_entries(ship: ShipLike, m_eff: ArrayLike, Lt: ArrayLike) -> tuple[Array, ...]:
    """Entries of ``M(t)``: ``[[a + m, -d + m Lt], [-D + m Lt, A + m Lt^2]]`` (eqs. 18-19)."""
    m_eff, Lt = np.asarray(m_eff), np.asarray(Lt)
    return (
        ship.a + m_eff + 0.0 * Lt,
        -ship.d + m_eff * Lt,
        -ship.D + m_eff * Lt,
        ship.A + m_eff * Lt * Lt,
    )


def damping_entries(
    ship: ShipLike, m_eff: ArrayLike, v0: ArrayLike, Lt: ArrayLike
) -> tuple[Array, ...]:
    """Entries of ``Cd(t)``: ``[[b, -e - 2 m v0], [-E, B - 2 m v0 Lt]]`` (eqs. 18-19)."""
    mv = 2.0 * np.asarray(m_eff) * np.asarray(v0)
    Lt = np.asarray(Lt)
    zero = 0.0 * Lt
    return (
        ship.b + zero + 0.0 * mv,
        -ship.e - mv + zero,
        -ship.E + zero + 0.0 * mv,
        ship.B - mv * Lt,
    )


def stiffness_entries(ship: ShipLike) -> tuple[Array, ...]:
    """Entries of ``K = [[c, -g], [-G, C]]`` (eqs. 1-2)."""
    return (np.asarray(ship.c), -np.asarray(ship.g), -np.asarray(ship.G), np.asarray(ship.C))


def mass_matrix(ship: ShipLike, m_eff: ArrayLike, Lt: ArrayLike) -> Array:
    """``M(t)`` [slug, slug ft; slug ft, slug ft^2] for the load mass ``m_eff`` at lever arm ``Lt``.

    ``m_eff = m`` gives the moving mass (eqs. 18-19); ``m_eff = 0`` the bare hull (eqs. 1-2).
    """
    return _stack(*mass_entries(ship, m_eff, Lt))


def damping_matrix(ship: ShipLike, m_eff: ArrayLike, v0: ArrayLike, Lt: ArrayLike) -> Array:
    """``Cd(t)`` [lbf s/ft, lbf s; lbf s, lbf s ft] (eqs. 18-19; ``m_eff = 0``: eqs. 1-2).

    The pitch entry ``B - 2 m v0 Lt`` is negative while the load is far enough aft of G: the
    work that keeps ``v0`` constant enters the hull (docs/model.md, "Matrix form").
    """
    return _stack(*damping_entries(ship, m_eff, v0, Lt))


def stiffness_matrix(ship: ShipLike) -> Array:
    """``K`` [lbf/ft, lbf/rad; lbf, lbf ft/rad] (eqs. 1-2)."""
    return _stack(*stiffness_entries(ship))


def load_vector(ship: ShipLike, m: ArrayLike, Lt: ArrayLike) -> Array:
    """``F(t) = m g0 [1, Lt]`` [lbf, lbf ft]: the weight and its moment about G (eqs. 18-19)."""
    w = np.asarray(m) * np.asarray(ship.g0)
    f1, f2 = np.broadcast_arrays(w + 0.0 * np.asarray(Lt), w * np.asarray(Lt))
    return np.stack([f1, f2], -1)


def static_equilibrium(ship: ShipLike, m: ArrayLike, x0: ArrayLike) -> tuple[Array, Array]:
    """Initial heave and pitch with the load standing at ``x0`` (eqs. 20-21, corrected).

    Solves ``K q_st = m g0 [1, Lg - x0]``. The paper prints ``A`` in the static pitch equation;
    dropping the time derivatives from eq. (19) gives the pitch stiffness ``C``, used here, and
    ``m g0`` where eq. (21) prints ``m g``.

    Parameters
    ----------
    m : load mass [slug]
    x0 : load position measured from the stern [ft]

    Returns
    -------
    z_st : heave [ft], positive downward
    theta_st : pitch [rad]
    """
    w = np.asarray(m) * np.asarray(ship.g0)
    arm = np.asarray(ship.Lg) - np.asarray(x0)
    det = np.asarray(ship.c) * ship.C - np.asarray(ship.g) * ship.G
    z_st = w * (ship.C + ship.g * arm) / det
    theta_st = w * (ship.G + ship.c * arm) / det
    return np.asarray(z_st, dtype=float), np.asarray(theta_st, dtype=float)


def quasi_static_envelope(
    ship: ShipLike, m: ArrayLike, x0: ArrayLike
) -> tuple[Array, Array]:
    """The largest static response over the load's path, normalised: ``max z_qs / z_st`` and
    ``max |theta_qs / theta_st|`` for the load standing anywhere in ``[x0, L]``.

    ``q_qs(u) = K^-1 m g0 [1, Lg - u]`` (eqs. 20-21 with the load at ``u``) is linear in ``u``,
    so its extremes lie at the ends of the path. Dividing a dynamic maximum by this envelope
    separates the dynamic amplification from the load simply moving towards the bow.
    """
    z0, th0 = static_equilibrium(ship, m, x0)
    z1, th1 = static_equilibrium(ship, m, ship.L)
    return np.maximum(1.0, z1 / z0), np.maximum(1.0, np.abs(th1 / th0))


def solve2(m11, m12, m21, m22, r1, r2):
    """``M^-1 r`` for 2x2 matrices ``M`` given by their entries (Cramer's rule, elementwise)."""
    det = m11 * m22 - m12 * m21
    return (m22 * r1 - m12 * r2) / det, (m11 * r2 - m21 * r1) / det


def accelerations(
    ship: ShipLike,
    m_eff: ArrayLike,
    m: ArrayLike,
    v0: ArrayLike,
    Lt: ArrayLike,
    q: tuple[ArrayLike, ArrayLike],
    qd: tuple[ArrayLike, ArrayLike],
) -> tuple[Array, Array]:
    """``q'' = M^-1 (F - Cd q' - K q)`` [ft/s^2, rad/s^2] (eqs. 18-19, or 1-2 with ``m_eff = 0``).

    ``m`` is the load's mass in the forcing (``0`` for the free vibration).
    """
    (z, th), (zd, thd) = q, qd
    M = mass_entries(ship, m_eff, Lt)
    Cd = damping_entries(ship, m_eff, v0, Lt)
    K = stiffness_entries(ship)
    w = np.asarray(m) * ship.g0
    r1 = w - Cd[0] * zd - Cd[1] * thd - K[0] * z - K[1] * th
    r2 = w * Lt - Cd[2] * zd - Cd[3] * thd - K[2] * z - K[3] * th
    return solve2(*M, r1, r2)


def state_derivatives(
    ship: ShipLike,
    m_eff: ArrayLike,
    m: ArrayLike,
    v0: ArrayLike,
    Lt: ArrayLike,
    q: tuple[ArrayLike, ArrayLike],
    qd: tuple[ArrayLike, ArrayLike],
) -> tuple[tuple[Array, Array], ...]:
    """Second to fifth time derivatives of ``q`` from the equations of motion.

    Differentiating ``M q'' + Cd q' + K q = F`` with ``Lt' = -v0`` gives
    ``M q''' = F' - (M' + Cd) q'' - (Cd' + K) q'``,
    ``M q'''' = -(2 M' + Cd) q''' - (M'' + 2 Cd' + K) q''`` and
    ``M q''''' = -(3 M' + Cd) q'''' - (3 M'' + 3 Cd' + K) q'''``, where
    ``M' = m [[0, -v0], [-v0, -2 v0 Lt]]``, ``M'' = m [[0, 0], [0, 2 v0^2]]``, ``M''' = 0``,
    ``Cd' = m [[0, 0], [0, 2 v0^2]]``, ``Cd'' = 0``, ``F' = m g0 [0, -v0]`` and ``F'' = 0``.
    They feed the Hermite interpolation of the solution between samples and the derivatives
    of the contact force (eq. 17).

    Returns
    -------
    The pairs (z, theta) of the 2nd, 3rd, 4th and 5th derivatives [ft/s^k, rad/s^k]
    """
    (z, th), (zd, thd) = q, qd
    m_eff, v0, Lt = np.asarray(m_eff), np.asarray(v0), np.asarray(Lt)
    M = mass_entries(ship, m_eff, Lt)
    Cd = damping_entries(ship, m_eff, v0, Lt)
    K = stiffness_entries(ship)
    w = np.asarray(m) * ship.g0
    z2, th2 = accelerations(ship, m_eff, m, v0, Lt, (z, th), (zd, thd))
    # M' entries (12, 21, 22); (11) is zero.
    dm12 = -m_eff * v0
    dm22 = -2.0 * m_eff * v0 * Lt
    dcd22 = 2.0 * m_eff * v0 * v0  # Cd' (22); the other entries are zero
    ddm22 = 2.0 * m_eff * v0 * v0  # M'' (22)
    z3, th3 = solve2(
        *M,
        -(Cd[0] * z2 + (dm12 + Cd[1]) * th2) - (K[0] * zd + K[1] * thd),
        -w * v0 - ((dm12 + Cd[2]) * z2 + (dm22 + Cd[3]) * th2) - (K[2] * zd + (dcd22 + K[3]) * thd),
    )
    z4, th4 = solve2(
        *M,
        -(Cd[0] * z3 + (2 * dm12 + Cd[1]) * th3) - (K[0] * z2 + K[1] * th2),
        -((2 * dm12 + Cd[2]) * z3 + (2 * dm22 + Cd[3]) * th3)
        - (K[2] * z2 + (ddm22 + 2 * dcd22 + K[3]) * th2),
    )
    z5, th5 = solve2(
        *M,
        -(Cd[0] * z4 + (3 * dm12 + Cd[1]) * th4) - (K[0] * z3 + K[1] * th3),
        -((3 * dm12 + Cd[2]) * z4 + (3 * dm22 + Cd[3]) * th4)
        - (K[2] * z3 + (3 * ddm22 + 3 * dcd22 + K[3]) * th3),
    )
    return (z2, th2), (z3, th3), (z4, th4), (z5, th5)


def contact_force(
    m: ArrayLike,
    g0: ArrayLike,
    v0: ArrayLike,
    Lt: ArrayLike,
    thetad: ArrayLike,
    zdd: ArrayLike,
    thetadd: ArrayLike,
) -> Array:
    """Contact force between load and deck, ``P = m [g0 - z'' + 2 v0 theta' - theta'' Lt]`` [lbf].

    Eq. (17): eq. (16) without the small term ``h theta theta''``. The model holds while
    ``P >= 0``.
    """
    return np.asarray(m) * (
        np.asarray(g0) - zdd + 2.0 * np.asarray(v0) * thetad - np.asarray(thetadd) * Lt
    )


def contact_force_derivatives(
    m: ArrayLike,
    v0: ArrayLike,
    Lt: ArrayLike,
    th2: ArrayLike,
    z3: ArrayLike,
    th3: ArrayLike,
    z4: ArrayLike,
    th4: ArrayLike,
    z5: ArrayLike,
    th5: ArrayLike,
) -> tuple[Array, Array, Array]:
    """``P'`` [lbf/s], ``P''`` [lbf/s^2] and ``P'''`` [lbf/s^3] from eq. (17), ``Lt' = -v0``:
    ``P^(k) = m [-z^(k+2) + (k+2) v0 theta^(k+1) - Lt theta^(k+2)]``."""
    m, v0 = np.asarray(m), np.asarray(v0)
    return (
        m * (-z3 + 3 * v0 * th2 - Lt * th3),
        m * (-z4 + 4 * v0 * th3 - Lt * th4),
        m * (-z5 + 5 * v0 * th4 - Lt * th5),
    )


def contact_time(ship: ShipLike, x0: ArrayLike, v0: ArrayLike) -> Array:
    """Time the load takes to reach the bow, ``t1 = (L - x0) / v0`` [s] (section 3, with
    ``u = x0 + v0 t`` of eq. 23's assumptions)."""
    return (np.asarray(ship.L) - np.asarray(x0)) / np.asarray(v0)


def natural_frequencies(
    ship: ShipLike, m_eff: ArrayLike = 0.0, Lt: ArrayLike = 0.0
) -> tuple[Array, Array]:
    """Undamped natural frequencies ``(omega_low, omega_high)`` [rad/s] of ``M q'' + K q = 0``
    (eqs. 1-2 or 18-19 without damping and forcing).

    The eigenvalues of the 2x2 matrix ``M^-1 K`` in closed form; their moduli are used should a
    coupling make them complex. ``m_eff = 0`` gives the unloaded hull.
    """
    return undamped_frequencies(mass_entries(ship, m_eff, Lt), stiffness_entries(ship))


def undamped_frequencies(M: tuple, K: tuple) -> tuple[Array, Array]:
    """``(omega_low, omega_high)`` [rad/s] of ``M q'' + K q = 0`` from the entries
    ``(11, 12, 21, 22)`` of ``M`` and ``K``: the eigenvalues of the 2x2 matrix ``M^-1 K`` in
    closed form, their moduli should a coupling make them complex."""
    p11, p21 = solve2(*M, K[0], K[2])  # M^-1 K, column by column
    p12, p22 = solve2(*M, K[1], K[3])
    half_tr = 0.5 * (p11 + p22)
    disc = np.sqrt((half_tr * half_tr - (p11 * p22 - p12 * p21)).astype(complex))
    lam1, lam2 = np.abs(half_tr - disc), np.abs(half_tr + disc)
    return np.sqrt(np.minimum(lam1, lam2)), np.sqrt(np.maximum(lam1, lam2))


def free_duration(ship: ShipLike, free_periods: float) -> Array:
    """Length of the free-vibration window [s]: ``free_periods`` periods of the slowest
    undamped mode of the unloaded hull (eqs. 1-2 with ``P = 0``)."""
    w_low, _ = natural_frequencies(ship)
    return free_periods * 2.0 * np.pi / w_low
