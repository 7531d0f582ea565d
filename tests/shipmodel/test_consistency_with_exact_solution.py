"""The moving force against two independent routes: the reference integrator, and the
closed-form quasi-static and static solutions; and the batch integrator's convergence order."""

from __future__ import annotations

import numpy as np
import pytest

from shipmodel import (
    CaseArrays,
    MovingLoad,
    SolverSettings,
    paper_ship,
    solve_batch,
    solve_reference,
    static_equilibrium,
)
from shipmodel.model import accelerations, natural_frequencies

SHIP = paper_ship()
V_REF = float(np.sqrt(SHIP.L * SHIP.g0))
TAU = np.linspace(0.0, 2.0, 97)


@pytest.mark.parametrize("v_norm", [0.05, 0.3, 1.0, 4.0])
@pytest.mark.parametrize("x0", [0.0, 7.5])
def test_moving_force_series_match_reference(v_norm, x0):
    """Exact (matrix exponential) vs DOP853 at rtol 1e-13: states within 1e-10 of their scale
    (the static heave and pitch; velocities times the highest natural frequency)."""
    load = MovingLoad("force", 10.0, x0, v_norm * V_REF)
    batch = solve_batch(CaseArrays.from_cases(SHIP, [load]), tau=TAU).series
    ref = solve_reference(SHIP, load, tau=TAU, rtol=1e-13).series
    z_st, th_st = static_equilibrium(SHIP, load.m, load.x0)
    w = float(natural_frequencies(SHIP)[1])
    for name, scale in (("z", z_st), ("theta", th_st), ("zdot", z_st * w), ("thetadot", th_st * w)):
        np.testing.assert_allclose(
            batch[name][0], ref[name], rtol=0, atol=1e-10 * abs(scale), err_msg=name
        )
    np.testing.assert_array_equal(batch["phase"][0], ref["phase"])


def test_moving_force_metrics_match_reference_tightly():
    """With a tight target the refined peaks of the exact solution agree to 1e-10."""
    loads = [MovingLoad("force", 10.0, 0.0, v * V_REF) for v in (0.1, 0.8, 2.5)]
    batch = solve_batch(CaseArrays.from_cases(SHIP, loads), SolverSettings(rtol=1e-11)).metrics
    for i, load in enumerate(loads):
        ref = solve_reference(SHIP, load, rtol=1e-13).metrics
        for name in ("z_max_norm", "z_max_norm_free", "theta_min_norm", "theta_absmax_norm_free"):
            np.testing.assert_allclose(batch[name][i], ref[name], rtol=1e-10, err_msg=name)


def test_initial_state_is_static_equilibrium():
    """At t = 0 the accelerations vanish and P = m g0 (eqs. 17, 20-21)."""
    for model in ("mass", "force"):
        load = MovingLoad(model, 25.0, 3.0, 15.0)
        res = solve_batch(CaseArrays.from_cases(SHIP, [load]), tau=[0.0, 0.5])
        z_st, th_st = static_equilibrium(SHIP, load.m, load.x0)
        np.testing.assert_allclose(res.series["z_norm"][0, 0], 1.0, rtol=1e-14)
        np.testing.assert_allclose(res.series["theta_norm"][0, 0], 1.0, rtol=1e-14)
        np.testing.assert_allclose(res.series["P_ratio"][0, 0], 1.0, rtol=1e-12)
        m_eff = load.m if model == "mass" else 0.0
        acc = accelerations(
            SHIP, m_eff, load.m, load.v0, SHIP.Lg - load.x0, (z_st, th_st), (0.0, 0.0)
        )
        np.testing.assert_allclose(acc, 0.0, atol=1e-12 * SHIP.g0)


def test_static_equilibrium_solves_the_stiffness_equations():
    """K q_st = m g0 [1, Lg - x0], with C (not A) in the pitch row (eq. 20 corrected)."""
    m, x0 = 10.0, np.array([0.0, 4.0, 12.0])
    z, th = static_equilibrium(SHIP, m, x0)
    np.testing.assert_allclose(SHIP.c * z - SHIP.g * th, m * SHIP.g0, rtol=1e-13)
    np.testing.assert_allclose(
        -SHIP.G * z + SHIP.C * th,
        m * SHIP.g0 * (SHIP.Lg - x0),
        rtol=1e-12,
        atol=1e-12 * m * SHIP.g0 * SHIP.L,
    )


@pytest.mark.slow
def test_quasi_static_limit():
    """v0 -> 0: the heave follows K^-1 F(t) (the static response at the load's place), with a
    lag that shrinks in proportion to v0."""
    tau = np.linspace(0.1, 0.9, 9)
    errors = []
    for v_norm in (2e-3, 1e-3):
        load = MovingLoad("mass", 10.0, 0.0, v_norm * V_REF)
        res = solve_batch(CaseArrays.from_cases(SHIP, [load]), tau=tau)
        u = load.x0 + load.v0 * res.series["t"][0]
        z_qs, th_qs = static_equilibrium(SHIP, load.m, u)
        z_st, _ = static_equilibrium(SHIP, load.m, load.x0)
        errors.append(np.max(np.abs(res.series["z"][0] - z_qs)) / z_st)
    assert errors[0] < 1e-2
    np.testing.assert_allclose(errors[0] / errors[1], 2.0, rtol=0.1)  # first order in v0


def test_small_mass_limit():
    """m -> 0: the normalised moving-mass response tends to the moving force's, at a rate
    proportional to m."""
    diffs = []
    for ratio in (1e-3, 1e-4):
        loads = [MovingLoad(mod, ratio * SHIP.a, 0.0, 0.8 * V_REF) for mod in ("mass", "force")]
        met = solve_batch(CaseArrays.from_cases(SHIP, loads)).metrics
        diffs.append(
            max(
                abs(met[k][0] - met[k][1])
                for k in ("z_max_norm", "theta_absmax_norm", "z_max_norm_free")
            )
        )
        assert abs(met["P_min_ratio"][0] - 1.0) < 50 * ratio
    assert diffs[1] < 20 * 1e-4  # O(m/a): at m/a = 0.06 the paper's case differs by ~0.5
    np.testing.assert_allclose(diffs[0] / diffs[1], 10.0, rtol=0.1)


def test_integrator_converges_at_eighth_order():
    """Doubling the steps divides the error by about 2^8: fixed-step DOP853, states compared at
    the sample instants tau = k/8 (no interpolation) with the reference at rtol 1e-13."""
    load = MovingLoad("mass", 30.0, 0.0, 0.4 * V_REF)
    tau = np.arange(9) / 8.0
    ref = solve_reference(SHIP, load, tau=tau, rtol=1e-13).series
    cases = CaseArrays.from_cases(SHIP, [load])
    errors = []
    for n in (8, 16, 32):
        s = solve_batch(cases, SolverSettings(fixed_steps=n), tau=tau).series
        errors.append(np.max(np.abs(s["z"][0] - ref["z"])) / abs(s["z"][0, 0]))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] < 1e-11
    assert 7.0 < orders[-1] < 9.5, (errors, orders)
    assert orders[0] > 6.0, (errors, orders)


@pytest.mark.slow
def test_accuracy_target_is_met_and_followed():
    """The per-case step choice meets the target, and a tighter target gives more steps."""
    load = MovingLoad("mass", 10.0, 0.0, 0.05 * V_REF)  # slow: many natural periods
    ref = solve_reference(SHIP, load).metrics
    prev = 0
    for rtol in (1e-6, 1e-8, 1e-10):
        met = solve_batch(CaseArrays.from_cases(SHIP, [load]), SolverSettings(rtol=rtol)).metrics
        assert met["n_steps"][0] > prev
        prev = met["n_steps"][0]
        for name in ("z_max_norm", "theta_absmax_norm", "P_min_ratio"):
            assert abs(met[name][0] - ref[name]) <= rtol * abs(ref[name]) * 10, (rtol, name)


def test_step_exponential_matches_scipy_expm():
    """The vectorised scaling-and-squaring Taylor exponential against scipy.linalg.expm, for
    step maps of small norm and for large ones that need many squarings."""
    import scipy.linalg

    from shipmodel import step_exponential

    rng = np.random.default_rng(7)
    for scale in (0.05, 0.5, 3.0, 40.0):
        a = rng.normal(size=(50, 6, 6)) * scale / 6
        mine = step_exponential(a.transpose(1, 2, 0)).transpose(2, 0, 1)
        ref = scipy.linalg.expm(a)
        np.testing.assert_allclose(mine, ref, rtol=1e-12, atol=1e-13 * np.abs(ref).max())


def test_quasi_static_envelope_is_the_largest_static_response_along_the_deck():
    """Brute force over 2001 load positions against the closed form (ends of the path)."""
    from shipmodel.model import quasi_static_envelope

    for x0 in (0.0, 5.0, 12.0):
        u = np.linspace(x0, SHIP.L, 2001)
        z, th = static_equilibrium(SHIP, 10.0, u)
        z_env, th_env = quasi_static_envelope(SHIP, 10.0, x0)
        np.testing.assert_allclose(z_env, np.max(z / z[0]), rtol=1e-13)
        np.testing.assert_allclose(th_env, np.max(np.abs(th / th[0])), rtol=1e-13)
