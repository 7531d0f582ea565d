"""The production solver with the Cummins equation (:mod:`shipmodel.radiation_block`) against
the independent references of :mod:`shipmodel.reference_cummins`, stored by
``tests/oracle/generate_cummins.py`` (``cummins_reference.npz``), and against closed forms.

Oracles:
- (a), the augmented state by ``solve_ivp`` at rtol 1e-11, with the exact three-resonator
  kernel on the paper's ship: a moving mass and a moving force (contact phase and free
  vibration: series and refined peaks), a heavy fast mass that loses contact beside a force
  running aft (series, contact forces, the instant of separation);
- (b), the frequency domain with the tabulated ``Ah(w)``, ``Bh(w)`` of the Table 1 hull by
  strip theory and no fit: a moving force, solved with the fit of that table;
- (c), the direct convolution of the same table's ``Kr`` (no fit): a moving mass;
- the matrix exponential of the enlarged first-order system (``scipy.linalg.expm``, the
  particular solution by ``numpy.linalg.solve``): the constant pieces are exact.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
from numpy.testing import assert_allclose

from shipmodel import LoadCases, ShipParameters, SolverSettings, paper_ship, solve
from shipmodel.loads import DeckLoad
from shipmodel.model import stiffness_entries
from shipmodel.radiation import (
    COLUMNS,
    RadiationModel,
    Realisation,
    radiation_data_from_table,
    radiation_model,
)
from shipmodel.radiation_block import PAD_RATE, RadiationBlock, radiation_block, with_radiation
from tests.oracle.generate_cummins import (
    METRIC_KEYS,
    TABLE1_MASS,
    TABLE1_V0_NORM,
    TAU,
    exact_model,
    paper_cases,
)

SHIP = paper_ship()
EXACT = exact_model()
ORACLE = Path(__file__).parents[1] / "oracle"
RTOL = 1e-9  # the solver's target in the tests against (a)


@pytest.fixture(scope="module")
def stored():
    with np.load(ORACLE / "cummins_reference.npz") as z:
        return {k: z[k] for k in z.files}


@pytest.fixture(scope="module")
def table1(stored):
    """The Table 1 hull: its ship (hydrostatics, L, Lg, g0) and the fit of its strip table."""
    with np.load(ORACLE / "radiation_table1.npz") as z:
        tab = {k: z[k] for k in z.files}
    data = radiation_data_from_table(
        {k: tab[k] for k in COLUMNS}, body_mass=float(tab["body_mass"]),
        body_inertia=float(tab["body_inertia"]), source="table1",
    )  # fmt: skip
    fields = {k[len("ship1_") :]: float(v) for k, v in stored.items() if k.startswith("ship1_")}
    return ShipParameters(**fields), radiation_model(data)


def _solve(ship, loads, model, tau, rtol=RTOL, kernel="auto"):
    lc = with_radiation(LoadCases.from_cases(ship, [loads]), model)
    return solve(lc, SolverSettings(rtol=rtol), tau, kernel=kernel)


def _scale(x):
    return float(np.max(np.abs(x)))


@pytest.mark.parametrize("kernel", ["auto", "maps"])
@pytest.mark.parametrize("name", ["mass", "force", "several"])
def test_against_the_augmented_state_reference(stored, name, kernel):
    """Series of the contact phase and the free vibration within 2 rtol of each quantity's
    largest excursion, every contact force within 2 rtol of the load's weight, the refined
    peaks of the one-load cases within 2 rtol, the same flags of separation and its instant
    within 1e-9 s, the same end of the run (measured at rtol 1e-9: at most 0.13 rtol, the
    instant 2e-13 s). ``maps``: the step maps on every piece, the constant ones too."""
    loads = paper_cases()[name]
    ref = {k[len(f"a_{name}_") :]: v for k, v in stored.items() if k.startswith(f"a_{name}_")}
    res = _solve(SHIP, loads, EXACT, TAU, kernel=kernel)
    s = res.series
    assert_allclose(s["t"][0], ref["t"], rtol=1e-12, atol=1e-14)  # the same instants
    tol = 2 * RTOL
    for k in ("z", "theta", "zdot", "thetadot"):
        assert_allclose(s[k][0], ref[k], rtol=0, atol=tol * _scale(ref[k]), err_msg=k)
    for i, ld in enumerate(loads):
        assert_allclose(res.load_series["P"][0, i], ref["P"][i], rtol=0,
                        atol=tol * ld.m * SHIP.g0, err_msg=f"P {i}")  # fmt: skip
    lm = res.load_metrics
    assert lm["separated"][0].tolist() == ref["separated"].tolist()
    sep = ref["separated"]
    assert_allclose(lm["t_sep"][0][sep], ref["t_sep"][sep], rtol=0, atol=1e-9)
    assert_allclose(res.metrics["t_end"][0], ref["t_end"], rtol=1e-12)  # the same free window
    if len(loads) == 1:
        for k in METRIC_KEYS:
            assert_allclose(res.metrics[k][0], ref[k], rtol=tol, err_msg=k)


def test_a_moving_force_against_the_frequency_domain_without_a_fit(stored, table1):
    """The fit of the Table 1 strip table (16 states, within 2 % of ``Bh`` and ``Ah - Ah_inf``)
    against (b) with the table itself: heave, pitch and their rates within 5e-3 of their
    largest excursions (measured 1.5e-3; the fit's error on the coefficients bounds it, the
    solver's rtol 1e-8 does not show)."""
    ship, model = table1
    v0 = TABLE1_V0_NORM * np.sqrt(ship.L * ship.g0)
    res = _solve(ship, [DeckLoad("force", TABLE1_MASS, 0.0, v0=v0)], model, TAU, rtol=1e-8)
    assert_allclose(res.series["t"][0], stored["b_force_t"], rtol=1e-12)
    for k in ("z", "theta", "zdot", "thetadot"):
        want = stored[f"b_force_{k}"]
        assert_allclose(res.series[k][0], want, rtol=0, atol=5e-3 * _scale(want), err_msg=k)


def test_a_moving_mass_against_the_convolution_without_a_fit(stored, table1):
    """The fit of the Table 1 strip table against (c), the convolution of the table's ``Kr``:
    heave and pitch within 5e-3 of their largest excursions (measured 1.6e-3), the contact
    force of the contact phase within 3e-4 of the weight (measured 8e-5)."""
    ship, model = table1
    v0 = TABLE1_V0_NORM * np.sqrt(ship.L * ship.g0)
    t = stored["c_mass_t"]
    tau = t / float(stored["c_mass_t1"])
    res = _solve(ship, [DeckLoad("mass", TABLE1_MASS, 0.0, v0=v0)], model, tau, rtol=1e-8)
    assert_allclose(res.series["t"][0], t, rtol=1e-12, atol=1e-14)
    for k in ("z", "theta"):
        want = stored[f"c_mass_{k}"]
        assert_allclose(res.series[k][0], want, rtol=0, atol=5e-3 * _scale(want), err_msg=k)
    on = t < float(stored["c_mass_t1"])
    assert_allclose(res.load_series["P"][0, 0][on], stored["c_mass_P"][on], rtol=0,
                    atol=3e-4 * TABLE1_MASS * ship.g0)  # fmt: skip


def _enlarged(ship, model, load):
    """``A`` of ``y = (z, theta, z', theta', xr)`` and the forcing ``b0 + b1 t`` of a moving
    force from the coefficients of eqs. (1)-(2): ``M_inf q'' + K q + Cr xr = F(t)``,
    ``xr' = Ar xr + Br q'``."""
    n = model.order
    minv = np.linalg.inv(model.M_inf)
    k = np.array(stiffness_entries(ship), float).reshape(2, 2)
    a = np.zeros((4 + n, 4 + n))
    a[0:2, 2:4] = np.eye(2)
    a[2:4, 0:2] = -minv @ k
    a[2:4, 4:] = -minv @ model.Cr
    a[4:, 2:4], a[4:, 4:] = model.Br, model.Ar
    w = load.m * ship.g0
    b0, b1 = np.zeros(4 + n), np.zeros(4 + n)
    b0[2:4] = minv @ [w, w * (ship.Lg - load.x0)]
    b1[2:4] = minv @ [0.0, -w * load.v0]
    return a, b0, b1, k


def test_constant_pieces_are_the_exponential_of_the_enlarged_system():
    """A moving force with the exact kernel, then the free vibration: every sample against
    ``expm`` of the enlarged system and its particular solution, within 1e-10 of the scales
    (both exact: their rounding)."""
    load = DeckLoad("force", 10.0, 0.0, v0=20.0)
    res = _solve(SHIP, [load], EXACT, np.linspace(0.0, 2.0, 41), rtol=1e-8)
    a, b0, b1, k = _enlarged(SHIP, EXACT, load)
    p1 = np.linalg.solve(a, -b1)  # y_p = p0 + p1 t: A p1 = -b1, A p0 = p1 - b0
    p0 = np.linalg.solve(a, p1 - b0)
    y0 = np.zeros(a.shape[0])
    y0[:2] = np.linalg.solve(k, [load.m * SHIP.g0, load.m * SHIP.g0 * (SHIP.Lg - load.x0)])
    t1 = (SHIP.L - load.x0) / load.v0
    y1 = scipy.linalg.expm(a * t1) @ (y0 - p0) + p0 + p1 * t1
    want = np.stack([  # the force gone: the same matrix, no forcing
        scipy.linalg.expm(a * tj) @ (y0 - p0) + p0 + p1 * tj if tj <= t1
        else scipy.linalg.expm(a * (tj - t1)) @ y1
        for tj in res.series["t"][0]
    ], axis=1)  # fmt: skip
    for row, name in enumerate(("z", "theta", "zdot", "thetadot")):
        got = res.series[name][0]
        assert_allclose(got, want[row], rtol=0, atol=1e-10 * _scale(want[row]), err_msg=name)


def test_a_batch_of_orders_is_padded_with_decoupled_states():
    """Two models of different orders in one batch: the block pads the smaller with states
    ``x' = -PAD_RATE x`` seen by nothing, and each case's results are those of the case
    solved alone (within 1e-12 of the scales: the padding only enters the rounding)."""
    fast = exact_model()
    lam = 50.0  # a one-pole kernel lam B0 exp(-lam t) of the paper ship's damping
    b0 = np.array([[SHIP.b, -SHIP.e], [-SHIP.E, SHIP.B]])
    real = Realisation(-lam * np.eye(2), np.eye(2), lam * b0)
    small = RadiationModel(Ah_inf=EXACT.Ah_inf, Mb=EXACT.Mb, realisation=real)
    block = radiation_block([fast, small])
    assert isinstance(block, RadiationBlock) and block.size == 6
    assert_allclose(block.Ar[2:, 2:, 1], -PAD_RATE * np.eye(4))
    assert not block.Br[2:, :, 1].any() and not block.Cr[:, 2:, 1].any()
    load = [DeckLoad("mass", 10.0, 0.0, v0=20.0)]
    tau = np.linspace(0.0, 2.0, 21)
    both = solve(with_radiation(LoadCases.from_cases(SHIP, [load, load]), [fast, small]),
                 SolverSettings(rtol=1e-8), tau)  # fmt: skip
    for i, model in enumerate((fast, small)):
        alone = _solve(SHIP, load, model, tau, rtol=1e-8)
        for k in ("z", "theta"):
            assert_allclose(both.series[k][i], alone.series[k][0], rtol=0,
                            atol=1e-12 * _scale(alone.series[k][0]), err_msg=k)  # fmt: skip
