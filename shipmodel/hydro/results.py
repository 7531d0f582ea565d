"""The result types of a hull's hydrodynamics, shared by every method (strip theory, panel code).

- :class:`HullHydrodynamics`: the frequency-dependent ``a, b, d, e, A, B, D, E`` of a hull over
  a grid of frequencies (``omega = inf`` allowed), in the paper's signs, ``a`` and ``A``
  including the hull's own inertia;
- :class:`HullCoefficients`: the twelve constant coefficients of eqs. (1)-(2) (a
  :class:`~shipmodel.parameters.ShipParameters`) and the frequencies they were taken at (the
  frequency rule), with what every method reports; each method's own result adds its details
  (:class:`~shipmodel.hydro.strip.StripCoefficients`,
  :class:`~shipmodel.hydro.bem.PanelCoefficients`).

Signs (docs/model.md, "Coefficients from the hull"): heave ``z`` of G positive down, pitch
``theta`` positive stern-down (bow up), ``x'`` from G positive towards the bow. The inertia
matrix of the free hull is ``[[a, -d], [-D, A]]``, its damping ``[[b, -e], [-E, B]]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from ..parameters import ParameterError, ShipParameters

__all__ = ["HullCoefficients", "HullHydrodynamics", "frequency_rule"]


@dataclass(frozen=True, eq=False)
class HullHydrodynamics:
    """The hull's frequency-dependent coefficients over a frequency grid.

    Attributes
    ----------
    omega : frequencies [rad/s] (``inf``: the high-frequency limit, computed directly)
    a : heave inertia, hull mass plus heave added mass (strip: ``int m' dx' + rho_w nabla``)
        [mass]
    b : heave damping (strip: ``int N' dx'``) [force*time/length]
    d : coupling of the heave row (strip: ``int m' x' dx'``) [mass*length]
    e : coupling of the heave row (strip: ``int N' x' dx'``) [force*time]
    A : pitch inertia about G, the hull's ``k_yy^2 rho_w nabla`` plus the pitch added inertia
        (strip: ``int m' x'^2 dx' + k_yy^2 rho_w nabla``) [mass*length^2]
    B : pitch damping (strip: ``int N' x'^2 dx'``) [force*time*length]
    D, E : the couplings of the pitch row [mass*length], [force*time] (strip theory: the same
        integrals as ``d``, ``e``; a panel code: its own solution, equal to ``d``, ``e`` by
        reciprocity up to the discretisation)
    hull : the hull (a :class:`~shipmodel.hydro.strip.Hull` or a
        :class:`~shipmodel.hydro.mesh.MeshHull`)
    method : ``"strip"`` or ``"bem"``
    panels : panels of the hull's mesh (both sides, without the lid; 0 for strip theory)
    lid_panels : panels of the lid on the waterplane (0 for strip theory or no lid)
    """

    omega: NDArray[np.float64]
    a: NDArray[np.float64]
    b: NDArray[np.float64]
    d: NDArray[np.float64]
    e: NDArray[np.float64]
    A: NDArray[np.float64]
    B: NDArray[np.float64]
    D: NDArray[np.float64]
    E: NDArray[np.float64]
    hull: Any
    method: str = "strip"
    panels: int = 0
    lid_panels: int = 0


@dataclass(frozen=True, eq=False)
class HullCoefficients:
    """The twelve coefficients of a hull by one method, and how they were obtained.

    Attributes
    ----------
    ship : the coefficients with ``L``, ``Lg``, ``g0``, ``displacement`` and ``units``
    frequency : the rule: ``"natural"``, ``"given"`` or ``"inf"``
    omega_heave : frequency of the heave row ``a, b, d, e`` [rad/s]
    omega_pitch : frequency of the pitch row ``A, B, D, E`` [rad/s]
    iterations_heave, iterations_pitch : fixed-point iterations (0 unless ``"natural"``)
    iterations : the larger of the two
    Lg : G from the stern [length]
    Lg_from_lcb : whether ``Lg`` is the hull's LCB (not given)
    displacement : ``rho_w g0 nabla`` [force]
    volume : ``nabla`` [length^3]
    k_yy : pitch radius of gyration about G [length]
    """

    #: The method that computed the hydrodynamic coefficients (each subclass sets its own).
    method: ClassVar[str] = ""

    ship: ShipParameters
    frequency: str
    omega_heave: float
    omega_pitch: float
    iterations_heave: int
    iterations_pitch: int
    iterations: int
    Lg: float
    Lg_from_lcb: bool
    displacement: float
    volume: float
    k_yy: float


def frequency_rule(frequency: float | str) -> str:
    """The rule of a ``frequency`` argument: ``"natural"`` (each row at its own natural
    frequency), ``"inf"`` (``"inf"`` or ``math.inf``: the high-frequency limit) or ``"given"``
    (a number > 0 [rad/s], both rows).

    Raises
    ------
    ParameterError
        anything else (key ``frequency``).
    """
    if isinstance(frequency, str):
        if frequency not in ("natural", "inf"):
            raise ParameterError(
                "frequency", frequency, "expected 'natural', 'inf' or a number > 0 [rad/s]"
            )
        return frequency
    if isinstance(frequency, int | float) and not isinstance(frequency, bool) and frequency > 0:
        return "inf" if math.isinf(frequency) else "given"
    raise ParameterError(
        "frequency", frequency, "expected 'natural', 'inf' or a number > 0 [rad/s]"
    )
