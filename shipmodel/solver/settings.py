"""The solver's settings and its one error (docs/model.md, "Numerical methods")."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..parameters import ParameterError

__all__ = ["SolverError", "SolverSettings"]


class SolverError(RuntimeError):
    """A case that cannot be solved numerically: valid inputs, but out of the solver's reach
    (e.g. a run of eqs. 18-19 spanning millions of periods [s])."""


@dataclass(frozen=True)
class SolverSettings:
    """Settings of the solver of eqs. (1)-(2), (16)-(19) and several loads; all dimensionless.

    Attributes
    ----------
    rtol : accuracy target of the solution relative to its scale (the static response)
    free_periods : length of the free-vibration window after the last load has gone, in
        periods of the slowest undamped mode of the unloaded hull
    min_steps : fewest steps of a piece
    max_entries : largest number of (case, step) pairs evaluated at once by the free phase's
        maxima; bounds their memory
    fixed_steps : steps of the contact phase of the paper's model (one load at constant speed
        from ``t = 0``) for every such case, overriding ``rtol`` (convergence studies); None
        chooses them per case from ``rtol``
    max_steps : most steps a case may take over its run; a slower case (a load so slow that
        its run spans millions of periods) raises :class:`SolverError` before any step is
        taken, instead of exhausting memory
    theta_term : include eq. (16)'s ``h theta theta''`` in the contact forces of the loads;
        a load without deck height (the paper's, ``h = 0``) has none
    """

    rtol: float = 1.0e-8
    free_periods: float = 3.0
    min_steps: int = 8
    max_entries: int = 60_000
    fixed_steps: int | None = None
    max_steps: int = 2_000_000
    theta_term: bool = False

    def __post_init__(self) -> None:
        if not (0 < self.rtol < 1e-2):
            raise ParameterError("solver.rtol", self.rtol, "expected 0 < rtol < 1e-2")
        if not (self.free_periods > 0 and np.isfinite(self.free_periods)):
            raise ParameterError("solver.free_periods", self.free_periods, "expected > 0")
        if self.min_steps < 2:
            raise ParameterError("solver.min_steps", self.min_steps, "expected >= 2")
        if self.max_entries < 1000:
            raise ParameterError("solver.max_entries", self.max_entries, "expected >= 1000")
        if self.fixed_steps is not None and self.fixed_steps < 1:
            raise ParameterError("solver.fixed_steps", self.fixed_steps, "expected >= 1")
        if self.max_steps < 1:
            raise ParameterError("solver.max_steps", self.max_steps, "expected >= 1")
