"""Sections of the strip theory (eq. 3): Lewis forms and their 2-D heave added mass and damping.

Oracles:

- the Lewis map's own definition of B, T and sigma, evaluated on the mapped contour by exact
  quadrature (the contour is a trigonometric polynomial in the mapping angle);
- the exact high-frequency limit of a semicircle, ``rho pi R^2 / 2`` (Ursell 1949: at infinite
  frequency the free surface is a rigid "phi = 0" wall, and the half-immersed circle's heave
  added mass is half that of a circle in infinite fluid);
- a second, independent solution of the same boundary-value problem at finite frequency: a
  source-panel method (Frank's close-fit method, Frank 1967, "Oscillation of cylinders in or
  below the free surface of deep fluids", NSRDC report 2375) with the deep-water free-surface
  Green function (Wehausen and Laitone 1960, "Surface waves", eq. 13.31 in 2-D form) written
  here from scratch, with no code shared with ``shipmodel.strip``; constant-strength straight
  panels, its discretisation error falls as 1/N and is removed by Richardson extrapolation;
- the energy balance between the damping (pressure on the hull) and the radiated waves (far
  field), ``N' = rho g0^2 Abar^2 / omega^3``;
- the limits ``m'(omega) -> m'(inf)``, ``N'(omega) -> 0`` as ``omega`` grows.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import special

from shipmodel import ParameterError, lewis_coefficients, lewis_contour, section_coefficients
from shipmodel.hydro import strip as strip_module  # the implementation (shipmodel.strip re-exports)
from tests.oracle import generate_sections

RHO, G0 = 1025.0, 9.81

# (B/T, sigma) pairs across the Lewis range: wide and narrow, full and fine, near the edges.
LEWIS_FORMS = [
    (2.0, np.pi / 4),  # the semicircle
    (2.5, 0.9),
    (0.8, 0.75),
    (3.5, 0.6),
    (1.16, 0.999),
    (6.0, 0.95),
    (0.3, 0.7),
    (1.0, 0.5),
    (4.0, 1.1),
]


# ------------------------------------------------------------------------------------------
# Lewis mapping
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("bt", "sigma"), LEWIS_FORMS)
def test_the_mapped_contour_reproduces_beam_draft_and_area_coefficient(bt, sigma):
    # Oracle: B is twice the half-breadth at the waterline (theta = pi/2), T the depth at the
    # keel (theta = 0), S = int y dz over the immersed half contour (closed by the waterline,
    # where dz = 0) by Gauss-Legendre, exact for this trigonometric polynomial. Tolerance 1e-10:
    # rounding of the closed-form a1, a3 (a square root and a few divisions).
    beam, draft = 2.7 * bt, 2.7
    y_wl, _ = lewis_contour(beam, draft, sigma, np.pi / 2)
    _, z_keel = lewis_contour(beam, draft, sigma, 0.0)
    nodes, weights = np.polynomial.legendre.leggauss(40)
    theta = 0.5 * np.pi * nodes
    y, _ = lewis_contour(beam, draft, sigma, theta)
    a1, a3 = lewis_coefficients(beam, draft, sigma)
    ms = 0.5 * beam / (1 + a1 + a3)
    # z(theta) = Ms ((1 - a1) cos t + a3 cos 3t), so dz/dtheta = -Ms ((1 - a1) sin t + 3 a3 sin 3t)
    dz = -ms * ((1 - a1) * np.sin(theta) + 3 * a3 * np.sin(3 * theta))
    area = abs(np.sum(0.5 * np.pi * weights * y * dz))
    assert_allclose(2 * y_wl, beam, rtol=1e-10)
    assert_allclose(z_keel, draft, rtol=1e-10)
    assert_allclose(area / (beam * draft), sigma, rtol=1e-10)
    # The contour is the same as the closed form of the area (a second check on a1, a3).
    assert_allclose(0.5 * np.pi * ms**2 * (1 - a1**2 - 3 * a3**2), area, rtol=1e-10)


@pytest.mark.parametrize(("bt", "sigma"), LEWIS_FORMS)
def test_an_accepted_lewis_form_is_a_simple_contour_below_the_waterline(bt, sigma):
    # Oracle: geometry. The half contour from the keel to the waterline must not cross itself
    # and must stay at or below the waterline (z >= 0) and on its side (y >= 0).
    theta = np.linspace(0.0, np.pi / 2, 801)
    y, z = lewis_contour(bt, 1.0, sigma, theta)
    assert np.all(y >= -1e-12) and np.all(z >= -1e-12)
    seg = np.stack([y, z], axis=-1)
    p, r = seg[:-1], np.diff(seg, axis=0)
    # every segment i against every later segment j but its neighbour (arrays (i, j)): they
    # cross where p_i + t r_i = p_j + u r_j with 0 < t, u < 1
    pi_, ri, pj, rj = p[:, None], r[:, None], p[None, :], r[None, :]
    denom = ri[..., 0] * rj[..., 1] - ri[..., 1] * rj[..., 0]
    d = pj - pi_
    pairs = np.triu(np.ones(denom.shape, bool), k=2) & (np.abs(denom) >= 1e-15)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (d[..., 0] * rj[..., 1] - d[..., 1] * rj[..., 0]) / denom
        u = (d[..., 0] * ri[..., 1] - d[..., 1] * ri[..., 0]) / denom
    cross = pairs & (0 < t) & (t < 1) & (0 < u) & (u < 1)
    assert not cross.any(), f"segments cross: {np.argwhere(cross)[:3].tolist()}"


def _lewis_bounds(h0):
    """The range of sigma that Lewis forms cover at H0 = B / (2T), as published (Journee and
    Massie, "Offshore Hydromechanics", 2001, sec. 6.3.2; from the conditions that the map be
    conformal outside the unit circle): lower ``3 pi/32 (2 - H0)`` for ``H0 < 1`` and
    ``3 pi/32 (2 - 1/H0)`` for ``H0 >= 1``, upper ``pi/32 (10 + H0 + 1/H0)``."""
    lower = 3 * np.pi / 32 * (2 - h0) if h0 < 1 else 3 * np.pi / 32 * (2 - 1 / h0)
    return lower, np.pi / 32 * (10 + h0 + 1 / h0)


@pytest.mark.parametrize("h0", [0.1, 0.3, 0.6, 0.9, 1.0, 1.5, 3.0, 6.0])
def test_the_accepted_range_is_the_published_range_of_lewis_forms(h0):
    # Oracle: the published bounds above; 0.1 % inside is accepted, 0.1 % outside rejected.
    lower, upper = _lewis_bounds(h0)
    for sigma in (lower * 1.001, upper * 0.999):
        lewis_coefficients(2 * h0, 1.0, sigma)
    for sigma in (lower * 0.999, upper * 1.001):
        with pytest.raises(ParameterError):
            lewis_coefficients(2 * h0, 1.0, sigma)


@pytest.mark.parametrize(
    ("bt", "sigma"),
    [(2.0, 0.25), (2.0, 1.25), (0.5, 0.2), (10.0, 0.4), (2.0, -0.1), (1.0, 0.0)],
)
def test_a_section_outside_the_lewis_range_names_the_station_and_its_shape(bt, sigma):
    # Each pair lies outside the published range (_lewis_bounds) or has no area.
    with pytest.raises(ParameterError) as err:
        lewis_coefficients([2.0, bt], [1.0, 1.0], [np.pi / 4, sigma], stations=["aft", "fwd"])
    assert err.value.key == "sigma"
    msg = str(err.value)
    assert "station fwd" in msg and f"{bt:.6g}" in msg and "\n" not in msg


def test_negative_draft_is_named():
    with pytest.raises(ParameterError) as err:
        lewis_coefficients(2.0, -1.0, 0.8)
    assert err.value.key == "draft"


# ------------------------------------------------------------------------------------------
# Semicircle: exact limit and a second route
# ------------------------------------------------------------------------------------------


def test_semicircle_high_frequency_limit_is_half_the_circle_added_mass():
    # Oracle: rho pi R^2 / 2 exactly (module docstring). 1e-12: the closed form has no
    # approximation; a1 = a3 = 0 exactly for H0 = 1 and sigma = pi/4.
    for radius in (0.37, 1.0, 12.5):
        m, n = section_coefficients(2 * radius, radius, np.pi / 4, np.inf, RHO, G0)
        assert_allclose(m, RHO * np.pi * radius**2 / 2, rtol=1e-12)
        assert n == 0.0


def _log_panel(p, a, t, ell):
    """int_0^ell log|p - a - s t| ds and the p-derivative of int log(p - q) ds."""
    big_a = (p - a) * np.conj(t)
    big_b = big_a - ell
    val = np.real(big_a * np.log(big_a) - big_a) - np.real(big_b * np.log(big_b) - big_b)
    return val, np.conj(t) * (np.log(big_a) - np.log(big_b))


def _panel_heave(nodes, k, n_gauss=8):
    """Source-panel solution of the heave radiation problem (the second route).

    ``nodes``: the contour as ``y + i x`` (y down), from one waterline to the other.
    Green function of a unit source at q, time factor exp(-j omega t), outgoing waves,
    ``G = log r1 - log r2 - 2 PV int_0^inf e^{-k'(y+eta)} cos k'(x-xi) / (k' - K) dk'
    - 2 pi j e^{-K(y+eta)} cos K(x-xi)``. With ``Z = (y + eta) + i (x - xi)`` the PV integral is
    ``Re[e^{-KZ} (E1(-KZ) - i pi sgn(x - xi))]``; its log singularity at the image point is
    split off analytically. Returns ``int Phi n_y ds`` for unit downward heave velocity.
    """
    a, b = nodes[:-1], nodes[1:]
    ell = np.abs(b - a)
    t = (b - a) / ell
    n = 1j * t
    if np.real(n[len(n) // 2]) < 0:  # the normal out of the body, into the fluid
        n = -n
    n_y = np.real(n)
    p = (0.5 * (a + b) + 1e-10 * ell * n)[:, None]  # collocation on the fluid side
    v1, d1 = _log_panel(p, a, t, ell)
    v2, d2 = _log_panel(p, -np.conj(a), -np.conj(t), ell)  # image above the free surface
    gx, gw = np.polynomial.legendre.leggauss(n_gauss)
    q = a[None, :, None] + (0.5 * (gx + 1) * ell[:, None] * t[:, None])[None]
    wq = (0.5 * gw * ell[:, None])[None]
    z = p[..., None] + np.conj(q)
    w = np.exp(-k * z) * (special.exp1(-k * z) - 1j * np.pi * np.sign(np.imag(z)))
    rest = -2 * np.real(w) - 2 * np.log(np.abs(z))  # smooth remainder (log r2 taken out)
    nn = n[:, None, None]
    wave = np.exp(-k * z)
    g_val = v1 + v2 + np.sum(wq * rest, -1) - 2j * np.pi * np.sum(wq * np.real(wave), -1)
    g_dn = (
        np.real(d1 * n[:, None])
        + np.real(d2 * n[:, None])
        + np.sum(wq * np.real(2 * k * w * nn), -1)
        - 2j * np.pi * np.sum(wq * np.real(-k * wave * nn), -1)
    )
    source = np.linalg.solve(g_dn, n_y.astype(complex))
    return np.sum((g_val @ source) * n_y * ell)


def _panel_coefficients(beam, draft, sigma, omega, rho, g0, n_panels=(128, 256)):
    """m' and N' by the panel method, Richardson-extrapolated in 1/N."""
    k = omega**2 / g0
    out = []
    for n in n_panels:
        theta = np.linspace(-np.pi / 2, np.pi / 2, n + 1)
        y, z = lewis_contour(beam, draft, sigma, theta)
        integral = _panel_heave(z + 1j * y, k)
        out.append(np.array([-rho * np.real(integral), -omega * rho * np.imag(integral)]))
    return 2 * out[1] - out[0]


SEMICIRCLE_KR = (0.1, 0.5, 1.0, 1.5)
LEWIS_PANEL_FORMS = ((2.5, 0.9), (0.8, 0.75), (3.5, 0.6))
LEWIS_KB = (0.3, 1.0)


def _semicircle(kr: float) -> tuple[float, float, float, float]:
    radius = 1.3
    return 2 * radius, radius, np.pi / 4, float(np.sqrt(kr * G0 / radius))


def _lewis(bt: float, sigma: float, kb: float) -> tuple[float, float, float, float]:
    draft = 0.8
    beam = bt * draft
    return beam, draft, sigma, float(np.sqrt(kb / (beam / 2) * G0))


def panel_cases() -> dict[str, tuple[float, float, float, float]]:
    """The sections the panel method solves: name -> (beam, draft, sigma, omega)."""
    out = {f"semicircle/{kr:g}": _semicircle(kr) for kr in SEMICIRCLE_KR}
    for bt, sigma in LEWIS_PANEL_FORMS:
        for kb in LEWIS_KB:
            out[f"lewis/{bt:g}-{sigma:g}-{kb:g}"] = _lewis(bt, sigma, kb)
    return out


@pytest.mark.parametrize("kr", SEMICIRCLE_KR)
def test_semicircle_at_finite_frequency_agrees_with_a_panel_method(kr):
    # Oracle: the panel method above (stored: python -m tests.oracle.generate_sections).
    # Tolerance 1e-3: the panel method's extrapolated error, measured as at most 2.5e-4
    # between the (128, 256) and (256, 512) extrapolations over these frequencies (the
    # multipole series is converged to about 1e-7 here).
    inputs = _semicircle(kr)
    m, n = section_coefficients(*inputs, RHO, G0)
    m_ref, n_ref = generate_sections.stored(f"semicircle/{kr:g}", inputs)
    assert_allclose([m, n], [m_ref, n_ref], rtol=1e-3)


@pytest.mark.parametrize(("bt", "sigma"), LEWIS_PANEL_FORMS)
@pytest.mark.parametrize("kb", LEWIS_KB)
def test_lewis_forms_at_finite_frequency_agree_with_a_panel_method(bt, sigma, kb):
    # Oracle and tolerance as for the semicircle (measured differences at most 2.6e-4).
    inputs = _lewis(bt, sigma, kb)
    m, n = section_coefficients(*inputs, RHO, G0)
    m_ref, n_ref = generate_sections.stored(f"lewis/{bt:g}-{sigma:g}-{kb:g}", inputs)
    assert_allclose([m, n], [m_ref, n_ref], rtol=1e-3)


@pytest.mark.slow
def test_the_stored_panel_solutions_are_what_the_panel_method_gives():
    """The panel method rerun on one stored case (a Lewis form at kB/2 = 1): the stored
    coefficients within 1e-9 (the same code: bit for bit on one machine; 1e-9 leaves room for
    another LAPACK's rounding in the dense panel solve, far below the 1e-3 compared with)."""
    name, inputs = "lewis/2.5-0.9-1", _lewis(2.5, 0.9, 1.0)
    got = _panel_coefficients(*inputs, RHO, G0)
    assert_allclose(got, generate_sections.stored(name, inputs), rtol=1e-9)


def test_semicircle_values_on_the_scale_of_published_curves():
    # Orders of magnitude from the published curves (Vugts 1968, "The hydrodynamic
    # coefficients for swaying, heaving and rolling cylinders in a free surface", fig. for the
    # circle; reproduced in Journee and Massie, fig. 6.x): the heave added-mass coefficient
    # m' / (rho pi R^2 / 2) falls to a minimum of about 0.6 near K R = 1 and exceeds 1 at low
    # frequency. Coarse bounds (read off a figure, not a table); the tight checks are above.
    radius = 1.0
    kr = np.array([0.05, 0.5, 1.0, 2.0])
    m, _ = section_coefficients(2 * radius, radius, np.pi / 4, np.sqrt(kr * G0), RHO, G0)
    coef = m / (RHO * np.pi * radius**2 / 2)
    assert coef[0] > 1.5 and 0.55 < coef[2] < 0.65 and coef[1] > coef[2] < coef[3] < 1.0


# ------------------------------------------------------------------------------------------
# Energy balance, limits, convergence
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("bt", "sigma"), LEWIS_FORMS)
def test_damping_equals_the_energy_carried_away_by_the_radiated_waves(bt, sigma):
    # Oracle: N' = rho g0^2 Abar^2 / omega^3 (the damper's mean power equals the wave energy
    # flux rho g0^2 A^2 / (4 omega) on both sides). Abar comes from the source strength (far
    # field), N' from the pressure integral on the hull: they agree only if the boundary
    # condition is met. Tolerance 1e-4: the measured residual of the truncated multipole
    # series is at most 6e-7 on the semicircle and a few 1e-5 for the sharper forms here.
    draft = 1.1
    beam = bt * draft
    omega = np.sqrt(np.array([0.05, 0.3, 1.0, 3.0]) * G0 / (beam / 2))
    m, n, amp = section_coefficients(beam, draft, sigma, omega, RHO, G0, return_amplitude=True)
    assert np.all(n > 0) and np.all(amp > 0)
    assert_allclose(n, RHO * G0**2 * amp**2 / omega**3, rtol=1e-4)


@pytest.mark.parametrize(("bt", "sigma"), LEWIS_FORMS)
def test_high_frequencies_tend_to_the_closed_form_limit(bt, sigma):
    # Oracle: the closed-form limit at omega = inf. The approach is slow (Ursell: the added
    # mass tends to its limit like 1/(K B) with a log), so the test checks a monotone approach
    # of the relative gap and N' -> 0 rather than a fixed tolerance.
    draft = 1.0
    beam = bt * draft
    m_inf, _ = section_coefficients(beam, draft, sigma, np.inf, RHO, G0)
    kb = np.array([10.0, 40.0, 160.0])
    omega = np.sqrt(kb * G0 / (beam / 2))
    m, n = section_coefficients(beam, draft, sigma, omega, RHO, G0)
    gap = np.abs(m / m_inf - 1)
    assert gap[-1] < 0.02 and np.all(np.diff(gap) < 0)
    scale = RHO * omega * beam**2
    assert np.all(np.diff(n / scale) < 0) and n[-1] / scale[-1] < 1e-4


@pytest.mark.slow
def test_the_multipole_series_is_converged(monkeypatch):
    # Oracle: the same method with twice the multipoles and points. The default (64, 160) is
    # within 2e-6 relative of (128, 320) (measured: 7e-8 to 4e-7 on these forms).
    beam, draft, sigma = np.array([2.0, 2.5, 3.5, 0.8]), 1.0, np.array([np.pi / 4, 0.9, 0.6, 0.75])
    omega = np.sqrt(1.0 * G0 / (beam / 2))
    m1, n1 = section_coefficients(beam, draft, sigma, omega, RHO, G0)
    monkeypatch.setattr(strip_module, "N_MULTIPOLES", 128)
    monkeypatch.setattr(strip_module, "N_POINTS", 320)
    m2, n2 = section_coefficients(beam, draft, sigma, omega, RHO, G0)
    assert_allclose(m1, m2, rtol=2e-6)
    assert_allclose(n1, n2, rtol=2e-6)


def test_arrays_broadcast_and_match_one_by_one():
    # Oracle: the scalar calls (vectorisation must not mix sections).
    beam = np.array([[2.0], [3.0]])
    omega = np.array([1.5, 3.0, np.inf])
    m, n = section_coefficients(beam, 1.0, 0.8, omega, RHO, G0)
    assert m.shape == (2, 3)
    for i in range(2):
        for j in range(3):
            mi, ni = section_coefficients(float(beam[i, 0]), 1.0, 0.8, omega[j], RHO, G0)
            assert_allclose([m[i, j], n[i, j]], [mi, ni], rtol=1e-13, atol=0)


def test_a_vertical_plate_has_no_heave_added_mass_or_damping():
    m, n = section_coefficients(0.0, 1.0, 0.7, [2.0, np.inf], RHO, G0)
    assert np.all(m == 0) and np.all(n == 0)


@pytest.mark.parametrize("omega", [0.0, -1.0, np.nan])
def test_zero_or_negative_frequency_is_rejected(omega):
    with pytest.raises(ParameterError) as err:
        section_coefficients(2.0, 1.0, 0.8, omega, RHO, G0)
    assert err.value.key == "omega"
