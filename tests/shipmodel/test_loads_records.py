"""The rounds and records of the several-loads solver against independent routes: the record
order against numpy's lexsort, and the batched rounds (the groups of a round evaluated side
by side, the refinement data packed once per round, rows gathered where they are read)
against each case solved alone, where every round has one group and no padding."""

import numpy as np
import pytest

from shipmodel import LoadCases, paper_ship, solve
from shipmodel.loads import DeckLoad as DL
from shipmodel.solver.arith import step_exponential, step_exponential_distinct
from shipmodel.solver.refine import record_order
from tests.shipmodel.test_loads_batch import _random_cases

SHIP = paper_ship()
TAU = np.linspace(0.0, 2.0, 81)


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
    np.testing.assert_array_equal(record_order(case, t0, 50), np.lexsort((t0, case)))
    back = t0.copy()
    back[np.nonzero(case == 7)[0][-1]] = -1.0  # out of time order: the fallback
    np.testing.assert_array_equal(record_order(case, back, 50), np.lexsort((back, case)))
    big = case * 1000  # beyond 16-bit codes
    np.testing.assert_array_equal(record_order(big, t0, 50_000), np.lexsort((t0, big)))


def test_the_exponential_of_repeated_matrices_is_each_ones_own():
    # a matrix's exponential depends on it alone: the stack with repeats (a sweep's parked
    # pieces) against each matrix's own exponential, one by one, bit for bit; a stack of
    # distinct matrices takes the plain route
    rng = np.random.default_rng(5)
    base = rng.normal(scale=0.3, size=(4, 4, 3))
    pick = rng.integers(0, 3, 40)
    a = base[:, :, pick]
    got = step_exponential_distinct(a)
    for i in range(a.shape[2]):
        np.testing.assert_array_equal(got[:, :, i], step_exponential(a[:, :, i : i + 1])[:, :, 0])
    mixed = rng.normal(scale=2.0, size=(4, 4, 20))
    np.testing.assert_array_equal(step_exponential_distinct(mixed), step_exponential(mixed))


def _launch_sweep(n: int) -> list[list[DL]]:
    """The benchmark's launch sequence: three catapult launches at intervals 0.1-3 s."""
    return [
        [DL("mass", 10.0, 2.0, a=20.0, t_start=0.5 + k * iv, h=1.0, driven=True) for k in range(3)]
        for iv in np.linspace(0.1, 3.0, n)
    ]


@pytest.mark.parametrize("sweep", ["launch", "random"])
def test_a_case_in_a_sweep_is_the_case_alone_bit_for_bit(sweep):
    """In a sweep a round's pieces fall into groups of several step counts and kernels (the
    launch sweep: up to five a round, losses of contact in the random mixtures); alone, a
    case's round is one group. The work is elementwise, so every metric and series of the
    case must be the same to the bit either way."""
    cases = _launch_sweep(60) if sweep == "launch" else _random_cases(40, 11)
    batch = solve(LoadCases.from_cases(SHIP, cases), tau=TAU)
    assert batch.metrics["general"].all() if sweep == "launch" else batch.metrics["general"].any()
    if sweep == "random":
        assert batch.metrics["separated"].any()  # the root search is exercised
    for i in range(0, len(cases), 7):
        alone = solve(LoadCases.from_cases(SHIP, [cases[i]]), tau=TAU)
        n = len(cases[i])
        for k, v in alone.metrics.items():
            np.testing.assert_array_equal(batch.metrics[k][i], v[0], err_msg=k)
        for k, v in alone.load_metrics.items():
            np.testing.assert_array_equal(batch.load_metrics[k][i, :n], v[0, :n], err_msg=k)
        for k, v in alone.series.items():
            np.testing.assert_array_equal(batch.series[k][i], v[0], err_msg=k)
        for k, v in alone.load_series.items():
            np.testing.assert_array_equal(batch.load_series[k][i, :n], v[0, :n], err_msg=k)


def test_the_sample_batches_bound_their_padding():
    """A round's groups go to the per-sample pass in batches padded to their longest group:
    every group in exactly one batch, and each batch of several groups within the padding
    ratio of its own samples (a speed sweep's round spans 16 to 725 steps: one padded table
    of them all took 5 times the time and 6 times the memory)."""
    from shipmodel.solver.driver import PAD_RATIO as _PAD_RATIO
    from shipmodel.solver.driver import _sample_batches

    rng = np.random.default_rng(7)
    for _ in range(50):
        sizes = [
            (int(n), int(w))
            for n, w in zip(rng.integers(1, 800, 12), rng.integers(1, 300, 12), strict=True)
        ]
        batches = _sample_batches(sizes)
        assert sorted(i for b in batches for i in b) == list(range(len(sizes)))
        for b in batches:
            own = sum((sizes[i][0] + 1) * sizes[i][1] for i in b)
            padded = (max(sizes[i][0] for i in b) + 1) * sum(sizes[i][1] for i in b)
            assert len(b) == 1 or padded <= _PAD_RATIO * own
    # groups of one step count share one batch; a 16 and a 725 do not
    assert _sample_batches([(8, 10), (8, 20), (8, 5)]) == [[0, 1, 2]]
    assert len(_sample_batches([(16, 1000), (725, 10)])) == 2
