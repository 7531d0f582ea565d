"""The seam ``shipmodel.hydro.hydrodynamics`` / ``coefficients``: one entry, two methods.

Oracles:

- strip theory through the seam is ``shipmodel.strip`` itself, bit for bit (the seam adds no
  arithmetic), and ``shipmodel.strip`` keeps its public names (the same objects);
- the panel code's frequency rule against its own definition: at the natural frequencies the
  fixed points ``w_z^2 a(w_z) = c``, ``w_t^2 A(w_t) = C`` hold (re-evaluated independently by
  ``hydrodynamics`` at the returned frequencies), a given frequency is used for both rows, and
  ``inf`` gives no damping;
- without the optional extra, the error is one line naming it.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest
from numpy.testing import assert_allclose

import shipmodel.strip as strip
from shipmodel.hydro import (
    BemUnavailable,
    Hull,
    MemoryStore,
    MeshHull,
    coefficients,
    hull_mesh,
    hydrodynamics,
)
from shipmodel.hydro import strip as hydro_strip
from shipmodel.parameters import ParameterError

HULL = Hull.table1(n=21)
OMEGAS = np.array([1.5, 3.0, 4.5, np.inf])


@pytest.mark.slow
def test_strip_theory_through_the_seam_is_shipmodel_strip_bit_for_bit():
    # Oracle: shipmodel.strip's own functions; exact equality (no arithmetic in between).
    hd = hydrodynamics(HULL, OMEGAS)
    ref = strip.added_mass_damping(HULL, OMEGAS)
    for k in "abdeABDE":
        assert np.array_equal(getattr(hd, k), getattr(ref, k)), k
    assert hd.method == "strip" and hd.panels == 0
    for rule in ("natural", 3.0, "inf"):
        got = coefficients(HULL, rule).ship
        assert got == strip.strip_coefficients(HULL, rule).ship
    for name in strip.__all__:
        assert getattr(strip, name) is getattr(hydro_strip, name), name


@pytest.mark.parametrize(
    ("call", "key"),
    [
        (lambda: hydrodynamics(HULL, OMEGAS, method="panel"), "method"),
        (lambda: hydrodynamics(HULL, OMEGAS, panels=100), "panels"),
        (lambda: coefficients(HULL, method="bem", resolution=3), "resolution"),
        (lambda: coefficients(HULL, "average"), "frequency"),
        (lambda: hydrodynamics("hull", OMEGAS), "hull"),
    ],
)
def test_a_bad_method_option_or_frequency_names_its_key(call, key):
    # Oracle: the key named in the one-line ParameterError.
    with pytest.raises(ParameterError) as err:
        call()
    assert err.value.key == key and "\n" not in str(err.value)


def test_a_mesh_hull_has_no_strip_theory():
    v, f = hull_mesh(HULL, panels=100).full()
    mh = MeshHull(v + np.array([HULL.lg, 0.0, 0.0]), f, L=HULL.L, Lg=HULL.lg, k_yy=HULL.k_yy)
    with pytest.raises(ParameterError, match="use method 'bem'"):
        hydrodynamics(mh, OMEGAS)


def test_without_the_extra_the_panel_code_is_one_line_naming_it(monkeypatch):
    # Oracle: the import machinery (a None entry in sys.modules makes the import fail).
    monkeypatch.setitem(sys.modules, "capytaine", None)
    with pytest.raises(BemUnavailable) as err:
        hydrodynamics(HULL, OMEGAS, method="bem", panels=100)
    text = str(err.value)
    assert "'bem'" in text and "pip install 'shipstudy[bem]'" in text and "\n" not in text
    assert isinstance(err.value, ImportError)


@pytest.mark.slow
def test_the_panel_codes_frequency_rule_meets_its_definition():
    # Oracle: the fixed-point equations themselves, evaluated again by hydrodynamics() at the
    # returned frequencies (from the same store, so no new solve): the residual is below the
    # rule's tolerance 1e-10 (relative, on w), so w^2 I(w) = k within 3e-10 relative.
    pytest.importorskip("capytaine", reason="the optional extra 'bem' (Capytaine) is missing")
    store = MemoryStore()
    opts = dict(method="bem", panels=120, lid=False, store=store)
    nat = coefficients(HULL, "natural", **opts)
    c, C = nat.ship.c, nat.ship.C
    hd = hydrodynamics(HULL, [nat.omega_heave, nat.omega_pitch], **opts)
    assert_allclose(nat.omega_heave**2 * hd.a[0], c, rtol=3e-10)
    assert_allclose(nat.omega_pitch**2 * hd.A[1], C, rtol=3e-10)
    assert (nat.ship.a, nat.ship.d, nat.ship.A, nat.ship.D) == (hd.a[0], hd.d[0], hd.A[1], hd.D[1])
    assert 2 <= nat.iterations <= 10 and nat.panels == hd.panels and nat.method == "bem"
    # c, g, C are the hull's waterplane integrals, as strip theory's
    ref = strip.strip_coefficients(HULL).ship
    assert (nat.ship.c, nat.ship.g, nat.ship.C, nat.ship.G) == (ref.c, ref.g, ref.C, ref.G)
    given = coefficients(HULL, 3.0, **opts)
    assert given.omega_heave == given.omega_pitch == 3.0 and given.iterations == 0
    assert given.ship.b == hydrodynamics(HULL, [3.0], **opts).b[0]
    inf = coefficients(HULL, math.inf, **opts)
    assert inf.frequency == "inf" and inf.ship.b == inf.ship.e == inf.ship.B == inf.ship.E == 0
