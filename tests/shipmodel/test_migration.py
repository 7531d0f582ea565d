"""The migration harness of the solver rewrite (issue #12): the solvers against their own
results before the rewrite, ``tests/oracle/solver_oracle.npz`` (written by
``python -m tests.oracle.generate`` at the commit it records, see that script).

This is a regression guard, not an accuracy oracle (the other tests hold the solvers to exact
solutions and to DOP853 at tight rtol). Where the arithmetic of a result is unchanged the
comparison is bit for bit; where the rewrite changed how a result is computed, the tolerance
and the reason are given in ``CHANGED`` below.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.oracle import generate

#: Every test here starts Python processes or solves tight-tolerance references: make test
#: runs them, make check does not.
pytestmark = pytest.mark.slow

ORACLE = Path(generate.__file__).with_name("solver_oracle.npz")

# Results whose computation the rewrite changed: key pattern (``{solver}/{rtol}/{kind}/{name}``,
# ``*`` for any part) -> (tolerance, why). A float tolerance is a multiple of the solver's rtol
# times the result's scale (its largest magnitude); "time" is 1e-5 of t1; "ulps" 1e-14
# relative; "rounding" 1e-13 of the result's scale; None: not compared.
# Every other result is compared bit for bit.
_EXTREMA = "extrema refined by Hermite interpolation with derivatives from the equations "
_EXTREMA += "instead of golden-section search on the DOP853 dense output"
_EXACT = "pieces with constant coefficients (no mass moving on the deck) solved exactly and "
_EXACT += "interpolated by septic Hermite, instead of DOP853 steps; both within rtol of the truth"
_TIMES = "the time of an extremum is ill-conditioned (error ~ sqrt of the value's); compared "
_TIMES += "where the extremum is not the initial static value (a flat stretch puts it anywhere)"
_MAPS = "pieces with moving masses by vectorised DOP853 step maps and septic Hermite between "
_MAPS += "samples, instead of the DOP853 loop with its dense output"
_ROOTS = "loss of contact by the root of the Hermite interpolant of the contact force "
_ROOTS += "instead of bisection on the DOP853 dense output; the departures' times to rounding"
_MODAL = "the exact free vibration evaluated in the bare hull's modal form, not by expm"
_POLISH = "the roots of the Hermite refinement polished to rounding (converged Newton steps "
_POLISH += "kept), and an end slope within rounding of zero taken as flat in the test for a peak"
_VALUES = [
    "z_max_norm",
    "z_max_norm_free",
    "theta_max_norm",
    "theta_min_norm",
    "theta_absmax_norm",
    "theta_absmax_norm_free",
    "P_min_ratio",
    "P_max_ratio",
    "z_qs_max_norm",
    "theta_qs_absmax_norm",
]
CHANGED: dict[str, tuple[float | str | None, str]] = {
    **{f"loads*/*/metrics/{k}": (1.0, _EXTREMA + "; " + _EXACT + "; " + _MAPS) for k in _VALUES},
    # the step maps take the Hermite spacing where it is tighter than DOP853's (at rtol
    # 1e-11), so the contact forces' extrema move within the accuracy target (measured 0.47
    # rtol at rtol 1e-11, 0.03 rtol at 1e-8)
    **{
        f"loads*/*/load_metrics/{k}": (1.0, _EXTREMA + "; " + _MAPS)
        for k in ("P_min_ratio", "P_max_ratio")
    },
    # the series between samples by the Hermite interpolant instead of the dense output: the
    # contact force of case 5 (a 50 slug mass at 60 ft/s) is 0.39 rtol from DOP853 at rtol
    # 1e-13 (the old dense output 0.06), within the target; the difference is 0.33 rtol
    **{
        f"loads*/*/{kind}/*": (1.0, _EXACT + "; " + _MAPS)
        for kind in ("series", "load_series")
    },
    **{f"loads*/*/metrics/{k}": ("time", _TIMES) for k in ("tau_z_max", "tau_theta_absmax")},
    "loads*/*/metrics/tau_P_min": ("time", _TIMES),
    "loads*/*/metrics/n_steps": (None, "an exact piece counts its samples, not DOP853 steps"),
    # a loss of contact is the root of the septic Hermite interpolant of P_i (derivatives
    # from the equations) instead of bisection on the DOP853 dense output: a simple root,
    # well conditioned, so both are within a few rtol of the truth (measured: 1.2e-9
    # relative at rtol 1e-8); a departure over the bow or stern is unchanged to rounding
    **{
        f"loads*/*/{kind}/{k}": (10.0, _ROOTS)
        for kind in ("metrics", "load_metrics")
        for k in ("t_sep", "tau_sep")
    },
    **{f"loads*/*/load_metrics/{k}": (10.0, _ROOTS) for k in ("t_leave", "tau_leave")},
    # the one-load series of the phases with constant coefficients (the free vibration, the
    # moving force) in the modal form of the bare hull instead of scipy.linalg.expm at every
    # sample: the same exact solution, rounded differently (measured: 1.1e-14 of the scale
    # at most, on thetadot); the moving mass's contact phase and P are unchanged, bit for bit
    **{
        f"single/*/series/{k}": ("rounding", _MODAL)
        for k in ("z", "theta", "zdot", "thetadot", "z_norm", "theta_norm")
    },
    # the root polishing of every refined extremum and crossing takes a converged Newton step
    # (it refused a step onto the bracket's end it had just set and fell back to midpoints,
    # leaving roots up to 1e-5 of an interval off: extrema off by up to 2e-11 relative, at
    # rtol 1e-11 about 2 rtol, crossings' times by 1e-7 of a step); measured here: one
    # P_max_ratio moved by 2.2e-16 (compared to rounding: 1e-13 of the scale)
    **{f"single/*/metrics/{k}": ("rounding", _POLISH) for k in _VALUES},
    **{f"single/*/metrics/{k}": ("time", _POLISH) for k in ("tau_z_max", "tau_theta_absmax")},
    "single/*/metrics/tau_P_min": ("time", _POLISH),
}
# the value whose flat stretch makes the time of its extremum arbitrary
_TIME_OF = {
    "tau_z_max": "z_max_norm",
    "tau_theta_absmax": "theta_absmax_norm",
    "tau_P_min": "P_min_ratio",
}


def _rule(key: str):
    parts = key.split("/")
    for pattern, (tol, _) in CHANGED.items():
        pat = pattern.split("/")
        if len(pat) == len(parts) and all(
            p == k or p == "*" or (p.endswith("*") and k.startswith(p[:-1]))
            for p, k in zip(pat, parts, strict=True)
        ):
            return True, tol
    return False, None


@pytest.fixture(scope="module")
def results():
    with np.load(ORACLE) as f:
        oracle = {k: f[k] for k in f.files if k != "commit"}
    return oracle, generate.compute()


def test_the_oracle_covers_both_solvers(results):
    oracle, new = results
    assert set(oracle) == set(new)
    assert {k.split("/")[0] for k in oracle} == {"single", "loads0", "loads1"}


# The one-load step rule now tightens a heavy fast mass's target by its contact force's gain
# (shipmodel.batch.steps_for): the cases of SINGLES whose step count changed for it (the mass
# that loses contact, 0.3 a at 3 sqrt(L g0)) moved by the old result's own error, 4 rtol on
# P_max_ratio and up to 30 rtol on the contact-force series at rtol 1e-8 (measured against
# DOP853 at rtol 1e-13 in tests/shipmodel/test_step_rule_mixtures.py); every other case is
# still compared bit for bit.
_RESTEPPED = 100.0


def _restepped(oracle, new, key) -> np.ndarray | None:
    """The cases of a one-load result whose step count the new rule changed, or None."""
    if not key.startswith("single/"):
        return None
    steps = "/".join(key.split("/")[:2]) + "/metrics/n_steps"
    return np.asarray(new[steps]) != oracle[steps]


@pytest.mark.parametrize("solver", ["single", "loads0", "loads1"])
def test_the_solvers_reproduce_their_results_before_the_rewrite(results, solver):
    oracle, new = results
    for key in sorted(k for k in oracle if k.startswith(solver + "/")):
        old, got = oracle[key], np.asarray(new[key])
        assert got.shape == old.shape and got.dtype == old.dtype, key
        moved = _restepped(oracle, new, key)
        if moved is not None and moved.any():
            assert moved.sum() <= 1, key  # only the heavy fast case of SINGLES
            if not key.endswith("/n_steps"):
                rtol = float(key.split("/")[1])
                scale = float(np.nanmax(np.abs(old[moved]), initial=0.0)) or 1.0
                atol = _RESTEPPED * rtol * scale if "tau" not in key else 1e-5
                np.testing.assert_allclose(
                    got[moved], old[moved], rtol=0, atol=atol, equal_nan=True, err_msg=key
                )
            old, got = old[~moved], got[~moved]
        changed, tol = _rule(key)
        if not changed or (old.dtype.kind in "biu" and tol is not None):
            np.testing.assert_array_equal(got, old, err_msg=key)
            continue
        if tol is None:
            continue
        rtol = float(key.split("/")[1])
        if tol == "ulps":  # 1e-14 relative: a few units in the last place
            np.testing.assert_allclose(got, old, rtol=1e-14, equal_nan=True, err_msg=key)
            continue
        if tol == "rounding":  # the same exact solution, rounded differently
            scale = float(np.nanmax(np.abs(old), initial=0.0)) or 1.0
            np.testing.assert_allclose(got, old, rtol=0, atol=1e-13 * scale, err_msg=key)
            continue
        if tol == "time":
            value = oracle[key.replace(key.split("/")[-1], _TIME_OF[key.split("/")[-1]])]
            if moved is not None and moved.any():  # the cases compared above left out
                value = value[~moved]
            keep = np.abs(value - 1.0) > 1e-9
            np.testing.assert_allclose(got[keep], old[keep], rtol=0, atol=1e-5, err_msg=key)
            continue
        scale = float(np.nanmax(np.abs(old), initial=0.0)) or 1.0
        atol = tol * rtol * scale
        np.testing.assert_allclose(got, old, rtol=0, atol=atol, equal_nan=True, err_msg=key)
