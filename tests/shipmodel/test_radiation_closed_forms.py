"""The retardation function and the state-space fit against closed forms.

Oracles: a damping curve whose cosine transform is known in closed form
(``w^2 exp(-a w^2)``); a kernel chosen as an exact state-space model (a sum of band-pass
resonators ``v v^T s / (s^2 + 2 zeta w s + w^2)``) whose ``Kr(t)``, ``Ah(w)`` and ``Bh(w)`` are
closed forms; a change of units (the fit's scaled errors are dimensionless).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from shipmodel.radiation import (
    RadiationData,
    Realisation,
    fit_errors,
    fit_state_space,
    radiation_model,
    retardation,
)

# ------------------------------------------------------------------------------------------
# A chosen exact kernel: sum_k v_k v_k^T s / (s^2 + 2 zeta_k w_k s + w_k^2)
# ------------------------------------------------------------------------------------------

#: (w_k [rad/s], zeta_k [-], v_k): heave-like, coupled, and pitch-like modes of a hull with the
#: paper ship's scale (damping ~ 100 lbf s/ft in heave, ~ 3000 lbf s ft in pitch).
MODES = (
    (2.0, 0.6, np.array([12.0, -4.0])),
    (5.0, 0.4, np.array([3.0, 25.0])),
    (9.0, 0.5, np.array([-2.0, 10.0])),
)
MB = np.diag([88.1, 2030.0])  # body mass [slug] and pitch inertia [slug ft^2]
AH_INF = np.array([[105.0, -29.0], [-29.0, 2077.0]])  # [slug, slug ft; slug ft, slug ft^2]


def exact_kernel(t):
    """Closed form ``Kr(t) = sum v v^T e^{-zeta w t} (cos w_d t - zeta w / w_d sin w_d t)``."""
    t = np.asarray(t, float)[:, None, None]
    out = 0.0
    for w, z, v in MODES:
        wd = w * math.sqrt(1 - z * z)
        shape = np.exp(-z * w * t) * (np.cos(wd * t) - z * w / wd * np.sin(wd * t))
        out = out + shape * np.outer(v, v)[None]
    return out


def exact_damping(w):
    """``Bh(w) = sum v v^T 2 zeta w_k w^2 / D``, ``D = (w_k^2 - w^2)^2 + (2 zeta w_k w)^2``."""
    w = np.asarray(w, float)[:, None, None]
    out = 0.0
    for wk, z, v in MODES:
        den = (wk * wk - w * w) ** 2 + (2 * z * wk * w) ** 2
        out = out + 2 * z * wk * w * w / den * np.outer(v, v)[None]
    return out


def exact_added_mass(w):
    """``Ah(w) - Ah_inf = sum v v^T (w_k^2 - w^2) / D``."""
    w = np.asarray(w, float)[:, None, None]
    out = 0.0
    for wk, z, v in MODES:
        den = (wk * wk - w * w) ** 2 + (2 * z * wk * w) ** 2
        out = out + (wk * wk - w * w) / den * np.outer(v, v)[None]
    return AH_INF + out


def exact_realisation():
    """The same kernel as states ``y'' + 2 zeta w y' + w^2 y = v^T q'``, output ``v y'``."""
    a = np.zeros((6, 6))
    b = np.zeros((6, 2))
    c = np.zeros((2, 6))
    for k, (w, z, v) in enumerate(MODES):
        i = 2 * k
        a[i : i + 2, i : i + 2] = [[0.0, 1.0], [-w * w, -2 * z * w]]
        b[i + 1] = v
        c[:, i + 1] = v
    return Realisation(a, b, c)


def exact_data(omega):
    return RadiationData(
        omega=omega,
        Ah=exact_added_mass(omega),
        Bh=exact_damping(omega),
        Ah_inf=AH_INF,
        Mb=MB,
        source="exact",
    )


def test_the_realisation_is_the_closed_form():
    # Oracle: the closed forms above, against Realisation's modal sum and its solve.
    real = exact_realisation()
    t = np.linspace(0.0, 8.0, 57)
    assert_allclose(real.kernel(t), exact_kernel(t), rtol=0, atol=1e-12 * 794.0)
    w = np.geomspace(0.05, 80.0, 41)
    fr = real.frequency_response(w)
    assert_allclose(fr.real, exact_damping(w), rtol=1e-12, atol=1e-12)
    assert_allclose(fr.imag / w[:, None, None] + AH_INF, exact_added_mass(w), rtol=1e-12)


# ------------------------------------------------------------------------------------------
# The retardation function against a closed-form cosine transform
# ------------------------------------------------------------------------------------------

#: Bh_ij(w) = C_ij w^2 exp(-A_ij w^2): (2/pi) int_0^inf w^2 e^{-a w^2} cos(w t) dw =
#: (2/pi) sqrt(pi) / (4 a^1.5) (1 - t^2 / (2a)) exp(-t^2 / (4a)).
GAUSS_C = np.array([[150.0, -60.0], [-60.0, 3000.0]])
GAUSS_A = np.array([[0.10, 0.15], [0.15, 0.08]])


def gauss_damping(w):
    w = np.asarray(w, float)[:, None, None]
    return GAUSS_C * w * w * np.exp(-GAUSS_A * w * w)


def gauss_kernel(t):
    t = np.asarray(t, float)[:, None, None]
    a = GAUSS_A[None]
    shape = math.sqrt(math.pi) / (4 * a**1.5) * (1 - t * t / (2 * a)) * np.exp(-t * t / (4 * a))
    return (2 / math.pi) * GAUSS_C * shape


@pytest.mark.parametrize("grid", ["uniform", "geometric"])
def test_retardation_is_the_closed_form_cosine_transform(grid):
    # Oracle: the closed form above. The damping is tabulated to where it is below 1e-13 of its
    # peak (w = 21 rad/s: e^{-0.08 * 21^2} * 21^2 = 2e-13 against ~1.15e3 at the peak), on 600
    # points; the cubic spline's error O(h^4) is then below 1e-9 of the kernel's peak, and the
    # quadrature of the spline is exact to ~1e-13: 1e-8 relative to max |Kr_ii| holds.
    w = np.linspace(0.035, 21.0, 600) if grid == "uniform" else np.geomspace(0.01, 21.0, 900)
    t = np.linspace(0.0, 12.0, 97)
    kr = retardation(w, gauss_damping(w), t)
    scale = np.max(np.abs(np.diagonal(gauss_kernel(t), axis1=1, axis2=2)), axis=0)
    err = np.abs(kr - gauss_kernel(t)) / np.sqrt(np.outer(scale, scale))[None]
    assert np.max(err) < 1e-8


def test_retardation_converges_as_the_fourth_power_of_the_frequency_step():
    # Oracle: the closed form; the error of a cubic spline interpolant falls as h^4. Between
    # single halvings the ratio wanders (12 to 21 measured), so the order is taken over three
    # halvings, 120 to 960 points (measured 3.95): within [3.5, 4.5].
    t = np.linspace(0.0, 6.0, 31)
    errs = []
    for n in (120, 960):
        w = np.linspace(21.0 / n, 21.0, n)
        errs.append(np.max(np.abs(retardation(w, gauss_damping(w), t) - gauss_kernel(t))))
    assert 3.5 < math.log(errs[0] / errs[1]) / math.log(8.0) < 4.5


def test_retardation_rejects_bad_grids():
    w = np.linspace(0.1, 5.0, 20)
    with pytest.raises(ValueError, match="omega"):
        retardation(w[::-1], gauss_damping(w), [0.0])
    with pytest.raises(ValueError, match="rows"):
        retardation(w, gauss_damping(w)[:-1], [0.0])
    with pytest.raises(ValueError, match="t must"):
        retardation(w, gauss_damping(w), [-1.0])


# ------------------------------------------------------------------------------------------
# Round trip: tabulated, fitted, the chosen model comes back
# ------------------------------------------------------------------------------------------


def test_round_trip_recovers_the_chosen_model():
    # Oracle: the closed forms. Vector fitting with the right number of poles reproduces a
    # rational kernel exactly: the six poles of the three resonators, and Bh, Ah and Kr(t)
    # between the data's frequencies (off the grid) to near rounding (1e-9 of the scales).
    w = np.geomspace(0.1, 200.0, 120)
    real, diag = fit_state_space(exact_data(w), tol_damping=1e-9, tol_added_mass=1e-9)
    assert diag.order == 6 and diag.stable and diag.passive
    assert_allclose(np.sort_complex(real.poles), np.sort_complex(exact_realisation().poles),
                    rtol=1e-9)  # fmt: skip
    off = np.sqrt(w[:-1] * w[1:])
    fr = real.frequency_response(off)
    sb = np.max(np.abs(np.diagonal(exact_damping(w), axis1=1, axis2=2)), axis=0)
    assert_allclose(fr.real, exact_damping(off), rtol=0, atol=1e-9 * sb.max())
    ah = AH_INF + fr.imag / off[:, None, None]
    assert_allclose(ah, exact_added_mass(off), rtol=0, atol=1e-9 * 0.06)
    t = np.linspace(0.0, 10.0, 81)
    assert_allclose(real.kernel(t), exact_kernel(t), rtol=0, atol=1e-9 * 794.0)


def test_the_default_fit_meets_its_stated_accuracy_off_the_grid():
    # Oracle: the closed forms. At the default tolerances (2 %) the fit may use fewer poles
    # than the chosen model; its stated worst errors hold between the data's frequencies too,
    # within twice the stated error (a smooth error curve between the samples).
    w = np.geomspace(0.2, 60.0, 50)
    data = exact_data(w)
    model = radiation_model(data)
    d = model.diagnostics
    assert d.meets_tolerances and d.err_damping <= 0.02 and d.err_added_mass <= 0.02
    off = np.sqrt(w[:-1] * w[1:])
    sb, sa = data.scales()
    e_b = np.abs(model.damping(off) - exact_damping(off)) / np.sqrt(np.outer(sb, sb))
    e_a = np.abs(model.added_mass(off) - exact_added_mass(off)) / np.sqrt(np.outer(sa, sa))
    assert e_b.max() <= 2 * d.err_damping + 1e-12
    assert e_a.max() <= 2 * d.err_added_mass + 1e-12


def test_passivity_holds_on_a_grid_much_finer_than_the_check():
    # Oracle: eigenvalues of the fit's damping, a symmetric 2x2 matrix in closed form (no
    # grid of the fit's own), on 20001 log-spaced frequencies across eight decades.
    w = np.geomspace(0.2, 60.0, 50)
    model = radiation_model(exact_data(w), tol_damping=0.05, tol_added_mass=0.05)
    fine = np.geomspace(1e-3, 1e5, 20001)
    b = model.damping(fine)
    sb = np.max(np.abs(np.diagonal(exact_damping(w), axis1=1, axis2=2)), axis=0)
    b = b / np.sqrt(np.outer(sb, sb))
    tr = b[:, 0, 0] + b[:, 1, 1]
    det = b[:, 0, 0] * b[:, 1, 1] - (0.5 * (b[:, 0, 1] + b[:, 1, 0])) ** 2
    low = 0.5 * (tr - np.sqrt(np.maximum(tr * tr - 4 * det, 0.0)))
    assert low.min() >= -model.diagnostics.passivity_tol
    assert np.all(model.realisation.poles.real < 0)


def test_fit_errors_of_the_exact_realisation_are_rounding():
    # Oracle: the chosen model is its own exact fit; only R^2 carries the data kernel's
    # truncation at the last frequency (a rational Bh decays only as 1/w^2).
    w = np.geomspace(0.1, 400.0, 150)
    d = fit_errors(exact_data(w), exact_realisation())
    assert d.err_damping < 1e-12 and d.err_added_mass < 1e-12
    assert d.stable and d.passive and d.order == 6 and 0.999 < d.r2 <= 1.0


def test_the_fit_does_not_depend_on_the_unit_system():
    # Oracle: invariance. Heave in metres instead of feet, pitch unchanged, masses in kg: the
    # scaled errors are dimensionless, so the same order and errors come out (to 1e-6, the
    # rounding of the least-squares problems), and the kernels convert by the units.
    ft, slug = 0.3048, 14.5939029372
    w = np.geomspace(0.2, 60.0, 50)
    data = exact_data(w)
    # entry (i, j) scales as L_i L_j with L = (ft, 1) per heave and pitch coordinate, times slug
    units = slug * np.outer([ft, 1.0], [ft, 1.0])
    si = RadiationData(omega=w, Ah=data.Ah * units, Bh=data.Bh * units,
                       Ah_inf=data.Ah_inf * units, Mb=data.Mb * units, source="SI")  # fmt: skip
    a, b = radiation_model(data), radiation_model(si)
    assert a.order == b.order
    assert_allclose(b.diagnostics.err_damping, a.diagnostics.err_damping, rtol=1e-6)
    assert_allclose(b.diagnostics.err_added_mass, a.diagnostics.err_added_mass, rtol=1e-6)
    t = np.linspace(0.0, 6.0, 25)
    assert_allclose(b.kernel(t), a.kernel(t) * units, rtol=1e-6, atol=1e-9 * 800 * slug)
