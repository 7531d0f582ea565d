"""The step rule: how many fixed steps a piece of ``rho T`` radians takes (``rho`` [1/s] its
fastest rate, :func:`shipmodel.solver.equations.rate`), and its two calibrations
(docs/model.md, "Numerical methods"). The steps meet two targets: the fixed-step DOP853's
global error ``C (rho h)^8 rho T`` below ``rtol`` (:func:`rk_spacing`) and the septic Hermite
interpolation's ``C4 (rho h)^8``, ``C4 = 1 / (8! 4^4)``, below its target
(:func:`interp_spacing`); a mass's target divided by its contact force's gain
(:func:`contact_force_gain`); the count rounded up on :func:`ladder` (:func:`step_count`).
The paper's model keeps the calibration measured on it (:data:`PAPER`, :func:`steps_for`),
every other case takes :data:`GENERAL`: changing either would change its answers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import hermite
from .arith import RK_ORDER, contact_force_gain, ladder
from .equations import Mode, rate, static_state

__all__ = [
    "Calibration", "GENERAL", "PAPER", "contact_force_gain", "interp_spacing", "rk_spacing",
    "step_count", "steps_for"
]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Calibration:
    """A step rule's constants: ``C`` of the integrator's error, the largest ``rho h``
    [rad] of a step, and the interpolation's target as a fraction of ``rtol``."""

    error_constant: float
    max_step: float
    interp_fraction: float


PAPER = Calibration(error_constant=3.0e-6, max_step=np.inf, interp_fraction=1.0)
GENERAL = Calibration(error_constant=3.0e-7, max_step=0.7, interp_fraction=0.1)


def rk_spacing(rtol: ArrayLike, span: ArrayLike, error_constant: float) -> Array:
    """Largest ``rho h`` [rad] at which the fixed-step DOP853's global error
    ``error_constant (rho h)^8 max(rho T, 1)`` stays below ``rtol`` over a stretch of
    ``span = rho T`` [rad]."""
    return (rtol / (error_constant * np.maximum(span, 1.0))) ** (1.0 / RK_ORDER)


def interp_spacing(rtol: ArrayLike, k: int = 4) -> Array:
    """Largest ``rho h`` [rad] at which Hermite interpolation with ``k`` conditions per end
    (``k = 4``, septic: the value and three derivatives) meets ``rtol``."""
    return (rtol / hermite.error_constant(k)) ** (1.0 / (2 * k))


def step_count(span: ArrayLike, x: ArrayLike, min_steps: int) -> NDArray[np.int64]:
    """Steps of a stretch of ``span`` [rad] at a spacing of at most ``x`` [rad]: at least
    ``min_steps``, rounded up on :func:`ladder`."""
    n = np.ceil(np.asarray(span) / x).astype(np.int64)
    return ladder(np.maximum(n, min_steps))


def steps_for(cases, settings) -> NDArray[np.int64]:
    """Steps of the contact phase (``0 <= t <= t1`` [s]) of the paper's model per case, from
    the accuracy target (:data:`PAPER`), before the ladder: ``cases`` of one load each
    (:class:`shipmodel.cases.LoadCases`, or the deprecated
    :class:`shipmodel.cases.CaseArrays`).

    Moving mass: the fixed-step DOP853 error ``C (rho h)^8 rho t1`` must stay below ``rtol``
    (``rho`` the largest rate at ``tau`` = 0, 0.5 and 1), so a case that spans many natural
    periods (a slow one) takes proportionally more steps. Both models: the septic Hermite
    interpolation between samples must also meet ``rtol``.
    """
    lc = cases.to_load_cases() if hasattr(cases, "to_load_cases") else cases
    rows = np.arange(len(lc))
    j = np.argmax(lc.present, axis=1)
    mass = lc.is_mass[rows, j]
    t1 = (lc.L - lc.x0[rows, j]) / lc.v0[rows, j]
    mode = Mode(lc.present, lc.present, np.zeros(lc.m.shape))
    rho = np.zeros(len(lc))
    for tau in (0.0, 0.5, 1.0):
        rho = np.maximum(rho, rate(lc, mode, t1 * tau))
    span = rho * t1  # radians of the fastest rate covered by the contact phase
    y_st = static_state(lc)
    gain = contact_force_gain(rho, y_st[0], y_st[1], lc)
    rtol = settings.rtol / np.where(mass, gain, 1.0)
    x_rk = rk_spacing(rtol, span, PAPER.error_constant)
    x_int = interp_spacing(rtol)
    x = np.where(mass, np.minimum(x_rk, x_int), x_int)
    return np.maximum(settings.min_steps, np.ceil(span / x)).astype(np.int64)
