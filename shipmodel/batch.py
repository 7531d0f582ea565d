"""Deprecated: the one-load entry point of before the one driver (issue #21). Use
:func:`shipmodel.solve` with :class:`shipmodel.LoadCases`; :func:`solve_batch` converts its
:class:`shipmodel.cases.CaseArrays` and calls it."""

from __future__ import annotations

import warnings

from numpy.typing import ArrayLike

from .cases import CaseArrays, HullArrays, validate_loads
from .solver import (
    DEFAULT_TAU,
    METRICS,
    PHASES,
    TIMESERIES,
    SolverError,
    SolveResult,
    SolverSettings,
    solve,
)
from .solver.arith import step_exponential
from .solver.steps import steps_for

__all__ = [
    "BatchResult",
    "CaseArrays",
    "DEFAULT_TAU",
    "HullArrays",
    "METRICS",
    "PHASES",
    "SolverError",
    "SolverSettings",
    "TIMESERIES",
    "solve_batch",
    "step_exponential",
    "steps_for",
    "validate_loads",
]

#: The one result type, under the one-load entry point's old name.
BatchResult = SolveResult


def solve_batch(
    cases: CaseArrays, settings: SolverSettings | None = None, tau: ArrayLike | None = None
) -> SolveResult:
    """Deprecated alias: :func:`shipmodel.solve` of ``cases`` (one load each, validated by
    :func:`validate_loads`), with the metrics of :data:`METRICS` and the series of
    :data:`TIMESERIES` and ``phase`` only."""
    warnings.warn(
        "solve_batch is deprecated: use shipmodel.solve(cases.to_load_cases(), ...)",
        DeprecationWarning,
        stacklevel=2,
    )
    validate_loads(cases)
    res = solve(cases.to_load_cases(), settings, tau)
    metrics = {k: res.metrics[k] for k in METRICS}
    series = None if res.series is None else {k: res.series[k] for k in TIMESERIES + ("phase",)}
    return SolveResult(metrics, tau=res.tau, series=series)
