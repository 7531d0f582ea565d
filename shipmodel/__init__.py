"""shipmodel: heave and pitch of a rigid hull under a moving mass or force (the physics core).

Pure functions over frozen dataclasses; no file, config or Hydra I/O. The model and its
corrections to the paper are in docs/model.md.
"""

from importlib import metadata as _metadata

from .batch import BatchResult, solve_batch
from .cases import CaseArrays, HullArrays, LoadCases, validate_loads
from .loads import DeckLoad, solve_reference_loads
from .loads_batch import LoadsBatchResult, solve_loads_batch
from .model import (
    contact_force,
    contact_time,
    damping_matrix,
    free_duration,
    load_vector,
    mass_matrix,
    natural_frequencies,
    static_equilibrium,
    stiffness_matrix,
)
from .paper import paper_load, paper_ship
from .parameters import COEFFICIENTS, MODELS, MovingLoad, ParameterError, ShipParameters
from .reference import ReferenceResult, solve_reference
from .solver import (
    DEFAULT_TAU,
    METRICS,
    PHASES,
    TIMESERIES,
    SolverError,
    SolveResult,
    SolverSettings,
    StateBlock,
    solve,
)
from .solver.arith import step_exponential
from .solver.steps import steps_for
from .strip import (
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
from .units import load_to_si, rescale_load, rescale_ship, to_si

try:
    __version__ = _metadata.version("shipstudy")
except _metadata.PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"

__all__ = [
    "BatchResult",
    "CaseArrays",
    "DEFAULT_TAU",
    "DeckLoad",
    "HullArrays",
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
    "LoadCases",
    "LoadsBatchResult",
    "COEFFICIENTS",
    "METRICS",
    "MODELS",
    "MovingLoad",
    "ParameterError",
    "PHASES",
    "ReferenceResult",
    "ShipParameters",
    "SolveResult",
    "SolverError",
    "SolverSettings",
    "TIMESERIES",
    "contact_force",
    "contact_time",
    "damping_matrix",
    "free_duration",
    "load_to_si",
    "load_vector",
    "mass_matrix",
    "natural_frequencies",
    "paper_load",
    "paper_ship",
    "rescale_load",
    "rescale_ship",
    "solve",
    "solve_batch",
    "solve_loads_batch",
    "solve_reference",
    "solve_reference_loads",
    "StateBlock",
    "static_equilibrium",
    "step_exponential",
    "steps_for",
    "stiffness_matrix",
    "to_si",
    "validate_loads",
]
