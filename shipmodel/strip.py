"""Strip theory (eq. 3), kept under its first name: :mod:`shipmodel.hydro.strip` re-exported.

The implementation moved to :mod:`shipmodel.hydro.strip`, beside the panel code
(:mod:`shipmodel.hydro.bem`) and the seam that chooses between them
(:func:`shipmodel.hydro.hydrodynamics`, :func:`shipmodel.hydro.coefficients`). Every public
name of this module stays importable from here.
"""

from .hydro.strip import (
    DEFAULT_WATER,
    N_MULTIPOLES,
    N_POINTS,
    Hull,
    HullHydrodynamics,
    StripCoefficients,
    StripError,
    added_mass_damping,
    lewis_coefficients,
    lewis_contour,
    lewis_scale,
    section_coefficients,
    strip_coefficients,
)

__all__ = [
    "DEFAULT_WATER",
    "N_MULTIPOLES",
    "N_POINTS",
    "Hull",
    "HullHydrodynamics",
    "StripCoefficients",
    "StripError",
    "added_mass_damping",
    "lewis_coefficients",
    "lewis_contour",
    "lewis_scale",
    "section_coefficients",
    "strip_coefficients",
]
