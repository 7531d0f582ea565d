"""Quantities the report derives from the summary table (pandas only; no solver).

Definitions (also in the README and the report):

- overall maximum: the larger of the contact-phase and free-phase maxima of a case;
  ``peak_window="contact"`` uses the contact phase alone.
- critical speed: the ``v0/sqrt(L g0)`` at which the maximum heave of a speed sweep peaks,
  refined by a parabola through the largest grid point and its two neighbours.
- threshold speed: the lowest speed above the critical one beyond which the maximum heave no
  longer exceeds a reference, i.e. stays at or below it up to the end of the sweep; the
  crossing is interpolated linearly between grid points. Two references: the initial static
  heave (``z/z_st = 1``) and the quasi-static envelope (the largest static heave over all load
  positions, ``z_qs_max_norm``). NaN: the maximum still exceeds the reference at the sweep's
  end, or never exceeded it above the critical speed.
- dynamic amplification: a maximum divided by its quasi-static envelope.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = [
    "HULL_KEYS",
    "SHIP_KEYS",
    "swept_keys",
    "with_peaks",
    "speed_sweeps",
    "critical_speeds",
    "refined_argmax",
    "threshold_speed",
    "pair_models",
]

_GROUP = ["experiment", "model", "mass_ratio", "x0", "a", "b", "c", "d", "e", "g", "A", "B",
          "C", "D", "E", "G", "L", "Lg", "g0"]  # fmt: skip
EXCEED_TOL = 1e-6  # a maximum "exceeds" a reference when above it by more than this (relative)
#: The summary's input columns of a ship given by its hull (what a hull sweep sweeps) ...
HULL_KEYS = ("hull_L", "hull_beam", "hull_draft", "hull_Cb", "hull_Cwp", "hull_LCB",
             "hull_LCF", "hull_k_yy", "hull_rho_w", "hull_KG")  # fmt: skip
#: ... and of a ship given by its coefficients.
SHIP_KEYS = ("a", "b", "c", "d", "e", "g", "A", "B", "C", "D", "E", "G", "L", "Lg", "g0",
             "displacement")  # fmt: skip


def swept_keys(rows: pd.DataFrame) -> list[str]:
    """The ship or hull input columns that vary within ``rows`` (a ship sweep's keys)."""
    keys = HULL_KEYS if "hull_id" in rows else SHIP_KEYS
    return [k for k in keys if k in rows and rows[k].nunique(dropna=True) > 1]


def with_peaks(summary: pd.DataFrame, peak_window: str = "overall") -> pd.DataFrame:
    """The summary with ``z_peak``, ``theta_peak`` (normalised maxima over the chosen window),
    ``z_peak_dim`` [length], and the dynamic amplifications ``z_amp``, ``theta_amp``."""
    df = summary.copy()
    if peak_window == "overall":
        df["z_peak"] = np.fmax(df["z_max_norm"], df["z_max_norm_free"])
        df["theta_peak"] = np.fmax(df["theta_absmax_norm"], df["theta_absmax_norm_free"])
    elif peak_window == "contact":
        df["z_peak"] = df["z_max_norm"]
        df["theta_peak"] = df["theta_absmax_norm"]
    else:
        raise ValueError(f"report.peak_window={peak_window!r}: expected 'overall' or 'contact'")
    df["z_peak_dim"] = df["z_peak"] * df["z_st"]
    df["z_amp"] = df["z_peak"] / df["z_qs_max_norm"]
    df["theta_amp"] = df["theta_peak"] / df["theta_qs_absmax_norm"]
    return df


def speed_sweeps(df: pd.DataFrame, min_points: int = 5) -> list[tuple[dict, pd.DataFrame]]:
    """Groups of rows that differ only in speed (at least ``min_points`` speeds), each sorted
    by ``v0_norm``: ``(keys, rows)``."""
    ok = df[df["status"] == "ok"]
    out = []
    for keys, rows in ok.groupby(_GROUP, sort=False, dropna=False):
        if rows["v0_norm"].nunique() >= min_points:
            out.append((dict(zip(_GROUP, keys, strict=True)), rows.sort_values("v0_norm")))
    return out


def refined_argmax(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """The maximum of sampled ``y(x)``, refined by the parabola through the largest sample and
    its neighbours (the sample itself at an end of the range)."""
    i = int(np.nanargmax(y))
    if i == 0 or i == len(y) - 1:
        return float(x[i]), float(y[i])
    x0, x1, x2 = x[i - 1 : i + 2]
    y0, y1, y2 = y[i - 1 : i + 2]
    denom = (x0 - x1) * (x0 - x2) * (x1 - x2)
    a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / denom
    b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / denom
    if a >= 0:
        return float(x1), float(y1)
    xv = -b / (2 * a)
    c = y1 - a * x1 * x1 - b * x1
    return float(xv), float(a * xv * xv + b * xv + c)


def threshold_speed(x: np.ndarray, y: np.ndarray, ref: np.ndarray, above: float) -> float:
    """Lowest ``x > above`` beyond which ``y <= ref`` up to the end (linear crossing); NaN when
    ``y`` still exceeds ``ref`` at the end, or never does above ``above``."""
    ref = np.broadcast_to(np.asarray(ref, float), np.shape(y))
    exceeds = y > ref * (1 + EXCEED_TOL)
    sel = np.nonzero(x > above)[0]
    if sel.size == 0:
        return float("nan")
    if exceeds[sel[-1]]:
        return float("nan")
    ex = sel[exceeds[sel]]
    if ex.size == 0:
        return float("nan")
    j = int(ex[-1])
    d0, d1 = y[j] - ref[j], y[j + 1] - ref[j + 1]
    return float(x[j] + (x[j + 1] - x[j]) * d0 / (d0 - d1))


def critical_speeds(df: pd.DataFrame) -> pd.DataFrame:
    """Per speed sweep (experiment, model, mass ratio, and in a ship sweep the swept hull keys
    and the ship's coefficients that vary): critical speed, the peak there, and the threshold
    speeds against the static heave and the quasi-static envelope."""
    rows = []
    ok = df[df["status"] == "ok"]
    ship = [c for c in _GROUP[4:] if c in ok and ok[c].nunique() > 1]  # a ship sweep's keys
    hull = [k for k in swept_keys(ok) if k not in ship]  # a hull sweep's: each hull by its key
    for keys, g in speed_sweeps(df):
        v, z = g["v0_norm"].to_numpy(), g["z_peak"].to_numpy()
        vc, zc = refined_argmax(v, z)
        env = g["z_qs_max_norm"].to_numpy()
        rows.append({
            "experiment": keys["experiment"], "model": keys["model"],
            "mass_ratio": keys["mass_ratio"], "x0": keys["x0"],
            **{k: g[k].iloc[0] for k in hull}, **{c: keys[c] for c in ship},
            "v_crit_norm": vc, "z_peak_at_v_crit": zc,
            "v_threshold_static_norm": threshold_speed(v, z, 1.0, vc),
            "v_threshold_quasi_static_norm": threshold_speed(v, z, env, vc),
            "n_speeds": len(g),
        })  # fmt: skip
    return pd.DataFrame(rows)


def pair_models(df: pd.DataFrame) -> pd.DataFrame:
    """Moving mass and moving force side by side for the same experiment and case inputs, on
    the same ship (a ship sweep pairs each ship's mass with its own force): columns suffixed
    ``_mass`` and ``_force``."""
    keys = ["experiment", "mass_ratio", "v0_norm", "x0", *(c for c in _GROUP[4:] if c in df)]
    mass = df[(df["model"] == "mass") & (df["status"] == "ok")]
    force = df[(df["model"] == "force") & (df["status"] == "ok")]
    return mass.merge(force, on=keys, suffixes=("_mass", "_force"))
