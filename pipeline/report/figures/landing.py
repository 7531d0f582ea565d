"""Sprung loads (issue #24; beyond the paper): a landing on a gear through time beside the
rigid mass of the same landing, and the peaks of a landing sweep over the sink rate and the
gear stiffness (a map, and the load factor against the sink rate for each stiffness)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..data import StudyData
from .common import LOAD_GREYS, Drawn, Family, FigureSpec, new_figure

__all__ = ["FAMILY", "LANDING_FIGURES"]

_SAME_LANDING = ("m", "x0", "v0", "a")  # a rigid load of the same landing: these equal


def _sprung_loads(data: StudyData) -> pd.DataFrame:
    """The loads table's rows with a gear (empty without one)."""
    if data.loads is None or "gear_k" not in data.loads:
        return pd.DataFrame()
    return data.loads[np.isfinite(data.loads["gear_k"].to_numpy(float))]


def _rigid_twin(data: StudyData, row: pd.Series) -> str | None:
    """The case id of a rigid one-load case with a time series and the same landing (mass,
    touch-down point, speed, deceleration), or None."""
    if data.several_series is None:
        return None
    kept = set(data.several_series["case_id"])
    loads = data.loads
    rigid = loads[~np.isfinite(loads["gear_k"].to_numpy(float)) & loads["case_id"].isin(kept)]
    counts = loads.groupby("case_id")["load"].count()
    rigid = rigid[rigid["case_id"].map(counts) == 1]
    same = np.ones(len(rigid), bool)
    for k in _SAME_LANDING:
        same &= np.isclose(rigid[k].to_numpy(float), float(row[k]), rtol=1e-12)
    same &= (rigid["model"] == "mass").to_numpy()
    return str(rigid["case_id"].iloc[int(np.argmax(same))]) if same.any() else None


def landing_histories(data: StudyData) -> Drawn:
    """Gear force, heave and pitch through a landing, and the rigid mass's beside them."""
    sprung = _sprung_loads(data)
    if data.several_series is None or data.load_series is None or sprung.empty:
        return None, "no time series of a geared load"
    kept = sprung[sprung["case_id"].isin(set(data.load_series["case_id"]))]
    if kept.empty:
        return None, "no time series of a geared load"
    row = kept.iloc[0]
    case_id, weight = row["case_id"], float(row["m"]) * _g0(data, row["case_id"])
    fig, axes = new_figure(ncols=3, width=12.0, height=3.4)
    axes = axes[0]
    s = data.several_series[data.several_series["case_id"] == case_id].sort_values("t")
    ls = data.load_series[(data.load_series["case_id"] == case_id)
                          & (data.load_series["load"] == row["load"])].sort_values("t")  # fmt: skip
    axes[0].plot(ls["t"], ls["gear_force"] / weight, "-", color="k", lw=1.1, label="gear force")
    on = ls["on_deck"].to_numpy(bool)
    axes[0].plot(ls["t"][on], (ls["P"] / weight)[on], ":", color="0.45", lw=1.0,
                 label="wheel's contact force")  # fmt: skip
    lab = f"sprung, sink rate {float(row['touchdown_sink_rate']):.3g} {data.L}/s"
    axes[1].plot(s["t"], s["z_norm"], "-", color="k", lw=1.1, label=lab)
    axes[2].plot(s["t"], s["theta_norm"], "-", color="k", lw=1.1, label=lab)
    twin = _rigid_twin(data, row)
    note = f"case {case_id}"
    if twin is not None:
        r = data.several_series[data.several_series["case_id"] == twin].sort_values("t")
        rl = data.load_series[data.load_series["case_id"] == twin].sort_values("t")
        on = rl["on_deck"].to_numpy(bool)
        axes[0].plot(rl["t"][on], (rl["P"] / weight)[on], "--", color=LOAD_GREYS[1], lw=1.1,
                     label="rigid mass: contact force")  # fmt: skip
        axes[1].plot(r["t"], r["z_norm"], "--", color=LOAD_GREYS[1], lw=1.1, label="rigid mass")
        axes[2].plot(r["t"], r["theta_norm"], "--", color=LOAD_GREYS[1], lw=1.1,
                     label="rigid mass")  # fmt: skip
        note += f", rigid case {twin}"
    labels = ("force / (m g0) [-]", "z / z_st [-]", "theta / theta_st [-]")
    for ax, yl in zip(axes, labels, strict=True):
        ax.set_xlabel("t [s]")
        ax.set_ylabel(yl)
        ax.legend(fontsize=7, framealpha=0.6)
    axes[0].set_title(f"experiment {row['experiment']}: gear k = {float(row['gear_k']):.3g} "
                      f"{data.F}/{data.L}", fontsize=8, loc="left")  # fmt: skip
    return fig, note


def _g0(data: StudyData, case_id: str) -> float:
    return float(data.several.loc[data.several["case_id"] == case_id, "g0"].iloc[0])


def _map_sweep(data: StudyData):
    """An experiment whose geared loads sweep the sink rate and the gear stiffness (two
    values at least each), at one mass: its per-load rows joined with the case peaks."""
    sprung = _sprung_loads(data)
    if sprung.empty:
        return None
    peaks = data.several.set_index("case_id")[["z_peak", "theta_peak", "g0"]]
    for exp, rows in sprung.groupby("experiment", sort=False):
        rows = rows.join(peaks, on="case_id")
        rows = rows[(rows["status"] == "ok") & (rows["load"] == 0)]
        if rows["m"].nunique() > 1:
            rows = rows[np.isclose(rows["m"], rows["m"].median())]
        if rows["gear_k"].nunique() >= 2 and rows["touchdown_sink_rate"].nunique() >= 2:
            return exp, rows
    return None


def landing_map(data: StudyData) -> Drawn:
    """Peak gear force / (m g0) and peak |pitch| / theta_st over sink rate x gear stiffness."""
    got = _map_sweep(data)
    if got is None:
        return None, "no landing experiment sweeps both the sink rate and the gear stiffness"
    exp, rows = got
    vs = np.sort(rows["touchdown_sink_rate"].unique())
    ks = np.sort(rows["gear_k"].unique())
    grid = rows.set_index(["gear_k", "touchdown_sink_rate"])
    fig, axes = new_figure(ncols=2, width=11.0, height=4.0)
    for ax, (col, title) in zip(axes[0], (("load_factor", "peak gear force / (m g0) [-]"),
                                          ("theta_peak", "peak |theta / theta_st| [-]")),
                                strict=True):  # fmt: skip
        vals = np.full((ks.size, vs.size), np.nan)
        for i, k in enumerate(ks):
            for j, v in enumerate(vs):
                if (k, v) in grid.index:
                    r = grid.loc[(k, v)]
                    r = r.iloc[0] if isinstance(r, pd.DataFrame) else r
                    vals[i, j] = (r["gear_force_max"] / (r["m"] * r["g0"]) if col == "load_factor"
                                  else r[col])  # fmt: skip
        mesh = ax.pcolormesh(vs, ks, vals, shading="nearest", cmap="viridis")
        cs = ax.contour(vs, ks, vals, colors="w", linewidths=0.6)
        ax.clabel(cs, fontsize=6, fmt="%.3g")
        fig.colorbar(mesh, ax=ax, label=title)
        ax.set_yscale("log")
        ax.set_xlabel(f"sink rate [{data.L}/s]")
        ax.set_ylabel(f"gear stiffness k [{data.F}/{data.L}]")
    axes[0][0].set_title(f"experiment {exp}, m = {float(rows['m'].iloc[0]):.3g} {data.M}",
                         fontsize=8, loc="left")  # fmt: skip
    return fig, f"experiment {exp}"


def landing_load_factor(data: StudyData) -> Drawn:
    """Peak gear force / (m g0) and peak heave against the sink rate, one line per stiffness."""
    got = _map_sweep(data)
    if got is None:
        return None, "no landing experiment sweeps both the sink rate and the gear stiffness"
    exp, rows = got
    fig, axes = new_figure(ncols=3, width=13.0, height=3.6)
    axes = axes[0]
    styles = ["-", "--", "-.", ":", (0, (5, 1))]
    for n, (k, g) in enumerate(rows.groupby("gear_k")):
        g = g.sort_values("touchdown_sink_rate")
        st = dict(ls=styles[n % len(styles)], color="k", lw=1.1,
                  label=f"k = {k:.3g} {data.F}/{data.L}")  # fmt: skip
        x = g["touchdown_sink_rate"]
        axes[0].plot(x, g["gear_force_max"] / (g["m"] * g["g0"]), **st)
        axes[1].plot(x, g["z_peak"], **st)
        axes[2].plot(x, g["bounces"], marker="o", ms=3, **st)
    labels = ("peak gear force / (m g0) [-]", data.peak_label("z / z_st") + " [-]",
              "bounces (lift-offs) [-]")  # fmt: skip
    for ax, yl in zip(axes, labels, strict=True):
        ax.set_xlabel(f"sink rate [{data.L}/s]")
        ax.set_ylabel(yl, fontsize=8)
        ax.legend(fontsize=6)
    axes[0].set_title(f"experiment {exp}", fontsize=8, loc="left")
    return fig, f"experiment {exp}"


FAMILY = Family(
    name="sprung loads",
    applies=lambda data: not _sprung_loads(data).empty,
    absent="no load with a gear",
    figures=(
        FigureSpec("landing_histories", "A landing on a gear: the gear force and the wheel's "
                   "contact force over the aircraft's weight, heave and pitch against time; "
                   "dashed: the rigid mass of the same landing (standing on the deck from "
                   "t = 0), where the study has it.", landing_histories),
        FigureSpec("landing_peak_map", "Peak gear force over the weight (left) and peak pitch "
                   "(right) over the sink rate and the gear stiffness.", landing_map),
        FigureSpec("landing_load_factor", "Peak gear force over the weight, peak heave and the "
                   "number of bounces against the sink rate, one line per gear stiffness.",
                   landing_load_factor),
    ),
)  # fmt: skip
LANDING_FIGURES = tuple(f.name for f in FAMILY.figures)
