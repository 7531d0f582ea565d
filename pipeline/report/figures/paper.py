"""The paper's figures (Figs. 5-10), drawn for whatever experiments fit them.

A study gets Figs. 5-7 when an experiment keeps the time series of one case per model, Fig. 10
when one keeps those of the moving mass at two or more mass ratios, Fig. 8 for a speed sweep
(the one with the fewest mass ratios) and Fig. 9 for speed sweeps of the moving mass at two
to six mass ratios (more are the map of the comparisons).
"""

from __future__ import annotations

import pandas as pd

from ...analysis import swept_keys
from ..data import SHIP_COLUMNS, StudyData, first_case
from ..hull import key_unit
from .common import (
    MASS_STYLE,
    RATIO_STYLES,
    Drawn,
    Family,
    FigureSpec,
    case_tau_sep,
    mark_deck_end,
    mark_separation,
    new_figure,
)

__all__ = ["FAMILY", "history_case", "single_ratio_sweeps", "ratio_sweeps", "ship_note"]

MAX_LINES = 6  # more mass ratios than this are a map, not lines


def history_case(data: StudyData) -> tuple[str, pd.DataFrame, list[str]] | None:
    """The time series of Figs. 5-7: the first experiment that keeps one case per model (both
    models preferred), else the first with series (its first case per model)."""
    exps = data.history_experiments()
    if not exps:
        return None

    def score(item):
        _, s = item
        per_model = s.groupby("model")["case_id"].nunique()
        return (not (per_model == 1).all(), -len(per_model))

    name, s = min(exps, key=score)  # min keeps the study order among equals
    models = [m for m in ("mass", "force") if (s["model"] == m).any()]
    return name, s, models


def _history(data: StudyData, column: str, ylabel: str, title: str, contact_only=False,
             second=None) -> Drawn:  # fmt: skip
    found = history_case(data)
    if found is None:
        return None, "no time series of the paper's model"
    exp, s, models = found
    fig, axes = new_figure()
    ax = axes[0, 0]
    for model in models:
        c = first_case(s, model)
        if contact_only:
            c = c[c["phase"].astype(str) == "contact"]
        ax.plot(c["tau"], c[column], MASS_STYLE[model], color="k", lw=1.2, label=f"moving {model}")
    for model in models:
        mark_separation(ax, case_tau_sep(first_case(s, model)), f"moving {model}")
    mark_deck_end(ax)
    r = first_case(s, models[0]).iloc[0]
    ax.set_xlabel("t / t1 [-]")
    ax.set_ylabel(ylabel)
    ax.set_title(
        f"{title}\nm/M = {r['mass_ratio']:.3g}, v0/sqrt(L g0) = {r['v0_norm']:.3g}, "
        f"x0 = {r['x0']:.3g} {data.L}",
        fontsize=9,
    )
    if second is not None:
        second(ax, r)
    ax.legend(fontsize=7)
    return fig, f"experiment {exp}"


def fig05(data: StudyData) -> Drawn:
    return _history(data, "z_norm", "z / z_st [-]", "Heave against time (Fig. 5)")


def fig06(data: StudyData) -> Drawn:
    return _history(data, "theta_norm", "theta / theta_st [-]", "Pitch against time (Fig. 6)")


def fig07(data: StudyData) -> Drawn:
    def second_axis(ax, r):
        mr = float(r["mass_ratio"])
        sec = ax.secondary_yaxis("right", functions=(lambda p: p / mr, lambda q: q * mr))
        sec.set_ylabel("P / (m g0) [-]")

    title = "Contact force while the load is on the deck (Fig. 7)"
    return _history(data, "P_norm", "P / (M g0) [-]", title, True, second_axis)


def single_ratio_sweeps(data: StudyData) -> tuple[list, float | None]:
    """The speed sweeps of Fig. 8: of the experiment that sweeps the fewest mass ratios (both
    models preferred), every model at its first mass ratio, on its first ship (a ship sweep
    draws its ships in ``ship_sweep_<experiment>``)."""
    exps = data.speed_sweep_experiments()
    if not exps:
        return [], None
    best = min(exps, key=lambda e: (max(len(r) for r in e["ratios"].values()),
                                    -len(e["models"])))  # fmt: skip
    first = best["groups"][0][0]
    ratio, ship = first["mass_ratio"], _ship(first)
    return [
        (k, g) for k, g in best["groups"] if k["mass_ratio"] == ratio and _ship(k) == ship
    ], ratio


def ship_note(data: StudyData, keys: dict) -> str:
    """What a figure or table of one ship of a ship sweep says of it: which ship (the swept
    keys' values, with units) of how many, why one, and where every ship is; "" when the
    experiment has one ship."""
    exp = keys["experiment"]
    if data.one_ship(exp):
        return ""
    rows = data.summary[data.summary["experiment"] == exp]
    n = len(rows.drop_duplicates([c for c in SHIP_COLUMNS if c in rows]))
    cols = [c for c in SHIP_COLUMNS if c in rows and c in keys]
    mine = rows[(rows[cols] == pd.Series({c: keys[c] for c in cols})).all(axis=1)]
    values = ", ".join(
        f"{k} = {mine[k].iloc[0]:.4g} {key_unit(k, data.units)}".rstrip(" -")
        for k in swept_keys(rows)
    )
    return (
        f"; the first of its {n} ships ({values}): the models are compared on one ship, "
        f"the peaks of every ship are in ship_sweep_{exp}"
    )


def _ship(keys: dict) -> tuple:
    """The ship's coefficients among the keys of a speed sweep."""
    return tuple(keys.get(c) for c in SHIP_COLUMNS)


def ratio_sweeps(data: StudyData, model: str = "mass", both: bool = False) -> list:
    """Speed sweeps of ``model`` at 2 to :data:`MAX_LINES` mass ratios on one ship: of the
    experiment with the most such ratios (``both``: only experiments with both models)."""
    cands = [
        e for e in data.speed_sweep_experiments()
        if 2 <= len(e["ratios"].get(model, [])) <= MAX_LINES
        and (not both or {"mass", "force"} <= set(e["models"]))
        and data.one_ship(e["experiment"])
    ]  # fmt: skip
    if not cands:
        return []
    best = max(cands, key=lambda e: len(e["ratios"][model]))
    return [(k, g) for k, g in best["groups"] if both or k["model"] == model]


def sweep_axes(data: StudyData, groups: list, column: str, ylabel: str, title: str, by="model"):
    fig, axes = new_figure()
    ax = axes[0, 0]
    ratios = sorted({k["mass_ratio"] for k, _ in groups})
    for keys, g in groups:
        if by == "model":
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


def fig08(data: StudyData) -> Drawn:
    groups, ratio = single_ratio_sweeps(data)
    if not groups:
        return None, "no speed sweep of the paper's model"
    fig, _ = sweep_axes(
        data, groups, "z_peak", f"{data.peak_label('z')} / z_st [-]",
        f"Maximum heave against speed (Fig. 8), m/M = {ratio:.3g}",
    )  # fmt: skip
    return fig, f"experiment {groups[0][0]['experiment']}{ship_note(data, groups[0][0])}"


def fig09(data: StudyData) -> Drawn:
    groups = ratio_sweeps(data, "mass")
    if not groups:
        return (
            None,
            f"no speed sweeps of the moving mass at 2 to {MAX_LINES} mass ratios on one ship",
        )
    fig, axes = new_figure(ncols=2, width=10.0)
    ax1, ax2 = axes[0]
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


def fig10(data: StudyData) -> Drawn:
    found = None
    for exp, s in data.history_experiments():
        mass = s[s["model"] == "mass"]
        if mass["mass_ratio"].nunique() >= 2:
            found = exp, mass
            break
    if found is None:
        return None, "no time series of the moving mass at two or more mass ratios"
    exp, s = found
    fig, axes = new_figure()
    ax = axes[0, 0]
    ratios = sorted(s["mass_ratio"].unique())[: len(RATIO_STYLES)]
    for i, r in enumerate(ratios):
        c = s[s["mass_ratio"] == r]
        c = c[c["case_id"] == c["case_id"].iloc[0]]
        contact = c[c["phase"].astype(str) == "contact"]
        ax.plot(contact["tau"], contact["P_ratio"], RATIO_STYLES[i], color="k", lw=1.0,
                label=f"m/M = {r:.3g}")  # fmt: skip
        mark_separation(ax, case_tau_sep(c), f"m/M = {r:.3g}")
    ax.axhline(1.0, color="0.6", lw=0.8, ls=":")
    mark_deck_end(ax)
    ax.set_xlabel("t / t1 [-]")
    ax.set_ylabel("P / (m g0) [-]")
    ax.set_title(
        "Contact force while the load is on the deck (Fig. 10), v0/sqrt(L g0) = "
        f"{s['v0_norm'].iloc[0]:.3g}",
        fontsize=9,
    )
    ax.legend(fontsize=7)
    return fig, f"experiment {exp}"


FAMILY = Family(
    name="paper",
    applies=lambda data: len(data.summary) > 0,
    absent="no case of the paper's model (one load at constant speed from t = 0)",
    figures=(
        FigureSpec("fig05_heave_history", "Heave z/z_st against t/t1; solid: moving mass, "
                   "dashed: moving force; dash-dot: a loss of contact.", fig05),
        FigureSpec("fig06_pitch_history", "Pitch theta/theta_st against t/t1; dash-dot: a "
                   "loss of contact.", fig06),
        FigureSpec("fig07_contact_force", "Contact force P/(M g0) (right axis P/(m g0)) until "
                   "the load leaves the deck; the force model's is constant.", fig07),
        FigureSpec("fig08_max_heave_vs_speed", "Maximum heave against v0/sqrt(L g0).", fig08),
        FigureSpec("fig09_max_heave_mass_ratios", "Maximum heave of the moving mass for "
                   "several m/M; right: dimensional.", fig09),
        FigureSpec("fig10_contact_force_mass_ratios", "Contact force until loss of contact "
                   "(dash-dot) or the bow, for several m/M.", fig10),
    ),
)  # fmt: skip
