"""The Arrow schemas of the results, with units and descriptions (a leaf).

One schema per table, defined here and nowhere else; every field carries ``unit`` and
``description`` metadata in the unit system of the study (:data:`UNITS`). The run stage writes
each file against its schema (:func:`pipeline.fsio.stage_table`, which rejects unexpected
columns), with the resolved config, the package version, the git commit and the unit system in
the file's metadata.
"""

from __future__ import annotations

import pyarrow as pa

__all__ = [
    "UNITS",
    "summary_schema",
    "timeseries_schema",
    "loads_schema",
    "load_series_schema",
    "hull_coefficients_schema",
    "hull_sections_schema",
    "hull_frequencies_schema",
    "HULL_SUMMARY_COLUMNS",
    "RADIATION_SUMMARY_COLUMNS",
    "radiation_curves_schema",
    "radiation_models_schema",
]

#: Base units of the two unit systems.
UNITS = {
    "US": {"length": "ft", "mass": "slug", "force": "lbf", "time": "s"},
    "SI": {"length": "m", "mass": "kg", "force": "N", "time": "s"},
}
_SHIP_UNITS = {
    "US": dict(
        a="slug",
        b="lbf s/ft",
        c="lbf/ft",
        d="slug ft",
        e="lbf s",
        g="lbf/rad",
        A="slug ft^2",
        B="lbf s ft",
        C="lbf ft/rad",
        D="slug ft",
        E="lbf s",
        G="lbf",
        L="ft",
        Lg="ft",
        g0="ft/s^2",
        displacement="lbf",
    ),
    "SI": dict(
        a="kg",
        b="N s/m",
        c="N/m",
        d="kg m",
        e="N s",
        g="N/rad",
        A="kg m^2",
        B="N s m",
        C="N m/rad",
        D="kg m",
        E="N s",
        G="N",
        L="m",
        Lg="m",
        g0="m/s^2",
        displacement="N",
    ),
}
_SHIP_DOCS = dict(
    a="heave inertia with added mass (eq. 22)", b="heave damping", c="heave stiffness",
    d="heave-pitch inertia coupling", e="heave-pitch damping coupling",
    g="heave-pitch stiffness coupling", A="pitch inertia with added inertia",
    B="pitch damping", C="pitch stiffness", D="pitch-heave inertia coupling",
    E="pitch-heave damping coupling", G="pitch-heave stiffness coupling", L="hull length",
    Lg="distance of G from the stern", g0="gravitational acceleration",
    displacement="displacement as a weight (M = displacement/g0 for mass_reference=displacement)",
)  # fmt: skip

# name -> (arrow type, unit key or literal unit, description)
_SUMMARY = [
    ("case_id", pa.string(), "-", "content hash of the case's inputs (model, ship, m, x0, v0; or the ship and every load)"),
    ("experiment", pa.string(), "-", "experiment of the study this row belongs to"),
    ("model", pa.string(), "-", "mass (eqs. 18-19) or force (eqs. 1-2, P = m g0); mixed when several loads differ"),
    ("m", pa.float64(), "mass", "load mass (several loads: their total)"),
    ("mass_ratio", pa.float64(), "-", "m/M, M = a (virtual) or displacement/g0 (mass_reference)"),
    ("v0", pa.float64(), "velocity", "load speed along the deck at t = 0 (NaN for several loads)"),
    ("v0_norm", pa.float64(), "-", "v0 / sqrt(L g0)"),
    ("x0", pa.float64(), "length", "start of the load, measured from the stern (NaN for several loads)"),
    ("n_loads", pa.int64(), "-", "number of loads on the deck (1 for the paper's model)"),
    ("acceleration", pa.float64(), "acceleration", "the loads' acceleration along the deck (0 at constant speed; NaN when the loads differ)"),
    ("interval", pa.float64(), "s", "delay between the starts of successive loads (NaN when not set)"),
    ("loads", pa.string(), "-", "several loads: JSON list of {model, m, x0, v0, a, t_start, h, driven} (units as their columns in loads.parquet); empty for one constant-speed load"),
    ("z_st", pa.float64(), "length", "static heave with the load(s) at x0 (eq. 21, corrected), positive down"),
    ("theta_st", pa.float64(), "rad", "static pitch with the load(s) at x0 (eq. 21, corrected)"),
    ("t1", pa.float64(), "s", "time scale of tau: (L - x0) / v0; several loads: the last departure over bow or stern, or t_end if a load stays"),
    ("t_end", pa.float64(), "s", "end of the run: free_periods periods of the bare hull's slowest mode after the last kinematic instant, and at least twice it"),
    ("z_max_norm", pa.float64(), "-", "max of z/z_st over the contact phase, refined between samples"),
    ("z_max_norm_free", pa.float64(), "-", "max of z/z_st over the free phase (free_periods periods)"),
    ("theta_max_norm", pa.float64(), "-", "max of theta/theta_st over the contact phase"),
    ("theta_min_norm", pa.float64(), "-", "min of theta/theta_st over the contact phase"),
    ("theta_absmax_norm", pa.float64(), "-", "max of |theta/theta_st| over the contact phase"),
    ("theta_absmax_norm_free", pa.float64(), "-", "max of |theta/theta_st| over the free phase"),
    ("P_min_ratio", pa.float64(), "-", "min of P/(m g0) over the contact phase; 0 when contact is lost"),
    ("P_max_ratio", pa.float64(), "-", "max of P/(m g0) over the contact phase"),
    ("separated", pa.bool_(), "-", "the contact force fell to zero: the load left the deck (free vibration follows)"),
    ("tau_sep", pa.float64(), "-", "t_sep / t1 at loss of contact; NaN when not separated"),
    ("tau_z_max", pa.float64(), "-", "t / t1 where z_max_norm is reached"),
    ("tau_theta_absmax", pa.float64(), "-", "t / t1 where theta_absmax_norm is reached"),
    ("tau_P_min", pa.float64(), "-", "t / t1 where P_min_ratio is reached"),
    ("z_qs_max_norm", pa.float64(), "-", "quasi-static envelope: max over load positions in [x0, L] of z_static/z_st"),
    ("theta_qs_absmax_norm", pa.float64(), "-", "quasi-static envelope: max over load positions of |theta_static/theta_st|"),
    ("n_steps", pa.int64(), "-", "steps the solver took, one count for every case: those of the run until the last load leaves the hull (a load that loses contact counts its steps up to that instant, then the bare hull's up to its departure time); the free vibration after the last departure is exact and takes none, and the decayed rest of a parked piece counts one"),
    ("status", pa.string(), "-", "ok, or failed (the metrics are then NaN)"),
    ("message", pa.string(), "-", "why a case failed; empty when ok"),
]  # fmt: skip
_TIMESERIES = [
    ("case_id", pa.string(), "-", "content hash of the case's inputs (joins summary.case_id)"),
    ("experiment", pa.string(), "-", "experiment of the study"),
    ("tau", pa.float64(), "-", "normalised time t / t1"),
    ("t", pa.float64(), "s", "time since the load started"),
    ("phase", pa.dictionary(pa.int8(), pa.string()), "-", "contact, or free (load gone or separated)"),
    ("z", pa.float64(), "length", "heave of G, positive down"),
    ("theta", pa.float64(), "rad", "pitch"),
    ("zdot", pa.float64(), "velocity", "heave velocity"),
    ("thetadot", pa.float64(), "rad/s", "pitch rate"),
    ("P", pa.float64(), "force", "contact force (eq. 17; m g0 for the force model; 0 in the free phase); several loads: their sum"),
    ("z_norm", pa.float64(), "-", "z / z_st"),
    ("theta_norm", pa.float64(), "-", "theta / theta_st"),
    ("P_norm", pa.float64(), "-", "P / (M g0), the paper's normalisation"),
    ("P_ratio", pa.float64(), "-", "P / (m g0) (several loads: m their total mass)"),
]  # fmt: skip
_LOADS = [
    ("case_id", pa.string(), "-", "the case (joins summary.case_id)"),
    ("experiment", pa.string(), "-", "experiment of the study"),
    ("load", pa.int64(), "-", "index of the load in its case, from 0"),
    ("model", pa.string(), "-", "mass (contact force from eq. 17 with v0 -> u') or force (m g0)"),
    ("m", pa.float64(), "mass", "load mass"),
    ("x0", pa.float64(), "length", "start, measured from the stern"),
    ("v0", pa.float64(), "velocity", "speed at t = 0, positive towards the bow"),
    ("a", pa.float64(), "acceleration", "constant acceleration along the deck, positive towards the bow"),
    ("t_start", pa.float64(), "s", "parked at x0 until then, then accelerating from rest"),
    ("h", pa.float64(), "length", "height of the deck above G"),
    ("driven", pa.bool_(), "-", "the deck drives the load tangentially: pitch moment m h u'' on the hull"),
    ("gear_k", pa.float64(), "force/length", "gear spring stiffness; NaN: a rigid load"),
    ("gear_c", pa.float64(), "force s/length", "gear damper coefficient; NaN: a rigid load"),
    ("gear_m_unsprung", pa.float64(), "mass", "unsprung (wheel) mass, part of m; NaN: a rigid load"),
    ("gear_lift", pa.float64(), "-", "share of the sprung weight carried by the wing (0 to 1); NaN: a rigid load"),
    ("touchdown_t", pa.float64(), "s", "touch-down time (off the deck before it); NaN: on the deck from t = 0"),
    ("touchdown_sink_rate", pa.float64(), "velocity", "sink rate of the sprung mass relative to the deck at the touch-down; NaN: no touch-down"),
    ("P_min_ratio", pa.float64(), "-", "min of P_i/(m_i g0) while on the deck; 0 when contact is lost"),
    ("P_max_ratio", pa.float64(), "-", "max of P_i/(m_i g0) while on the deck"),
    ("separated", pa.bool_(), "-", "the load's contact force fell to zero: it left the deck there"),
    ("tau_sep", pa.float64(), "-", "t_sep / t1 (summary.t1); NaN when not separated"),
    ("t_sep", pa.float64(), "s", "loss of contact; NaN when not separated"),
    ("t_leave", pa.float64(), "s", "when the load left the deck (over bow or stern, or by loss of contact); NaN if it stays"),
    ("tau_leave", pa.float64(), "-", "t_leave / t1"),
    ("departure", pa.string(), "-", "bow, stern, separated, or stays (parked on the deck to the end; a failed case's loads too: see status)"),
    ("gear_force_max", pa.float64(), "force", "peak gear force k s + c s' over the contact phase; NaN: no gear"),
    ("t_gear_force_max", pa.float64(), "s", "time of gear_force_max; NaN: no gear"),
    ("compression_max", pa.float64(), "length", "peak gear compression s over the contact phase; NaN: no gear"),
    ("bounces", pa.float64(), "-", "lift-offs of the wheel after the first touch-down; NaN: no gear"),
    ("airborne_time", pa.float64(), "s", "time with the wheel off the deck after the first touch-down, up to the departure; NaN: no gear"),
    ("status", pa.string(), "-", "the case's status (ok or failed)"),
]  # fmt: skip
_LOAD_SERIES = [
    ("case_id", pa.string(), "-", "the case (joins summary.case_id)"),
    ("experiment", pa.string(), "-", "experiment of the study"),
    ("load", pa.int64(), "-", "index of the load in its case, from 0"),
    ("tau", pa.float64(), "-", "normalised time t / t1 (summary.t1)"),
    ("t", pa.float64(), "s", "time"),
    ("u", pa.float64(), "length", "position of the load from the stern; NaN once it has left"),
    ("P", pa.float64(), "force", "the load's contact force; 0 off the deck"),
    ("P_ratio", pa.float64(), "-", "P / (m g0) of this load"),
    ("on_deck", pa.bool_(), "-", "the load is on the deck (departed or separated: false)"),
    ("w", pa.float64(), "length", "sprung mass's displacement, down, from deck level plus the unloaded gear; NaN: no gear; 0 before the touch-down and once gone"),
    ("compression", pa.float64(), "length", "gear compression s (against the deck, or the wheel in the air); NaN: no gear"),
    ("gear_force", pa.float64(), "force", "gear force k s + c s'; NaN: no gear (the wheel's contact force is P)"),
]  # fmt: skip


_HULL_SUMMARY = [
    ("hull_id", pa.string(), "-", "content hash of the hull's config node (joins hull_sections.parquet and hull_frequencies.parquet)"),
    ("hull_form", pa.string(), "-", "how the stations were made: table, box, wigley or parametric; mesh: a mesh file"),
    ("hull_L", pa.float64(), "length", "ship.hull.L: hull length"),
    ("hull_beam", pa.float64(), "length", "ship.hull.beam: the form's beam (NaN for a table)"),
    ("hull_draft", pa.float64(), "length", "ship.hull.draft: the form's draft (NaN for a table)"),
    ("hull_Cb", pa.float64(), "-", "ship.hull.Cb: block coefficient asked of the parametric form (NaN otherwise)"),
    ("hull_Cwp", pa.float64(), "-", "ship.hull.Cwp: waterplane coefficient asked of the parametric form (NaN otherwise)"),
    ("hull_LCB", pa.float64(), "length", "ship.hull.LCB: centre of buoyancy asked of the parametric form, from the stern (NaN otherwise)"),
    ("hull_LCF", pa.float64(), "length", "ship.hull.LCF: centre of the waterplane asked of the parametric form, from the stern (NaN: the form's own)"),
    ("hull_k_yy", pa.float64(), "length", "pitch radius of gyration of the hull about G used (ship.hull.k_yy, default 0.25 L)"),
    ("hull_rho_w", pa.float64(), "density", "water density used (ship.hull.rho_w)"),
    ("hull_KG", pa.float64(), "length", "ship.hull.KG: G above the keel (NaN: eq. 3's waterplane pitch stiffness only)"),
    ("hull_n_stations", pa.int64(), "-", "number of stations of the strip integrals (0: a hull given by its mesh)"),
    ("hull_volume", pa.float64(), "volume", "displaced volume nabla by the station quadrature (a mesh: the mesh's volume)"),
    ("hull_lcb", pa.float64(), "length", "centre of buoyancy from the stern by the station quadrature (a mesh: the mesh's)"),
    ("hull_Lg_from_lcb", pa.bool_(), "-", "Lg was taken as the centre of buoyancy (ship.hull.Lg null)"),
    ("frequency", pa.string(), "-", "frequency rule of the coefficients: natural, given or inf"),
    ("omega_heave", pa.float64(), "rad/s", "frequency of the heave row's coefficients a, b, d, e (inf: the high-frequency limit)"),
    ("omega_pitch", pa.float64(), "rad/s", "frequency of the pitch row's coefficients A, B, D, E"),
    ("strip_iterations", pa.int64(), "-", "fixed-point iterations of the natural frequencies (0 unless frequency=natural), of the method that computed the coefficients (the panel code: its solves per row)"),
    ("hull_method", pa.string(), "-", "ship.hull.method: what computed a, b, d, e, A, B, D, E: strip (eq. 3) or bem (the 3-D panel code)"),
    ("hull_panels", pa.int64(), "-", "panels of the panel code's mesh of the hull, both sides, without the lid (0 for strip theory)"),
    ("hull_lid_panels", pa.int64(), "-", "panels of the panel code's lid on the waterplane (0: none)"),
    ("hull_mesh", pa.string(), "-", "ship.hull.mesh: the mesh file of a hull given by its mesh (empty otherwise)"),
]  # fmt: skip
#: The summary's columns of a ship given by its hull (``summary_schema(units, hull=True)``).
HULL_SUMMARY_COLUMNS: tuple[str, ...] = tuple(r[0] for r in _HULL_SUMMARY)
_OMEGAS = ("omega_heave", "omega_pitch")
_RADIATION_SUMMARY = [
    ("radiation", pa.string(), "-", "the radiation forces: constant (the ship's coefficients a ... E) or cummins (the Cummins equation: M_inf = Mb + Ah_inf and the fitted memory term)"),
    ("radiation_id", pa.string(), "-", "content hash of the Cummins model (joins radiation_models.parquet; empty for constant)"),
    ("radiation_source", pa.string(), "-", "where its frequency data came from: strip, bem (the hull's method) or the ship.hydro.file table (empty for constant)"),
    ("radiation_order", pa.int64(), "-", "states of the fitted memory term (0 for constant)"),
    ("radiation_r2", pa.float64(), "-", "R^2 of the fit's retardation function Kr(t) against the data's (NaN for constant)"),
    ("radiation_err_damping", pa.float64(), "-", "worst error of the fit's damping Bh(w) over the data, relative to each entry's scale"),
    ("radiation_err_added_mass", pa.float64(), "-", "worst error of the fit's Ah(w) - Ah_inf over the data, relative to each entry's scale"),
    ("radiation_stable", pa.bool_(), "-", "every pole of the fit in the left half-plane (false for constant)"),
    ("radiation_passive", pa.bool_(), "-", "the fit's damping Bh(w) positive semi-definite at every frequency checked (false for constant)"),
    ("radiation_passivity_margin", pa.float64(), "-", "smallest scaled eigenvalue of the fit's Bh(w) over the frequencies checked (NaN for constant)"),
]  # fmt: skip
#: The summary's columns of a study with Cummins cases (``summary_schema(units, radiation=True)``).
RADIATION_SUMMARY_COLUMNS: tuple[str, ...] = tuple(r[0] for r in _RADIATION_SUMMARY)
_RADIATION_MODELS = [
    ("radiation_id", pa.string(), "-", "the model (joins summary.radiation_id)"),
    ("source", pa.string(), "-", "its frequency data: strip, bem or the table's path"),
    ("order", pa.int64(), "-", "states of the memory term"),
    ("r2", pa.float64(), "-", "R^2 of the fit's Kr(t) against the data's"),
    ("err_damping", pa.float64(), "-", "worst scaled error of the fit's Bh(w)"),
    ("omega_err_damping", pa.float64(), "rad/s", "where it is"),
    ("err_added_mass", pa.float64(), "-", "worst scaled error of the fit's Ah(w) - Ah_inf"),
    ("omega_err_added_mass", pa.float64(), "rad/s", "where it is"),
    ("stable", pa.bool_(), "-", "every pole in the left half-plane"),
    ("passive", pa.bool_(), "-", "Bh(w) of the fit positive semi-definite where checked"),
    ("passivity_margin", pa.float64(), "-", "smallest scaled eigenvalue of the fit's Bh(w)"),
    ("tol_damping", pa.float64(), "-", "the fit's accuracy asked on Bh"),
    ("tol_added_mass", pa.float64(), "-", "the fit's accuracy asked on Ah - Ah_inf"),
    ("M_inf", pa.list_(pa.float64()), "-", "Mb + Ah_inf row-major [mass, mass length; mass length, mass length^2]"),
    ("Mb", pa.list_(pa.float64()), "-", "the body's own inertia, row-major (as M_inf): Ah = a - Mb"),
    ("Ar", pa.list_(pa.float64()), "1/s", "the realisation's state matrix, row-major (order x order)"),
    ("Br", pa.list_(pa.float64()), "-", "its input matrix, row-major (order x 2): xr' = Ar xr + Br q'"),
    ("Cr", pa.list_(pa.float64()), "-", "its output matrix, row-major (2 x order): the memory force Cr xr [force; force length]"),
    ("pole", pa.int64(), "-", "index of the pole (eigenvalue of Ar) of this row"),
    ("pole_real", pa.float64(), "1/s", "its real part"),
    ("pole_imag", pa.float64(), "1/s", "its imaginary part"),
]  # fmt: skip
_HULL_SECTIONS = [
    ("hull_id", pa.string(), "-", "the hull (joins summary.hull_id)"),
    ("station", pa.int64(), "-", "index of the station from the stern, from 0"),
    ("x", pa.float64(), "length", "station position from the stern"),
    ("x_prime", pa.float64(), "length", "x' = x - Lg, from G, positive towards the bow (eq. 3)"),
    ("B1", pa.float64(), "length", "waterline beam of the section"),
    ("T", pa.float64(), "length", "draft of the section"),
    ("sigma", pa.float64(), "-", "area coefficient S / (B1 T) of the section"),
    ("S", pa.float64(), "area", "immersed area of the section"),
    ("m_prime_heave", pa.float64(), "mass/length", "sectional heave added mass m' at omega_heave (2-D, deep water, Lewis form)"),
    ("N_prime_heave", pa.float64(), "damping/length", "sectional heave radiation damping N' at omega_heave"),
    ("m_prime_pitch", pa.float64(), "mass/length", "m' at omega_pitch (the pitch row's)"),
    ("N_prime_pitch", pa.float64(), "damping/length", "N' at omega_pitch"),
    ("omega_heave", pa.float64(), "rad/s", "frequency of the heave row's coefficients"),
    ("omega_pitch", pa.float64(), "rad/s", "frequency of the pitch row's coefficients"),
]  # fmt: skip
_HULL_FREQ_DOCS = dict(
    a="hull mass plus heave added mass (strip: int m' dx' + rho_w nabla, eq. 3; bem: A33 + rho_w nabla)",
    b="heave damping (strip: int N' dx'; bem: B33)",
    d="heave-pitch inertia coupling (strip: int m' x' dx'; bem: -A35)",
    e="heave-pitch damping coupling (strip: int N' x' dx'; bem: -B35)",
    A="pitch inertia (strip: int m' x'^2 dx' + k_yy^2 rho_w nabla; bem: A55 + k_yy^2 rho_w nabla)",
    B="pitch damping (strip: int N' x'^2 dx'; bem: B55)",
    D="pitch-heave inertia coupling (strip: = d; bem: -A53)",
    E="pitch-heave damping coupling (strip: = e; bem: -B53)",
)  # fmt: skip
_METHOD = ("method", pa.string(), "-", "what computed the row: strip (strip theory, eq. 3) or bem (the 3-D panel code)")


def _unit(kind: str, units: str) -> str:
    base = UNITS[units]
    length, mass, force = base["length"], base["mass"], base["force"]
    composite = {
        "velocity": f"{length}/s",
        "acceleration": f"{length}/s^2",
        "area": f"{length}^2",
        "volume": f"{length}^3",
        "density": f"{mass}/{length}^3",
        "mass/length": f"{mass}/{length}",
        "damping/length": f"{force} s/{length}^2",
        "force/length": f"{force}/{length}",
        "force s/length": f"{force} s/{length}",
    }
    return composite.get(kind, base.get(kind, kind))


def _schema(rows, units: str, extra) -> pa.Schema:
    fields = [
        pa.field(n, t, metadata={"unit": _unit(u, units), "description": d}) for n, t, u, d in rows
    ]
    fields += extra
    return pa.schema(fields)


def summary_schema(units: str, hull: bool = False, radiation: bool = False) -> pa.Schema:
    """Schema of ``summary.parquet`` for the unit system ``units`` (``US`` or ``SI``); with
    ``hull``, the hull's columns (:data:`HULL_SUMMARY_COLUMNS`) follow the ship's; with
    ``radiation`` (a study with Cummins cases), :data:`RADIATION_SUMMARY_COLUMNS` after
    them."""
    ship = [
        pa.field(k, pa.float64(), metadata={"unit": u, "description": _SHIP_DOCS[k]})
        for k, u in _SHIP_UNITS[units].items()
    ]
    ship.append(
        pa.field(
            "mass_reference",
            pa.string(),
            metadata={"unit": "-", "description": "reference mass M: virtual (a) or displacement"},
        )
    )
    if hull:
        ship += list(_schema(_HULL_SUMMARY, units, []))
    if radiation:
        ship += list(_schema(_RADIATION_SUMMARY, units, []))
    return _schema(_SUMMARY, units, ship)


_RADIATION_CURVES = [
    ("radiation_id", pa.string(), "-", "the model (joins summary.radiation_id)"),
    ("quantity", pa.string(), "-", "Bh (damping [as b, e, B]), Ah (added mass [as a, d, A], without the body's inertia) or Kr (retardation function [damping/s])"),
    ("entry", pa.string(), "-", "11 heave-heave, 12 heave-pitch, 21 pitch-heave, 22 pitch-pitch (the paper's signs: Bh_12 = -e, Ah_12 = -d + 0)"),
    ("omega", pa.float64(), "rad/s", "frequency (NaN for Kr)"),
    ("t", pa.float64(), "s", "time lag (NaN for Bh, Ah)"),
    ("data", pa.float64(), "-", "the frequency data's value (NaN where only the fit is given), in the ship's units of the quantity"),
    ("fit", pa.float64(), "-", "the fitted state-space model's value, in the same units"),
]  # fmt: skip


def radiation_curves_schema(units: str) -> pa.Schema:
    """Schema of ``radiation_curves.parquet``: the data and the fit of each Cummins model."""
    return _schema(_RADIATION_CURVES, units, [])


def radiation_models_schema(units: str) -> pa.Schema:
    """Schema of ``radiation_models.parquet``: one row per Cummins model and pole."""
    return _schema(_RADIATION_MODELS, units, [])


def timeseries_schema(units: str) -> pa.Schema:
    """Schema of ``timeseries.parquet`` for the unit system ``units``."""
    return _schema(_TIMESERIES, units, [])


def loads_schema(units: str) -> pa.Schema:
    """Schema of ``loads.parquet`` (one row per case and load of the several-loads cases)."""
    return _schema(_LOADS, units, [])


def load_series_schema(units: str) -> pa.Schema:
    """Schema of ``load_timeseries.parquet`` (per load, per time of the kept series)."""
    return _schema(_LOAD_SERIES, units, [])


def hull_sections_schema(units: str) -> pa.Schema:
    """Schema of ``hull_sections.parquet``: one row per hull and station (ships from a hull)."""
    return _schema(_HULL_SECTIONS, units, [])


def hull_frequencies_schema(units: str) -> pa.Schema:
    """Schema of ``hull_frequencies.parquet``: one row per hull and frequency of the grid, the
    frequency-dependent coefficients of eq. (3)."""
    coeffs = [
        pa.field(k, pa.float64(), metadata={"unit": _SHIP_UNITS[units][k], "description": doc})
        for k, doc in _HULL_FREQ_DOCS.items()
    ]
    rows = [
        ("hull_id", pa.string(), "-", "the hull (joins summary.hull_id)"),
        ("omega", pa.float64(), "rad/s", "frequency of the grid (inf: the panel code's infinite-frequency limit)"),
    ]
    tail = [r for r in _HULL_SECTIONS if r[0] in _OMEGAS] + [_METHOD]
    return pa.schema(list(_schema(rows, units, [])) + coeffs + list(_schema(tail, units, [])))


def hull_coefficients_schema(units: str) -> pa.Schema:
    """Schema of ``hull_coefficients.parquet``: one row per hull and method, the twelve
    coefficients at the method's frequency rule."""
    coeffs = [
        pa.field(k, pa.float64(), metadata={"unit": _SHIP_UNITS[units][k], "description": _SHIP_DOCS[k]})
        for k in "abcdegABCDEG"
    ]
    head = [("hull_id", pa.string(), "-", "the hull (joins summary.hull_id)"), _METHOD]
    tail = [
        ("frequency", pa.string(), "-", "frequency rule: natural, given or inf"),
        *(r for r in _HULL_SECTIONS if r[0] in _OMEGAS),
        ("iterations", pa.int64(), "-", "fixed-point iterations (strip) or solves per row (bem) of the natural frequencies"),
        ("panels", pa.int64(), "-", "panels of the panel code's mesh, both sides, without the lid (0 for strip theory)"),
        ("lid_panels", pa.int64(), "-", "panels of the panel code's lid (0: none, or strip theory)"),
    ]
    return pa.schema(list(_schema(head, units, [])) + coeffs + list(_schema(tail, units, [])))
