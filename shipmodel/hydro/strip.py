"""The hull's twelve coefficients by strip theory (eq. 3): Lewis sections, Ursell-Tasai multipoles.

Eq. (3) builds the coefficients of eqs. (1)-(2) from strips of the hull: the sectional heave
added mass ``m'(x')``, the sectional radiation damping ``N'(x')`` and the waterline beam
``B1(x')``. This module evaluates it by quadrature over stations:

- each section is a **Lewis form** (a conformal map of the unit circle with two coefficients
  ``a1, a3`` fixed by its beam-to-draft ratio and area coefficient, Lewis 1929);
- its ``m'`` and ``N'`` at frequency ``omega`` on deep water at zero speed come from the
  **Ursell-Tasai multipole method** (Ursell 1949 for the circle, Tasai 1959 for Lewis forms; set
  out in Journee and Massie, "Offshore Hydromechanics", ch. 6): a wave source at the origin plus
  multipoles that each satisfy the free-surface condition, their strengths fitted to the body
  boundary condition by least squares on the contour;
- the hull's integrals use Simpson's rule over the stations (``scipy.integrate.simpson``).

Coordinates and signs (they reproduce eq. 22's matrix signs): ``x`` is measured from the stern;
``x' = x - Lg`` from G, **positive towards the bow**; heave ``z`` of G positive downward, pitch
``theta`` positive stern-down (bow up). A section at ``x'`` then moves down by ``z - theta x'``.
Its hydrodynamic and hydrostatic force, downward, is
``f = -[m' (z'' - theta'' x') + N' (z' - theta' x') + rho g0 B1 (z - theta x')]``. Summed over
the hull, the heave equation has ``a z'' - d theta'' + b z' - e theta' + c z - g theta`` with
``d = int m' x'``, ``e = int N' x'``, ``g = rho g0 int B1 x'``. The moment of a downward force at
``x'`` about G, in the stern-down sense, is ``-f x'``, so the pitch equation has
``-D z'' + A theta'' - E z' + B theta' - G z + C theta`` with ``D = d``, ``E = e``, ``G = g`` and
``A = int m' x'^2 (+ k_yy^2 rho nabla)``, ``C = rho g0 int B1 x'^2``: exactly
``M = [[a, -d], [-D, A]]``, ``K = [[c, -g], [-G, C]]`` of eq. (22), and a load ``P`` at a lever
arm ``Lt = -x'`` aft of G enters as ``P [1, Lt]`` (eqs. 1-2). A waterplane centroid aft of G
(more beam aft, ``x' < 0``) gives ``g = G < 0``, as eq. (22) has.

Floating at rest without trim puts G above the centre of buoyancy: a hull given by its sections
fixes ``Lg`` as its LCB (measured from the stern) unless ``Lg`` is given.

Eq. (3)'s ``C`` is the waterplane term only; with ``KG`` given the exact hydrostatic pitch
stiffness ``rho g0 nabla (KB - KG)`` is added.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import integrate, optimize, special

from ..parameters import ParameterError, ShipParameters
from .results import HullCoefficients, HullHydrodynamics, frequency_rule

__all__ = [
    "Hull",
    "HullHydrodynamics",
    "StripCoefficients",
    "StripError",
    "added_mass_damping",
    "lewis_coefficients",
    "lewis_contour",
    "lewis_scale",
    "section_coefficients",
    "strip_coefficients",
]

#: Water density [mass/length^3] and gravity [length/s^2] by unit system, when a hull leaves
#: them out: sea water of ``rho_w g0 = 64 lbf/ft^3`` (the paper's Table 1: 2837.76 lb of
#: displacement for its volume) and ``g0 = 32.2 ft/s^2`` (eq. 23); SI: 1025 kg/m^3, 9.81 m/s^2.
DEFAULT_WATER: dict[str, tuple[float, float]] = {"US": (64.0 / 32.2, 32.2), "SI": (1025.0, 9.81)}

#: Multipoles in the Ursell-Tasai series, and collocation points on the half contour.
#: The series converges algebraically (about as N^-3: the potential has a weak ``r log r``
#: singularity where the body meets the free surface); on the semicircle 64 multipoles and 160
#: Gauss points give m' and N' within about 2e-7 relative of 128 and 320
#: (``tests/shipmodel/test_strip_sections.py``).
N_MULTIPOLES = 64
N_POINTS = 160
#: Sections per block in the vectorised solve (bounds the memory of large grids).
_BLOCK = 256


class StripError(RuntimeError):
    """The natural-frequency fixed point of :func:`strip_coefficients` did not converge."""


# --------------------------------------------------------------------------------------------
# Lewis forms
# --------------------------------------------------------------------------------------------


def _labels(stations: Sequence[Any] | None, n: int) -> list[str]:
    if stations is None:
        return [str(i) for i in range(n)]
    labels = [str(s) for s in np.ravel(np.asarray(stations, dtype=object))]
    return labels if len(labels) == n else [str(i) for i in range(n)]


def lewis_coefficients(
    beam: ArrayLike,
    draft: ArrayLike,
    sigma: ArrayLike,
    *,
    stations: Sequence[Any] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Lewis mapping coefficients ``a1, a3`` of sections (Lewis 1929; Journee and Massie ch. 6).

    The section is the image of the unit circle under
    ``y + i z = Ms (zeta - a1/zeta + a3/zeta^3)`` (``z`` down, see :func:`lewis_contour`), with
    half-beam ``Ms (1 + a1 + a3)``, draft ``Ms (1 - a1 + a3)`` and area
    ``(pi/2) Ms^2 (1 - a1^2 - 3 a3^2)``. With ``H0 = B / (2T)``:
    ``C1 = (3 + 4 sigma/pi) + (1 - 4 sigma/pi) ((H0 - 1)/(H0 + 1))^2``,
    ``a3 = (-C1 + 3 + sqrt(9 - 2 C1)) / C1``, ``a1 = (1 + a3) (H0 - 1)/(H0 + 1)``.

    A section is a Lewis form when the square root is real and the map is conformal outside the
    circle (``1 - a1 w - 3 a3 w^2`` has no root with ``|w| < 1``, ``w = zeta^-2``): otherwise the
    contour is re-entrant or crosses itself. A root on ``|w| = 1`` is a cusp (a vertical plate,
    ``B -> 0``) and is accepted.

    Parameters
    ----------
    beam : waterline beam B1 [length], > 0
    draft : draft T [length], > 0
    sigma : area coefficient S / (B1 T) [-]
    stations : labels of the sections for error messages (default: their flat index)

    Returns
    -------
    a1, a3 : Lewis coefficients [-], broadcast shape of the inputs

    Raises
    ------
    ParameterError
        (a ``ValueError``) with key ``"beam"``, ``"draft"`` or ``"sigma"`` naming the first
        offending station and its ``(B/T, sigma)``.
    """
    b, t, s = np.broadcast_arrays(
        np.asarray(beam, dtype=float),
        np.asarray(draft, dtype=float),
        np.asarray(sigma, dtype=float),
    )
    labels = _labels(stations, b.size)
    for key, arr in (("beam", b), ("draft", t)):
        bad = np.flatnonzero(~(np.isfinite(arr) & (arr > 0)).ravel())
        if bad.size:
            i = int(bad[0])
            raise ParameterError(key, float(arr.ravel()[i]), f"station {labels[i]}: must be > 0")
    h0 = b / (2.0 * t)
    r = (h0 - 1.0) / (h0 + 1.0)
    c1 = (3.0 + 4.0 * s / np.pi) + (1.0 - 4.0 * s / np.pi) * r**2
    disc = 9.0 - 2.0 * c1
    with np.errstate(invalid="ignore"):
        a3 = (-c1 + 3.0 + np.sqrt(disc)) / c1
        a1 = (1.0 + a3) * r
    ok = np.isfinite(s) & (s > 0) & (disc >= 0) & _conformal(a1, a3)
    bad = np.flatnonzero(~ok.ravel())
    if bad.size:
        i = int(bad[0])
        raise ParameterError(
            "sigma",
            float(s.ravel()[i]),
            f"station {labels[i]}: (B/T, sigma) = ({2 * h0.ravel()[i]:.6g}, {s.ravel()[i]:.6g}) "
            "is not a Lewis form (its mapped contour would be re-entrant or cross itself)",
        )
    return a1, a3


def _conformal(a1: NDArray[np.float64], a3: NDArray[np.float64]) -> NDArray[np.bool_]:
    """True where ``1 - a1 w - 3 a3 w^2 = 0`` has no root ``|w| < 1`` (map conformal, |zeta|>1)."""
    a1c = np.asarray(a1, dtype=complex)
    a3c = np.asarray(a3, dtype=complex)
    with np.errstate(invalid="ignore", divide="ignore"):
        # Roots of 3 a3 w^2 + a1 w - 1 = 0 (a3 = 0: the single root w = 1/a1).
        root = np.sqrt(a1c**2 + 12.0 * a3c)
        small = np.abs(a3c) < 1e-14
        inv_a1 = np.where(a1c == 0, np.inf, 1.0 / np.where(a1c == 0, 1.0, a1c))
        w1 = np.where(small, inv_a1, (-a1c + root) / (6.0 * a3c))
        w2 = np.where(small, np.inf, (-a1c - root) / (6.0 * a3c))
    tol = 1e-9
    m1 = np.where(np.isfinite(w1), np.abs(w1), np.inf)
    m2 = np.where(np.isfinite(w2), np.abs(w2), np.inf)
    return (
        (m1 >= 1.0 - tol)
        & (m2 >= 1.0 - tol)
        & np.isfinite(np.real(a1c))
        & np.isfinite(np.real(a3c))
    )


def lewis_scale(beam: ArrayLike, a1: ArrayLike, a3: ArrayLike) -> NDArray[np.float64]:
    """Scale ``Ms = (B1/2) / (1 + a1 + a3)`` [length] of a Lewis map (half-beam at ``zeta = i``)."""
    return 0.5 * np.asarray(beam, dtype=float) / (1.0 + np.asarray(a1) + np.asarray(a3))


def lewis_contour(
    beam: ArrayLike, draft: ArrayLike, sigma: ArrayLike, theta: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Points of the Lewis contour ``y + i z = Ms (e^{it} - a1 e^{-it} + a3 e^{-3it})``.

    Parameters
    ----------
    beam, draft, sigma : the section (as :func:`lewis_coefficients`), scalars or arrays
    theta : mapping angle [rad]: 0 at the keel, ``+-pi/2`` at the waterline (broadcast against
        the section's shape with a trailing axis)

    Returns
    -------
    y : athwartships coordinate [length] (half-beam at ``theta = pi/2``)
    z : depth below the waterline [length] (draft at ``theta = 0``)
    """
    a1, a3 = lewis_coefficients(beam, draft, sigma)
    ms = lewis_scale(beam, a1, a3)[..., None]
    t = np.asarray(theta, dtype=float)
    zeta = np.exp(1j * t)
    w = ms * (zeta - a1[..., None] / zeta + a3[..., None] / zeta**3)
    return np.imag(w), np.real(w)


# --------------------------------------------------------------------------------------------
# Sectional added mass and damping
# --------------------------------------------------------------------------------------------


def _m_inf(
    rho: NDArray[np.float64],
    ms: NDArray[np.float64],
    a1: NDArray[np.float64],
    a3: NDArray[np.float64],
) -> NDArray[np.float64]:
    """High-frequency limit ``(rho pi / 2) Ms^2 ((1 + a1)^2 + 3 a3^2)`` [mass/length]."""
    return 0.5 * rho * np.pi * ms**2 * ((1.0 + a1) ** 2 + 3.0 * a3**2)


def _exp_e1(u: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """``e^u E1(u)`` (principal branch), without overflow for large ``|u|``.

    Directly for ``|u| <= 40``; beyond, the asymptotic series ``sum_n (-1)^n n! / u^(n+1)``
    to 20 terms (error below ``20! / 40^21``, about 5e-16 relative; the Stokes term
    ``+-i pi e^u`` near the negative real axis is below ``e^-40``)."""
    u = np.asarray(u, dtype=complex)
    big = np.abs(u) > 40.0
    out = np.empty_like(u)
    small = ~big
    out[small] = np.exp(u[small]) * special.exp1(u[small])
    if np.any(big):
        ub = u[big]
        term = 1.0 / ub
        total = term.copy()
        for n in range(1, 21):
            term = term * (-n / ub)
            total += term
        out[big] = total
    return out


@functools.lru_cache(maxsize=8)
def _tables(n_multipoles: int, n_points: int) -> tuple[NDArray[np.float64], ...]:
    """Gauss points and weights on the half contour ``0 < theta < pi/2``, and the real parts
    of ``zeta^-n`` there that build the multipoles and their normal derivatives:
    ``phi_m = U0 + K (U1 + a1 U2 - 3 a3 U3)``,
    ``Re(zeta F_m') = V0 - K (V1 + a1 V2 - 3 a3 V3)``."""
    nodes, weights = np.polynomial.legendre.leggauss(n_points)
    theta = 0.25 * np.pi * (nodes + 1.0)
    zeta = np.exp(1j * theta)
    m = np.arange(1, n_multipoles + 1)

    def re_pow(n: NDArray[np.int_]) -> NDArray[np.float64]:
        return np.real(zeta[:, None] ** (-n[None, :].astype(float)))

    v0 = -2 * m * re_pow(2 * m)
    v1, v2, v3 = re_pow(2 * m - 1), re_pow(2 * m + 1), re_pow(2 * m + 3)
    u0 = re_pow(2 * m)
    u1, u2, u3 = v1 / (2 * m - 1), v2 / (2 * m + 1), v3 / (2 * m + 3)
    return theta, 0.25 * np.pi * weights, u0, u1, u2, u3, v0, v1, v2, v3


def _multipole_solve(
    nu: NDArray[np.float64], a1: NDArray[np.float64], a3: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Ursell-Tasai heave problem of unit-scale Lewis sections (``Ms = 1``) at ``nu = K Ms``.

    Complex amplitudes with time factor ``exp(-j omega t)``; ``w = y + i x`` in the physical
    plane with ``y`` down (here ``x`` athwartships), ``zeta = e^{i theta}`` on the contour,
    ``w = zeta - a1/zeta + a3/zeta^3``. The potential (body heaving downward at unit velocity) is
    ``Phi = c (phi_s - j phi_0) + sum_m p_m phi_2m`` where, for ``x > 0``,

    - ``phi_0 = Re[pi e^{-K w}]`` (the regular standing wave ``pi e^{-K y} cos K x``),
    - ``phi_s = Re[e^{-K w} (i pi - E1(-K w))]`` (Ursell's wave source:
      ``pi e^{-K y} sin K|x| - int_0^inf e^{-k|x|} (k cos ky - K sin ky)/(k^2 + K^2) dk``),
      so that far away ``Phi -> -j pi c e^{-K y} e^{j K |x|}``, an outgoing wave,
    - ``phi_2m = Re[zeta^-2m + K (zeta^-(2m-1)/(2m-1) + a1 zeta^-(2m+1)/(2m+1)
      - 3 a3 zeta^-(2m+3)/(2m+3))]`` (Tasai's multipoles: each satisfies
      ``K phi + d phi/dy = 0`` on the free surface ``theta = +-pi/2``).

    ``c`` and ``p_m`` fit ``d Phi / dn = n_y`` at Gauss points of the half contour by least
    squares (columns scaled to unit norm). Returns the dimensionless added mass
    ``m' / (rho Ms^2)``, damping ``N' / (rho omega Ms^2)`` and ``pi |c|`` (far-field wave
    potential amplitude per unit heave velocity, divided by Ms).
    """
    theta, weights, u0, u1, u2, u3, v0, v1, v2, v3 = _tables(N_MULTIPOLES, N_POINTS)
    zeta = np.exp(1j * theta)  # (P,)
    n_sec = nu.size
    out_m = np.empty(n_sec)
    out_n = np.empty(n_sec)
    out_c = np.empty(n_sec)
    for lo in range(0, n_sec, _BLOCK):
        sl = slice(lo, lo + _BLOCK)
        k = nu[sl][:, None]
        b1 = a1[sl][:, None]
        b3 = a3[sl][:, None]
        z = zeta[None, :]
        w = z - b1 / z + b3 / z**3  # (S, P)
        dw = 1.0 + b1 / z**2 - 3.0 * b3 / z**4  # w'(zeta)
        zdw = z * dw  # outward normal direction (conformal image of the radial direction)
        jac = np.abs(dw)  # ds / dtheta on |zeta| = 1
        normal = zdw / jac
        n_y = np.real(normal)
        # Source terms in the physical plane (x = Im w > 0 on the open half contour).
        ekw = np.exp(-k * w)
        f_s = 1j * np.pi * ekw - _exp_e1(-k * w)
        df_s = -k * f_s + 1.0 / w
        f_0 = np.pi * ekw
        src_dn = np.real(df_s * normal) - 1j * np.real(-k * f_0 * normal)  # (S, P)
        src_phi = np.real(f_s) - 1j * np.real(f_0)
        # Multipoles: phi = Re F(zeta), d phi/dn = Re(zeta F'(zeta)) / |w'(zeta)|. Rows are
        # weighted by the square root of the quadrature weight times ds: the fit minimises the
        # L2 norm of the normal-velocity error on the contour. Built in place (the largest
        # arrays here, sections x points x multipoles).
        kk, c1, c3 = k[..., None], b1[..., None], b3[..., None]
        row = np.sqrt(weights[None, :] * jac)
        x_m = c1 * v2
        x_m += v1
        x_m -= (3.0 * c3) * v3
        x_m *= -kk
        x_m += v0
        x_m *= (row / jac)[..., None]
        scale = np.linalg.norm(x_m, axis=1, keepdims=True)
        x_m /= scale
        s_col = src_dn * row
        rhs = n_y * row
        # The multipole block is real: project it out by its normal equations (unit-norm
        # columns; they agree with a QR solve to 1e-12 and avoid LAPACK's threaded QR, slow on
        # small matrices), for three real right-hand sides at once (the source column's real
        # and imaginary parts, the boundary data); the complex source strength c follows from
        # the projected source column, then the multipole strengths p_m.
        x_t = np.swapaxes(x_m, 1, 2)
        three = np.stack([np.real(s_col), np.imag(s_col), rhs], axis=-1)  # (S, P, 3)
        y = np.linalg.solve(x_t @ x_m, x_t @ three)  # (S, M, 3)
        perp = three - x_m @ y
        s_perp = perp[..., 0] + 1j * perp[..., 1]
        c = np.sum(np.conj(s_perp) * perp[..., 2], axis=1) / np.sum(np.abs(s_perp) ** 2, axis=1)
        p_m = (y[..., 2] - c[:, None] * (y[..., 0] + 1j * y[..., 1])) / scale[:, 0, :]
        # Force integral over the whole contour (symmetric halves):
        # int Phi n_y ds = 2 int_0^{pi/2} Phi Re(zeta w') dtheta, with
        # phi_m = U0 + K (U1 + a1 U2 - 3 a3 U3) contracted with the weights first.
        h = weights[None, :] * np.real(zdw)  # (S, P)
        g_m = h @ u0 + k * (h @ u1 + b1 * (h @ u2) - 3.0 * b3 * (h @ u3))  # (S, M)
        integral = 2.0 * (c * np.sum(h * src_phi, axis=1) + np.sum(g_m * p_m, axis=1))
        # Force on the body (downward) F = -int p n_y ds with p = j omega rho Phi and
        # F = (j omega m' - N') V: m' = -rho Re(integral), N' = -omega rho Im(integral).
        out_m[sl] = -np.real(integral)
        out_n[sl] = -np.imag(integral)
        out_c[sl] = np.pi * np.abs(c)
    return out_m, out_n, out_c


def section_coefficients(
    beam: ArrayLike,
    draft: ArrayLike,
    sigma: ArrayLike,
    omega: ArrayLike,
    rho: float,
    g0: float,
    *,
    stations: Sequence[Any] | None = None,
    return_amplitude: bool = False,
) -> tuple[NDArray[np.float64], ...]:
    """2-D heave added mass and radiation damping of Lewis sections (Ursell-Tasai, deep water).

    The section oscillates in heave on the free surface of deep water at zero forward speed.
    ``omega = inf`` gives the closed-form high-frequency limit
    ``m' = (rho pi / 2) Ms^2 ((1 + a1)^2 + 3 a3^2)`` (a semicircle: ``rho pi R^2 / 2``) and
    ``N' = 0``. A section of zero beam (a vertical plate, the end of a fine hull) has
    ``m' = N' = 0``. In 2-D ``m'`` grows without bound as ``omega -> 0``: zero is rejected.

    Parameters
    ----------
    beam : waterline beam B1 [length], >= 0
    draft : draft T [length], > 0
    sigma : area coefficient S / (B1 T) [-] (ignored where ``beam == 0``)
    omega : circular frequency [rad/s], > 0, may be ``np.inf``; broadcasts with the section
    rho : water density [mass/length^3]
    g0 : gravitational acceleration [length/s^2]
    stations : labels of the sections for error messages
    return_amplitude : also return ``Abar``, the radiated wave amplitude (each side) per unit
        heave amplitude [-]; energy balance: ``N' = rho g0^2 Abar^2 / omega^3``

    Returns
    -------
    m_prime : added mass per unit length [mass/length]
    N_prime : damping per unit length [force*time/length^2]
    Abar : (only with ``return_amplitude``) wave amplitude ratio [-]

    Notes
    -----
    Accuracy (measured; :data:`N_MULTIPOLES` multipoles): against an independent panel method
    within 3e-4 (the panel method's own error) on the semicircle and on Lewis forms; the
    energy balance closes to about 1e-6 on ordinary sections, but only to a few 1e-3 on
    sections close to a cusp (a very narrow section, ``B/T ~ 0.05``, whose contribution to a
    hull is small), where the multipole series converges slowly.

    Raises
    ------
    ParameterError
        ``omega <= 0`` or nan, a section that is not a Lewis form (see
        :func:`lewis_coefficients`), ``rho <= 0`` or ``g0 <= 0``.
    """
    for key, value in (("rho", rho), ("g0", g0)):
        if not (math.isfinite(value) and value > 0):
            raise ParameterError(key, value, "must be a finite number > 0")
    b, t, s, om = np.broadcast_arrays(
        np.asarray(beam, dtype=float),
        np.asarray(draft, dtype=float),
        np.asarray(sigma, dtype=float),
        np.asarray(omega, dtype=float),
    )
    if np.any(~(om > 0)):
        bad = om[~(om > 0)].ravel()[0]
        raise ParameterError("omega", float(bad), "the frequency must be > 0 (inf allowed)")
    labels = _labels(stations, b.size)
    bad = np.flatnonzero(~(np.isfinite(b) & (b >= 0)).ravel())
    if bad.size:
        i = int(bad[0])
        raise ParameterError("beam", float(b.ravel()[i]), f"station {labels[i]}: must be >= 0")
    full = (b > 0).ravel()
    shape = b.shape
    m_out = np.zeros(b.size)
    n_out = np.zeros(b.size)
    amp = np.zeros(b.size)
    if np.any(full):
        idx = np.flatnonzero(full)
        bf, tf, sf, of = (arr.ravel()[idx] for arr in (b, t, s, om))
        a1, a3 = lewis_coefficients(bf, tf, sf, stations=[labels[i] for i in idx])
        ms = lewis_scale(bf, a1, a3)
        m_out[idx] = _m_inf(np.asarray(rho), ms, a1, a3)
        fin = np.isfinite(of)
        if np.any(fin):
            nu = of[fin] ** 2 / g0 * ms[fin]
            mh, nh, ch = _multipole_solve(nu, a1[fin], a3[fin])
            j = idx[fin]
            m_out[j] = rho * ms[fin] ** 2 * mh
            n_out[j] = rho * of[fin] * ms[fin] ** 2 * nh
            # Far-field wave elevation per unit heave amplitude: omega^2 |Phi_far| / g0.
            amp[j] = of[fin] ** 2 * ms[fin] * ch / g0
    result = (m_out.reshape(shape), n_out.reshape(shape))
    if return_amplitude:
        return (*result, amp.reshape(shape))
    return result


# --------------------------------------------------------------------------------------------
# The hull
# --------------------------------------------------------------------------------------------


def _as_tuple(key: str, value: ArrayLike) -> tuple[float, ...]:
    try:
        arr = np.asarray(value, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ParameterError(key, value, "expected a list of numbers") from None
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise ParameterError(key, float(arr[bad[0]]), f"station {int(bad[0])}: must be finite")
    return tuple(float(v) for v in arr)


def _quad(y: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """Simpson's rule over the stations (last axis), exact for cubics on uniform stations."""
    return np.asarray(integrate.simpson(y, x=x, axis=-1))


class CentreOfGravity:
    """G of a hull geometry (:class:`Hull`, :class:`shipmodel.hydro.mesh.MeshHull`): its
    ``Lg`` field when given, else its ``lcb``."""

    Lg: float | None
    lcb: float

    @property
    def lg(self) -> float:
        """G from the stern [length]: ``Lg`` if given, else the LCB."""
        return self.lcb if self.Lg is None else float(self.Lg)

    @property
    def lg_from_lcb(self) -> bool:
        """Whether :attr:`lg` is the LCB (``Lg`` not given)."""
        return self.Lg is None


@dataclass(frozen=True)
class Hull(CentreOfGravity):
    """A hull described by its sections, for eq. (3).

    Attributes
    ----------
    x : station positions measured from the stern [length], strictly increasing, at least
        three, within ``[0, L]``
    beam : waterline beam ``B1`` of each station [length], ``>= 0`` (0: an empty end station,
        the vertical-plate limit, with no area, no waterline and ``m' = N' = 0``)
    draft : draft ``T`` of each station [length], ``> 0``
    sigma : area coefficient ``S / (B1 T)`` of each station [-]; each section with a beam must
        be a Lewis form (:func:`lewis_coefficients`)
    L : hull length [length] (used as ``L`` of the equations; the load crosses ``0..L``)
    Lg : G measured from the stern [length]; ``None``: G above the centre of buoyancy
        (``Lg = LCB``), as floating at rest without trim requires
    k_yy : pitch radius of gyration of the hull about G [length]; ``None``: ``0.25 L``, a
        common estimate for ships (the paper does not give it)
    rho_w : water density [mass/length^3]; ``None``: :data:`DEFAULT_WATER` of ``units``
    g0 : gravitational acceleration [length/s^2]; ``None``: :data:`DEFAULT_WATER` of ``units``
    units : ``"US"`` (ft, slug, lbf, s) or ``"SI"`` (m, kg, N, s)
    KG : height of G above the keel [length]; ``None``: eq. (3)'s waterplane-only ``C``;
        given: ``C`` adds ``rho_w g0 nabla (KB - KG)``
    form : the form that generated the stations (``"table"`` when given explicitly)
    targets : the main dimensions and coefficients a form was asked to meet, as
        ``(key, value)`` pairs (see :meth:`residuals`)

    Raises
    ------
    ParameterError
        naming the field (and the station) of any invalid value.
    """

    x: tuple[float, ...]
    beam: tuple[float, ...]
    draft: tuple[float, ...]
    sigma: tuple[float, ...]
    L: float
    Lg: float | None = None
    k_yy: float | None = None
    rho_w: float | None = None
    g0: float | None = None
    units: str = "US"
    KG: float | None = None
    form: str = "table"
    targets: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if self.units not in DEFAULT_WATER:
            raise ParameterError("units", self.units, f"expected one of {list(DEFAULT_WATER)}")
        for key in ("x", "beam", "draft", "sigma"):
            set_(self, key, _as_tuple(key, getattr(self, key)))
        try:
            set_(self, "targets", tuple((str(k), float(v)) for k, v in self.targets))
        except (TypeError, ValueError):
            raise ParameterError("targets", self.targets, "expected (key, value) pairs") from None
        n = len(self.x)
        if n < 3:
            raise ParameterError("x", list(self.x), "at least 3 stations are needed")
        for key in ("beam", "draft", "sigma"):
            if len(getattr(self, key)) != n:
                raise ParameterError(
                    key, list(getattr(self, key)), f"expected {n} values, one per station of x"
                )
        for key in ("L", "rho_w", "g0", "k_yy", "Lg", "KG"):
            value = getattr(self, key)
            if value is None and key not in ("L",):
                continue
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not math.isfinite(value)
            ):
                raise ParameterError(key, value, "expected a finite number")
            set_(self, key, float(value))
        rho_default, g_default = DEFAULT_WATER[self.units]
        if self.rho_w is None:
            set_(self, "rho_w", rho_default)
        if self.g0 is None:
            set_(self, "g0", g_default)
        if self.k_yy is None:
            set_(self, "k_yy", 0.25 * self.L)
        if self.L <= 0:
            raise ParameterError("L", self.L, "the hull length must be > 0")
        for key in ("rho_w", "g0", "k_yy"):
            if not getattr(self, key) > 0:
                raise ParameterError(key, getattr(self, key), "must be > 0")
        x = np.asarray(self.x)
        steps = np.diff(x)
        if np.any(steps <= 0):
            i = int(np.flatnonzero(steps <= 0)[0]) + 1
            raise ParameterError(
                "x", self.x[i], f"station {i}: stations must be strictly increasing from the stern"
            )
        if x[0] < 0 or x[-1] > self.L * (1 + 1e-12):
            i = 0 if x[0] < 0 else n - 1
            raise ParameterError("x", self.x[i], f"station {i}: must lie within [0, L = {self.L}]")
        beam = np.asarray(self.beam)
        draft = np.asarray(self.draft)
        for key, arr, ok, what in (
            ("beam", beam, beam >= 0, ">= 0"),
            ("draft", draft, draft > 0, "> 0"),
        ):
            if not np.all(ok):
                i = int(np.flatnonzero(~ok)[0])
                raise ParameterError(key, float(arr[i]), f"station {i} (x={self.x[i]:g}): {what}")
        full = beam > 0
        if np.count_nonzero(full) < 2:
            raise ParameterError("beam", list(self.beam), "at least two stations need a beam > 0")
        lewis_coefficients(
            beam[full],
            draft[full],
            np.asarray(self.sigma)[full],
            stations=[f"{i} (x={self.x[i]:g})" for i in np.flatnonzero(full)],
        )
        if self.Lg is not None and not 0 < self.Lg < self.L:
            raise ParameterError("Lg", self.Lg, f"G must lie on the hull, 0 < Lg < L = {self.L}")
        if self.KG is not None and self.KG < 0:
            raise ParameterError("KG", self.KG, "G must be above the keel, KG >= 0")
        lcb = self.lcb
        if not 0 < lcb < self.L:
            raise ParameterError("x", list(self.x), f"the centre of buoyancy {lcb} is off the hull")

    # -- derived quantities ------------------------------------------------------------------

    @property
    def stations(self) -> NDArray[np.float64]:
        """Station positions from the stern [length]."""
        return np.asarray(self.x)

    @property
    def beams(self) -> NDArray[np.float64]:
        """Waterline beams ``B1`` [length]."""
        return np.asarray(self.beam)

    @property
    def drafts(self) -> NDArray[np.float64]:
        """Drafts ``T`` [length]."""
        return np.asarray(self.draft)

    @property
    def sigmas(self) -> NDArray[np.float64]:
        """Area coefficients ``sigma`` [-]."""
        return np.asarray(self.sigma)

    @property
    def area(self) -> NDArray[np.float64]:
        """Immersed section areas ``S = sigma B1 T`` [length^2] (0 at empty stations)."""
        return np.where(self.beams > 0, self.sigmas * self.beams * self.drafts, 0.0)

    @property
    def volume(self) -> float:
        """Displaced volume ``nabla = int S dx`` [length^3]."""
        return float(_quad(self.area, self.stations))

    @property
    def displacement(self) -> float:
        """Displacement as a weight ``rho_w g0 nabla`` [force]."""
        return float(self.rho_w * self.g0 * self.volume)  # type: ignore[operator]

    @property
    def lcb(self) -> float:
        """Longitudinal centre of buoyancy from the stern ``int S x dx / nabla`` [length]."""
        return float(_quad(self.area * self.stations, self.stations)) / self.volume

    @property
    def x_prime(self) -> NDArray[np.float64]:
        """Stations measured from G, positive towards the bow, ``x' = x - Lg`` [length]."""
        return self.stations - self.lg

    @property
    def waterplane_area(self) -> float:
        """Waterplane area ``int B1 dx`` [length^2]."""
        return float(_quad(self.beams, self.stations))

    @property
    def lcf(self) -> float:
        """Centre of the waterplane (LCF) from the stern [length]."""
        return float(_quad(self.beams * self.stations, self.stations)) / self.waterplane_area

    @property
    def kb(self) -> float:
        """Height of the centre of buoyancy above the keel ``KB`` [length], from the Lewis
        sections' area centroids (keel: the deepest draft)."""
        full = self.beams > 0
        depth = np.zeros(len(self.x))
        a1, a3 = lewis_coefficients(self.beams[full], self.drafts[full], self.sigmas[full])
        ms = lewis_scale(self.beams[full], a1, a3)
        # Centroid depth of a Lewis section by Green's theorem on its immersed half contour
        # (closed by the waterline, where dz = 0): depth = int y z dz / int y dz. The
        # integrands are trigonometric polynomials; 32 Gauss points are exact to rounding.
        nodes, wts = np.polynomial.legendre.leggauss(32)
        t = 0.5 * np.pi * nodes
        zeta = np.exp(1j * t)[None, :]
        w = ms[:, None] * (zeta - a1[:, None] / zeta + a3[:, None] / zeta**3)
        dw = ms[:, None] * 1j * zeta * (1 + a1[:, None] / zeta**2 - 3 * a3[:, None] / zeta**4)
        zz, yy, dz = np.real(w), np.imag(w), np.real(dw)
        area = np.sum(wts * yy * dz, axis=-1)
        mom = np.sum(wts * yy * zz * dz, axis=-1)
        depth[full] = mom / area
        s = self.area
        kb_depth = float(_quad(s * depth, self.stations)) / self.volume
        return float(np.max(self.drafts)) - kb_depth

    def residuals(self) -> dict[str, float]:
        """What the stations achieve (by the same quadrature) minus what the form was asked
        (:attr:`targets`): ``L, B, T`` [length], ``Cb, Cwp`` [-], ``LCB, LCF`` [length]
        (``Cm``, a value the parametric form chose, is not a target and has no residual)."""
        achieved = {
            "L": self.L,
            "B": float(np.max(self.beams)),
            "T": float(np.max(self.drafts)),
            "LCB": self.lcb,
            "LCF": self.lcf,
        }
        b, t = achieved["B"], achieved["T"]
        achieved["Cb"] = self.volume / (self.L * b * t)
        achieved["Cwp"] = self.waterplane_area / (self.L * b)
        return {k: achieved[k] - v for k, v in self.targets if k in achieved}

    def as_dict(self) -> dict[str, Any]:
        """Every field by name (tuples as lists), for tables and configs."""
        out: dict[str, Any] = {}
        for f in fields(self):
            v = getattr(self, f.name)
            out[f.name] = (
                [list(p) for p in v]
                if f.name == "targets"
                else (list(v) if isinstance(v, tuple) else v)
            )
        return out

    # -- forms ------------------------------------------------------------------------------

    @classmethod
    def box(cls, L: float, B: float, T: float, *, n: int = 21, **kw: Any) -> Hull:
        """A box barge: ``n`` equally spaced stations of beam ``B``, draft ``T``, ``sigma = 1``
        (a rectangle is the Lewis form with ``a1, a3`` of its B/T; its corners are rounded:
        the hydrostatics use the true rectangle area, the hydrodynamics the Lewis form)."""
        n = _check_n(n)
        x = np.linspace(0.0, L, n)
        targets = (("L", L), ("B", B), ("T", T), ("Cb", 1.0), ("Cwp", 1.0))
        return cls(x=x, beam=np.full(n, B), draft=np.full(n, T), sigma=np.ones(n), L=L,
                   form="box", targets=targets, **kw)  # fmt: skip

    @classmethod
    def wigley(cls, L: float, B: float, T: float, *, n: int = 41, **kw: Any) -> Hull:
        """The Wigley hull, ``y = (B/2) (1 - (2 x'/L)^2) (1 - (z/T)^2)``: waterline beam
        ``B (1 - (2 x'/L)^2)``, constant draft, ``sigma = 2/3`` (parabolic sections), ``Cb = 4/9``,
        ``Cwp = 2/3``, waterplane moment of inertia about midship ``B L^3 / 30``."""
        n = _check_n(n)
        x = np.linspace(0.0, L, n)
        xi = 2.0 * x / L - 1.0
        beam = np.clip(B * (1.0 - xi**2), 0.0, None)
        beam[[0, -1]] = 0.0
        targets = (("L", L), ("B", B), ("T", T), ("Cb", 4.0 / 9.0), ("Cwp", 2.0 / 3.0),
                   ("LCB", 0.5 * L), ("LCF", 0.5 * L))  # fmt: skip
        return cls(x=x, beam=beam, draft=np.full(n, T), sigma=np.full(n, 2.0 / 3.0), L=L,
                   form="wigley", targets=targets, **kw)  # fmt: skip

    @classmethod
    def parametric(
        cls,
        L: float,
        B: float,
        T: float,
        Cb: float,
        Cwp: float,
        LCB: float,
        *,
        LCF: float | None = None,
        n: int = 41,
        **kw: Any,
    ) -> Hull:
        """A hull meeting given main dimensions, block and waterplane coefficients and LCB.

        The family: with ``xi = 2 x / L - 1`` (-1 at the stern, +1 at the bow) and constant
        draft ``T``, the waterline beam is ``B1 = B (1 - |xi|^p)``, the exponent taking one
        value aft (``xi < 0``) and another forward, and the sections' area coefficient varies
        linearly along the hull, ``sigma = s0 (1 + alpha xi)``. With ``r = p / (p + 1)`` the
        mean of ``1 - |xi|^p`` is ``(r_aft + r_fwd) / 2`` and its centroid
        ``[(1-r_aft)/(2-r_aft) - (1-r_fwd)/(2-r_fwd)] / (r_aft + r_fwd)``: the exponents are
        solved (``brentq``) for ``Cwp`` and ``LCF`` (``LCF=None``: one exponent fore and aft,
        the LCF at midship), kept within ``[0.5, 200]``. ``Cb`` and ``LCB`` are then linear in
        ``s0`` and ``s0 alpha``, solved in closed form from the waterline's moments (by the
        same quadrature over the stations as every hull integral, so they are met to
        rounding). The end stations have no beam (empty).

        Residuals (:meth:`residuals`): ``L, B, T, Cb, LCB`` to rounding; ``Cwp`` and ``LCF``
        to Simpson's rule on ``|xi|^p`` (about 1e-6 relative at ``n = 41`` for Table 1,
        falling as stations are added; up to 1e-3 for very full waterlines, ``p > 20``).
        Not controlled: the midship coefficient ``s0`` (reported as ``Cm`` with the targets),
        the section shapes (Lewis forms of the resulting ``B1/T, sigma``), and, with
        ``LCF=None``, the LCF. Every section must be a Lewis form: roughly
        ``0.62 <~ Cb / Cwp <~ 1.15``.

        Parameters
        ----------
        L, B, T : length, maximum waterline beam, draft [length]
        Cb : block coefficient ``nabla / (L B T)`` [-]
        Cwp : waterplane coefficient ``A_wp / (L B)`` [-]
        LCB : centre of buoyancy from the stern [length]
        LCF : centre of the waterplane from the stern [length], optional
        n : number of equally spaced stations, >= 3 (odd is best for Simpson's rule)

        Raises
        ------
        ParameterError
            naming ``Cb``, ``Cwp``, ``LCB`` or ``LCF`` when the family cannot meet it (its
            sections would not be Lewis forms, or a coefficient is out of range), or any
            :class:`Hull` field.
        """
        n = _check_n(n)
        for key, value in (("L", L), ("B", B), ("T", T)):
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ParameterError(key, value, "must be a finite number > 0")
        p_aft, p_fwd = _exponents("Cwp", Cwp, "LCF", 0.5 * L if LCF is None else LCF, L)
        if not (isinstance(Cb, int | float) and math.isfinite(Cb) and 0 < Cb < 1):
            raise ParameterError("Cb", Cb, "the block coefficient must lie in (0, 1)")
        if not (isinstance(LCB, int | float) and math.isfinite(LCB) and 0 < LCB < L):
            raise ParameterError("LCB", LCB, f"must lie on the hull, 0 < LCB < L = {L}")
        x = np.linspace(0.0, L, n)
        xi = 2.0 * x / L - 1.0
        p = np.where(xi < 0, p_aft, p_fwd)
        wl = np.clip(1.0 - np.abs(xi) ** p, 0.0, None)
        wl[[0, -1]] = 0.0
        # Moments of the waterline by the hull's own quadrature: Cb L = s0 (M0 + alpha M1),
        # LCB: (M1 + alpha M2) / (M0 + alpha M1) = xi_B.
        m0, m1, m2 = (float(_quad(wl * xi**k, x)) for k in (0, 1, 2))
        xi_b = 2.0 * LCB / L - 1.0
        alpha = (xi_b * m0 - m1) / (m2 - xi_b * m1)
        s0 = Cb * L / (m0 + alpha * m1)
        sigma = s0 * (1.0 + alpha * xi)
        if np.min(sigma) <= 0:
            raise ParameterError(
                "LCB", LCB, f"with Cb={Cb}, Cwp={Cwp} the family cannot put the LCB there"
            )
        beam = B * wl
        targets = [("L", L), ("B", B), ("T", T), ("Cb", Cb), ("Cwp", Cwp), ("LCB", LCB)]
        if LCF is not None:
            targets.append(("LCF", LCF))
        targets.append(("Cm", s0))
        try:
            return cls(x=x, beam=beam, draft=np.full(n, float(T)), sigma=sigma, L=L,
                       form=kw.pop("form", "parametric"), targets=tuple(targets), **kw)  # fmt: skip
        except ParameterError as err:
            if err.key != "sigma":
                raise
            raise ParameterError(
                "Cb",
                Cb,
                f"with Cwp={Cwp}, LCB={LCB}, LCF={LCF} the family's sections are not Lewis "
                f"forms: {err}",
            ) from None

    @classmethod
    def table1(cls, *, n: int = 41, **kw: Any) -> Hull:
        """The paper's Table 1 hull (US units): 19.2 ft x 2.592 ft x 1.114 ft, ``Cb = 0.8``,
        sea water ``rho_w g0 = 64 lbf/ft^3``, in the :meth:`parametric` family.

        Reading of Table 1 (it states "LCG 0.48 ft, LCB 0.48 ft" without origin or direction):
        G is at midship (``Lg = 9.6 ft`` of eq. 23) and above the centre of buoyancy, so
        ``LCB = 9.6 ft`` from the stern; the 0.48 ft is the distance of the waterplane centroid
        aft of G, which is what eq. (22) shows (``g / c = -0.480 ft``). Table 1 gives no
        waterplane, so ``Cwp = c / (rho_w g0 L B) = 0.8128`` and ``LCF = 9.6 - 0.480 ft`` are
        taken from eq. (22)'s ``c`` and ``g``: the strip theory's ``c, g, G`` then agree with
        eq. (22) by construction, and ``a, b, d, e, A, B, C, D, E`` are its predictions.
        ``k_yy = 0.25 L = 4.8 ft`` (not given by the paper; a common estimate for ships).
        The displacement this gives, ``64 Cb L B T = 2838.5 lbf``, is 0.03 % above Table 1's
        2837.76 lb (Table 1's own rounding).
        """
        c22, g22 = 2588.5, -1242.5  # eq. (22) [lbf/ft], [lbf/rad]
        L, B, T = 19.2, 2.592, 1.114
        rho_g = 64.0
        args: dict[str, Any] = {"Lg": 9.6, "k_yy": 0.25 * L, "units": "US",
                                "rho_w": rho_g / 32.2, "g0": 32.2, "form": "table1"}  # fmt: skip
        args.update(kw)
        return cls.parametric(L, B, T, 0.8, c22 / (rho_g * L * B), 9.6,
                              LCF=9.6 + g22 / c22, n=n, **args)  # fmt: skip


def _check_n(n: int) -> int:
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or not 3 <= n <= 100_001:
        raise ParameterError("n", n, "the number of stations must be an integer in [3, 100001]")
    return int(n)


_R_MIN, _R_MAX = 0.5 / 1.5, 200.0 / 201.0  # r = p / (p + 1) for exponents in [0.5, 200]


def _centroid(r_aft: float, r_fwd: float) -> float:
    """Centroid in ``xi`` of ``1 - |xi|^p`` with ``r = p / (p + 1)`` aft and forward."""
    return ((1 - r_aft) / (2 - r_aft) - (1 - r_fwd) / (2 - r_fwd)) / (r_aft + r_fwd)


def _exponents(
    mean_key: str, mean: float, pos_key: str, pos: float, L: float
) -> tuple[float, float]:
    """Exponents ``(p_aft, p_fwd)`` of ``1 - |xi|^p`` with the given mean and centroid."""
    if not (isinstance(mean, int | float) and math.isfinite(mean) and _R_MIN <= mean <= _R_MAX):
        raise ParameterError(
            mean_key, mean,
            f"the parametric family meets only {_R_MIN:.4f} <= {mean_key} <= {_R_MAX:.4f}",
        )  # fmt: skip
    if not (isinstance(pos, int | float) and math.isfinite(pos) and 0 < pos < L):
        raise ParameterError(pos_key, pos, f"must lie on the hull, 0 < {pos_key} < L = {L}")
    target = 2.0 * pos / L - 1.0
    lo = max(_R_MIN, 2 * mean - _R_MAX)
    hi = min(_R_MAX, 2 * mean - _R_MIN)
    c_lo, c_hi = _centroid(2 * mean - lo, lo), _centroid(2 * mean - hi, hi)
    if abs(target - _centroid(mean, mean)) < 1e-15:
        r_fwd = mean
    elif not c_lo <= target <= c_hi:
        reach = (0.5 * L * (1 + c_lo), 0.5 * L * (1 + c_hi))
        raise ParameterError(
            pos_key, pos,
            f"with {mean_key}={mean} the parametric family reaches only "
            f"{reach[0]:.6g} <= {pos_key} <= {reach[1]:.6g}",
        )  # fmt: skip
    else:
        r_fwd = optimize.brentq(
            lambda r: _centroid(2 * mean - r, r) - target, lo, hi, xtol=1e-15, rtol=1e-15
        )
    r_aft = 2 * mean - r_fwd
    return r_aft / (1 - r_aft), r_fwd / (1 - r_fwd)


# --------------------------------------------------------------------------------------------
# Eq. (3)
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class StripCoefficients(HullCoefficients):
    """The twelve coefficients of a hull by strip theory (eq. 3), and how they were obtained.

    Attributes
    ----------
    ship, frequency, omega_heave, omega_pitch, iterations_heave, iterations_pitch, iterations,
    Lg, Lg_from_lcb, displacement, volume, k_yy : as :class:`HullCoefficients`
    x_prime : stations from G, positive towards the bow [length]
    B1 : waterline beams [length]
    m_prime_heave, N_prime_heave : ``m'`` [mass/length], ``N'`` [force*time/length^2] per
        station at ``omega_heave``
    m_prime_pitch, N_prime_pitch : the same at ``omega_pitch``
    """

    method: ClassVar[str] = "strip"

    x_prime: NDArray[np.float64]
    B1: NDArray[np.float64]
    m_prime_heave: NDArray[np.float64]
    N_prime_heave: NDArray[np.float64]
    m_prime_pitch: NDArray[np.float64]
    N_prime_pitch: NDArray[np.float64]


def _sections(hull: Hull, omega: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``m', N'`` of every station at each ``omega`` (leading axes of ``omega``)."""
    om = np.asarray(omega, dtype=float)[..., None]
    return section_coefficients(
        hull.beams, hull.drafts, hull.sigmas, om, hull.rho_w, hull.g0,  # type: ignore[arg-type]
        stations=[f"{i} (x={v:g})" for i, v in enumerate(hull.x)],
    )  # fmt: skip


def _stiffness(hull: Hull) -> tuple[float, float, float]:
    """``c, g (= G), C`` of eq. (3) [force/length, force, force*length]."""
    xp, x = hull.x_prime, hull.stations
    rg = hull.rho_w * hull.g0  # type: ignore[operator]
    c = rg * float(_quad(hull.beams, x))
    g = rg * float(_quad(hull.beams * xp, x))
    C = rg * float(_quad(hull.beams * xp**2, x))
    if hull.KG is not None:
        C += rg * hull.volume * (hull.kb - hull.KG)
    return c, g, C


def _heave_row(hull: Hull, m: NDArray[np.float64], n: NDArray[np.float64]) -> tuple[Any, ...]:
    xp, x = hull.x_prime, hull.stations
    mass = hull.rho_w * hull.volume  # type: ignore[operator]
    return (_quad(m, x) + mass, _quad(n, x), _quad(m * xp, x), _quad(n * xp, x))


def _pitch_row(hull: Hull, m: NDArray[np.float64], n: NDArray[np.float64]) -> tuple[Any, ...]:
    xp, x = hull.x_prime, hull.stations
    inertia = hull.k_yy**2 * hull.rho_w * hull.volume  # type: ignore[operator]
    return (_quad(m * xp**2, x) + inertia, _quad(n * xp**2, x), _quad(m * xp, x),
            _quad(n * xp, x))  # fmt: skip


def added_mass_damping(hull: Hull, omegas: ArrayLike) -> HullHydrodynamics:
    """The hull's ``a, b, d, e, A, B, D, E`` of eq. (3) at each frequency of a grid.

    Parameters
    ----------
    hull : the hull
    omegas : frequencies [rad/s], each > 0 (``np.inf`` allowed: the high-frequency limit)

    Returns
    -------
    HullHydrodynamics
        arrays of the shape of ``omegas`` (units in :class:`HullHydrodynamics`).
    """
    om = np.asarray(omegas, dtype=float)
    m, n = _sections(hull, om)
    a, b, d, e = (np.asarray(v) for v in _heave_row(hull, m, n))
    A, B, D, E = (np.asarray(v) for v in _pitch_row(hull, m, n))
    return HullHydrodynamics(omega=om, a=a, b=b, d=d, e=e, A=A, B=B, D=D, E=E, hull=hull)


def _natural(
    row: str, stiffness: float, inertia: Any, hull: Hull, max_iter: int = 100
) -> tuple[float, int]:
    """Fixed point ``w^2 = k / I(w)`` from ``w_0 = sqrt(k / I(inf))``; returns ``(w, n_iter)``."""
    if not stiffness > 0:
        raise ParameterError(
            "C" if row == "pitch" else "c", stiffness,
            f"the {row} stiffness must be > 0 for a natural frequency (use a given frequency)",
        )  # fmt: skip
    w = math.sqrt(stiffness / inertia(math.inf))
    history = [w]
    for it in range(1, max_iter + 1):
        w_new = math.sqrt(stiffness / inertia(w))
        history.append(w_new)
        if abs(w_new - w) <= 1e-12 * w_new:
            return w_new, it
        w = w_new
    raise StripError(
        f"the {row} natural frequency did not converge in {max_iter} iterations "
        f"(last iterates {history[-3:]} rad/s)"
    )


def strip_coefficients(hull: Hull, frequency: float | str = "natural") -> StripCoefficients:
    """The twelve coefficients of eqs. (1)-(2) from the hull by strip theory (eq. 3).

    ``c = rho_w g0 int B1 dx'``, ``g = G = rho_w g0 int B1 x' dx'``,
    ``C = rho_w g0 int B1 x'^2 dx'`` (+ ``rho_w g0 nabla (KB - KG)`` when ``hull.KG`` is given);
    ``a = int m' dx' + rho_w nabla``, ``b = int N' dx'``, ``d = int m' x' dx'``,
    ``e = int N' x' dx'`` at the heave row's frequency; ``A = int m' x'^2 dx' + k_yy^2 rho_w
    nabla``, ``B = int N' x'^2 dx'``, ``D = int m' x' dx'``, ``E = int N' x' dx'`` at the pitch
    row's. ``x'`` from G positive towards the bow (signs: module docstring).

    Parameters
    ----------
    hull : the hull
    frequency : ``"natural"`` (default): each row at its own natural frequency, fixed points
        ``w_z^2 = c / a(w_z)`` and ``w_t^2 = C / A(w_t)`` iterated from the high-frequency
        values to a relative change below 1e-12; a number ``omega > 0`` [rad/s] for both rows;
        or ``"inf"`` / ``math.inf``: the high-frequency limit (``b = e = B = E = 0``)

    Returns
    -------
    StripCoefficients
        ``.ship`` (a :class:`ShipParameters`) and the frequencies, iterations, ``Lg``,
        displacement and the sectional values used.

    Raises
    ------
    ParameterError
        ``frequency`` not one of the above; the resulting coefficients are not a valid ship
        (e.g. a mass matrix that is not positive definite).
    StripError
        the fixed point did not converge within 100 iterations.
    """
    rule = frequency_rule(frequency)
    c, g, C = _stiffness(hull)
    it_z = it_t = 0
    if rule == "natural":

        def heave_inertia(w: float) -> float:
            m, n = _sections(hull, w)
            return float(_heave_row(hull, m, n)[0])

        def pitch_inertia(w: float) -> float:
            m, n = _sections(hull, w)
            return float(_pitch_row(hull, m, n)[0])

        w_z, it_z = _natural("heave", c, heave_inertia, hull)
        w_t, it_t = _natural("pitch", C, pitch_inertia, hull)
    elif rule == "inf":
        w_z = w_t = math.inf
    else:
        w_z = w_t = float(frequency)
    m_z, n_z = _sections(hull, w_z)
    m_t, n_t = _sections(hull, w_t)
    a, b, d, e = (float(v) for v in _heave_row(hull, m_z, n_z))
    A, B, D, E = (float(v) for v in _pitch_row(hull, m_t, n_t))
    ship = ShipParameters(
        a=a, b=b, c=c, d=d, e=e, g=g, A=A, B=B, C=C, D=D, E=E, G=g,
        L=hull.L, Lg=hull.lg, g0=float(hull.g0),  # type: ignore[arg-type]
        displacement=hull.displacement, units=hull.units,
    )  # fmt: skip
    return StripCoefficients(
        ship=ship, frequency=rule, omega_heave=w_z, omega_pitch=w_t,
        iterations_heave=it_z, iterations_pitch=it_t, iterations=max(it_z, it_t),
        Lg=hull.lg, Lg_from_lcb=hull.lg_from_lcb, displacement=hull.displacement,
        volume=hull.volume, k_yy=float(hull.k_yy),  # type: ignore[arg-type]
        x_prime=hull.x_prime, B1=hull.beams,
        m_prime_heave=m_z, N_prime_heave=n_z, m_prime_pitch=m_t, N_prime_pitch=n_t,
    )  # fmt: skip
