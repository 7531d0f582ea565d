"""The radiation model of the paper's Table 1 hull by strip theory, against Ogilvie's relation.

Oracles: Ogilvie's relation ``Ah(w) = Ah_inf - (1/w) int_0^inf Kr(t) sin(w t) dt``, evaluated by
quadrature in the time domain: of the fitted kernel (against the table, within the fit's stated
accuracy) and of the tabulated kernel (strip theory's ``m'`` and ``N'`` come from one complex
potential, so the table itself is a Hilbert pair up to its numerical and truncation errors);
the definitions of ``Mb``, ``Ah`` and ``Bh`` (docs/model.md, "Frequency-dependent radiation").

The table is stored (``tests/oracle/radiation_table1.npz``, written by
``tests/oracle/generate_radiation.py``): strip theory takes seconds over its 41 frequencies.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import integrate

from shipmodel.radiation import (
    COLUMNS,
    radiation_data,
    radiation_data_from_table,
    radiation_model,
    retardation,
)
from shipmodel.strip import Hull, HullHydrodynamics, added_mass_damping

STORED = Path(__file__).parents[1] / "oracle" / "radiation_table1.npz"


@pytest.fixture(scope="module")
def stored():
    with np.load(STORED) as z:
        return {k: z[k] for k in z.files}


@pytest.fixture(scope="module")
def data(stored):
    return radiation_data_from_table(
        {k: stored[k] for k in COLUMNS},
        body_mass=float(stored["body_mass"]),
        body_inertia=float(stored["body_inertia"]),
        source="table1",
    )


@pytest.fixture(scope="module")
def model(data):
    return radiation_model(data)


def test_the_stored_table_is_strip_theory_today(stored):
    # Oracle: strip theory itself, at one finite frequency and at inf (a regression guard on
    # the stored input; 1e-12: the same arithmetic).
    hull = Hull.table1()
    k = 20
    omegas = np.array([stored["omega"][k], np.inf])
    now = added_mass_damping(hull, omegas)
    for c in COLUMNS[1:]:
        assert_allclose(getattr(now, c), stored[c][[k, -1]], rtol=1e-12, atol=1e-12)


def test_radiation_data_splits_the_hull_inertia_off(stored):
    # Oracle: the definitions: Mb = diag(rho nabla, k_yy^2 rho nabla), Ah = [[a - m_b, -d],
    # [-D, A - I_b]], Bh = [[b, -e], [-E, B]], Ah_inf from the row at inf.
    hull = Hull.table1()
    hydro = HullHydrodynamics(hull=hull, **{k: stored[k] for k in COLUMNS})
    d = radiation_data(hydro)
    m = hull.rho_w * hull.volume
    assert_allclose(d.Mb, np.diag([m, hull.k_yy**2 * m]), rtol=1e-14)
    fin = np.isfinite(stored["omega"])
    assert_allclose(d.omega, stored["omega"][fin])
    assert_allclose(d.Ah[:, 0, 0], stored["a"][fin] - m, rtol=1e-14)
    assert_allclose(d.Ah[:, 0, 1], -stored["d"][fin], rtol=1e-14)
    assert_allclose(d.Ah[:, 1, 0], -stored["D"][fin], rtol=1e-14)
    assert_allclose(d.Ah[:, 1, 1], stored["A"][fin] - hull.k_yy**2 * m, rtol=1e-14)
    assert_allclose(d.Bh[:, 0, 1], -stored["e"][fin], rtol=1e-14)
    assert_allclose(d.Bh[:, 1, 1], stored["B"][fin], rtol=1e-14)
    assert_allclose(d.M_inf, [[stored["a"][-1], -stored["d"][-1]],
                              [-stored["D"][-1], stored["A"][-1]]], rtol=1e-14)  # fmt: skip


def test_the_fit_of_the_table1_hull_meets_its_tolerances(model):
    # Oracle: the fit's own stated tolerances and the requirements (stable, passive,
    # the lowest order within 24 states). Its speed (the target: under 1 s; measured
    # 0.2 to 0.4 s on a loaded 2-core machine) is a benchmark figure, not asserted here: a
    # wall-clock bound fails on a machine shared by a dozen processes.
    d = model.diagnostics
    assert d.meets_tolerances and d.stable and d.passive
    assert d.order <= 24 and d.r2 > 0.999


def _ogilvie(data, t, kr):
    """``Ah_inf - (1/w) int Kr(t) sin(w t) dt`` at the data's frequencies (Simpson's rule)."""
    w = data.omega
    s = np.sin(np.outer(w, t))[:, :, None, None]
    return data.Ah_inf - integrate.simpson(kr[None] * s, x=t, axis=1) / w[:, None, None]


def test_ogilvie_added_mass_of_the_fitted_kernel_is_the_table_within_the_fit_accuracy(data, model):
    # Oracle: Ogilvie's relation by quadrature of the fit's Kr(t) = Cr exp(Ar t) Br over 60 s
    # (its slowest pole decays by e^-20 by then; Simpson with dt = 5 ms: error below 1e-7),
    # against the table: within the stated worst error of Ah - Ah_inf (+ 1e-6 of quadrature).
    t = np.linspace(0.0, 60.0, 12001)
    ah = _ogilvie(data, t, model.kernel(t))
    _, sa = data.scales()
    err = np.abs(ah - data.Ah) / np.sqrt(np.outer(sa, sa))
    assert err.max() <= model.diagnostics.err_added_mass + 1e-6
    assert model.diagnostics.err_added_mass <= 0.02


def test_ogilvie_added_mass_of_the_tabulated_kernel_is_the_table(data):
    # Oracle: Ogilvie's relation on the table's own Kr (retardation of Bh, no fit): strip
    # theory's added mass and damping are a Hilbert pair. Measured 2.4e-3 of the scale of
    # Ah - Ah_inf, at the lowest frequency, from the kernel's slow 1/t^2 tail cut at 40 s
    # (about 1.2e-3 there) and the damping's extension below the first frequency; 5e-3 allowed.
    t = np.linspace(0.0, 40.0, 2001)
    ah = _ogilvie(data, t, retardation(data.omega, data.Bh, t))
    _, sa = data.scales()
    err = np.abs(ah - data.Ah) / np.sqrt(np.outer(sa, sa))
    assert err.max() < 5e-3
