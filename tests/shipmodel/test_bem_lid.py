"""The lid on the waterplane removes the irregular frequencies of the panel code.

Oracle: smoothness. The true ``a(w)`` and ``b(w)`` of a hull are smooth; the boundary integral
equation without a lid fails near the interior sloshing frequencies of the hull (capytaine's
estimate for the Table 1 hull: 6.7 rad/s), where it gives spikes (even negative damping). Over
a fine grid around them the second difference ``|f_i - (f_{i-1} + f_{i+1}) / 2|`` relative to
the curve's largest value stays below 3 % with the lid (measured 0.7 % on ``b``, the coarse
mesh's own wiggle; 0.05 % on ``a``) and exceeds it without (measured 110 %: the test fails when
the lid does nothing).
"""

from __future__ import annotations

import numpy as np
import pytest

from shipmodel.hydro import Hull, hydrodynamics

pytest.importorskip("capytaine", reason="the optional extra 'bem' (Capytaine) is not installed")


def roughness(f: np.ndarray) -> float:
    return float(np.max(np.abs(f[1:-1] - 0.5 * (f[:-2] + f[2:]))) / np.max(np.abs(f)))


@pytest.mark.slow
def test_no_spike_over_a_fine_grid_with_the_lid_and_spikes_without():
    hull = Hull.table1(n=21)
    omega = np.linspace(5.5, 8.5, 13)  # step 0.25 rad/s
    lid = hydrodynamics(hull, omega, method="bem", panels=200)
    bare = hydrodynamics(hull, omega, method="bem", panels=200, lid=False)
    assert lid.lid_panels > 0 and bare.lid_panels == 0
    for k in ("a", "b", "A", "B"):
        assert roughness(getattr(lid, k)) < 0.03, k
    assert np.all(lid.b > 0) and np.all(lid.B > 0)
    assert max(roughness(getattr(bare, k)) for k in ("a", "b", "A", "B")) > 0.03
