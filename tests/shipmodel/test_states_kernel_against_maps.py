"""The ``states`` kernel (DOP853 stepping the state, :mod:`shipmodel.solver.kernels.states`)
against the ``maps`` kernel (the same DOP853 steps as affine step maps, whose results the
references of the radiation and sprung tests hold): for a linear system the two are the same
step, ``y + h sum b_i K_i = Phi [y, 1]`` in exact arithmetic, so they agree to rounding.

Forced on every linear piece (``kernel="maps"`` and ``kernel="states"``: the same pieces, the
same step counts), on the Cummins cases (the exact three-resonator kernel on the paper's ship:
a mass, a force, a heavy mass losing contact beside a force; the Table 1 hull's fit of order
16 at three speeds, ``d = 20``), the landings of :mod:`tests.oracle.sprung_cases` (touch-down,
bounces, several loads, a launch, a loss of contact, an unsprung impact: events located on
each kernel's samples) and the paper's model (``d = 4``). Tolerances, per quantity of the
results (every metric, per-load metric, series and per-load series), against its largest
magnitude over the batch: values 1e-11 (measured at most 4e-15 on the radiation cases and the
paper's, 7e-14 on the landings: rounding, amplified a little by the events' roots); the
times of the extrema (``t_*``, ``tau_*``, which a flat peak defines only to the square root
of its value's rounding) 1e-8 (measured 1e-14, and 5.2e-12 for a gear force's peak); counts,
flags and step numbers exactly; the time of a contact force's minimum only where that
minimum is not zero (a bouncing wheel's is zero at each lift-off, to rounding: which one is
reported is rounding's choice). ``auto`` with its
choice per piece (:func:`shipmodel.solver.kernels.states.longest`) gives a case alone what it
gives in a batch, bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from shipmodel import LoadCases, SolverSettings, paper_ship, solve
from shipmodel.loads import DeckLoad
from shipmodel.radiation_block import with_radiation
from tests.oracle.generate_cummins import TABLE1_MASS, exact_model, paper_cases
from tests.oracle.sprung_cases import CASES, RTOL
from tests.oracle.table1 import table1_ship_and_fit

SHIP = paper_ship()
TAU = np.linspace(0.0, 2.0, 41)
VALUE_TOL = 1e-11
TIME_TOL = 1e-8


def _table1():
    return table1_ship_and_fit()


def _radiation_cases() -> LoadCases:
    lc = LoadCases.from_cases(SHIP, list(paper_cases().values()))
    return with_radiation(lc, exact_model())


def _table1_cases() -> LoadCases:
    ship, model = _table1()
    v0 = np.array([0.3, 1.0, 2.5]) * np.sqrt(ship.L * ship.g0)
    lc = LoadCases.from_cases(ship, [[DeckLoad("mass", TABLE1_MASS, 0.0, v0=v)] for v in v0])
    return with_radiation(lc, model)


def _landing_cases() -> LoadCases:
    return LoadCases.from_cases(SHIP, list(CASES.values()))


def _paper_cases() -> LoadCases:
    loads = [[DeckLoad("mass", 10.0, 0.0, v0=v)] for v in (5.0, 20.0, 60.0)]
    loads.append([DeckLoad("mass", 10.0, 2.0, a=20.0, t_start=0.5, h=1.0, driven=True)])
    return LoadCases.from_cases(SHIP, loads)


BUILDS = {"radiation": _radiation_cases, "table1": _table1_cases, "landings": _landing_cases,
          "paper": _paper_cases}  # fmt: skip


def _fields(res):
    """Every array of the results, by a name that says where it came from."""
    out = {f"metrics/{k}": v for k, v in res.metrics.items()}
    out.update({f"load_metrics/{k}": v for k, v in res.load_metrics.items()})
    out.update({f"series/{k}": v for k, v in res.series.items()})
    out.update({f"load_series/{k}": v for k, v in res.load_series.items()})
    return out


@pytest.mark.parametrize("name", list(BUILDS))
@pytest.mark.slow
def test_states_equal_the_maps_to_rounding(name):
    lc = BUILDS[name]()
    settings = SolverSettings(rtol=RTOL)
    maps = _fields(solve(lc, settings, TAU, kernel="maps"))
    states = _fields(solve(lc, settings, TAU, kernel="states"))
    assert maps.keys() == states.keys()
    for key, want in maps.items():
        got = states[key]
        want, got = np.asarray(want), np.asarray(got)
        if want.dtype.kind != "f":  # counts, flags, phases, step numbers
            np.testing.assert_array_equal(got, want, err_msg=key)
            continue
        np.testing.assert_array_equal(np.isnan(got), np.isnan(want), err_msg=key)
        ok = np.isfinite(want)
        if key == "metrics/tau_P_min":  # a minimum of zero (to rounding) is reached at every
            # lift-off of a bouncing wheel: its time is any of them, rounding picks one
            ok &= np.abs(maps["metrics/P_min_ratio"]) > 1e-12
        if not ok.any():
            continue
        scale = max(float(np.abs(want[ok]).max()), 1e-300)
        leaf = key.split("/")[1]
        tol = TIME_TOL if leaf.startswith(("t_", "tau_")) else VALUE_TOL
        assert_allclose(got[ok], want[ok], rtol=0, atol=tol * scale, err_msg=key)


@pytest.mark.parametrize("name", ["table1", "landings"])
@pytest.mark.slow
def test_a_case_alone_gets_what_it_gets_in_the_batch(name):
    """``auto`` (the states kernel for the short pieces with blocks, the maps for the long
    ones, by each piece's own step count): every case alone, bit for bit its batch's."""
    lc = BUILDS[name]()
    settings = SolverSettings(rtol=RTOL)
    whole = _fields(solve(lc, settings, TAU))
    for i in range(len(lc)):
        alone = _fields(solve(lc.take(np.array([i])), settings, TAU))
        for key, v in alone.items():
            v = np.asarray(v)
            w = np.asarray(whole[key])[i : i + 1]
            if key.startswith("load_"):  # the batch's loads padded beyond the case's own
                w = w[:, : v.shape[1]]
            np.testing.assert_array_equal(v, w, err_msg=f"{key} case {i}")
