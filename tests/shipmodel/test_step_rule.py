"""The shared step rule (:mod:`shipmodel.solver.steps`) against its definitions.

The solver counts its steps with it; the counts themselves are held by the migration harness
(``test_migration.py``, against the code before the one driver) and its accuracy by
``test_step_rule_mixtures.py`` and ``test_loads_batch.py``. Here the three
functions are checked against what they promise, each from its definition:

- ``rk_spacing``: the error model ``C x^8 max(span, 1)`` equals ``rtol`` at the returned
  ``x`` (to rounding: 1e-14 relative over the 8th power);
- ``interp_spacing``: the Hermite error bound ``max|f^(8)| h^8 / (8! 4^4)`` of a sinusoid of
  rate ``rho`` (``max|f^(8)| = rho^8``) equals ``rtol`` at ``rho h = x``;
- ``step_count``: the steps cover the span at the spacing (``n x >= span``), at least
  ``min_steps``, and the ladder adds less than its ratio sqrt(2) (plus one step).
"""

from math import factorial

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shipmodel.solver.steps import interp_spacing, rk_spacing, step_count


@pytest.mark.parametrize("rtol", [1e-6, 1e-8, 1e-11])
@pytest.mark.parametrize("span", [0.3, 1.0, 57.0, 4.0e3])
def test_rk_spacing_meets_the_error_model(rtol, span):
    c = 3.0e-6
    x = rk_spacing(rtol, span, c)
    np.testing.assert_allclose(c * x**8 * max(span, 1.0), rtol, rtol=1e-14)


@pytest.mark.parametrize("rtol", [1e-6, 1e-9, 1e-12])
def test_interp_spacing_meets_the_hermite_bound(rtol):
    x = interp_spacing(rtol)
    bound = x**8 / (factorial(8) * 4.0**4)  # rho^8 h^8 / (8! 4^4) at rho h = x
    np.testing.assert_allclose(bound, rtol, rtol=1e-14)


@settings(max_examples=200, deadline=None)
@given(
    span=st.floats(0.0, 1.0e5, allow_nan=False),
    x=st.floats(1e-3, 1.0),
    min_steps=st.integers(1, 64),
)
def test_step_count_covers_the_span(span, x, min_steps):
    n = int(step_count(np.array([span]), x, min_steps)[0])
    need = max(int(np.ceil(span / x)), min_steps)
    assert n * x >= span * (1 - 1e-15)
    assert n >= min_steps
    assert need <= n <= np.sqrt(2.0) * need + 1
