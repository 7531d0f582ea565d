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

ORACLE = Path(generate.__file__).with_name("solver_oracle.npz")
RUNS = ("single", "general", "loads0", "loads1", "maps", "rk")

#: Results whose arithmetic the rewrite changed: key pattern (``{run}/{rtol}/{kind}/{name}``,
#: ``*`` for any part, ``x*`` for any part starting with ``x``) -> (tolerance, why). ``"ulps"``:
#: within 1e-12 of the array's scale (its largest magnitude): the same algorithm, rounded
#: differently; ``"time"``: a time of an extremum within 1e-6 of its time scale (a value
#: rounded differently by ``d`` moves a peak's time by about ``sqrt(2 d / |f''|)``, so values
#: within 1e-12 put their times within about 1e-6); a float: a multiple of the run's rtol
#: times the array's scale, for a result whose algorithm changed (the reason says how).
CHANGED: dict[str, tuple[float | str, str]] = {}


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


def _close(got: np.ndarray, old: np.ndarray, tol: float | str, rtol: float, key: str) -> None:
    if old.dtype.kind in "biu":  # flags, codes and counts: equal, or a stated change
        np.testing.assert_array_equal(got, old, err_msg=key)
        return
    scale = float(np.nanmax(np.abs(old), initial=0.0)) or 1.0
    atol = {"ulps": 1e-12 * scale, "time": 1e-6 * scale}.get(tol)
    if atol is None:
        atol = float(tol) * rtol * scale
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
            _close(got, old, rule[0], float(key.split("/")[1]), key)
