"""The migration harness of the one-driver rewrite (issue #21): the solver against the results
of both solvers before it, ``tests/oracle/solver_oracle.npz`` (written by
``python -m tests.oracle.generate`` from the code of the commit it records, see that script:
the one-load and the several-loads drivers, every test case of both, each kernel).

This is a regression guard, not an accuracy oracle (the other tests hold the solver to exact
solutions and to DOP853 at tight rtol). Every result is compared bit for bit, except those
listed in ``CHANGED``, whose computation the rewrite changed: each with its tolerance and the
reason, in the units of ``_close``.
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
RUNS = ("single", "general", "loads0", "loads1", "maps", "rk")

#: Results whose arithmetic the rewrite changed: key pattern (``{run}/{rtol}/{kind}/{name}``,
#: ``*`` for any part, ``x*`` for any part starting with ``x``) -> (tolerance, why). ``"ulps"``:
#: within 1e-12 of the array's scale (its largest magnitude): the same algorithm, rounded
#: differently; ``"steps"``: a step count, equal except for the cases that lose contact; a
#: float: a multiple of the run's rtol times the array's scale, for a result whose algorithm
#: changed (the reason says how, and what was measured).
_PAPER = (
    "the paper's model through the one driver: the same step rule, samples and refinement, "
    "the arithmetic in physical time (t, not tau) with the static state by Cramer's rule, the "
    "derivatives by Leibniz's rule and the quasi-static envelope refined on the records "
    "instead of in closed form (measured: 6.5e-14 of the scale at most, on tau_P_min)"
)
_COUNT = (
    "one count of the steps for every case: those taken up to the loss of contact and on "
    "the bare hull until the load's departure, not the contact phase planned"
)
_SERIES = (
    "the paper's model's contact force from the equations at the interpolated state, as for "
    "every case, instead of the septic Hermite interpolant of its samples, and the step of a "
    "loss of contact interpolated on its whole step (measured: 0.19 rtol at rtol 1e-8, 0.78 "
    "at 1e-11, on P)"
)
_EXACT = (
    "the pieces with constant coefficients evaluated exactly (the modal form of their matrix) "
    "instead of by the septic Hermite interpolant of their samples (measured: 4e-3 rtol)"
)
_KINDS = ("series", "load_series")
CHANGED: dict[str, tuple[float | str, str]] = {
    "single/*/metrics/n_steps": ("steps", _COUNT),
    "single/*/metrics/*": ("ulps", _PAPER),
    "single/*/series/*": (1.0, _SERIES),
    # the random mixtures hold cases of the paper's model
    "loads0/*/metrics/*": ("ulps", _PAPER),
    "loads0/*/load_metrics/*": ("ulps", _PAPER),
    "loads0/*/load_series/P": ("padding", _SERIES + "; " + _EXACT + "; and the padding loads "
                               "of the paper's cases 0, as every case's, not NaN"),  # fmt: skip
    **{f"loads0/*/{kind}/*": (1.0, _SERIES + "; " + _EXACT) for kind in _KINDS},
    **{f"{run}/*/{kind}/*": (0.01, _EXACT) for run in ("general", "rk") for kind in _KINDS},
}


def _rule(key: str) -> tuple[float | str, str] | None:
    parts = key.split("/")
    for pattern, rule in CHANGED.items():
        pat = pattern.split("/")
        if len(pat) == len(parts) and all(
            p == k or p == "*" or (p.endswith("*") and k.startswith(p[:-1]))
            for p, k in zip(pat, parts, strict=True)
        ):
            return rule
    return None


def _close(got, old, tol: float | str, rtol: float, key: str, oracle: dict) -> None:
    if tol == "steps":  # the cases that lose contact count their steps anew
        sep = oracle[key.replace("/n_steps", "/separated")]
        np.testing.assert_array_equal(got[~sep], old[~sep], err_msg=key)
        return
    if old.dtype.kind in "biu":  # flags and codes: equal
        np.testing.assert_array_equal(got, old, err_msg=key)
        return
    if tol == "padding":  # NaN may have become 0; the rest as the series
        old = np.where(np.isnan(old) & (got == 0.0), 0.0, old)
        tol = 1.0
    scale = float(np.nanmax(np.abs(old), initial=0.0)) or 1.0
    atol = 1e-12 * scale if tol == "ulps" else float(tol) * rtol * scale
    np.testing.assert_allclose(got, old, rtol=0, atol=atol, equal_nan=True, err_msg=key)


@pytest.fixture(scope="module")
def results():
    with np.load(ORACLE) as f:
        oracle = {k: f[k] for k in f.files if k != "commit"}
    return oracle, generate.compute()


def test_the_oracle_covers_both_drivers_and_every_kernel(results):
    oracle, new = results
    assert set(oracle) <= set(new)  # the solver may add results, never drop one
    assert {k.split("/")[0] for k in oracle} == set(RUNS)


@pytest.mark.parametrize("run", RUNS)
def test_the_solver_reproduces_the_results_before_the_rewrite(results, run):
    oracle, new = results
    for key in sorted(k for k in oracle if k.startswith(run + "/")):
        old, got = oracle[key], np.asarray(new[key])
        assert got.shape == old.shape and got.dtype == old.dtype, key
        rule = _rule(key)
        if rule is None:
            np.testing.assert_array_equal(got, old, err_msg=key)
        else:
            _close(got, old, rule[0], float(key.split("/")[1]), key, oracle)
