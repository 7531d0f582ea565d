"""The one result type of the solver: per-case metrics, per-load metrics, time series, and the
names of their columns (definitions and units in the README)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "DEFAULT_TAU", "DEPARTURES", "LOAD_METRICS", "LOAD_TIMESERIES", "METRICS", "PHASES",
    "SolveResult", "TIMESERIES", "empty_result"
]

#: Per-case metrics, in output order; :func:`shipmodel.solver.solve` adds ``t_end`` (the end
#: of the run [s]) and ``general`` (a case other than the paper's model, or one solved with
#: the several-loads calibration).
METRICS: tuple[str, ...] = (
    "z_st", "theta_st", "t1", "v0_norm", "mass_ratio", "z_max_norm", "z_max_norm_free",
    "theta_max_norm", "theta_min_norm", "theta_absmax_norm", "theta_absmax_norm_free",
    "P_min_ratio", "P_max_ratio", "separated", "tau_sep", "tau_z_max", "tau_theta_absmax",
    "tau_P_min", "z_qs_max_norm", "theta_qs_absmax_norm", "n_steps"
)
#: Time-series columns (besides ``tau`` and ``phase``).
TIMESERIES: tuple[str, ...] = (
    "t", "z", "theta", "zdot", "thetadot", "P", "z_norm", "theta_norm", "P_norm", "P_ratio"
)
#: Per-load metrics (arrays ``(N, n_loads)``).
LOAD_METRICS: tuple[str, ...] = (
    "P_min_ratio", "P_max_ratio", "separated", "tau_sep", "t_sep", "t_leave", "tau_leave",
    "departure"
)
#: Per-load time series (arrays ``(N, n_loads, len(tau))``).
LOAD_TIMESERIES: tuple[str, ...] = ("u", "P", "P_ratio", "on_deck")
#: How a load left the deck (codes of the ``departure`` metric).
DEPARTURES: tuple[str, ...] = ("bow", "stern", "separated", "stays")
#: Phase codes of the time series: 0 = contact, 1 = free vibration.
PHASES: tuple[str, ...] = ("contact", "free")
#: The default time-series grid, ``tau = t / t1`` from 0 to 2 [-]: the contact phase, then as
#: long again of free vibration (docs/model.md: the figures' horizontal range).
DEFAULT_TAU = np.linspace(0.0, 2.0, 401)



@dataclass
class SolveResult:
    """Output of :func:`shipmodel.solver.solve`.

    Attributes
    ----------
    metrics : per-case arrays ``(N,)`` keyed by :data:`METRICS`, ``t_end`` [s], ``general``,
        and those the cases' state blocks declare
    load_metrics : per-load arrays ``(N, n_loads)`` keyed by :data:`LOAD_METRICS` (NaN, or
        False, for the padding of cases with fewer loads)
    tau : the time-series grid [-], or None
    series : per-case arrays ``(N, len(tau))`` keyed by :data:`TIMESERIES`, ``phase`` (int8
        codes into :data:`PHASES`) and the blocks' columns, or None
    load_series : per-load arrays ``(N, n_loads, len(tau))`` keyed by :data:`LOAD_TIMESERIES`,
        or None
    """

    metrics: dict[str, NDArray]
    load_metrics: dict[str, NDArray] | None = None
    tau: NDArray[np.float64] | None = None
    series: dict[str, NDArray] | None = None
    load_series: dict[str, NDArray] | None = None


def empty_result(n: int, n_loads: int, tau: NDArray | None) -> SolveResult:
    """The result of ``n`` cases before any is solved: NaN, False for the flags, ``stays``
    for the departures, no steps, phase 0."""
    metrics = {k: np.full(n, np.nan) for k in METRICS + ("t_end",)}
    metrics.update(separated=np.zeros(n, bool), n_steps=np.zeros(n, np.int64))
    metrics["general"] = np.zeros(n, bool)
    lm = {k: np.full((n, n_loads), np.nan) for k in LOAD_METRICS}
    lm["separated"] = np.zeros((n, n_loads), bool)
    lm["departure"] = np.full((n, n_loads), DEPARTURES.index("stays"), np.int8)
    if tau is None:
        return SolveResult(metrics, lm)
    q = tau.size
    series = {k: np.full((n, q), np.nan) for k in TIMESERIES}
    series["phase"] = np.zeros((n, q), np.int8)
    ls = {k: np.full((n, n_loads, q), np.nan) for k in LOAD_TIMESERIES}
    ls["on_deck"] = np.zeros((n, n_loads, q), bool)
    return SolveResult(metrics, lm, tau, series, ls)
