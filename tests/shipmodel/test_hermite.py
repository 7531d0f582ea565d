"""The Hermite refinement of maxima over intervals (:mod:`shipmodel.hermite`) against closed
forms: sinusoids, whose maxima and their times are known exactly."""

from __future__ import annotations

import numpy as np

from shipmodel import hermite

N_CASES = 5


def _sinusoids(seed: int):
    """Per case an amplitude, frequency [1/s] and phase, and irregular intervals covering
    ``[0, 10]`` s per case, shuffled across cases (not sorted)."""
    rng = np.random.default_rng(seed)
    amp = rng.uniform(0.5, 2.0, N_CASES)
    w = rng.uniform(1.0, 3.0, N_CASES)
    phase = rng.uniform(0, 2 * np.pi, N_CASES)
    case, ta, tb = [], [], []
    for c in range(N_CASES):
        edges = np.sort(np.r_[0.0, rng.uniform(0, 10, 120), 10.0])
        case.append(np.full(edges.size - 1, c))
        ta.append(edges[:-1])
        tb.append(edges[1:])
    case, ta, tb = (np.concatenate(x) for x in (case, ta, tb))
    order = rng.permutation(case.size)
    return amp, w, phase, case[order], ta[order], tb[order]


def _derivs(amp, w, phase, case, t, sign):
    """``sign * amp sin(w t + phase)`` and its first three derivatives at ``t``."""
    a, om, ph = amp[case], w[case], phase[case]
    x = om * t + ph
    return [
        sign * a * np.sin(x),
        sign * a * om * np.cos(x),
        -sign * a * om**2 * np.sin(x),
        -sign * a * om**3 * np.cos(x),
    ]


def _quantity(amp, w, phase, case, ta, tb, sign, asked=None):
    ends = (_derivs(amp, w, phase, case, ta, sign), _derivs(amp, w, phase, case, tb, sign))

    def get(side, k, r):
        if asked is not None:
            asked.append((k, case.size if r is None else len(r)))
        return ends[side][k] if r is None else ends[side][k][r]

    return (case, ta, tb, get), ends


def test_the_maxima_of_sinusoids_are_their_amplitudes():
    """Over 10 s every case's sinusoid (1 to 3 rad/s) peaks: the maximum of ``+f`` and of
    ``-f`` is the amplitude, at a time where ``w t + phase`` is ``pi/2`` (or ``3 pi/2``)
    modulo ``2 pi``. The intervals reach 1.35 rad (rate times length), where the septic
    interpolant's error bound ``(w h)^8 / (8! 4^4)`` is 1e-6 of the amplitude; the end values
    near a peak lie ~1e-4 below it, so only the refinement meets 1e-9 relative (measured
    1e-13 on this draw) and 1e-6 rad on the peak's phase (measured 6e-8)."""
    amp, w, phase, case, ta, tb = _sinusoids(1)
    quantities = [_quantity(amp, w, phase, case, ta, tb, sg)[0] for sg in (1.0, -1.0)]
    for sign, (value, t_at) in zip(
        (1.0, -1.0), hermite.interval_maxima_many(quantities, N_CASES), strict=True
    ):
        np.testing.assert_allclose(value, amp, rtol=1e-9)
        x = w * t_at + phase - (np.pi / 2 if sign > 0 else 3 * np.pi / 2)
        np.testing.assert_allclose(np.angle(np.exp(1j * x)), 0.0, atol=1e-6)


def test_many_quantities_at_once_equal_each_alone():
    """The quantities refined together give what each gives alone, bit for bit (the per-
    interval arithmetic is elementwise), also on a subset of the intervals."""
    amp, w, phase, case, ta, tb = _sinusoids(2)
    sub = np.nonzero(ta < 6.0)[0]
    qs, alone = [], []
    for sg, rows in ((1.0, slice(None)), (-1.0, slice(None)), (1.0, sub)):
        q, ends = _quantity(amp, w, phase, case[rows], ta[rows], tb[rows], sg)
        qs.append(q)
        alone.append(hermite.interval_maxima(case[rows], ta[rows], tb[rows], *ends, N_CASES))
    for (v, t), (va, tat) in zip(hermite.interval_maxima_many(qs, N_CASES), alone, strict=True):
        np.testing.assert_array_equal(v, va)
        np.testing.assert_array_equal(t, tat)


def test_higher_derivatives_are_asked_only_where_a_peak_may_be():
    """Values and slopes on every interval; curvatures only where the slope goes from >= 0
    to < 0 (a sinusoid has about one such interval a period); the third derivative only on
    those that pass the reach bound."""
    amp, w, phase, case, ta, tb = _sinusoids(3)
    asked: list = []
    q, ends = _quantity(amp, w, phase, case, ta, tb, 1.0, asked)
    hermite.interval_maxima_many([q], N_CASES)
    by_k = {k: [n for kk, n in asked if kk == k] for k in range(4)}
    assert by_k[0] == by_k[1] == [case.size, case.size]
    turning = int(np.sum((ends[0][1] >= 0) & (ends[1][1] < 0)))
    assert by_k[2] == [turning, turning]
    assert turning < case.size / 10
    assert len(by_k[3]) == 2 and by_k[3][0] <= turning


def _flat_start(noise: float):
    """``f(t) = 1 + t^2 (1 - t)`` on ``[0, 1]`` (a flat start, ``f'(0) = 0``, then a peak of
    ``1 + 4/27`` at ``t = 2/3``, then ``f'(1) = -1``), in one interval and on a sampled grid,
    with the start slope replaced by rounding ``noise``: the septic interpolant of a cubic is
    the cubic itself, so the peak is known exactly."""
    f = [1.0, noise, 2.0, -6.0]  # f, f', f'', f''' at t = 0
    g = [1.0, -1.0, -4.0, -6.0]  # at t = 1
    return f, g


def test_a_peak_after_a_flat_start_is_found_whatever_the_sign_of_the_noise():
    """A slope that is zero in exact arithmetic comes out of the equations as rounding noise
    of either sign; a tiny negative one used to fail the slope test ``f'(0) >= 0`` and hide
    the peak (a contact force's maximum, 1.1 rtol off at rtol 1e-6). The peak is
    ``1 + 4/27`` at ``t = 2/3`` (to rounding: 1e-15)."""
    for noise in (0.0, 1e-15, -2.8e-19, -1e-15):
        f, g = _flat_start(noise)
        case, ta, tb = np.zeros(1, np.int64), np.zeros(1), np.ones(1)
        value, t_at = hermite.interval_maxima(
            case, ta, tb, [np.array([x]) for x in f], [np.array([x]) for x in g], 1
        )
        np.testing.assert_allclose(value, 1.0 + 4.0 / 27.0, rtol=1e-15)
        np.testing.assert_allclose(t_at, 2.0 / 3.0, rtol=1e-15)  # a simple root of p'
        # the same on a sampled grid (refined_max): samples at 0 and 1
        t = np.array([[0.0, 1.0]])
        derivs = [np.array([[a, b]]) for a, b in zip(f, g, strict=True)]
        value, t_at = hermite.refined_max(t, derivs, np.ones((1, 2), bool))
        np.testing.assert_allclose(value, 1.0 + 4.0 / 27.0, rtol=1e-15)


def test_a_clearly_falling_start_is_not_a_candidate():
    """The flat-slope margin is rounding-sized: a start slope of -1e-6 (a real fall, with the
    rise after it still above the start) is outside it, so the interval is left to its end
    values, as before (the test is about the margin's size, not a new search)."""
    f, g = _flat_start(-1e-6)
    asked = []

    def get(side, k, r):
        asked.append(k)
        x = (f, g)[side][k]
        return np.array([x]) if r is None else np.array([x])[r]

    hermite.interval_maxima_many([(np.zeros(1, np.int64), np.zeros(1), np.ones(1), get)], 1)
    assert max(asked) == 1  # no second derivative asked: not a candidate


def test_a_flat_stretch_is_no_candidate_and_keeps_its_earliest_time():
    """A quantity that does not change (a parked load's static response: slopes of zero or
    rounding noise at both ends of every interval) has its maximum at its first sample: no
    interval of the stretch is searched, so the time is not moved into the stretch."""
    n = 40
    case = np.zeros(n, np.int64)
    ta = np.linspace(0.0, 3.9, n)
    tb = ta + 0.1
    rng = np.random.default_rng(2)
    noise = rng.normal(scale=1e-17, size=(2, n))  # rounding noise on the zero slopes
    asked = []

    def get(side, k, r):
        asked.append(k)
        x = np.ones(n) if k == 0 else (noise[side] if k == 1 else np.zeros(n))
        return x if r is None else x[r]

    ((value, t_at),) = hermite.interval_maxima_many([(case, ta, tb, get)], 1)
    assert value[0] == 1.0 and t_at[0] == 0.0
    assert max(asked) == 1  # no interval's curvature was asked for: none a candidate
