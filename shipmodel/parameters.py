"""Validated inputs of the model: the hull's coefficients (eq. 22) and the moving load (eq. 23).

Units are those of any consistent system. The paper's system is US customary (ft, slug, lbf, s,
``g0 = 32.2 ft/s^2``); the unit of each coefficient below is given in that system, as it follows
from eqs. (1)-(2) (several labels printed with eq. 22 are garbled; see docs/model.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Literal

__all__ = ["ParameterError", "ShipParameters", "MovingLoad", "COEFFICIENTS", "MODELS"]

#: The twelve coefficients of eqs. (1)-(2) and (22), under the paper's own symbols.
COEFFICIENTS: tuple[str, ...] = ("a", "b", "c", "d", "e", "g", "A", "B", "C", "D", "E", "G")
#: The load models: a moving mass (eqs. 18-19) or a constant moving force (eqs. 1-2, P = m g0).
MODELS: tuple[str, ...] = ("mass", "force")


class ParameterError(ValueError):
    """An invalid model parameter (of eqs. 1-2, 18-19 or 22-23). ``key`` names the field,
    ``value`` is what was given (in the field's unit), ``allowed`` says what is valid."""

    def __init__(self, key: str, value: object, allowed: str) -> None:
        self.key, self.value, self.allowed = key, value, allowed
        super().__init__(f"{key}={value!r} is invalid: {allowed}")


def _check_finite(obj: object) -> None:
    for f in fields(obj):  # type: ignore[arg-type]
        value = getattr(obj, f.name)
        if f.type in ("float", float) and not (
            isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
        ):
            raise ParameterError(f.name, value, "expected a finite number")


@dataclass(frozen=True)
class ShipParameters:
    """Rigid hull in heave and pitch: the coefficients of eqs. (1)-(2), values of eq. (22).

    Heave ``z`` of the mass centre G is positive downward; pitch ``theta`` is about the y-axis.
    In US customary units:

    Attributes
    ----------
    a : heave inertia, hull mass plus added mass [slug] (= lbf s^2/ft)
    b : heave damping [lbf s/ft]
    c : heave restoring stiffness [lbf/ft]
    d : heave-pitch inertia coupling [slug ft] (= lbf s^2)
    e : heave-pitch damping coupling [lbf s]
    g : heave-pitch stiffness coupling [lbf/rad]
    A : pitch inertia, hull plus added [slug ft^2] (= lbf s^2 ft)
    B : pitch damping [lbf s ft]
    C : pitch restoring stiffness [lbf ft/rad]
    D : pitch-heave inertia coupling [slug ft]
    E : pitch-heave damping coupling [lbf s]
    G : pitch-heave stiffness coupling [lbf]
    L : hull length [ft]
    Lg : distance of G from the stern [ft] (eq. 23: 9.6 ft)
    g0 : gravitational acceleration [ft/s^2]
    displacement : displacement as a weight [lbf]; the mass ``displacement / g0`` is the
        alternative reference mass of the mass ratio (``mass_reference="displacement"``)
    units : label of the unit system, carried into the outputs (``"US"`` or ``"SI"``)

    Raises
    ------
    ParameterError
        A value is not finite, ``L <= 0``, ``Lg`` outside ``(0, L)``, ``g0 <= 0``,
        ``displacement <= 0``, ``c C - g G == 0`` (singular stiffness, eq. 21) or the mass matrix
        ``[[a, -d], [-D, A]]`` is not positive definite.
    """

    a: float
    b: float
    c: float
    d: float
    e: float
    g: float
    A: float
    B: float
    C: float
    D: float
    E: float
    G: float
    L: float
    Lg: float
    g0: float
    displacement: float
    units: str = "US"

    def __post_init__(self) -> None:
        _check_finite(self)
        if self.L <= 0:
            raise ParameterError("L", self.L, "the hull length must be > 0")
        if not 0 < self.Lg < self.L:
            raise ParameterError("Lg", self.Lg, f"G must lie on the hull, 0 < Lg < L = {self.L}")
        if self.g0 <= 0:
            raise ParameterError("g0", self.g0, "gravity must be > 0")
        if self.displacement <= 0:
            raise ParameterError("displacement", self.displacement, "must be > 0")
        det_k = self.c * self.C - self.g * self.G
        if det_k == 0 or not math.isfinite(det_k):
            raise ParameterError(
                "C", self.C, f"the stiffness is singular: c C - g G = {det_k!r} must be nonzero"
            )
        # A non-symmetric matrix is positive definite when its symmetric part is.
        if self.a <= 0:
            raise ParameterError("a", self.a, "the mass matrix must be positive definite (a > 0)")
        sym_det = self.a * self.A - (0.5 * (self.d + self.D)) ** 2
        if sym_det <= 0:
            raise ParameterError(
                "A",
                self.A,
                f"the mass matrix must be positive definite: a A - ((d+D)/2)^2 = "
                f"{sym_det:.6g} must be > 0",
            )

    @property
    def displacement_mass(self) -> float:
        """Displacement mass ``displacement / g0`` [slug]."""
        return self.displacement / self.g0

    def reference_mass(
        self, mass_reference: Literal["virtual", "displacement"] = "virtual"
    ) -> float:
        """Reference mass ``M`` of the mass ratio ``m/M`` and of ``P/(M g0)`` [slug].

        ``"virtual"`` (default) is ``a``, the heave mass with added mass: the paper's ``m = 10
        slug`` is its ``m/M = 0.06`` only for this choice (docs/model.md, "Normalisation").
        """
        if mass_reference == "virtual":
            return self.a
        if mass_reference == "displacement":
            return self.displacement_mass
        raise ParameterError(
            "mass_reference", mass_reference, "expected 'virtual' or 'displacement'"
        )

    def as_dict(self) -> dict[str, float | str]:
        """Every field by name, for tables and configs."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class MovingLoad:
    """A load crossing the deck at constant speed (eq. 23): ``u(t) = x0 + v0 t``.

    Attributes
    ----------
    model : ``"mass"`` (eqs. 18-19, contact force from eq. 17) or ``"force"`` (eqs. 1-2 with
        ``P = m g0``)
    m : load mass [slug]; a force has the magnitude ``m g0`` [lbf]
    x0 : starting position measured from the stern [ft], ``0 <= x0 < L``
    v0 : speed along the deck [ft/s], ``> 0``
    """

    model: str
    m: float
    x0: float
    v0: float

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ParameterError("model", self.model, f"expected one of {list(MODELS)}")
        _check_finite(self)
        if self.m <= 0:
            raise ParameterError("m", self.m, "the load mass must be > 0")
        if self.v0 <= 0:
            raise ParameterError("v0", self.v0, "the speed must be > 0")
        if self.x0 < 0:
            raise ParameterError("x0", self.x0, "the start must be on the deck, x0 >= 0")

    def check_on(self, ship: ShipParameters) -> None:
        """Raise :class:`ParameterError` unless the load starts on ``ship``'s deck (x0 < L)."""
        if not self.x0 < ship.L:
            raise ParameterError("x0", self.x0, f"the start must be on the deck, x0 < L = {ship.L}")
