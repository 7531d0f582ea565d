"""The one result type of the solvers: per-case metrics, per-load metrics, time series."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["SolveResult"]


@dataclass
class SolveResult:
    """Output of :func:`shipmodel.solve_batch` (one load per case) and of
    :func:`shipmodel.solve_loads_batch` (any number of loads).

    Attributes
    ----------
    metrics : per-case arrays ``(N,)`` keyed by :data:`shipmodel.batch.METRICS` (definitions
        and units in the README); the several-loads solver adds ``t_end`` (the end of the run
        [s]) and ``general`` (solved by the several-loads driver rather than the one-load
        kernel)
    load_metrics : per-load arrays ``(N, n_loads)`` keyed by
        :data:`shipmodel.loads_batch.LOAD_METRICS`, or None (one-load solver)
    tau : the time-series grid [-], or None
    series : per-case arrays ``(N, len(tau))`` keyed by :data:`shipmodel.batch.TIMESERIES`,
        plus ``phase`` (int8 codes into :data:`shipmodel.batch.PHASES`), or None
    load_series : per-load arrays ``(N, n_loads, len(tau))`` keyed by
        :data:`shipmodel.loads_batch.LOAD_TIMESERIES`, or None
    """

    metrics: dict[str, NDArray]
    load_metrics: dict[str, NDArray] | None = None
    tau: NDArray[np.float64] | None = None
    series: dict[str, NDArray] | None = None
    load_series: dict[str, NDArray] | None = None
