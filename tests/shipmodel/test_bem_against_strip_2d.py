"""The panel code against strip theory's 2-D solutions where 3-D effects are small: a long prism.

Oracle: ``shipmodel.strip.section_coefficients`` (the Ursell-Tasai multipole solution of the
2-D heave problem, itself held to an independent panel method, the energy balance and the
closed-form high-frequency limit in ``test_strip_sections.py``). A prism 20 radii long of
semicircular section (a Lewis form with ``a1 = a3 = 0``, so its mesh is the exact circle up to
the chords), heaving at mid-range frequencies ``K R = 1, 1.5`` and at infinite frequency, has
per unit length the 2-D added mass ``m'`` and damping ``N'`` but for its two ends: ``A33 / (L
m')`` and ``B33 / (L N')`` near 1. Expected deviation: a few per cent of end effects (3-D flow
round the ends over about a radius each, 1 / 10 of the length) plus the coarse mesh's own
error (panels a third of a radius: measured A33 / (L m') = 1.056, 1.023, 1.005 and
B33 / (L N') = 0.993, 1.014 here; 1.032, 1.006, 0.980 and 0.972, 0.979 with panels a fifth of
a radius, 2.8 times the panels). Bound: 6 %.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from shipmodel.hydro import Hull, hydrodynamics
from shipmodel.strip import section_coefficients

pytest.importorskip("capytaine", reason="the optional extra 'bem' (Capytaine) is not installed")

R, RHO, G0 = 1.0, 1025.0, 9.81


@pytest.mark.slow
def test_a_long_semicircular_prism_has_the_2d_coefficients_per_length():
    L = 20.0 * R
    prism = Hull(x=[0.0, L / 2, L], beam=[2 * R] * 3, draft=[R] * 3, sigma=[math.pi / 4] * 3,
                 L=L, units="SI", rho_w=RHO, g0=G0)  # fmt: skip
    omega = np.append(np.sqrt(np.array([1.0, 1.5]) * G0 / R), np.inf)
    hd = hydrodynamics(prism, omega, method="bem", panel_size=R / 3)
    m2d, n2d = section_coefficients(2 * R, R, math.pi / 4, omega, RHO, G0)
    a33 = hd.a - RHO * prism.volume
    assert_allclose(a33 / (L * m2d), 1.0, atol=0.06)
    assert_allclose(hd.b[:2] / (L * n2d[:2]), 1.0, atol=0.06)
    assert hd.b[2] == 0.0 and hd.d[2] == pytest.approx(0.0, abs=1e-3 * a33[2] * L)
    # the semicircle's closed-form limit (rho pi R^2 / 2 per length), for the record
    assert_allclose(m2d[2], RHO * math.pi * R**2 / 2, rtol=1e-12)
