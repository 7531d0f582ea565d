"""Deprecated: the several-loads entry point of before the one driver (issue #21). Use
:func:`shipmodel.solve`; :func:`solve_loads_batch` calls it."""

from __future__ import annotations

import warnings
from dataclasses import replace

from numpy.typing import ArrayLike

from .cases import LoadCases
from .solver import DEPARTURES, LOAD_METRICS, LOAD_TIMESERIES, SolveResult, SolverSettings, solve
from .solver import OPTIONS as KERNELS

__all__ = [
    "DEPARTURES",
    "KERNELS",
    "LOAD_METRICS",
    "LOAD_TIMESERIES",
    "LoadCases",
    "LoadsBatchResult",
    "solve_loads_batch",
]

#: The one result type, under the several-loads entry point's old name.
LoadsBatchResult = SolveResult


def solve_loads_batch(
    cases: LoadCases,
    settings: SolverSettings | None = None,
    tau: ArrayLike | None = None,
    *,
    theta_term: bool | None = None,
    general: bool = False,
    kernel: str = "auto",
) -> SolveResult:
    """Deprecated alias: :func:`shipmodel.solve`, with ``theta_term`` (None: the settings')
    overriding ``settings.theta_term``."""
    warnings.warn(
        "solve_loads_batch is deprecated: use shipmodel.solve", DeprecationWarning, stacklevel=2
    )
    settings = settings or SolverSettings()
    if theta_term is not None and theta_term != settings.theta_term:
        settings = replace(settings, theta_term=theta_term)
    return solve(cases, settings, tau, kernel=kernel, general=general)
