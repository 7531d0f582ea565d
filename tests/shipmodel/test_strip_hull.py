"""The hull's coefficients by strip theory (eq. 3): hydrostatics, signs, symmetry, units, forms.

Oracles: closed-form hydrostatics of a box barge and of the Wigley hull (exact integrals of
their waterlines), classical naval-architecture statics (parallel sinkage and trim about the
centre of flotation), fore-aft mirror symmetry, a change of unit system, and the fixed-point
equations themselves evaluated independently through :func:`added_mass_damping`.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from shipmodel import (
    CaseArrays,
    Hull,
    MovingLoad,
    ParameterError,
    added_mass_damping,
    paper_ship,
    solve_batch,
    static_equilibrium,
    strip_coefficients,
    to_si,
)
from shipmodel.units import FT, SLUG

RHO, G0 = 1025.0, 9.81


# ------------------------------------------------------------------------------------------
# Hydrostatics against closed forms
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("lg", [5.0, 4.0, 6.5])
def test_box_barge_hydrostatics_are_the_closed_forms(lg):
    # Oracle: a box of length L, beam B, draft T, G at Lg from the stern:
    # c = rho g B L, g = G = rho g B L (L/2 - Lg), C = rho g B ((L - Lg)^3 + Lg^3) / 3,
    # displacement rho g L B T. Simpson's rule is exact on these polynomials: 1e-12.
    L, B, T = 10.0, 2.0, 1.0
    ship = strip_coefficients(Hull.box(L, B, T, Lg=lg, units="SI"), math.inf).ship
    rg = RHO * G0
    assert_allclose(ship.c, rg * B * L, rtol=1e-12)
    assert_allclose(ship.g, rg * B * L * (L / 2 - lg), rtol=1e-12, atol=1e-9 * rg * B * L * L)
    assert ship.G == ship.g
    assert_allclose(ship.C, rg * B * ((L - lg) ** 3 + lg**3) / 3, rtol=1e-12)
    assert_allclose(ship.displacement, rg * L * B * T, rtol=1e-12)


def test_a_box_floating_free_has_g_above_the_centre_of_buoyancy():
    hull = Hull.box(10.0, 2.0, 1.0, units="SI")
    result = strip_coefficients(hull, math.inf)
    assert result.Lg_from_lcb and result.Lg == pytest.approx(5.0, rel=1e-14)


def test_wigley_waterplane_area_and_inertia_are_the_closed_forms_and_converge():
    # Oracle: B1 = B (1 - xi^2): waterplane area 2 L B / 3, moment of inertia about midship
    # int B1 x'^2 dx' = B L^3 / 30, volume 4 L B T / 9. The area (a quadratic) is exact under
    # Simpson (1e-12); the inertia (a quartic) converges as n^-4: the error must fall by 16
    # (within 1 %) per doubling of the intervals and be below 1e-6 at 81 stations.
    L, B, T = 100.0, 10.0, 6.0
    rg = RHO * G0
    errors = []
    for n in (11, 21, 41, 81):
        hull = Hull.wigley(L, B, T, n=n, units="SI")
        ship = strip_coefficients(hull, math.inf).ship
        assert_allclose(ship.c, rg * 2 * L * B / 3, rtol=1e-12)
        assert_allclose(hull.volume, 4 * L * B * T / 9, rtol=1e-12)
        errors.append(abs(ship.C / (rg * B * L**3 / 30) - 1))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert_allclose(ratios, 16.0, rtol=1e-2)
    assert errors[-1] < 1e-6


@pytest.mark.slow
def test_coefficients_converge_as_stations_are_added():
    # Oracle: Richardson's estimate of the quadrature error; the parametric hull's
    # coefficients (including m', N' at the natural frequencies) change by less and less as
    # the stations double, and by under 1e-4 relative from 81 to 161.
    values = []
    for n in (21, 41, 81, 161):
        ship = strip_coefficients(Hull.table1(n=n)).ship
        values.append(np.array([ship.a, ship.b, ship.c, ship.A, ship.B, ship.C, ship.g]))
    diffs = [np.max(np.abs(values[i + 1] / values[i] - 1)) for i in range(3)]
    assert diffs[0] > diffs[1] > diffs[2] and diffs[2] < 1e-4


def test_kb_of_semicircular_sections_is_the_closed_form():
    # Oracle: the centroid of a half disc lies 4 R / (3 pi) below its diameter.
    radius = 1.5
    hull = Hull(x=[0, 5, 10], beam=[3.0] * 3, draft=[1.5] * 3, sigma=[np.pi / 4] * 3, L=10.0,
                units="SI")  # fmt: skip
    assert_allclose(hull.kb, radius - 4 * radius / (3 * np.pi), rtol=1e-12)
    # With KG, C adds rho g nabla (KB - KG) (the metacentric term beyond eq. 3's waterplane).
    base = strip_coefficients(hull, math.inf).ship.C
    kg = 2.0
    with_kg = strip_coefficients(Hull(**{**hull.as_dict(), "KG": kg}), math.inf).ship.C
    assert_allclose(with_kg - base, RHO * G0 * hull.volume * (hull.kb - kg), rtol=1e-12)


# ------------------------------------------------------------------------------------------
# Signs and symmetry
# ------------------------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("frequency", ["natural", 2.0, math.inf])
@pytest.mark.parametrize("form", ["box", "wigley", "parametric"])
def test_a_fore_aft_symmetric_hull_with_g_at_midship_has_no_couplings(form, frequency):
    # Oracle: mirror symmetry x' -> -x'; every first moment vanishes. Tolerance: rounding of
    # sums of ~40 terms of size a L (1e-12 of a L, B L, c L).
    L, B, T = 12.0, 2.0, 0.8
    hull = {
        "box": lambda: Hull.box(L, B, T, units="SI"),
        "wigley": lambda: Hull.wigley(L, B, T, units="SI"),
        "parametric": lambda: Hull.parametric(L, B, T, 0.7, 0.8, L / 2, units="SI"),
    }[form]()
    ship = strip_coefficients(hull, frequency).ship
    assert ship.Lg == pytest.approx(L / 2, rel=1e-13)
    for key, ref in (("d", ship.a), ("D", ship.a), ("e", ship.b), ("E", ship.b),
                     ("g", ship.c), ("G", ship.c)):  # fmt: skip
        assert abs(getattr(ship, key)) <= 1e-12 * max(ref, 1.0) * L, key


def test_a_waterplane_centroid_aft_of_g_gives_negative_g_and_G():
    # Oracle: g = rho g0 A_wp (LCF - Lg) (the first moment of the waterplane about G, x'
    # positive towards the bow), negative when the LCF is aft of G, as eq. (22) has.
    hull = Hull.parametric(19.2, 2.592, 1.114, 0.8, 0.81, 9.6, LCF=9.0, units="US")
    ship = strip_coefficients(hull, math.inf).ship
    assert ship.g < 0 and ship.G == ship.g
    assert_allclose(ship.g, 64.0 * hull.waterplane_area * (hull.lcf - hull.lg), rtol=1e-12)
    # And the mirror image (LCF forward of G) flips the sign and keeps the magnitude.
    mirror = Hull.parametric(19.2, 2.592, 1.114, 0.8, 0.81, 9.6, LCF=19.2 - 9.0, units="US")
    assert_allclose(strip_coefficients(mirror, math.inf).ship.g, -ship.g, rtol=1e-9)


@pytest.mark.parametrize("u", [1.0, 3.0, 6.5, 9.0])
def test_statics_of_a_loaded_box_are_classical_sinkage_and_trim(u):
    # Oracle: naval architecture's statics, independent of eq. (3)'s sign conventions: a
    # weight P at u from the stern sinks a box by P / (rho g A_wp) and trims it by
    # P (LCF - u) / (rho g I_F) (stern down when aft of the LCF), I_F = B L^3 / 12 about the
    # LCF. At G the heave is the sinkage plus the trim times (LCF - Lg). Through eq. (22)'s
    # matrix K = [[c, -g], [-G, C]] and the solver's static equilibrium (eq. 20 corrected).
    L, B, T, lg = 10.0, 2.0, 1.0, 4.0
    ship = strip_coefficients(Hull.box(L, B, T, Lg=lg, units="SI"), math.inf).ship
    m = 1000.0
    z, theta = static_equilibrium(ship, m, u)
    rg, P, lcf = RHO * G0, m * G0, L / 2
    trim = P * (lcf - u) / (rg * B * L**3 / 12)
    sinkage = P / (rg * B * L)
    assert_allclose(theta, trim, rtol=1e-12)
    assert_allclose(z, sinkage + trim * (lcf - lg), rtol=1e-12)


@pytest.mark.slow
def test_the_table1_hull_has_the_signs_of_eq22():
    ship = strip_coefficients(Hull.table1()).ship
    ref = paper_ship()
    for key in ("a", "b", "c", "A", "B", "C"):
        assert getattr(ship, key) > 0, key
    for key in ("g", "G", "e", "E"):
        assert np.sign(getattr(ship, key)) == np.sign(getattr(ref, key)), key


# ------------------------------------------------------------------------------------------
# Frequencies
# ------------------------------------------------------------------------------------------


@pytest.mark.slow
def test_the_natural_frequencies_are_fixed_points():
    # Oracle: w_z^2 = c / a(w_z), w_t^2 = C / A(w_t) evaluated again, independently, through
    # added_mass_damping at the returned frequencies (1e-10: the iteration stops at 1e-12).
    hull = Hull.table1()
    result = strip_coefficients(hull)
    ship = result.ship
    assert result.frequency == "natural" and result.iterations >= 2
    hyd = added_mass_damping(hull, [result.omega_heave, result.omega_pitch])
    assert_allclose(result.omega_heave**2, ship.c / hyd.a[0], rtol=1e-10)
    assert_allclose(result.omega_pitch**2, ship.C / hyd.A[1], rtol=1e-10)
    assert_allclose([ship.a, ship.b, ship.d, ship.e], [hyd.a[0], hyd.b[0], hyd.d[0], hyd.e[0]],
                    rtol=1e-10)  # fmt: skip
    assert_allclose([ship.A, ship.B, ship.D, ship.E], [hyd.A[1], hyd.B[1], hyd.D[1], hyd.E[1]],
                    rtol=1e-10)  # fmt: skip
    # Different rows, different frequencies: d and D differ (why eq. 22 lists both).
    assert result.omega_heave != result.omega_pitch and ship.d != ship.D


def test_a_given_frequency_is_used_for_both_rows():
    hull = Hull.wigley(10.0, 1.0, 0.6, units="SI")
    result = strip_coefficients(hull, 3.0)
    assert result.frequency == "given" and result.iterations == 0
    assert result.omega_heave == result.omega_pitch == 3.0
    assert result.ship.d == result.ship.D and result.ship.e == result.ship.E
    inf = strip_coefficients(hull, "inf")
    assert inf.ship.b == inf.ship.B == inf.ship.e == 0.0 and inf.omega_heave == math.inf


def test_added_mass_damping_tends_to_the_infinite_frequency_values():
    # Oracle: the closed-form limit (m' -> m'(inf), N' -> 0 per section, so for the hull).
    hull = Hull.table1()
    hyd = added_mass_damping(hull, [1.0, 5.0, 50.0, np.inf])
    assert hyd.a.shape == (4,)
    gaps = np.abs(hyd.a[:3] / hyd.a[3] - 1)
    assert gaps[2] < gaps[1] and hyd.b[2] < hyd.b[1] and hyd.b[3] == 0


@pytest.mark.parametrize("bad", ["average", -1.0, 0.0, True, None])
def test_a_bad_frequency_rule_is_named(bad):
    with pytest.raises(ParameterError) as err:
        strip_coefficients(Hull.box(10.0, 2.0, 1.0), bad)
    assert err.value.key == "frequency"


# ------------------------------------------------------------------------------------------
# Units
# ------------------------------------------------------------------------------------------


def _table1_in_si(hull: Hull) -> Hull:
    d = hull.as_dict()
    for key in ("x", "beam", "draft"):
        d[key] = [v * FT for v in d[key]]
    for key in ("L", "Lg", "k_yy"):
        d[key] = d[key] * FT
    d.update(rho_w=hull.rho_w * SLUG / FT**3, g0=hull.g0 * FT, units="SI")
    return Hull(**d)


@pytest.mark.slow
def test_the_same_hull_in_si_and_us_gives_the_same_coefficients_and_normalised_results():
    # Oracle: unit invariance (the equations are unit-consistent). 1e-10: the iteration's
    # stopping tolerance (1e-12) and rounding.
    us_hull = Hull.table1()
    us = strip_coefficients(us_hull)
    si = strip_coefficients(_table1_in_si(us_hull))
    assert_allclose([si.omega_heave, si.omega_pitch], [us.omega_heave, us.omega_pitch],
                    rtol=1e-10)  # fmt: skip
    expected = to_si(us.ship)
    for key in ("a", "b", "c", "d", "e", "g", "A", "B", "C", "D", "E", "G", "L", "Lg",
                "displacement"):  # fmt: skip
        assert_allclose(getattr(si.ship, key), getattr(expected, key), rtol=1e-10, err_msg=key)
    loads_us = [MovingLoad("mass", 10.0, 0.0, v) for v in (5.0, 20.0)]
    loads_si = [MovingLoad("mass", 10.0 * SLUG, 0.0, v * FT) for v in (5.0, 20.0)]
    r_us = solve_batch(CaseArrays.from_cases(us.ship, loads_us)).metrics
    r_si = solve_batch(CaseArrays.from_cases(si.ship, loads_si)).metrics
    for key in ("z_max", "theta_max", "P_min"):
        if key in r_us:
            assert_allclose(r_si[key], r_us[key], rtol=1e-8, err_msg=key)


# ------------------------------------------------------------------------------------------
# Forms and bad hulls
# ------------------------------------------------------------------------------------------


def test_the_parametric_form_meets_its_targets():
    # Oracle: the requested values, measured on the stations by the hull's quadrature.
    # Cb and LCB are solved on the stations themselves (1e-12, rounding); Cwp and LCF carry
    # Simpson's error on |xi|^p (below 1e-4 relative at 41 stations, smaller at 161).
    for lcf in (None, 9.12, 9.9):
        res = {}
        for n in (41, 161):
            hull = Hull.parametric(19.2, 2.592, 1.114, 0.8, 0.8128, 9.6, LCF=lcf, n=n)
            res[n] = hull.residuals()
            for key in ("L", "B", "T"):
                assert res[n][key] == 0.0
            assert abs(res[n]["Cb"]) < 1e-12 and abs(res[n]["LCB"]) < 1e-12 * 19.2
        for key, scale in (("Cwp", 0.8128), ("LCF", 19.2)):
            if key in res[41]:
                assert abs(res[41][key]) / scale < 1e-4, key
                assert abs(res[161][key]) < abs(res[41][key]) or res[41][key] == 0.0, key
    asym = Hull.parametric(19.2, 2.592, 1.114, 0.7, 0.8, 9.0, n=81)
    assert abs(asym.residuals()["LCB"]) < 1e-12 * 19.2 and asym.lcb == pytest.approx(9.0)


def test_a_hull_round_trips_through_as_dict_and_is_hashable():
    hull = Hull.table1()
    again = Hull(**hull.as_dict())
    assert again == hull and hash(again) == hash(hull)


@pytest.mark.slow
def test_table1_hull_matches_table1():
    # Oracle: Table 1 of the paper (19.2 ft, 2.592 ft, 1.114 ft, Cb 0.8, 2837.76 lb). The
    # displacement differs by Table 1's own rounding: 64 Cb L B T = 2838.5 lbf (0.03 %).
    hull = Hull.table1()
    assert hull.L == 19.2 and max(hull.beam) == 2.592 and max(hull.draft) == 1.114
    assert_allclose(hull.displacement, 2837.76, rtol=5e-4)
    assert_allclose(hull.volume / (19.2 * 2.592 * 1.114), 0.8, rtol=1e-5)
    result = strip_coefficients(hull)
    assert result.Lg == 9.6 and not result.Lg_from_lcb and result.k_yy == 4.8


@pytest.mark.parametrize(
    ("make", "key"),
    [
        (
            lambda: Hull(
                x=[0, 1, 2], beam=[1, 1, 1], draft=[0.5, -0.5, 0.5], sigma=[0.9] * 3, L=2.0
            ),
            "draft",
        ),  # fmt: skip
        (
            lambda: Hull(
                x=[0, 1, 2], beam=[1, 1, 1], draft=[0.5] * 3, sigma=[0.9, 0.2, 0.9], L=2.0
            ),
            "sigma",
        ),  # fmt: skip
        (
            lambda: Hull(x=[0, 2, 1], beam=[1, 1, 1], draft=[0.5] * 3, sigma=[0.9] * 3, L=2.0),
            "x",
        ),  # fmt: skip
        (lambda: Hull(x=[0, 2], beam=[1, 1], draft=[0.5] * 2, sigma=[0.9] * 2, L=2.0), "x"),
        (
            lambda: Hull(x=[0, 1, 2], beam=[1, -1, 1], draft=[0.5] * 3, sigma=[0.9] * 3, L=2.0),
            "beam",
        ),  # fmt: skip
        (
            lambda: Hull(x=[0, 1, 2], beam=[1, 1], draft=[0.5] * 3, sigma=[0.9] * 3, L=2.0),
            "beam",
        ),  # fmt: skip
        (lambda: Hull(x=[0, 1, 3], beam=[1] * 3, draft=[0.5] * 3, sigma=[0.9] * 3, L=2.0), "x"),
        (lambda: Hull.box(10.0, 2.0, 1.0, Lg=12.0), "Lg"),
        (lambda: Hull.box(10.0, 2.0, 1.0, k_yy=-1.0), "k_yy"),
        (lambda: Hull.box(10.0, 2.0, 1.0, units="metric"), "units"),
        (lambda: Hull.box(10.0, 2.0, 1.0, n=2), "n"),
        (lambda: Hull.box(-10.0, 2.0, 1.0), "L"),
        (lambda: Hull.parametric(10.0, 2.0, 1.0, 1.2, 0.8, 5.0), "Cb"),
        (lambda: Hull.parametric(10.0, 2.0, 1.0, 0.0, 0.8, 5.0), "Cb"),
        (lambda: Hull.parametric(10.0, 2.0, 1.0, 0.1, 0.8, 5.0), "Cb"),
        (lambda: Hull.parametric(10.0, 2.0, 1.0, 0.2, 0.95, 5.0), "Cb"),  # sigma not Lewis
        (lambda: Hull.parametric(10.0, 2.0, 1.0, 0.8, 1.0, 5.0), "Cwp"),
        (lambda: Hull.parametric(10.0, 2.0, 1.0, 0.8, 0.8, 11.0), "LCB"),
        (lambda: Hull.parametric(10.0, 2.0, 1.0, 0.8, 0.8, 0.5), "LCB"),
        (lambda: Hull.parametric(10.0, 2.0, 1.0, 0.8, 0.8, 5.0, LCF=12.0), "LCF"),
    ],
)
def test_a_bad_hull_is_a_one_line_error_naming_its_key(make, key):
    with pytest.raises(ParameterError) as err:
        make()
    assert err.value.key == key
    assert "\n" not in str(err.value) and str(err.value).startswith(f"{key}=")
