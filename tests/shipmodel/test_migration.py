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

ORACLE = Path(generate.__file__).with_name("solver_oracle.npz")

# key pattern (``{solver}/{rtol}/{kind}/{name}``, ``*`` for any part) -> (rtol, atol, why).
# Empty: every result is still bit for bit what the solvers gave before the rewrite.
CHANGED: dict[str, tuple[float, float, str]] = {}


def _tolerance(key: str) -> tuple[float, float] | None:
    parts = key.split("/")
    for pattern, (rtol, atol, _) in CHANGED.items():
        pat = pattern.split("/")
        if len(pat) == len(parts) and all(p in ("*", k) for p, k in zip(pat, parts, strict=True)):
            return rtol, atol
    return None


@pytest.fixture(scope="module")
def results():
    with np.load(ORACLE) as f:
        oracle = {k: f[k] for k in f.files if k != "commit"}
    return oracle, generate.compute()


def test_the_oracle_covers_both_solvers(results):
    oracle, new = results
    assert set(oracle) == set(new)
    assert {k.split("/")[0] for k in oracle} == {"single", "loads0", "loads1"}


@pytest.mark.parametrize("solver", ["single", "loads0", "loads1"])
def test_the_solvers_reproduce_their_results_before_the_rewrite(results, solver):
    oracle, new = results
    for key in sorted(k for k in oracle if k.startswith(solver + "/")):
        old, got = oracle[key], np.asarray(new[key])
        assert got.shape == old.shape and got.dtype == old.dtype, key
        tol = _tolerance(key)
        if tol is None or old.dtype.kind in "biu":
            np.testing.assert_array_equal(got, old, err_msg=key)
        else:
            np.testing.assert_allclose(got, old, rtol=tol[0], atol=tol[1], err_msg=key)
