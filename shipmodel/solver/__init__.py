"""The solver of eqs. (1)-(2), (16)-(19), several loads and the blocks of extra states: one
entry point, :func:`solve`, and a table of piece kernels (docs/model.md, "Numerical
methods")."""

from .blocks import StateBlock, Terms
from .driver import solve
from .kernels import KERNELS, OPTIONS
from .result import (
    DEFAULT_TAU,
    DEPARTURES,
    LOAD_METRICS,
    LOAD_TIMESERIES,
    METRICS,
    PHASES,
    TIMESERIES,
    SolveResult,
)
from .settings import SolverError, SolverSettings

__all__ = [
    "DEFAULT_TAU", "DEPARTURES", "KERNELS", "LOAD_METRICS", "LOAD_TIMESERIES", "METRICS",
    "OPTIONS", "PHASES", "SolveResult", "SolverError", "SolverSettings", "StateBlock",
    "TIMESERIES", "Terms", "solve"
]
