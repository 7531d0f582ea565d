"""The drivers' one DOP853 step-map builder (``shipmodel.solver.dop853.step_maps_into``).

Oracles: the textbook Runge-Kutta step written with dense 5 x 5 matrix products on one step
at a time (``K_i = s A(x_i) S_i``, ``S_i = I + h sum_j a_ij K_j``, ``Phi = I + h sum b_i K_i``,
scipy's published DOP853 tableau), which shares nothing with the builder's elementwise layout
but the tableau; and, for constant coefficients, the matrix exponential, which an 8th-order
step matches to O((h |A|)^9).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import DOP853
from scipy.linalg import expm

from shipmodel.solver.dop853 import N_STAGES, NODES, step_maps_into


def _augmented(rows: np.ndarray) -> np.ndarray:
    """``A = [[0, I, 0], [W, V, w], [0, 0, 0]]`` (5 x 5) from the rows ``(2, 5)``."""
    a = np.zeros((5, 5))
    a[0, 2] = a[1, 3] = 1.0
    a[2:4] = rows
    return a


def _textbook_step(rows_at, x0: float, h: float, scale: float) -> np.ndarray:
    """One DOP853 step map of ``y' = scale A(x) y`` by dense matrix products."""
    ks = []
    for i in range(N_STAGES):
        s_i = np.eye(5) + h * sum(DOP853.A[i, j] * ks[j] for j in range(i))
        ks.append(scale * _augmented(rows_at(x0 + DOP853.C[i] * h)) @ s_i)
    return (np.eye(5) + h * sum(DOP853.B[i] * ks[i] for i in range(N_STAGES)))[:4]


def _random_rows(rng: np.random.Generator):
    """Rows of ``A(x)`` that are polynomials in ``x`` (as the drivers' are), stiff-free and of
    order-one size: a damped oscillator pair with time-dependent coupling and forcing."""
    c = rng.normal(size=(3, 2, 5))
    c[0, :, :2] -= 2.0 * np.eye(2)  # restoring
    return lambda x: c[0] + c[1] * x + c[2] * x * x


@pytest.mark.parametrize("scale", [None, 3.7])
def test_the_maps_equal_the_textbook_step(scale):
    rng = np.random.default_rng(12)
    n = 7
    rows = [_random_rows(rng) for _ in range(n)]
    x0, h = rng.uniform(-1, 1, n), rng.uniform(0.01, 0.3, n)
    s = np.ones(n) if scale is None else np.full(n, scale)
    coef = np.empty((N_STAGES, 2, 5, n))
    for e in range(n):
        for i in range(N_STAGES):
            coef[i, :, :, e] = rows[e](x0[e] + NODES[i] * h[e])
    got = step_maps_into(coef, h, np.empty((4, 5, n)), None if scale is None else s)
    for e in range(n):
        want = _textbook_step(rows[e], x0[e], h[e], s[e])
        # the same tableau in another order of the sums: agreement to rounding (the map's
        # entries are of order one)
        np.testing.assert_allclose(got[:, :, e], want, rtol=0, atol=1e-14)


def test_constant_coefficients_give_the_exponential_to_the_method_order():
    rng = np.random.default_rng(3)
    rows = rng.normal(size=(2, 5))
    rows[:, :2] -= 2.0 * np.eye(2)
    a = _augmented(rows)
    norm = np.linalg.norm(a, 2)
    hs = np.array([2.0, 1.0, 0.5]) / norm
    coef = np.broadcast_to(rows[None, :, :, None], (N_STAGES, 2, 5, hs.size)).copy()
    got = step_maps_into(coef, hs, np.empty((4, 5, hs.size)))
    errs = [np.abs(got[:, :, e] - expm(hs[e] * a)[:4]).max() for e in range(hs.size)]
    # local error O((h |A|)^9): halving the step divides it by about 2^9 = 512 (measured 578
    # and 558 here, with errors from 6e-9 down to 2e-14, above rounding)
    assert 1e-10 < errs[0] < 1e-7
    for big, small in zip(errs, errs[1:], strict=False):
        assert 300.0 < big / small < 900.0


def _random_steps(seed: int, n: int):
    """Stage rows, step lengths and scales of ``n`` random steps (any values: the builder's
    arithmetic is what these tests hold, not a system's accuracy)."""
    rng = np.random.default_rng(seed)
    coef = rng.normal(size=(N_STAGES, 2, 5, n))
    return coef, rng.uniform(0.01, 0.2, n), rng.uniform(0.5, 2.0, n)


def test_a_steps_map_does_not_depend_on_the_steps_beside_it():
    n = 40
    coef, h, scale = _random_steps(5, n)
    whole = step_maps_into(coef, h, np.empty((4, 5, n)), scale)
    for part in (slice(0, 1), slice(3, 17), slice(39, 40)):
        alone = step_maps_into(
            coef[..., part].copy(), h[part], np.empty((4, 5, part.stop - part.start)), scale[part]
        )
        assert np.array_equal(alone, whole[..., part])


def test_a_strided_output_gets_the_same_maps():
    """The drivers write into strided views of a larger array (the other branch of the
    builder's last sum): the same maps to the bit as into a contiguous one."""
    n = 30
    coef, h, scale = _random_steps(8, n)
    whole = step_maps_into(coef, h, np.empty((4, 5, n)), scale)
    big = np.full((4, 5, 3 * n), np.nan)
    view = big[:, :, n : 2 * n]
    assert not view.flags.c_contiguous
    step_maps_into(coef, h, view, scale)
    assert np.array_equal(view, whole)
    assert np.isnan(big[:, :, :n]).all() and np.isnan(big[:, :, 2 * n :]).all()
