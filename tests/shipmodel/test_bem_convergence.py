"""The panel code's default mesh is converged: against a mesh of three times the panels.

Oracle: ``tests/oracle/bem_reference.json``, the Table 1 and Wigley hulls solved on meshes of
4800 hull panels (three times ``DEFAULT_PANELS``, 0.58 times the panel size), written once by
``tests/oracle/bem_reference.py`` (about fifteen minutes). The test solves the default mesh at the
same frequencies (``w sqrt(L/g0)`` from 1 to 6 for Table 1, see :data:`CHECKED`; 2, 3, 5 for
the Wigley hull) and holds it to the reference within 2 %: ``a`` and ``A`` (hull plus added
inertia) pointwise, the added parts ``a - rho_w nabla`` and ``A - k_yy^2 rho_w nabla`` and
the damping ``b``, ``B`` relative to each one's largest value over the frequencies (the
damping falls to a few per cent of its peak at the high end, where its relative error
grows), and the couplings ``d, e, D, E`` relative to ``sqrt(A33 A55)`` and
``sqrt(B33 B55)``. This is the one slow test of the panel code (about 20 CPU-s, in this
process). It also holds the README's table
of strip theory against the panel code at ``w sqrt(L/g0) = 2, 3, 5`` to what it computes.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from shipmodel.hydro import DEFAULT_PANELS, hydrodynamics
from shipmodel.strip import added_mass_damping

pytest.importorskip("capytaine", reason="the optional extra 'bem' (Capytaine) is not installed")

REFERENCE = Path(__file__).parents[1] / "oracle" / "bem_reference.json"
#: The frequencies ``w sqrt(L/g0)`` of the reference solved here, per hull (each costs ~2.2
#: CPU-s of panel solves): every one the reference holds.
CHECKED = {"table1": (1.0, 2.0, 3.0, 4.0, 5.0, 6.0), "wigley": (2.0, 3.0, 5.0)}


@pytest.mark.slow
def test_the_default_mesh_agrees_with_three_times_the_panels_within_two_percent():
    from tests.oracle.bem_reference import hulls

    ref_all = json.loads(REFERENCE.read_text())
    assert ref_all["requested_panels"] >= 3 * DEFAULT_PANELS, "regenerate the reference"
    for name, hull in hulls().items():
        ref = {k: np.asarray(v, dtype=float) for k, v in ref_all[name].items()
               if isinstance(v, list)}  # fmt: skip
        keep = np.isin(ref["w_sqrt_L_g"], CHECKED[name])
        assert keep.sum() == len(CHECKED[name]), (name, ref["w_sqrt_L_g"])
        ref = {k: v[keep] for k, v in ref.items()}
        omega = ref["w_sqrt_L_g"] / math.sqrt(hull.L / hull.g0)
        np.testing.assert_allclose(omega, ref["omega"], rtol=1e-14)
        # in this process: the workers' path is tested by test_bem_kinematics_and_symmetry,
        # and two workers cost ~8 CPU-s more than the solves themselves (their imports)
        got = hydrodynamics(hull, omega, method="bem", n_jobs=1)
        assert got.panels * 2.5 < ref_all[name]["panels"]
        mass, inertia = hull.rho_w * hull.volume, hull.k_yy**2 * hull.rho_w * hull.volume
        for k in ("a", "A"):
            rel = np.abs(getattr(got, k) / ref[k] - 1.0)
            assert np.all(rel <= 0.02), (name, k, rel)
        for k, own in (("a", mass), ("A", inertia), ("b", 0.0), ("B", 0.0)):
            peak = np.max(np.abs(ref[k] - own))
            dev = np.abs(getattr(got, k) - ref[k]) / peak
            assert np.all(dev <= 0.02), (name, k, dev)
        s_m = np.sqrt((ref["a"] - mass) * (ref["A"] - inertia))
        s_b = np.sqrt(ref["b"] * ref["B"])
        for k, scale in (("d", s_m), ("D", s_m), ("e", s_b), ("E", s_b)):
            dev = np.abs(getattr(got, k) - ref[k]) / np.max(scale)
            assert np.all(dev <= 0.02), (name, k, dev)
        _readme_table_is(name, hull, got)


def _readme_table_is(name, hull, got) -> None:
    """The README's table "When strip theory is good enough" is what the two methods compute
    at the default mesh (a snapshot printed to 3-4 significant digits: rtol 2e-3, a ratio to
    its 2 digits)."""
    readme = (Path(__file__).parents[2] / "README.md").read_text()
    table = readme.split("When strip theory is good enough.", 1)[1].split("\n\n", 2)[1]
    label = {"table1": "Table 1", "wigley": "Wigley"}[name]
    strip = added_mass_damping(hull, got.omega)
    mass, inertia = hull.rho_w * hull.volume, hull.k_yy**2 * hull.rho_w * hull.volume
    for nd in (2.0, 3.0, 5.0):
        i = int(np.flatnonzero(np.isclose(got.omega * math.sqrt(hull.L / hull.g0), nd))[0])
        row = re.search(rf"^\| {label} \| {nd:g} \| (.*) \|$", table, re.M)
        assert row, (label, nd)
        cells = [c.strip() for c in row.group(1).split("|")]
        for cell, k, own in zip(cells, "abAB", (mass, 0.0, inertia, 0.0), strict=True):
            s_, b_, r_ = (float(v) for v in re.match(r"([-\d.]+) / ([-\d.]+) \(([-\d.]+)\)",
                                                     cell).groups())  # fmt: skip
            want_s, want_b = float(getattr(strip, k)[i] - own), float(getattr(got, k)[i] - own)
            np.testing.assert_allclose((s_, b_), (want_s, want_b), rtol=2e-3, err_msg=(label, k))
            np.testing.assert_allclose(r_, want_s / want_b, atol=0.006, err_msg=(label, k))
