"""``python -m pipeline.report [overrides]``: figures, tables and a report from the Parquet.

Reads only ``<results_dir>/<name>/*.parquet`` (never the solver): the paper's Figs. 5-10, the
moving-mass vs moving-force comparisons, the critical and threshold speeds, and the paper's
conclusions tested against the data. Writes ``figures/`` (PNG and PDF), ``tables/`` (CSV),
``report.md`` and a self-contained ``report.html`` into the study folder. Figures whose data
are absent are skipped with a note.
"""

from __future__ import annotations

import base64
import html
import io
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import hydra  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pyarrow.parquet as pq  # noqa: E402
from omegaconf import DictConfig  # noqa: E402

from . import schema  # noqa: E402,F401  (registers the structured-config schema)
from .analysis import critical_speeds, pair_models, speed_sweeps, with_peaks  # noqa: E402
from .entry import check_command_line  # noqa: E402
from .paths import CONFIG_PATH, results_dir, study_name  # noqa: E402
from .tables import UNITS, atomic_write_text  # noqa: E402

__all__ = ["EXT_FIGURES", "FIGURES", "Report", "build_report", "main"]

MASS_STYLE = {"mass": "-", "force": "--"}  # the paper: solid moving mass, dashed moving force
RATIO_STYLES = ["-", "--", "-."]  # Figs. 9-10: m/M = 0.03, 0.06, 0.1
FIGURES = (
    "fig05_heave_history", "fig06_pitch_history", "fig07_contact_force",
    "fig08_max_heave_vs_speed", "fig09_max_heave_mass_ratios", "fig10_contact_force_mass_ratios",
    "cmp_max_pitch_vs_speed", "cmp_mass_over_force", "cmp_max_heave_map",
    "cmp_min_contact_force_vs_speed", "cmp_dynamic_amplification",
)  # fmt: skip


@dataclass
class Report:
    """What :func:`build_report` made: figure files, notes on skipped figures, tables."""

    folder: Path
    figures: dict[str, list[Path]] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    captions: dict[str, str] = field(default_factory=dict)


class _Data:
    """The study's tables, read once."""

    def __init__(self, folder: Path, peak_window: str) -> None:
        path = folder / "summary.parquet"
        meta_table = pq.read_table(path)
        meta = meta_table.schema.metadata or {}
        self.config_yaml = meta.get(b"shipstudy.config", b"").decode()
        self.units = meta.get(b"shipstudy.units", b"US").decode()
        self.version = meta.get(b"shipstudy.version", b"?").decode()
        self.commit = meta.get(b"shipstudy.git_commit", b"?").decode()
        self.mass_reference = meta.get(b"shipstudy.mass_reference", b"virtual").decode()
        self.peak_window = peak_window
        full = with_peaks(meta_table.to_pandas(), peak_window)
        # the paper's figures and tables use the paper's model (one constant-speed load); the
        # several-loads cases (a non-empty ``loads``) have figures of their own
        several = (
            full["loads"].fillna("") != "" if "loads" in full else pd.Series(False, full.index)
        )
        self.summary = full[~several].reset_index(drop=True)
        self.several = full[several].reset_index(drop=True)
        ts_path = folder / "timeseries.parquet"
        self.series = self.several_series = None
        if ts_path.exists():
            series = pd.read_parquet(ts_path)
            info = full.drop_duplicates("case_id").set_index("case_id")
            cols = ["model", "m", "mass_ratio", "v0", "v0_norm", "x0", "separated", "tau_sep"]
            series = series.join(info[cols], on="case_id")
            is_several = series["case_id"].isin(set(self.several["case_id"]))
            self.series = series[~is_several] if (~is_several).any() else None
            self.several_series = series[is_several] if is_several.any() else None
        loads_path = folder / "loads.parquet"
        self.loads = pd.read_parquet(loads_path) if loads_path.exists() else None
        lts_path = folder / "load_timeseries.parquet"
        self.load_series = pd.read_parquet(lts_path) if lts_path.exists() else None
        self.L = self.units and UNITS[self.units]["length"]
        self.sweeps = speed_sweeps(self.summary)

    def peak_label(self, what: str) -> str:
        win = "contact and free phase" if self.peak_window == "overall" else "contact phase"
        return f"max {what} ({win})"

    # --- selections -----------------------------------------------------------------------
    def history_experiment(self, preferred: str, need_models: bool) -> pd.DataFrame | None:
        """Series of one experiment: the preferred one, else the first that fits."""
        if self.series is None:
            return None
        names = list(dict.fromkeys(self.series["experiment"]))
        order = [preferred] + [n for n in names if n != preferred] if preferred in names else names
        for name in order:
            s = self.series[self.series["experiment"] == name]
            if need_models and set(s["model"]) >= {"mass", "force"}:
                return s
            if not need_models and s[s["model"] == "mass"]["mass_ratio"].nunique() >= 2:
                return s
        return None

    def sweep_groups(self, preferred: str, multi_ratio: bool) -> list[tuple[dict, pd.DataFrame]]:
        """Speed sweeps of one experiment: the preferred one, else the first that fits."""
        by_exp: dict[str, list] = {}
        for keys, g in self.sweeps:
            by_exp.setdefault(keys["experiment"], []).append((keys, g))
        order = (
            [preferred] + [e for e in by_exp if e != preferred]
            if preferred in by_exp
            else list(by_exp)
        )
        for exp in order:
            groups = by_exp[exp]
            ratios = {k["mass_ratio"] for k, _ in groups if k["model"] == "mass"}
            if multi_ratio and len(ratios) >= 2:
                return groups
            if not multi_ratio and {k["model"] for k, _ in groups} >= {"mass", "force"}:
                return groups
        return []


# --- figures ---------------------------------------------------------------------------------


def _tau_line(ax) -> None:
    ax.axvline(1.0, color="0.5", lw=0.8, ls=":")
    ax.text(
        1.0,
        0.02,
        " load leaves (t/t1 = 1)",
        transform=ax.get_xaxis_transform(),
        fontsize=7,
        color="0.4",
    )


def _first_case(s: pd.DataFrame, model: str) -> pd.DataFrame:
    rows = s[s["model"] == model]
    return rows[rows["case_id"] == rows["case_id"].iloc[0]] if len(rows) else rows


def _history(data: _Data, column: str, ylabel: str, title: str, extra=None, contact_only=False):
    s = data.history_experiment("time_histories", need_models=True)
    if s is None:
        return None, "no time series with both a moving mass and a moving force"
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for model in ("mass", "force"):
        c = _first_case(s, model)
        if contact_only:
            c = c[c["phase"].astype(str) == "contact"]
        ax.plot(c["tau"], c[column], MASS_STYLE[model], color="k", lw=1.2, label=f"moving {model}")
    r = _first_case(s, "mass").iloc[0]
    _tau_line(ax)
    ax.set_xlabel("t / t1 [-]")
    ax.set_ylabel(ylabel)
    ax.set_title(
        f"{title}\nm/M = {r['mass_ratio']:.3g}, v0/sqrt(L g0) = {r['v0_norm']:.3g}, "
        f"x0 = {r['x0']:.3g} {data.L}",
        fontsize=9,
    )
    if extra:
        extra(ax, s)
    ax.legend(fontsize=8)
    return fig, f"experiment {s['experiment'].iloc[0]}"


def fig05(data):
    return _history(data, "z_norm", "z / z_st [-]", "Heave against time (Fig. 5)")


def fig06(data):
    return _history(data, "theta_norm", "theta / theta_st [-]", "Pitch against time (Fig. 6)")


def fig07(data):
    def second_axis(ax, s):
        mr = _first_case(s, "mass")["mass_ratio"].iloc[0]
        sec = ax.secondary_yaxis("right", functions=(lambda p: p / mr, lambda r: r * mr))
        sec.set_ylabel("P / (m g0) [-]")

    title = "Contact force until the load leaves (Fig. 7)"
    return _history(data, "P_norm", "P / (M g0) [-]", title, second_axis, contact_only=True)


def _sweep_plot(data, groups, column, ylabel, title, style_by="model"):
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ratios = sorted({k["mass_ratio"] for k, _ in groups})
    for keys, g in groups:
        if style_by == "model":
            ls, label = MASS_STYLE[keys["model"]], f"moving {keys['model']}"
        else:
            ls = RATIO_STYLES[ratios.index(keys["mass_ratio"]) % len(RATIO_STYLES)]
            label = f"m/M = {keys['mass_ratio']:.3g}"
        ax.plot(g["v0_norm"], g[column], ls, color="k", lw=1.0, label=label)
    ax.set_xlabel("v0 / sqrt(L g0) [-]")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    return fig, ax


def _fig8_sweeps(data) -> tuple[list, float | None]:
    """The speed sweeps of Fig. 8: both models at the first mass ratio of the preferred
    experiment (``speed_sweep``, else the first with both models)."""
    groups = data.sweep_groups("speed_sweep", multi_ratio=False)
    if not groups:
        return [], None
    ratio = groups[0][0]["mass_ratio"]
    return [(k, g) for k, g in groups if k["mass_ratio"] == ratio], ratio


def fig08(data):
    groups, ratio = _fig8_sweeps(data)
    if not groups:
        return None, "no speed sweep with both models"
    fig, _ = _sweep_plot(
        data,
        groups,
        "z_peak",
        f"{data.peak_label('z')} / z_st [-]",
        f"Maximum heave against speed (Fig. 8), m/M = {ratio:.3g}",
    )
    return fig, f"experiment {groups[0][0]['experiment']}"


def _fig9_sweeps(data) -> list:
    """The speed sweeps of Fig. 9: the moving mass at two or more mass ratios, from the
    preferred experiment (``mass_ratio_sweep``, else the first that has them)."""
    return [
        (k, g)
        for k, g in data.sweep_groups("mass_ratio_sweep", multi_ratio=True)
        if k["model"] == "mass"
    ]


def fig09(data):
    groups = _fig9_sweeps(data)
    if not groups:
        return None, "no speed sweeps of the moving mass at two or more mass ratios"
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4.0))
    ratios = sorted({k["mass_ratio"] for k, _ in groups})
    for keys, g in groups:
        ls = RATIO_STYLES[ratios.index(keys["mass_ratio"]) % len(RATIO_STYLES)]
        lab = f"m/M = {keys['mass_ratio']:.3g}"
        ax1.plot(g["v0_norm"], g["z_peak"], ls, color="k", lw=1.0, label=lab)
        ax2.plot(g["v0_norm"], g["z_peak_dim"], ls, color="k", lw=1.0, label=lab)
    ax1.set_ylabel(f"{data.peak_label('z')} / z_st [-]")
    ax2.set_ylabel(f"{data.peak_label('z')} [{data.L}]")
    ax2.set_title("dimensional: z_st grows with m", fontsize=9)
    ax1.set_title("Maximum heave, moving mass (Fig. 9)", fontsize=9)
    for ax in (ax1, ax2):
        ax.set_xlabel("v0 / sqrt(L g0) [-]")
        ax.legend(fontsize=8)
    return fig, f"experiment {groups[0][0]['experiment']}"


def fig10(data):
    s = data.history_experiment("contact_force_histories", need_models=False)
    if s is None:
        return None, "no time series of the moving mass at two or more mass ratios"
    s = s[s["model"] == "mass"]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ratios = sorted(s["mass_ratio"].unique())
    for i, r in enumerate(ratios):
        c = s[(s["mass_ratio"] == r)]
        c = c[c["case_id"] == c["case_id"].iloc[0]]
        c = c[c["phase"].astype(str) == "contact"]
        ax.plot(
            c["tau"],
            c["P_ratio"],
            RATIO_STYLES[i % 3],
            color="k",
            lw=1.0,
            label=f"m/M = {r:.3g}" + (" (separates)" if c["separated"].iloc[0] else ""),
        )
    ax.axhline(1.0, color="0.6", lw=0.8, ls=":")
    _tau_line(ax)
    ax.set_xlabel("t / t1 [-]")
    ax.set_ylabel("P / (m g0) [-]")
    ax.set_title(
        f"Contact force until the load leaves (Fig. 10), v0/sqrt(L g0) = "
        f"{s['v0_norm'].iloc[0]:.3g}",
        fontsize=9,
    )
    ax.legend(fontsize=8)
    return fig, f"experiment {s['experiment'].iloc[0]}"


def cmp_pitch(data):
    groups, ratio = _fig8_sweeps(data)
    if not groups:
        return None, "no speed sweep with both models"
    fig, _ = _sweep_plot(
        data,
        groups,
        "theta_peak",
        f"{data.peak_label('|theta|')} / theta_st [-]",
        f"Maximum pitch against speed, m/M = {ratio:.3g}",
    )
    return fig, f"experiment {groups[0][0]['experiment']}"


def cmp_ratio(data):
    pairs = pair_models(data.summary)
    pairs = pairs[
        pairs.groupby(["experiment", "mass_ratio", "x0"])["v0_norm"].transform("nunique") >= 5
    ]
    if pairs.empty:
        return None, "no speed sweep with both models"
    exps = list(dict.fromkeys(pairs["experiment"]))
    exp = "mass_ratio_sweep" if "mass_ratio_sweep" in exps else exps[0]
    pairs = pairs[pairs["experiment"] == exp]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ratios = sorted(pairs["mass_ratio"].unique())
    for i, r in enumerate(ratios):
        p = pairs[pairs["mass_ratio"] == r].drop_duplicates("v0_norm").sort_values("v0_norm")
        ls = RATIO_STYLES[i % 3]
        ax.plot(
            p["v0_norm"],
            p["z_peak_mass"] / p["z_peak_force"],
            ls,
            color="k",
            lw=1.0,
            label=f"heave, m/M = {r:.3g}",
        )
        ax.plot(
            p["v0_norm"],
            p["theta_peak_mass"] / p["theta_peak_force"],
            ls,
            color="tab:red",
            lw=1.0,
            label=f"pitch, m/M = {r:.3g}",
        )
    ax.axhline(1.0, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel("v0 / sqrt(L g0) [-]")
    ax.set_ylabel("moving mass / moving force [-]")
    window = "contact and free phase" if data.peak_window == "overall" else "contact phase"
    ax.set_title(f"Ratio of the maxima over the {window}, mass over force", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    return fig, f"experiment {exp}"


def cmp_map(data):
    mass = data.summary[(data.summary["model"] == "mass") & (data.summary["status"] == "ok")]
    best = None
    for exp, g in mass.groupby("experiment", sort=False):
        if g["mass_ratio"].nunique() >= 2 and g["v0_norm"].nunique() >= 5:
            best = g
            if exp == "mass_ratio_sweep":
                break
    if best is None:
        return None, "no moving-mass sweep over both speed and mass ratio"
    grid = best.pivot_table(index="mass_ratio", columns="v0_norm", values="z_peak")
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    mesh = ax.pcolormesh(
        grid.columns.to_numpy(),
        grid.index.to_numpy(),
        grid.to_numpy(),
        shading="nearest",
        cmap="viridis",
    )
    fig.colorbar(mesh, ax=ax, label=f"{data.peak_label('z')} / z_st [-]")
    ax.set_xlabel("v0 / sqrt(L g0) [-]")
    ax.set_ylabel("m / M [-]")
    ax.set_title("Maximum heave of the moving mass over speed and mass ratio", fontsize=9)
    return fig, f"experiment {best['experiment'].iloc[0]}"


def cmp_pmin(data):
    groups = _fig9_sweeps(data)
    if not groups:  # any one experiment's speed sweeps of the moving mass
        groups = [(k, g) for k, g in data.sweeps if k["model"] == "mass"]
        groups = [(k, g) for k, g in groups if k["experiment"] == groups[0][0]["experiment"]]
    if not groups:
        return None, "no speed sweep of the moving mass"
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ratios = sorted({k["mass_ratio"] for k, _ in groups})
    seen = set()
    for keys, g in groups:
        if keys["mass_ratio"] in seen:
            continue
        seen.add(keys["mass_ratio"])
        ls = RATIO_STYLES[ratios.index(keys["mass_ratio"]) % 3]
        ax.plot(
            g["v0_norm"],
            g["P_min_ratio"],
            ls,
            color="k",
            lw=1.0,
            label=f"m/M = {keys['mass_ratio']:.3g}",
        )
        sep = g[g["separated"]]
        if len(sep):
            ax.plot(sep["v0_norm"], sep["P_min_ratio"], "x", color="tab:red", ms=3)
    ax.plot([], [], "x", color="tab:red", label="loss of contact (P = 0)")
    ax.set_xlabel("v0 / sqrt(L g0) [-]")
    ax.set_ylabel("min P / (m g0) over the contact phase [-]")
    ax.set_title("Minimum contact force of the moving mass", fontsize=9)
    ax.legend(fontsize=8)
    return fig, f"experiment {groups[0][0]['experiment']}"


def cmp_amp(data):
    groups, ratio = _fig8_sweeps(data)
    if not groups:
        return None, "no speed sweep with both models"
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4.0))
    for keys, g in groups:
        ls = MASS_STYLE[keys["model"]]
        ax1.plot(g["v0_norm"], g["z_amp"], ls, color="k", lw=1.0, label=f"moving {keys['model']}")
        ax2.plot(
            g["v0_norm"], g["theta_amp"], ls, color="k", lw=1.0, label=f"moving {keys['model']}"
        )
    for ax, what in ((ax1, "heave"), (ax2, "pitch")):
        ax.axhline(1.0, color="0.6", lw=0.8, ls=":")
        ax.set_xlabel("v0 / sqrt(L g0) [-]")
        ax.set_ylabel(f"{what} maximum / quasi-static envelope [-]")
        ax.legend(fontsize=8)
    ax1.set_title(f"Dynamic amplification, m/M = {ratio:.3g}", fontsize=9)
    return fig, f"experiment {groups[0][0]['experiment']}"


_BUILDERS: dict[str, tuple[Callable, str]] = {
    "fig05_heave_history": (fig05, "Heave z/z_st against t/t1; solid: moving mass, dashed: moving force."),
    "fig06_pitch_history": (fig06, "Pitch theta/theta_st against t/t1."),
    "fig07_contact_force": (fig07, "Contact force P/(M g0) (right axis P/(m g0)); the force model is constant."),
    "fig08_max_heave_vs_speed": (fig08, "Maximum heave against v0/sqrt(L g0)."),
    "fig09_max_heave_mass_ratios": (fig09, "Maximum heave of the moving mass for several m/M; right: dimensional."),
    "fig10_contact_force_mass_ratios": (fig10, "Contact force until separation or the bow, for several m/M."),
    "cmp_max_pitch_vs_speed": (cmp_pitch, "Maximum |pitch| against speed, mass and force."),
    "cmp_mass_over_force": (cmp_ratio, "Ratio of the maxima, moving mass over moving force."),
    "cmp_max_heave_map": (cmp_map, "Maximum heave over speed and mass ratio."),
    "cmp_min_contact_force_vs_speed": (cmp_pmin, "Minimum contact force; crosses mark loss of contact."),
    "cmp_dynamic_amplification": (cmp_amp, "Maxima over the quasi-static envelope (largest static response along the deck)."),
}  # fmt: skip


# --- several loads (the extension beyond the paper) ------------------------------------------

LOAD_GREYS = ["k", "0.45", "0.7", "0.2", "0.6"]  # load 0, 1, 2, ...
EXT_FIGURES = (
    "ext_time_histories", "ext_peak_vs_interval", "ext_peak_vs_acceleration", "ext_peak_vs_mass",
)  # fmt: skip


def ext_histories(data):
    """Heave, pitch and each load's contact force against t/t1, one row per experiment."""
    if data.several_series is None:
        return None, "no several-loads time series"
    exps = list(dict.fromkeys(data.several_series["experiment"]))[:4]
    fig, axes = plt.subplots(len(exps), 3, figsize=(11.0, 2.9 * len(exps)), squeeze=False)
    for row, exp in zip(axes, exps, strict=True):
        s = data.several_series[data.several_series["experiment"] == exp]
        for model in dict.fromkeys(s["model"]):
            c = _first_case(s, model)
            ls = MASS_STYLE.get(model, ":")
            row[0].plot(c["tau"], c["z_norm"], ls, color="k", lw=1.1, label=f"moving {model}")
            row[1].plot(c["tau"], c["theta_norm"], ls, color="k", lw=1.1, label=f"moving {model}")
            if data.load_series is None:
                continue
            ld = data.load_series[data.load_series["case_id"] == c["case_id"].iloc[0]]
            for k, g in ld.groupby("load"):
                on = g[g["on_deck"]]
                row[2].plot(
                    on["tau"], on["P_ratio"], ls, color=LOAD_GREYS[int(k) % len(LOAD_GREYS)],
                    lw=1.1, label=f"load {k}, {model}",
                )  # fmt: skip
        r = data.several[data.several["experiment"] == exp].iloc[0]
        for ax, yl in zip(
            row, ("z / z_st [-]", "theta / theta_st [-]", "P_i / (m_i g0) [-]"), strict=True
        ):
            ax.axvline(1.0, color="0.5", lw=0.8, ls=":")
            ax.set_xlabel("t / t1 [-]")
            ax.set_ylabel(yl)
            ax.legend(fontsize=6)
        row[0].set_title(
            f"{exp}: {int(r['n_loads'])} load(s), m/M = {r['mass_ratio']:.3g} in all, "
            f"t1 = {r['t1']:.3g} s",
            fontsize=8, loc="left",
        )  # fmt: skip
    return fig, "experiments " + ", ".join(exps)


def _ext_sweep(data, column: str, xlabel: str):
    """Peaks of the several-loads experiment that sweeps ``column``, mass and force."""
    ok = data.several[data.several["status"] == "ok"]
    for exp, rows in ok.groupby("experiment", sort=False):
        if rows[column].nunique() < 3:
            continue
        fig, axes = plt.subplots(1, 4, figsize=(14.0, 3.4))
        for model, g in rows.groupby("model", sort=False):
            g = g.sort_values(column)
            ls = MASS_STYLE.get(model, ":")
            axes[0].plot(g[column], g["z_peak"], ls, color="k", lw=1.1, label=f"moving {model}")
            axes[3].plot(g[column], g["z_peak_dim"], ls, color="k", lw=1.1, label=f"moving {model}")
            axes[1].plot(g[column], g["theta_peak"], ls, color="k", lw=1.1, label=f"moving {model}")
            axes[2].plot(
                g[column], g["P_min_ratio"], ls, color="k", lw=1.1, label=f"moving {model}"
            )
            sep = g[g["separated"]]
            axes[2].plot(sep[column], sep["P_min_ratio"], "x", color="k", ms=5)
        labels = (
            data.peak_label("z / z_st") + " [-]",
            data.peak_label("|theta / theta_st|") + " [-]",
            "min P_i / (m_i g0) over the loads [-]",
            data.peak_label("z") + f" [{data.L}]",
        )
        for ax, yl in zip(axes, labels, strict=True):
            ax.set_xlabel(xlabel)
            ax.set_ylabel(yl, fontsize=8)
            ax.legend(fontsize=7)
        axes[0].set_title(f"experiment {exp}", fontsize=8, loc="left")
        return fig, f"experiment {exp}"
    return None, f"no several-loads experiment sweeps {column}"


def ext_interval(data):
    return _ext_sweep(data, "interval", "launch interval [s]")


def ext_acceleration(data):
    return _ext_sweep(data, "acceleration", f"acceleration along the deck [{data.L}/s^2]")


def ext_mass(data):
    return _ext_sweep(data, "mass_ratio", "m / M of all loads [-]")


_EXT_BUILDERS: dict[str, tuple[Callable, str]] = {
    "ext_time_histories": (ext_histories, "Several loads: heave, pitch and each load's contact force against t/t1 (t1: the last departure, or the end of the run); solid: moving mass, dashed: moving force."),
    "ext_peak_vs_interval": (ext_interval, "Peak response against the interval between launches (right: heave in length units); crosses mark a loss of contact."),
    "ext_peak_vs_acceleration": (ext_acceleration, "Peak response against the loads' acceleration along the deck."),
    "ext_peak_vs_mass": (ext_mass, "Peak response against the loads' total mass ratio."),
}  # fmt: skip


def _several_table(data: _Data) -> pd.DataFrame:
    """Per load, for the several-loads experiments that keep time series (the histories)."""
    if data.loads is None or data.several_series is None:
        return pd.DataFrame()
    exps = set(data.several_series["experiment"])
    peaks = data.several.drop_duplicates(["case_id", "experiment"])
    peaks = peaks[["case_id", "experiment", "z_peak", "theta_peak", "t1"]]
    rows = data.loads[data.loads["experiment"].isin(exps)].merge(
        peaks, on=["case_id", "experiment"], how="left"
    )
    cols = ["experiment", "model", "load", "m", "x0", "v0", "a", "t_start", "z_peak",
            "theta_peak", "P_min_ratio", "P_max_ratio", "separated", "t_leave", "departure"]  # fmt: skip
    return rows[cols].reset_index(drop=True)


# --- tables and conclusions ------------------------------------------------------------------


def _paper_case_peaks(data: _Data) -> pd.DataFrame:
    s = data.summary
    rows = (
        s[(s["experiment"] == "time_histories")] if "time_histories" in set(s["experiment"]) else s
    )
    pairs = pair_models(rows)
    if pairs.empty:
        return pd.DataFrame()
    p = pairs.iloc[0]
    out = []
    for k in (
        "z_max_norm",
        "z_max_norm_free",
        "theta_absmax_norm",
        "theta_absmax_norm_free",
        "theta_min_norm",
        "P_min_ratio",
        "P_max_ratio",
    ):
        out.append(
            {
                "metric": k,
                "moving_mass": p[f"{k}_mass"],
                "moving_force": p[f"{k}_force"],
                "mass_over_force": p[f"{k}_mass"] / p[f"{k}_force"],
            }
        )
    df = pd.DataFrame(out)
    df.attrs["case"] = (
        f"m/M = {p['mass_ratio']:.4g}, v0 = {p['v0_mass']:.4g} {data.L}/s "
        f"(v0/sqrt(L g0) = {p['v0_norm']:.4g}), x0 = {p['x0']:.4g} {data.L}"
    )
    return df


def _conclusions(data: _Data, crit: pd.DataFrame, peaks: pd.DataFrame) -> pd.DataFrame:
    """The paper's conclusions (physics.md), each tested on the data: quantity, value, verdict."""
    rows = []

    def add(claim, quantity, value, holds):
        rows.append(
            {
                "conclusion": claim,
                "quantity": quantity,
                "value": value,
                "verdict": "n/a (no data)"
                if holds is None
                else ("holds" if holds else "does not hold"),
            }
        )

    pairs = pair_models(data.summary)
    sw = pairs[
        pairs.groupby(["experiment", "mass_ratio", "x0"])["v0_norm"].transform("nunique") >= 5
    ]
    if len(sw):
        fz = float(np.mean(sw["z_peak_force"] > sw["z_peak_mass"]))
        ft = float(np.mean(sw["theta_peak_force"] > sw["theta_peak_mass"]))
        add(
            "Moving-force maxima exceed moving-mass maxima",
            "share of swept cases where the force's max heave / max pitch exceeds the mass's",
            f"heave {fz:.1%}, pitch {ft:.1%} of {len(sw)} speeds",
            fz == 1.0 and ft == 1.0,
        )
    else:
        add(
            "Moving-force maxima exceed moving-mass maxima",
            "needs a speed sweep of both models",
            "",
            None,
        )
    mass = data.summary[(data.summary["model"] == "mass") & (data.summary["status"] == "ok")]
    if len(mass):
        worst = mass.loc[mass["P_max_ratio"].idxmax()]
        add(
            "The contact force stays below the load's weight",
            "largest P/(m g0) over every moving-mass case (P = m g0 at t = 0)",
            f"{worst['P_max_ratio']:.4f} (at v0/sqrt(L g0) = {worst['v0_norm']:.3g}, m/M = {worst['mass_ratio']:.3g})",
            bool(worst["P_max_ratio"] <= 1.0 + 1e-9),
        )
    else:
        add("The contact force stays below the load's weight", "needs moving-mass cases", "", None)
    cm = crit[crit["model"] == "mass"] if len(crit) else crit
    if len(cm):
        r = cm.iloc[0]
        exceeds = r["z_peak_at_v_crit"] > 1.0
        finite = np.isfinite(r["v_threshold_quasi_static_norm"])
        add(
            "At some speeds the dynamic maxima exceed the static values; beyond a threshold "
            "speed they fall back",
            "max heave at the critical speed vs the static heave (1); threshold speed against "
            "the quasi-static envelope",
            f"peak {r['z_peak_at_v_crit']:.4f} at v_crit = {r['v_crit_norm']:.4f}; threshold "
            f"{r['v_threshold_quasi_static_norm']:.4f} (static: {r['v_threshold_static_norm']:.4f})",
            bool(exceeds and finite),
        )
    else:
        add(
            "At some speeds the dynamic maxima exceed the static values; beyond a threshold "
            "speed they fall back",
            "needs a speed sweep of the moving mass",
            "",
            None,
        )
    multi = (
        cm.groupby(["experiment", "x0"]).filter(lambda g: g["mass_ratio"].nunique() >= 2)
        if len(cm)
        else cm
    )
    if len(multi):
        exp = multi["experiment"].iloc[0]
        g = multi[multi["experiment"] == exp].sort_values("mass_ratio")
        zs = mass[mass["experiment"] == exp]
        tab = zs.pivot_table(index="v0_norm", columns="mass_ratio", values="z_peak")
        dim = zs.pivot_table(index="v0_norm", columns="mass_ratio", values="z_peak_dim")
        inc_n = float(np.mean(np.all(np.diff(tab.to_numpy(), axis=1) > 0, axis=1)))
        inc_d = float(np.mean(np.all(np.diff(dim.to_numpy(), axis=1) > 0, axis=1)))
        add(
            "A larger mass ratio gives larger heave (normalised, as in Fig. 9)",
            "share of speeds where max z/z_st increases with m/M",
            f"{inc_n:.1%} of {len(tab)} speeds",
            inc_n == 1.0,
        )
        add(
            "A larger mass ratio gives larger heave (dimensional)",
            f"share of speeds where max z [{data.L}] increases with m/M",
            f"{inc_d:.1%} of {len(dim)} speeds",
            inc_d == 1.0,
        )
        vc = g["v_crit_norm"].to_numpy()
        add(
            "A larger mass ratio gives a lower critical velocity",
            "critical v0/sqrt(L g0) for increasing m/M",
            ", ".join(f"{r:.3g}: {v:.4f}" for r, v in zip(g["mass_ratio"], vc, strict=True)),
            bool(np.all(np.diff(vc) < 0)),
        )
    else:
        for claim in (
            "A larger mass ratio gives larger heave",
            "A larger mass ratio gives a lower critical velocity",
        ):
            add(claim, "needs speed sweeps at two or more mass ratios", "", None)
    if data.series is not None:
        s = data.series[(data.series["model"] == "mass")]
        by = s.groupby("experiment")["mass_ratio"].nunique()
        exps = [e for e in by.index if by[e] >= 2]
        if exps:
            exp = "contact_force_histories" if "contact_force_histories" in exps else exps[0]
            cases = mass[mass["experiment"] == exp].sort_values("mass_ratio")
            drop = 1.0 - cases["P_min_ratio"].to_numpy()
            add(
                "A larger mass ratio gives a larger relative drop of the contact force",
                "1 - min P/(m g0) for increasing m/M",
                ", ".join(
                    f"{r:.3g}: {d:.4f}" for r, d in zip(cases["mass_ratio"], drop, strict=True)
                ),
                bool(np.all(np.diff(drop) > 0)),
            )
            rows_done = True
        else:
            rows_done = False
    else:
        rows_done = False
    if not rows_done:
        add(
            "A larger mass ratio gives a larger relative drop of the contact force",
            "needs contact-force histories at two or more mass ratios",
            "",
            None,
        )
    return pd.DataFrame(rows)


# --- output ----------------------------------------------------------------------------------

_DEFINITIONS = """\
| quantity | definition |
| --- | --- |
| z / z_st | heave of G (positive down) over the static heave with the load at x0 (eq. 21, corrected: C, not A) |
| theta / theta_st | pitch over the static pitch with the load at x0 |
| t / t1 | time over t1 = (L - x0) / v0, the time the load takes to reach the bow |
| P / (M g0) | contact force over the reference weight; M = a (virtual mass, the paper's choice) or displacement / g0 |
| P / (m g0) | contact force over the load's weight |
| v0 / sqrt(L g0) | speed over the reference speed |
| m / M | mass ratio with the reference mass M above |
| overall maximum | the larger of the contact-phase and free-phase maxima (report.peak_window=contact: contact phase only) |
| quasi-static envelope | the largest static response over all load positions in [x0, L], K^-1 F along the deck |
| dynamic amplification | a maximum divided by its quasi-static envelope |
| critical speed | the speed at which the maximum heave of a speed sweep peaks (parabola through the largest grid point) |
| threshold speed | the lowest speed above the critical one beyond which the maximum heave stays at or below a reference up to the sweep's end: the static heave (1) or the quasi-static envelope; NaN when not reached |
"""
_DEFINITIONS_SEVERAL = """\
| several loads: z_st, theta_st | the static response with every load standing at its start |
| several loads: t1 | the last departure over the bow or stern; the end of the run when a load stays on the deck |
| several loads: contact phase | until the last load is gone (departure or loss of contact); the free phase follows it for free_periods periods |
| P_i / (m_i g0) | a load's contact force (eq. 17 with v0 -> u_i') over its weight; min and max over its time on the deck |
| interval | the delay between the starts of successive loads of a sequence |
"""


def _md_table(df: pd.DataFrame) -> str:
    if df.empty:
        return "_no data_\n"
    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "| " + " | ".join("---" for _ in cols) + " |"]
    for _, r in df.iterrows():
        cells = [f"{v:.6g}" if isinstance(v, float) else str(v) for v in r]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _html_table(df: pd.DataFrame) -> str:
    if df.empty:
        return "<p><em>no data</em></p>"
    return df.to_html(index=False, float_format=lambda v: f"{v:.6g}", border=0, classes="t")


def build_report(folder: Path, peak_window: str = "overall", dpi: int = 150) -> Report:
    """Build every figure, table and the report of the study in ``folder`` from its Parquet.

    Raises
    ------
    FileNotFoundError
        ``folder/summary.parquet`` does not exist.
    """
    if not (folder / "summary.parquet").is_file():
        raise FileNotFoundError(f"{folder / 'summary.parquet'} does not exist: run the study first")
    data = _Data(folder, peak_window)
    rep = Report(folder=folder)
    fig_dir, tab_dir = folder / "figures", folder / "tables"
    fig_dir.mkdir(exist_ok=True)
    tab_dir.mkdir(exist_ok=True)
    pngs: dict[str, bytes] = {}
    # the paper's figures and tables when the study has cases of the paper's model; the
    # several-loads ones when it has several-loads cases
    paper = len(data.summary) > 0
    builders = dict(_BUILDERS) if paper else {}
    if len(data.several):
        builders.update(_EXT_BUILDERS)
    for name, (builder, caption) in builders.items():
        fig, note = builder(data)
        if fig is None:
            rep.skipped[name] = note
            continue
        fig.tight_layout()
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=dpi)
        pngs[name] = buf.getvalue()
        (fig_dir / f"{name}.png").write_bytes(pngs[name])
        fig.savefig(fig_dir / f"{name}.pdf")
        plt.close(fig)
        rep.figures[name] = [fig_dir / f"{name}.png", fig_dir / f"{name}.pdf"]
        rep.captions[name] = f"{caption} ({note})"
    if paper:
        crit = critical_speeds(data.summary)
        peaks = _paper_case_peaks(data)
        concl = _conclusions(data, crit, peaks)
        rep.tables = {"critical_speeds": crit, "paper_case_peaks": peaks, "conclusions": concl}
    several = _several_table(data)
    if len(data.several):
        rep.tables["several_loads"] = several
    for name, df in rep.tables.items():
        df.to_csv(tab_dir / f"{name}.csv", index=False)

    title = f"shipstudy report: {folder.name}"
    md = [
        f"# {title}\n",
        f"shipstudy {data.version}, commit {data.commit}, units {data.units}, "
        f"mass reference {data.mass_reference}, peaks over the "
        f"{'contact and free phase' if peak_window == 'overall' else 'contact phase'}.\n",
        "## Definitions\n",
        _definitions(data),
    ]
    if paper:
        md += [
            "## The paper's conclusions, tested\n",
            _md_table(concl),
            "## Critical and threshold speeds\n",
            _md_table(crit),
            "## Peaks of the paper's case, mass and force\n",
            (peaks.attrs.get("case", "") + "\n\n") if len(peaks) else "",
            _md_table(peaks),
        ]
    if len(data.several):
        md += [
            "## Several loads (beyond the paper)\n",
            "Per load, for the experiments with time series; t_leave [s] is NaN for a load "
            "that stays on the deck. Units as in loads.parquet.\n",
            _md_table(several),
        ]
    md.append("## Figures\n")
    for name in builders:
        if name in rep.figures:
            md.append(f"![{name}](figures/{name}.png)\n\n{rep.captions[name]}\n")
        else:
            md.append(f"- {name}: skipped, {rep.skipped[name]}\n")
    md += ["## Resolved config\n", "```yaml\n" + data.config_yaml + "```\n"]
    atomic_write_text(folder / "report.md", "\n".join(md))

    parts = [
        f"<h1>{html.escape(title)}</h1>",
        f"<p>{html.escape(md[1])}</p>",
        "<h2>Definitions</h2>",
        _html_table(_definitions_frame(data)),
    ]
    if paper:
        parts += [
            "<h2>The paper's conclusions, tested</h2>",
            _html_table(concl),
            "<h2>Critical and threshold speeds</h2>",
            _html_table(crit),
            "<h2>Peaks of the paper's case, mass and force</h2>",
            f"<p>{html.escape(peaks.attrs.get('case', ''))}</p>",
            _html_table(peaks),
        ]
    if len(data.several):
        parts += ["<h2>Several loads (beyond the paper)</h2>", _html_table(several)]
    parts.append("<h2>Figures</h2>")
    for name in builders:
        if name in pngs:
            b64 = base64.b64encode(pngs[name]).decode()
            parts.append(
                f'<figure><img alt="{name}" src="data:image/png;base64,{b64}"/>'
                f"<figcaption>{html.escape(name)}: {html.escape(rep.captions[name])}"
                "</figcaption></figure>"
            )
        else:
            parts.append(f"<p>{html.escape(name)}: skipped, {html.escape(rep.skipped[name])}</p>")
    parts += ["<h2>Resolved config</h2>", f"<pre>{html.escape(data.config_yaml)}</pre>"]
    style = (
        "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}"
        "img{max-width:100%}table.t{border-collapse:collapse;font-size:90%}"
        "table.t td,table.t th{border-bottom:1px solid #ddd;padding:2px 8px;text-align:left}"
        "pre{background:#f6f6f6;padding:1em;overflow:auto}"
    )
    page = (
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
        f"</title><style>{style}</style></head><body>{''.join(parts)}</body></html>"
    )
    atomic_write_text(folder / "report.html", page)
    return rep


def _definitions(data: _Data) -> str:
    """The definitions table, with the several-loads rows when the study has such cases."""
    return _DEFINITIONS + (_DEFINITIONS_SEVERAL if len(data.several) else "")


def _definitions_frame(data: _Data) -> pd.DataFrame:
    rows = [line.strip("|").split("|") for line in _definitions(data).splitlines()[2:]]
    return pd.DataFrame([[c.strip() for c in r] for r in rows], columns=["quantity", "definition"])


@hydra.main(version_base="1.3", config_path=CONFIG_PATH, config_name="config")
def _hydra_main(cfg: DictConfig) -> None:
    folder = results_dir(cfg) / study_name(cfg)
    if cfg.report.peak_window not in ("overall", "contact"):
        print(
            f"shipstudy: invalid configuration: report.peak_window={cfg.report.peak_window!r}: "
            "expected one of ['overall', 'contact']",
            file=sys.stderr,
        )
        sys.exit(2)
    try:
        rep = build_report(folder, str(cfg.report.peak_window), int(cfg.report.dpi))
    except FileNotFoundError as err:
        print(f"shipstudy: {err}", file=sys.stderr)
        sys.exit(2)
    print(
        f"[shipstudy] report: {len(rep.figures)} figures, {len(rep.skipped)} skipped -> "
        f"{folder / 'report.html'}",
        file=sys.stderr,
    )
    for name, note in rep.skipped.items():
        print(f"[shipstudy]   skipped {name}: {note}", file=sys.stderr)


def main() -> None:
    """Console script ``shipstudy-report``."""
    check_command_line()  # a composition error: one line, exit 2, before Hydra starts
    _hydra_main()


if __name__ == "__main__":
    main()
