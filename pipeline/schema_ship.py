"""The ship's part of the structured-config schema (:mod:`pipeline.schema`): the unit system,
the radiation model, the hull (its form, its hydrodynamics method and the panel code's mesh
keys, a hull sweep's axes) and the hull's frequency-domain data (``ship.hydro``).

A leaf: it imports no pipeline module; :mod:`pipeline.schema` builds the whole schema on it and
re-exports every name (split off when the schema passed the 500 lines of a module).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

__all__ = [
    "HullBemConf",
    "HullConf",
    "HullMethod",
    "HullTableConf",
    "HydroConf",
    "HydroFitConf",
    "Radiation",
    "SweepHullConf",
    "Units",
]


class Units(StrEnum):
    """Unit system of a ship and its loads: ``US`` (ft, slug, s, lbf) or ``SI`` (m, kg, s, N)."""

    US = "US"
    SI = "SI"


class Radiation(StrEnum):
    """The hull's radiation forces: ``constant`` (the paper's: added mass and damping frozen at
    the ship's coefficients) or ``cummins`` (frequency-dependent: the Cummins equation with a
    fitted state-space memory term; its data from the hull or ``ship.hydro.file``)."""

    constant = "constant"
    cummins = "cummins"


class HullMethod(StrEnum):
    """How a hull's hydrodynamic coefficients are computed: ``strip`` (eq. 3, strip theory of
    Lewis sections) or ``bem`` (a 3-D panel code, Capytaine: the optional extra ``bem``)."""

    strip = "strip"
    bem = "bem"


@dataclass
class HullBemConf:
    """The panel code's options (``ship.hull.bem``): the mesh of a hull built from its
    stations, ``panels`` (hull panels, both sides, without the lid; null: the default, 1600)
    or ``panel_size`` [length] (not both), and ``lid`` (a lid on the waterplane against
    irregular frequencies). A hull given by its mesh (``form: mesh``) keeps its panels."""

    panels: int | None = None
    panel_size: float | None = None
    lid: bool = True


@dataclass
class HullTableConf:
    """An explicit table of sections (``ship.hull.form: table``): per station its position
    from the stern ``x`` [length], waterline beam ``beam`` [length], draft ``draft`` [length]
    and area coefficient ``sigma`` [-], stations in increasing ``x``."""

    x: list[float] = field(default_factory=list)
    beam: list[float] = field(default_factory=list)
    draft: list[float] = field(default_factory=list)
    sigma: list[float] = field(default_factory=list)


@dataclass
class HullConf:
    """A hull from which strip theory computes the coefficients (eq. 3).

    ``form``: ``box``, ``wigley`` or ``parametric`` (stations generated from the main
    dimensions ``L, beam, draft`` [length] and, parametric, ``Cb, Cwp`` [-], ``LCB`` and
    ``LCF`` [length from the stern]), ``table`` (``table``'s stations and ``L``), or ``mesh``
    (a mesh file ``mesh`` of the immersed hull, and ``L``; panel code only).
    ``method``: ``strip`` (eq. 3) or ``bem`` (the panel code, options ``bem``).
    ``n``: stations of a form. ``Lg`` [length] (null: above the centre of buoyancy), ``k_yy``
    [length] (null: 0.25 L), ``rho_w`` [mass/length^3], ``g0`` [length/s^2] (null: sea water
    and standard gravity in the ship's units), ``KG`` [length] (null: eq. 3's waterplane
    pitch stiffness only). ``frequency``: ``natural`` (each row at its natural frequency),
    ``inf`` or a frequency [rad/s]."""

    form: str = "parametric"
    L: float | None = None
    beam: float | None = None
    draft: float | None = None
    Cb: float | None = None
    Cwp: float | None = None
    LCB: float | None = None
    LCF: float | None = None
    n: int | None = None
    table: HullTableConf = field(default_factory=HullTableConf)
    Lg: float | None = None
    k_yy: float | None = None
    rho_w: float | None = None
    g0: float | None = None
    KG: float | None = None
    frequency: Any = "natural"
    method: HullMethod = HullMethod.strip
    mesh: str | None = None
    bem: HullBemConf = field(default_factory=HullBemConf)


@dataclass
class SweepHullConf:
    """Sweep axes over the hull's numeric keys (``sweep.ship.hull.<key>``); ``frequency``
    takes frequencies [rad/s] (finite numbers)."""

    L: Any = None
    beam: Any = None
    draft: Any = None
    Cb: Any = None
    Cwp: Any = None
    LCB: Any = None
    LCF: Any = None
    Lg: Any = None
    k_yy: Any = None
    rho_w: Any = None
    g0: Any = None
    KG: Any = None
    frequency: Any = None


@dataclass
class HydroFitConf:
    """The state-space fit of the Cummins model (``ship.hydro.fit``,
    ``shipmodel.radiation.fit_state_space``): the worst errors allowed on the damping
    ``tol_damping`` and on the added mass ``tol_added_mass`` [-, relative to each entry's
    scale], the most states ``max_order`` [-]; null: the fit's defaults (0.02, 0.02, 24)."""

    tol_damping: float | None = None
    tol_added_mass: float | None = None
    max_order: int | None = None


@dataclass
class HydroConf:
    """Frequency-dependent data of the ship for ``radiation: cummins`` (``ship.hydro``):
    ``file``, a Parquet or CSV table with the columns of ``hull_frequencies.parquet``
    (``omega`` [rad/s], ``a, b, d, e, A, B, D, E`` in the ship's units and the paper's signs,
    ``a`` and ``A`` with the hull's own inertia, a row at ``omega = inf``; null: from the
    hull); ``k_yy`` [length], the body's pitch radius of gyration for a table on a ship given
    by its coefficients; ``fit`` (:class:`HydroFitConf`)."""

    file: str | None = None
    k_yy: float | None = None
    fit: HydroFitConf = field(default_factory=HydroFitConf)
