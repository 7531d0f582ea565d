"""The panel code's sign mapping and rotation centre, against rigid-body kinematics and symmetry.

Oracles:

- kinematics: a pitch about a point ``delta`` forward of G is the pitch about G plus a heave
  ``delta theta`` (``y x (p - c - delta x) = y x (p - c) + delta z``), so moving G forward by
  ``delta`` must give ``d' = d - delta A33``, ``D' = D - delta A33``,
  ``A55' = A55 - delta (d + D) + delta^2 A33`` and the same for the damping (the heave
  unchanged): exact, up to the solver's rounding. Strip theory obeys the same relations
  (``x' -> x' - delta`` in eq. 3), which is what ties the mapping's signs to the paper's;
- symmetry: a hull symmetric fore and aft with G at midship has no couplings (``d = e = D =
  E = 0`` to rounding); one whose waterplane lies aft of G has ``d``, ``e`` of strip theory's
  sign (negative, eq. 22's); reciprocity ``d = D``, ``e = E`` within the discretisation;
- invariance: the results do not depend on the number of worker processes (bit for bit), and a
  store returns what was solved without solving again.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from shipmodel.hydro import Hull, MemoryStore, hydrodynamics, panel_mesh
from shipmodel.hydro.bem import radiation_matrices
from shipmodel.strip import added_mass_damping

pytest.importorskip("capytaine", reason="the optional extra 'bem' (Capytaine) is not installed")

RHO, G0 = 64.0 / 32.2, 32.2
L, B, T = 19.2, 1.92, 1.2
OMEGAS = np.array([2.5, 4.0, 6.0])  # w sqrt(L/g0) = 1.9, 3.1, 4.6
COARSE = dict(method="bem", panels=200, lid=False)


def wigley(**kw) -> Hull:
    return Hull.wigley(L, B, T, n=21, rho_w=RHO, g0=G0, k_yy=0.25 * L, **kw)


def near(actual, desired, scale, tol=1e-9):
    """``|actual - desired| <= tol * scale`` elementwise (scale: the coefficient's size)."""
    assert np.all(np.abs(np.asarray(actual) - desired) <= tol * np.asarray(scale)), (
        actual, desired)  # fmt: skip


def added(hd, hull):
    """The added parts: A33, A55 (capytaine's), and B33, B55."""
    m = hull.rho_w * hull.volume
    return hd.a - m, hd.A - hull.k_yy**2 * m


def test_moving_g_moves_the_couplings_as_rigid_body_kinematics_say():
    # Tolerance: 1e-9 of each coefficient's scale (the two meshes differ by a shift of x,
    # which changes the vertices' rounding, and the LU solves' rounding is ~1e-13).
    delta = 1.3
    h0, h1 = wigley(Lg=0.45 * L), wigley(Lg=0.45 * L + delta)
    r0, r1 = hydrodynamics(h0, OMEGAS, **COARSE), hydrodynamics(h1, OMEGAS, **COARSE)
    a33, a55 = added(r0, h0)
    b33, b55 = r0.b, r0.B
    sc_m, sc_d = np.sqrt(a33 * a55), np.sqrt(b33 * b55)
    assert_allclose(r1.a, r0.a, rtol=1e-9)
    assert_allclose(r1.b, r0.b, rtol=1e-9)
    near(r1.d, r0.d - delta * a33, sc_m)
    near(r1.D, r0.D - delta * a33, sc_m)
    near(r1.e, r0.e - delta * b33, sc_d)
    near(r1.E, r0.E - delta * b33, sc_d)
    near(added(r1, h1)[1], a55 - delta * (r0.d + r0.D) + delta**2 * a33, a55)
    near(r1.B, b55 - delta * (r0.e + r0.E) + delta**2 * b33, b55)
    # strip theory obeys the same relations (its d, e the first moments of m', N' about G)
    s0, s1 = added_mass_damping(h0, OMEGAS), added_mass_damping(h1, OMEGAS)
    assert_allclose(s1.d, s0.d - delta * added(s0, h0)[0], rtol=1e-10)
    assert_allclose(s1.e, s0.e - delta * s0.b, rtol=1e-10)


def test_a_fore_and_aft_symmetric_hull_has_no_couplings_and_an_aft_waterplane_strips_signs():
    sym = hydrodynamics(wigley(), OMEGAS, **COARSE)
    a33, a55 = added(sym, wigley())
    for k, scale in (("d", np.sqrt(a33 * a55)), ("D", np.sqrt(a33 * a55)),
                     ("e", np.sqrt(sym.b * sym.B)), ("E", np.sqrt(sym.b * sym.B))):  # fmt: skip
        # The mesh's panels are warped quadrilaterals split along one diagonal, which its fore
        # and aft mirror image does not share: a discretisation asymmetry, measured up to
        # 2.3e-3 of the scale on this 200-panel mesh; bound 5e-3. (G off by 1 % of L would give
        # 2e-2 to 5e-2.)
        assert np.all(np.abs(getattr(sym, k)) <= 5e-3 * scale), k
    # G forward of the centre of buoyancy: the hull's water lies mostly aft of G
    fwd = wigley(Lg=0.6 * L)
    bem, st = hydrodynamics(fwd, OMEGAS, **COARSE), added_mass_damping(fwd, OMEGAS)
    for k in "deDE":
        assert np.all(getattr(st, k) < 0) and np.all(getattr(bem, k) < 0), k
    # reciprocity (d = D, e = E at zero speed): the indirect method's discretisation breaks it
    # slightly; measured on this 200-panel mesh within 0.3 % of the scale, bound 2 %
    a33, a55 = added(bem, fwd)
    assert np.all(np.abs(bem.d - bem.D) <= 0.02 * np.sqrt(a33 * a55))
    assert np.all(np.abs(bem.e - bem.E) <= 0.02 * np.sqrt(bem.b * bem.B))


@pytest.mark.slow
def test_workers_and_the_store_change_nothing():
    # Oracle: the same solve in this process; exact equality (one thread each way).
    hull = Hull.table1(n=21)
    mesh = panel_mesh(hull, panels=150)
    om = np.array([2.0, 3.0, 5.0, np.inf])
    one = radiation_matrices(mesh, om, rho=hull.rho_w, g0=hull.g0, n_jobs=1)
    store = MemoryStore()
    two = radiation_matrices(mesh, om, rho=hull.rho_w, g0=hull.g0, n_jobs=2, store=store)
    assert np.array_equal(one[0], two[0]) and np.array_equal(one[1], two[1])
    assert one[2] == two[2] == 4
    again = radiation_matrices(mesh, om[::-1], rho=hull.rho_w, g0=hull.g0, store=store)
    assert again[2] == 0 and np.array_equal(again[0], one[0][::-1])
    more = radiation_matrices(mesh, [3.0, 4.0], rho=hull.rho_w, g0=hull.g0, store=store)
    assert more[2] == 1 and np.array_equal(more[0][0], one[0][1])
    # another water is another entry
    other = radiation_matrices(mesh, [3.0], rho=1.01 * hull.rho_w, g0=hull.g0, store=store)
    assert other[2] == 1 and len(store.entries) == 2
    assert_allclose(other[0][0], 1.01 * one[0][1], rtol=1e-12)  # added mass scales with rho
    # the infinite frequency: no damping, and capytaine's added mass there
    assert np.all(one[1][-1] == 0.0) and np.all(np.diag(one[0][-1]) > 0)
