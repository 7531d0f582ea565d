"""Several loads (beyond the paper): the time histories of the experiments that keep series,
and the peaks against whatever load key an experiment sweeps (interval, acceleration, mass),
each in the sweep's own axis and unit."""

from __future__ import annotations

import numpy as np

from ..data import StudyData, first_case
from .common import (
    LOAD_GREYS,
    MASS_STYLE,
    SEPARATION,
    Drawn,
    Family,
    FigureSpec,
    mark_deck_end,
    mark_separation,
    new_figure,
)

__all__ = ["FAMILY", "EXT_FIGURES", "mass_axis"]

MAX_ROWS = 4  # experiments drawn in the time-history figure


def ext_histories(data: StudyData) -> Drawn:
    """Heave, pitch and each load's contact force against t/t1, one row per experiment."""
    if data.several_series is None:
        return None, "no several-loads time series"
    exps = list(dict.fromkeys(data.several_series["experiment"]))[:MAX_ROWS]
    fig, axes = new_figure(ncols=3, nrows=len(exps), width=11.0, height=3.1 * len(exps))
    for row, exp in zip(axes, exps, strict=True):
        s = data.several_series[data.several_series["experiment"] == exp]
        seps: dict[float, list[str]] = {}
        stays = False  # a load parked on the deck to the end: t1 is the end of the run
        for model in dict.fromkeys(s["model"]):
            c = first_case(s, model)
            ls = MASS_STYLE.get(model, ":")
            row[0].plot(c["tau"], c["z_norm"], ls, color="k", lw=1.1, label=f"moving {model}")
            row[1].plot(c["tau"], c["theta_norm"], ls, color="k", lw=1.1, label=f"moving {model}")
            case_id = c["case_id"].iloc[0]
            if data.load_series is not None:
                ld = data.load_series[data.load_series["case_id"] == case_id]
                for k, g in ld.groupby("load"):
                    on = g[g["on_deck"]]
                    row[2].plot(on["tau"], on["P_ratio"], ls,
                                color=LOAD_GREYS[int(k) % len(LOAD_GREYS)], lw=1.1,
                                label=f"load {k}, {model}")  # fmt: skip
            if data.loads is not None:
                own = data.loads[data.loads["case_id"] == case_id]
                stays |= bool((own["departure"] == "stays").any())
                lds = own[own["separated"]]
                for _, ld_row in lds.iterrows():
                    seps.setdefault(round(float(ld_row["tau_sep"]), 6), []).append(
                        f"load {int(ld_row['load'])} ({model})"
                    )
        for ax, yl in zip(
            row, ("z / z_st [-]", "theta / theta_st [-]", "P_i / (m_i g0) [-]"), strict=True
        ):
            for tau, who in seps.items():
                mark_separation(ax, tau, ", ".join(who))
            mark_deck_end(ax, "end of the run: a load stays" if stays else "last departure")
            ax.set_xlabel("t / t1 [-]")
            ax.set_ylabel(yl)
            ax.legend(fontsize=6, framealpha=0.6)
        r = data.several[data.several["experiment"] == exp].iloc[0]
        row[0].set_title(
            f"{exp}: {int(r['n_loads'])} load(s), m/M = {r['mass_ratio']:.3g} in all, "
            f"t1 = {r['t1']:.3g} s",
            fontsize=8, loc="left",
        )  # fmt: skip
    return fig, "experiments " + ", ".join(exps)


def mass_axis(data: StudyData, exp: str) -> tuple[str, str] | None:
    """The swept mass key of a several-loads experiment and its axis label: ``m`` in the
    mass unit when the sweep sets ``m``, ``mass_ratio`` when it sets m/M; None otherwise."""
    sweep = data.sweep_config(exp)
    if sweep.get("m") is not None:
        return "m", f"m of each load [{data.M}]"
    if sweep.get("mass_ratio") is not None:
        return "mass_ratio", "m / M of each load [-]"
    return None


def _peaks(data: StudyData, exp: str, rows, x: np.ndarray, xlabel: str):
    fig, axes = new_figure(ncols=4, width=14.0, height=3.4)
    axes = axes[0]
    for model in dict.fromkeys(rows["model"]):
        sel = (rows["model"] == model).to_numpy()
        g, xs = rows[sel], x[sel]
        order = np.argsort(xs, kind="stable")
        g, xs = g.iloc[order], xs[order]
        ls = MASS_STYLE.get(model, ":")
        lab = f"moving {model}"
        axes[0].plot(xs, g["z_peak"], ls, color="k", lw=1.1, label=lab)
        axes[1].plot(xs, g["theta_peak"], ls, color="k", lw=1.1, label=lab)
        axes[2].plot(xs, g["P_min_ratio"], ls, color="k", lw=1.1, label=lab)
        axes[3].plot(xs, g["z_peak_dim"], ls, color="k", lw=1.1, label=lab)
        sep = g["separated"].to_numpy(bool)
        if sep.any():
            axes[2].plot(xs[sep], g["P_min_ratio"].to_numpy()[sep], "x",
                         color=SEPARATION["color"], ms=5)  # fmt: skip
    if rows["separated"].any():
        axes[2].plot([], [], "x", color=SEPARATION["color"], label="loss of contact")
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


def _swept(data: StudyData, column: str):
    ok = data.several[data.several["status"] == "ok"]
    for exp, rows in ok.groupby("experiment", sort=False):
        if rows[column].nunique() >= 3:
            yield exp, rows


def ext_interval(data: StudyData) -> Drawn:
    for exp, rows in _swept(data, "interval"):
        return _peaks(data, exp, rows, rows["interval"].to_numpy(float), "launch interval [s]")
    return None, "no several-loads experiment sweeps interval"


def ext_acceleration(data: StudyData) -> Drawn:
    for exp, rows in _swept(data, "acceleration"):
        x = rows["acceleration"].to_numpy(float)
        return _peaks(data, exp, rows, x, f"acceleration along the deck [{data.L}/s^2]")
    return None, "no several-loads experiment sweeps acceleration"


def ext_mass(data: StudyData) -> Drawn:
    for exp, rows in _swept(data, "m"):
        axis = mass_axis(data, exp)
        if axis is None:
            continue
        key, label = axis
        x = rows[key].to_numpy(float) / rows["n_loads"].to_numpy(float)  # the swept value
        return _peaks(data, exp, rows, x, label)
    return None, "no several-loads experiment sweeps m or mass_ratio"


FAMILY = Family(
    name="several loads",
    applies=lambda data: len(data.several) > 0,
    absent="no several-loads experiment",
    figures=(
        FigureSpec("ext_time_histories", "Several loads: heave, pitch and each load's contact "
                   "force against t/t1 (t1: the last departure, or the end of the run); solid: "
                   "moving mass, dashed: moving force; dash-dot: a loss of contact.",
                   ext_histories),
        FigureSpec("ext_peak_vs_interval", "Peak response against the interval between "
                   "launches (right: heave in length units); crosses mark a loss of contact.",
                   ext_interval),
        FigureSpec("ext_peak_vs_acceleration", "Peak response against the loads' acceleration "
                   "along the deck.", ext_acceleration),
        FigureSpec("ext_peak_vs_mass", "Peak response against the swept mass of each load, in "
                   "the sweep's own key (m, or m/M).", ext_mass),
    ),
)  # fmt: skip
EXT_FIGURES = tuple(f.name for f in FAMILY.figures)
