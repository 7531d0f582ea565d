"""The step rule of both drivers: how many fixed steps a stretch of a run takes.

A stretch of duration ``T`` [s] whose fastest rate is ``rho`` [1/s] (an estimate of the
largest rate of the first-order system, see the drivers) covers ``rho T`` radians of it. Its
steps of length ``h`` must meet two targets:

- the fixed-step DOP853 of the moving-mass pieces: its global error ``C (rho h)^8 rho T``
  stays below ``rtol`` (:func:`rk_spacing`; ``C`` is calibrated per driver against a
  tight-tolerance reference, because the drivers measure ``rho`` and ``T`` differently);
- the septic Hermite interpolation between samples (every extremum, loss of contact and
  series value between samples comes from it): its error ``C4 (rho h)^8`` with
  ``C4 = 1 / (8! 4^4)`` stays below its target (:func:`interp_spacing`).

A mass's contact force amplifies the state's error (:func:`contact_force_gain`): both drivers
divide a mass's target by that gain. The step count is the stretch's radians over the tighter
spacing, at least ``min_steps``, rounded up on :func:`ladder` (:func:`step_count`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import hermite
from .kernels import RK_ORDER, contact_force_gain, ladder

__all__ = ["contact_force_gain", "interp_spacing", "rk_spacing", "step_count"]

Array = NDArray[np.float64]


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
