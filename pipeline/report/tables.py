"""The report's tables: critical speeds, the peaks of the time-history case, several loads
(one table per case, one per load), each with a unit for every numeric column.

The CSV files under ``tables/`` keep the plain column names (as in the Parquet files); the
report shows each header with its unit (:func:`headers`).
"""

from __future__ import annotations

import pandas as pd

from ..analysis import pair_models
from .data import SHIP_COLUMNS, StudyData
from .figures.paper import history_case, ship_note
from .hull import SHIP_UNITS

__all__ = ["UNIT_OF", "case_peaks", "headers", "several_cases", "several_loads", "sprung_loads"]

#: The unit of a report column; {L}, {M} stand for the study's length and mass units.
UNIT_OF = {
    "mass_ratio": "-", "x0": "{L}", "v0": "{L}/s", "m": "{M}", "a": "{L}/s^2", "t_start": "s",
    "t1": "s", "t_leave": "s", "tau_sep": "-", "n_loads": "-", "load": "-",
    "v_crit_norm": "-", "z_peak_at_v_crit": "-", "v_threshold_static_norm": "-",
    "v_threshold_quasi_static_norm": "-", "n_speeds": "-",
    "moving_mass": "-", "moving_force": "-", "mass_over_force": "-",
    "z_peak": "-", "theta_peak": "-", "z_peak_dim": "{L}", "P_min_ratio": "-",
    "P_max_ratio": "-", "separated": "-",
    "gear_k": "{F}/{L}", "touchdown_sink_rate": "{L}/s", "load_factor": "-",
    "t_gear_force_max": "s", "compression_max": "{L}", "bounces": "-", "airborne_time": "s",
}  # fmt: skip
_PEAK_METRICS = ("z_max_norm", "z_max_norm_free", "theta_absmax_norm", "theta_absmax_norm_free",
                 "theta_min_norm", "P_min_ratio", "P_max_ratio")  # fmt: skip


def headers(df: pd.DataFrame, data: StudyData) -> tuple[str, ...]:
    """Each column name with its unit in brackets (text columns as they are)."""
    out = []
    for c in df.columns:
        unit = UNIT_OF.get(c)
        if unit is None and c in SHIP_UNITS:  # a ship sweep's coefficient, e.g. b [lbf s/ft]
            unit = SHIP_UNITS[c](data.units)
        out.append(c if unit is None else f"{c} [{unit.format(L=data.L, M=data.M, F=data.F)}]")
    return tuple(out)


def case_peaks(data: StudyData) -> tuple[pd.DataFrame, str]:
    """The normalised peaks of the first case that has both models, mass and force side by
    side (from the experiment of Figs. 5-7 when there is one), and a line that says which
    case it is, and why that one when no experiment keeps time series (the first case of
    both models, on the first ship of a ship sweep)."""
    found = history_case(data)
    rows = data.summary
    if found is not None:
        rows = rows[rows["experiment"] == found[0]]
    pairs = pair_models(rows)
    if pairs.empty:
        return pd.DataFrame(), ""
    p = pairs.iloc[0]
    df = pd.DataFrame(
        [{"metric": k, "moving_mass": p[f"{k}_mass"], "moving_force": p[f"{k}_force"],
          "mass_over_force": p[f"{k}_mass"] / p[f"{k}_force"]} for k in _PEAK_METRICS]
    )  # fmt: skip
    case = (
        f"experiment {p['experiment']}: m/M = {p['mass_ratio']:.4g}, v0 = {p['v0_mass']:.4g} "
        f"{data.L}/s (v0/sqrt(L g0) = {p['v0_norm']:.4g}), x0 = {p['x0']:.4g} {data.L}"
    )
    if bool(p["separated_mass"]):
        case += f"; the moving mass loses contact at t/t1 = {p['tau_sep_mass']:.3g}"
    if found is None:
        # the case's ship: its columns (the same for both models, suffixed if not paired on)
        keys = {
            c: p[c] if c in p.index else p[f"{c}_mass"]
            for c in ("experiment", *SHIP_COLUMNS)
            if c in rows
        }
        case += (
            "; no experiment keeps time series: this is the first case with both models"
            f"{ship_note(data, keys)}"
        )
    return df, case


def _history_rows(data: StudyData) -> tuple[pd.DataFrame, set]:
    if data.several_series is None:
        return data.several.iloc[0:0], set()
    exps = set(data.several_series["experiment"])
    return data.several[data.several["experiment"].isin(exps)], exps


def several_cases(data: StudyData) -> pd.DataFrame:
    """One row per several-loads case of the experiments that keep series: its loads and
    its peaks (the case-level quantities, once)."""
    rows, _ = _history_rows(data)
    if rows.empty:
        return pd.DataFrame()
    cols = ["experiment", "model", "n_loads", "m", "mass_ratio", "t1", "z_peak", "theta_peak",
            "z_peak_dim", "P_min_ratio", "separated"]  # fmt: skip
    return rows.drop_duplicates(["case_id", "experiment"])[cols].reset_index(drop=True)


def several_loads(data: StudyData) -> pd.DataFrame:
    """One row per load of those cases: its inputs and its own contact metrics."""
    _, exps = _history_rows(data)
    if data.loads is None or not exps:
        return pd.DataFrame()
    rows = data.loads[data.loads["experiment"].isin(exps)]
    cols = ["experiment", "model", "load", "m", "x0", "v0", "a", "t_start", "P_min_ratio",
            "P_max_ratio", "separated", "t_leave", "departure"]  # fmt: skip
    return rows[cols].reset_index(drop=True)


def sprung_loads(data: StudyData) -> pd.DataFrame:
    """One row per geared load: its gear and sink rate, its peak gear force over its weight
    (``load_factor``) and when, its peak compression, bounces and time in the air, and its
    case's peaks of heave and pitch."""
    if data.loads is None or "gear_k" not in data.loads:
        return pd.DataFrame()
    rows = data.loads[data.loads["gear_k"].notna()]
    if rows.empty:
        return pd.DataFrame()
    peaks = data.several.set_index("case_id")[["z_peak", "theta_peak", "g0"]]
    rows = rows.join(peaks, on="case_id")
    rows = rows.assign(load_factor=rows["gear_force_max"] / (rows["m"] * rows["g0"]))
    cols = ["experiment", "load", "m", "gear_k", "touchdown_sink_rate", "load_factor",
            "t_gear_force_max", "compression_max", "bounces", "airborne_time", "z_peak",
            "theta_peak"]  # fmt: skip
    return rows[cols].reset_index(drop=True)
