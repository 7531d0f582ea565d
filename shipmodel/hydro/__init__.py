"""A hull's hydrodynamics: one seam, several methods (strip theory, a 3-D panel code).

- :func:`hydrodynamics` ``(hull, omegas, method="strip" | "bem", **options)``: the
  frequency-dependent ``a, b, d, e, A, B, D, E`` (:class:`HullHydrodynamics`, ``omega = inf``
  allowed);
- :func:`coefficients` ``(hull, frequency="natural", method=..., **options)``: the twelve
  constant coefficients by the frequency rule;
- :mod:`.strip`: strip theory (eq. 3; Lewis sections, Ursell-Tasai multipoles), the
  :class:`Hull` of stations and sections;
- :mod:`.mesh`: panel meshes from a ``Hull``, a user's :class:`MeshHull`, exact hydrostatics;
- :mod:`.bem`: the panel code (Capytaine, the optional extra ``bem``), its sign mapping and
  its store of solutions.

Nothing here reads or writes files: a user's mesh file is read by the pipeline, and the
panel code's solutions are kept in whatever :class:`~shipmodel.hydro.bem.HydroStore` the
caller passes.
"""

from .bem import (
    EXTRA,
    BemUnavailable,
    HydroStore,
    MemoryStore,
    PanelCoefficients,
    bem_hydrodynamics,
    panel_mesh,
)
from .coefficients import METHODS, coefficients, hydrodynamics, stiffness
from .mesh import DEFAULT_PANELS, MeshHull, PanelMesh, hull_mesh, polyhedron_hydrostatics
from .results import HullCoefficients, HullHydrodynamics, frequency_rule
from .strip import Hull, StripCoefficients, StripError, added_mass_damping, strip_coefficients

__all__ = [
    "BemUnavailable",
    "DEFAULT_PANELS",
    "EXTRA",
    "Hull",
    "HullCoefficients",
    "HullHydrodynamics",
    "HydroStore",
    "METHODS",
    "MemoryStore",
    "MeshHull",
    "PanelCoefficients",
    "PanelMesh",
    "StripCoefficients",
    "StripError",
    "added_mass_damping",
    "bem_hydrodynamics",
    "coefficients",
    "frequency_rule",
    "hull_mesh",
    "hydrodynamics",
    "panel_mesh",
    "polyhedron_hydrostatics",
    "stiffness",
    "strip_coefficients",
]
