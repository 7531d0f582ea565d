"""The radiation states' step rate (:func:`shipmodel.radiation_block.step_rates`: each pole's
modulus weighted by its mode's share of the hull's response) against independent routes:

- the rate of a one-pole realisation in closed form (its residue ``Cr Br``, the hull's
  frequency from ``scipy.linalg.eigvals``), in each of the rule's three regimes (a share
  of one or more: the pole's modulus; a small one: the stability bound; in between);
- the modal residues of the Table 1 fit rebuild its kernel ``Kr(t) = Cr exp(Ar t) Br``
  (``scipy.linalg.expm``) to 1e-10 of its largest entry (rounding of an eigendecomposition
  of order 16, measured 4e-14);
- the solver with that rate, a moving mass on the Table 1 hull at a slow and a moderate
  speed (where the step count matters: the slow passage is hundreds of steps), against the
  augmented state by ``solve_ivp`` at rtol 1e-11 (:func:`shipmodel.reference_cummins.
  solve_reference_cummins`): the state's series and the contact force within 2 rtol of
  their scales, the tolerance of test_radiation_block_against_references (measured at
  rtol 1e-8: at most 0.13 rtol, ``zdot``, the same as with the poles' moduli as the rate),
  in fewer steps than the poles' moduli give (91 against 128 at 0.15 sqrt(L g0), 16
  against 23 at 1.0);
- a realisation of one fast pole (40 rad/s) whose mode dominates the hull's response (share
  10): the rule keeps the pole's modulus, and the solver meets the same 2 rtol against the
  same reference, where a rule that ignored the poles (the hull's rate alone) misses it by
  far (measured: 0.25 rtol in 725 steps against 347 rtol in 32): so the comparison above can
  tell an under-resolved mode.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
import scipy.linalg
from numpy.testing import assert_allclose

from shipmodel import LoadCases, SolverSettings, paper_ship, solve
from shipmodel.loads import DeckLoad
from shipmodel.radiation import (
    RadiationModel,
    Realisation,
)
from shipmodel.radiation_block import (
    PAD_RATE,
    STABLE_FRACTION,
    modal_residues,
    step_rates,
    with_radiation,
)
from shipmodel.reference_cummins import solve_reference_cummins
from tests.oracle.table1 import table1_ship_and_fit

SHIP = paper_ship()
RTOL = 1e-8


@pytest.fixture(scope="module")
def table1():
    """The Table 1 hull (its stored ship fields) and the fit of its stored strip table."""
    return table1_ship_and_fit()


@pytest.mark.parametrize("gain", [1e3, 1e-1, 1e-9])
def test_one_pole_s_rate_in_closed_form(gain):
    p = 7.0
    M = np.array([[300.0, -20.0], [-20.0, 9000.0]])
    K = np.array([[SHIP.c, -SHIP.g], [-SHIP.G, SHIP.C]])
    w_h = float(np.sqrt(np.abs(scipy.linalg.eigvals(np.linalg.solve(M, K))).max()))
    b, c = np.array([[1.0, 0.5]]), gain * np.array([[200.0], [-3000.0]])
    model = SimpleNamespace(Ar=np.array([[-p]]), Br=b, Cr=c, M_inf=M)
    lc = LoadCases.from_cases(SHIP, [[DeckLoad("mass", 10.0, 0.0, v0=20.0)]])
    residue = np.abs(c @ b)  # Kr(t) = Cr Br exp(-p t): the mode's residue
    share = (residue / np.sqrt(np.outer(np.diag(M), np.diag(M)))).max() / (p * w_h)
    want = max(p * min(1.0, max(share**0.125, STABLE_FRACTION)), STABLE_FRACTION * PAD_RATE)
    assert_allclose(step_rates([model], lc), [want], rtol=1e-12)
    regime = {1e3: p, 1e-9: STABLE_FRACTION * p}.get(gain)
    if regime is None:
        assert STABLE_FRACTION * p < want < p
    else:
        assert_allclose(want, regime, rtol=1e-12)


def test_modal_residues_rebuild_the_fitted_kernel(table1):
    _, model = table1
    lam, R = modal_residues(model)
    for t in (0.0, 0.1, 0.7, 3.0):
        want = model.Cr @ scipy.linalg.expm(model.Ar * t) @ model.Br
        got = np.einsum("k,kij->ij", np.exp(lam * t), R)
        scale = np.abs(model.Cr @ model.Br).max()
        assert_allclose(got.real, want, rtol=0, atol=1e-10 * scale, err_msg=f"t = {t}")
        assert_allclose(got.imag, 0.0, atol=1e-10 * scale)


@pytest.mark.parametrize("v0_norm", [0.15, 1.0])
def test_the_step_rate_meets_rtol_against_the_augmented_state_reference(table1, v0_norm):
    ship, model = table1
    v0 = v0_norm * np.sqrt(ship.L * ship.g0)
    lc = with_radiation(
        LoadCases.from_cases(ship, [[DeckLoad("mass", 10.0, 0.0, v0=v0)]]), model
    )
    block = lc.blocks[-1]
    assert block.step_rate[0] < block.rho[0]  # the rule acts here
    res = solve(lc, SolverSettings(rtol=RTOL), np.linspace(0.0, 1.0, 21))
    s = res.series
    ref = solve_reference_cummins(ship, model, [DeckLoad("mass", 10.0, 0.0, v0=v0)],
                                  times=s["t"][0], t_end=float(res.metrics["t_end"][0]),
                                  rtol=1e-11)  # fmt: skip
    for k in ("z", "theta", "zdot", "thetadot"):
        want = getattr(ref, k)
        assert_allclose(s[k][0], want, rtol=0, atol=2 * RTOL * np.abs(want).max(), err_msg=k)
    assert_allclose(res.load_series["P"][0, 0], ref.P[0], rtol=0,
                    atol=2 * RTOL * 10.0 * ship.g0)  # fmt: skip
    block.step_rate = block.rho.copy()  # the poles' moduli: more steps
    assert solve(lc, SolverSettings(rtol=RTOL)).metrics["n_steps"][0] > res.metrics["n_steps"][0]


@pytest.mark.slow
def test_a_dominant_fast_mode_keeps_its_pole_as_the_rate_and_the_reference_sees_why(table1):
    ship, base = table1
    p, share = 40.0, 10.0
    M = base.M_inf
    K = np.array([[ship.c, -ship.g], [-ship.G, ship.C]])
    w_h = float(np.sqrt(np.abs(scipy.linalg.eigvals(np.linalg.solve(M, K))).max()))
    gain = share * p * w_h * M[0, 0]  # Kr = gain exp(-p t) on heave: B(w) > 0, passive
    model = RadiationModel(Ah_inf=base.Ah_inf, Mb=base.Mb, realisation=Realisation(
        np.array([[-p]]), np.array([[1.0, 0.0]]), np.array([[gain], [0.0]])))  # fmt: skip
    v0 = 0.3 * np.sqrt(ship.L * ship.g0)
    load = [DeckLoad("mass", 10.0, 0.0, v0=v0)]
    lc = with_radiation(LoadCases.from_cases(ship, [load]), model)
    block = lc.blocks[-1]
    assert_allclose(block.step_rate, [p], rtol=1e-12)  # share >= 1: the pole's modulus
    errors = []
    for rate in (block.step_rate.copy(), np.zeros(1)):  # the rule, then the hull's rate alone
        block.step_rate = rate
        res = solve(lc, SolverSettings(rtol=RTOL), np.linspace(0.0, 1.0, 21))
        ref = solve_reference_cummins(ship, model, load, times=res.series["t"][0],
                                      t_end=float(res.metrics["t_end"][0]), rtol=1e-11)  # fmt: skip
        errors.append(max(
            np.abs(res.series[k][0] - getattr(ref, k)).max() / np.abs(getattr(ref, k)).max()
            for k in ("z", "theta", "zdot", "thetadot")
        ) / RTOL)  # fmt: skip
    assert errors[0] <= 2.0, errors  # the rule: within 2 rtol, as above
    assert errors[1] > 10.0, errors  # ignoring the pole: the reference sees it
