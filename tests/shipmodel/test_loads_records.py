"""The record bookkeeping of the several-loads solver against plain numpy routes."""

import numpy as np

from shipmodel.loads_batch import _record_order


def test_the_record_order_is_the_lexsort_by_case_then_time():
    # the oracle: numpy's lexsort (stable) by case, then start time; the rounds' layout (each
    # case's records in time order, cases interleaved) takes the stable sort by case, a case
    # whose times go back takes the fallback; ties in time keep their order in both
    rng = np.random.default_rng(3)
    case = rng.integers(0, 50, 2000)
    t0 = np.empty(case.size)
    for c in range(50):
        rows = np.nonzero(case == c)[0]
        t0[rows] = np.sort(rng.integers(0, 40, rows.size)) * 0.25  # with ties
    np.testing.assert_array_equal(_record_order(case, t0, 50), np.lexsort((t0, case)))
    back = t0.copy()
    back[np.nonzero(case == 7)[0][-1]] = -1.0  # out of time order: the fallback
    np.testing.assert_array_equal(_record_order(case, back, 50), np.lexsort((back, case)))
    big = case * 1000  # beyond 16-bit codes
    np.testing.assert_array_equal(_record_order(big, t0, 50_000), np.lexsort((t0, big)))
