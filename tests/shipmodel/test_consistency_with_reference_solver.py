"""The batch solver against the tight-tolerance ``solve_ivp`` reference, case by case.

200 cases over ``v0/sqrt(L g0)`` in [0.02, 5], ``m/a`` in [0.01, 0.3], ``x0`` in [0, 0.8 L],
both models, ships perturbed by up to +-30 %. The reference runs DOP853 at ``rtol = 1e-12``,
so its own error is four orders below the 1e-6 asked of the batch solver; its metrics were
computed once and stored (``tests/oracle/reference.py``, which checks that the stored cases
are the ones drawn here).
"""

from __future__ import annotations

import numpy as np
import pytest

from shipmodel import CaseArrays, solve_batch
from tests.oracle.reference import reference_metrics
from tests.strategies import random_cases

COMPARED = (
    "z_st", "theta_st", "t1", "v0_norm", "mass_ratio",
    "z_max_norm", "z_max_norm_free", "theta_max_norm", "theta_min_norm", "theta_absmax_norm",
    "theta_absmax_norm_free", "P_min_ratio", "P_max_ratio",
)  # fmt: skip
RTOL, ATOL = 1e-6, 1e-9  # the target: relative, or absolute near zero


@pytest.fixture(scope="module")
def solved():
    cases = random_cases(200, seed=20261213)
    batch = solve_batch(CaseArrays.from_cases([s for s, _ in cases], [ld for _, ld in cases]))
    refs = reference_metrics("consistency", cases)  # solve_reference at rtol 1e-12, stored
    return cases, batch.metrics, refs


@pytest.mark.slow
def test_the_sample_spans_the_ranges(solved):
    cases, metrics, _ = solved
    v = metrics["v0_norm"]
    assert v.min() < 0.03 and v.max() > 4.0
    assert {ld.model for _, ld in cases} == {"mass", "force"}
    assert metrics["separated"].any(), "the sample should contain cases that lose contact"


@pytest.mark.slow
@pytest.mark.parametrize("name", COMPARED)
def test_metric_matches_reference(solved, name):
    _, metrics, refs = solved
    expected = np.array([r[name] for r in refs])
    np.testing.assert_allclose(metrics[name], expected, rtol=RTOL, atol=ATOL, err_msg=name)


@pytest.mark.slow
def test_loss_of_contact_matches_reference(solved):
    _, metrics, refs = solved
    np.testing.assert_array_equal(metrics["separated"], [r["separated"] for r in refs])
    sep = metrics["separated"]
    # the event instant, reference event location vs refined crossing, to the tolerance of
    # every metric here (test_loss_of_contact.py holds a fast case to 1e-8)
    np.testing.assert_allclose(
        metrics["tau_sep"][sep],
        [r["tau_sep"] for r, s in zip(refs, sep, strict=True) if s],
        rtol=RTOL,
        atol=ATOL,
    )
    assert np.isnan(metrics["tau_sep"][~sep]).all()
