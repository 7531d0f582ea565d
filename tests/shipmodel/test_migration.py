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

# Results whose computation the rewrite changed: key pattern (``{solver}/{rtol}/{kind}/{name}``,
# ``*`` for any part) -> (atol as a multiple of the solver's rtol, why). Every other result is
# compared bit for bit.
_EXTREMA = "the refinement of extrema: Hermite with derivatives from the equations instead of "
_EXTREMA += "golden-section search on the DOP853 dense output; both within rtol of the truth"
_TIMES = "the time of an extremum is ill-conditioned (error ~ sqrt of the value's): 1e-5 of t1"
CHANGED: dict[str, tuple[float, str]] = {
    **{
        f"loads0/*/{kind}/{name}": (0.1, _EXTREMA)
        for kind, names in (
            (
                "metrics",
                (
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
                ),
            ),
            ("load_metrics", ("P_min_ratio", "P_max_ratio")),
        )
        for name in names
    },
    **{f"loads0/*/metrics/{name}": (None, _TIMES) for name in ("tau_z_max", "tau_theta_absmax")},
    # P flat (every load parked, the hull at rest) puts its minimum anywhere: compared where
    # the minimum is not the static weight
    "loads0/*/metrics/tau_P_min": (None, _TIMES),
}


def _tolerance(key: str) -> float | None:
    """The absolute tolerance of a changed result, or None (bit for bit)."""
    parts = key.split("/")
    for pattern, (factor, _) in CHANGED.items():
        pat = pattern.split("/")
        if len(pat) == len(parts) and all(p in ("*", k) for p, k in zip(pat, parts, strict=True)):
            return 1e-5 if factor is None else factor * float(parts[1])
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
            continue
        if key.endswith("/tau_P_min"):
            flat = np.abs(oracle[key.replace("tau_P_min", "P_min_ratio")] - 1.0) < 1e-12
            old, got = old[~flat], got[~flat]
        np.testing.assert_allclose(got, old, rtol=0, atol=tol, equal_nan=True, err_msg=key)
