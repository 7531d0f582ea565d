"""Moving mass against moving force, and the maps and amplifications the paper does not draw.

The pitch and amplification figures take Fig. 8's sweep, the mass-over-force ratio the sweep
of both models at the most mass ratios (up to six), the map a grid of the moving mass over at
least :data:`MAP_MIN` mass ratios and speeds.
"""

from __future__ import annotations

import numpy as np

from ...analysis import pair_models
from ..data import StudyData
from .common import MASS_STYLE, RATIO_STYLES, SEPARATION, Drawn, Family, FigureSpec, new_figure
from .paper import ratio_sweeps, ship_note, single_ratio_sweeps, sweep_axes

__all__ = ["FAMILY", "MAP_MIN", "map_grid"]

MAP_MIN = 10  # a map needs at least this many mass ratios and speeds (a real 2-D grid)


def cmp_pitch(data: StudyData) -> Drawn:
    groups, ratio = single_ratio_sweeps(data)
    if not groups:
        return None, "no speed sweep of the paper's model"
    fig, _ = sweep_axes(
        data, groups, "theta_peak", f"{data.peak_label('|theta|')} / theta_st [-]",
        f"Maximum pitch against speed, m/M = {ratio:.3g}",
    )  # fmt: skip
    return fig, f"experiment {groups[0][0]['experiment']}{ship_note(data, groups[0][0])}"


def cmp_ratio(data: StudyData) -> Drawn:
    groups = ratio_sweeps(data, "mass", both=True) or single_ratio_sweeps(data)[0]
    exp = groups[0][0]["experiment"] if groups else None
    pairs = pair_models(data.summary[data.summary["experiment"] == exp]) if exp else None
    if pairs is None or pairs.empty:
        return None, "no speed sweep of both models"
    fig, axes = new_figure()
    ax = axes[0, 0]
    ratios = sorted(pairs["mass_ratio"].unique())[: len(RATIO_STYLES)]
    for i, r in enumerate(ratios):
        p = pairs[pairs["mass_ratio"] == r].drop_duplicates("v0_norm").sort_values("v0_norm")
        ls = RATIO_STYLES[i]
        ax.plot(
            p["v0_norm"],
            p["z_peak_mass"] / p["z_peak_force"],
            ls,
            color="k",
            lw=1.0,
            label=f"heave, m/M = {r:.3g}",
        )
        ax.plot(p["v0_norm"], p["theta_peak_mass"] / p["theta_peak_force"], ls,
                color="tab:red", lw=1.0, label=f"pitch, m/M = {r:.3g}")  # fmt: skip
    ax.axhline(1.0, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel("v0 / sqrt(L g0) [-]")
    ax.set_ylabel("moving mass / moving force [-]")
    ax.set_title(f"Ratio of the maxima over the {data.window}, mass over force", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    return fig, f"experiment {exp}"


def map_grid(data: StudyData):
    """The moving-mass experiment with the most mass ratios that forms a grid of at least
    :data:`MAP_MIN` ratios x :data:`MAP_MIN` speeds on one ship: (experiment, z_peak pivot, separated
    pivot), or None."""
    mass = data.summary[(data.summary["model"] == "mass") & (data.summary["status"] == "ok")]
    best = None
    for exp, g in mass.groupby("experiment", sort=False):
        if g["x0"].nunique() != 1 or not data.one_ship(exp):
            continue
        nr, nv = g["mass_ratio"].nunique(), g["v0_norm"].nunique()
        if nr >= MAP_MIN and nv >= MAP_MIN and (best is None or nr > best[1]):
            best = (exp, nr, g)
    if best is None:
        return None
    exp, _, g = best
    z = g.pivot_table(index="mass_ratio", columns="v0_norm", values="z_peak")
    sep = g.pivot_table(index="mass_ratio", columns="v0_norm", values="separated",
                        aggfunc="max").astype(float)  # fmt: skip
    return exp, z, sep


def cmp_map(data: StudyData) -> Drawn:
    found = map_grid(data)
    if found is None:
        return None, (
            f"no moving-mass grid of at least {MAP_MIN} mass ratios x {MAP_MIN} speeds on one ship"
        )
    exp, z, sep = found
    fig, axes = new_figure(height=4.4)
    ax = axes[0, 0]
    v, r = z.columns.to_numpy(float), z.index.to_numpy(float)
    mesh = ax.pcolormesh(v, r, z.to_numpy(), shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=f"{data.peak_label('z')} / z_st [-]")
    s = sep.to_numpy()
    if np.nanmax(s) > 0 and np.nanmin(s) < 1:
        ax.contour(v, r, s, levels=[0.5], colors=SEPARATION["color"], linewidths=1.0)
        ax.plot([], [], color=SEPARATION["color"], label="loss of contact beyond this line")
        ax.legend(fontsize=7, loc="upper right")
    ax.set_xlabel("v0 / sqrt(L g0) [-]")
    ax.set_ylabel("m / M [-]")
    ax.set_title(
        f"Maximum heave of the moving mass, {len(r)} mass ratios x {len(v)} speeds", fontsize=9
    )
    return fig, f"experiment {exp}"


def cmp_pmin(data: StudyData) -> Drawn:
    groups = ratio_sweeps(data, "mass")
    if not groups:
        groups = [(k, g) for k, g in single_ratio_sweeps(data)[0] if k["model"] == "mass"]
    if not groups:
        return None, "no speed sweep of the moving mass"
    fig, axes = new_figure()
    ax = axes[0, 0]
    ratios = sorted({k["mass_ratio"] for k, _ in groups})
    for keys, g in groups:
        ls = RATIO_STYLES[ratios.index(keys["mass_ratio"]) % len(RATIO_STYLES)]
        ax.plot(g["v0_norm"], g["P_min_ratio"], ls, color="k", lw=1.0,
                label=f"m/M = {keys['mass_ratio']:.3g}")  # fmt: skip
        sep = g[g["separated"]]
        if len(sep):
            ax.plot(sep["v0_norm"], sep["P_min_ratio"], "x", color=SEPARATION["color"], ms=3)
    if any(g["separated"].any() for _, g in groups):
        ax.plot([], [], "x", color=SEPARATION["color"], label="loss of contact (P = 0)")
    ax.set_xlabel("v0 / sqrt(L g0) [-]")
    ax.set_ylabel("min P / (m g0) over the contact phase [-]")
    ax.set_title("Minimum contact force of the moving mass", fontsize=9)
    ax.legend(fontsize=8)
    return fig, f"experiment {groups[0][0]['experiment']}{ship_note(data, groups[0][0])}"


def amplification_floor(groups: list) -> dict[str, float]:
    """What the amplifications tend to at the fastest speed: 1 over the quasi-static envelope
    (the hull starts at the static response with the load at x0, normalised to 1, and a load
    that crosses faster than the hull can respond leaves it there)."""
    g = groups[0][1]
    return {"z": 1.0 / float(g["z_qs_max_norm"].iloc[-1]),
            "theta": 1.0 / float(g["theta_qs_absmax_norm"].iloc[-1])}  # fmt: skip


def cmp_amp(data: StudyData) -> Drawn:
    groups, ratio = single_ratio_sweeps(data)
    if not groups:
        return None, "no speed sweep of the paper's model"
    fig, axes = new_figure(ncols=2, width=10.0)
    ax1, ax2 = axes[0]
    for keys, g in groups:
        ls = MASS_STYLE[keys["model"]]
        ax1.plot(g["v0_norm"], g["z_amp"], ls, color="k", lw=1.0, label=f"moving {keys['model']}")
        ax2.plot(g["v0_norm"], g["theta_amp"], ls, color="k", lw=1.0,
                 label=f"moving {keys['model']}")  # fmt: skip
    floor = amplification_floor(groups)
    g = groups[0][1]
    for ax, what, key in ((ax1, "heave", "z"), (ax2, "pitch", "theta")):
        ax.axhline(1.0, color="0.6", lw=0.8, ls=":")
        ax.axhline(floor[key], color="tab:blue", lw=0.8, ls="--",
                   label=f"1 / envelope = {floor[key]:.3f}")  # fmt: skip
        ax.set_xlabel("v0 / sqrt(L g0) [-]")
        ax.set_ylabel(f"{what} maximum / quasi-static envelope [-]")
        ax.legend(fontsize=8)
    ax1.set_title(f"Dynamic amplification, m/M = {ratio:.3g}", fontsize=9)
    env_t, env_z = float(g["theta_qs_absmax_norm"].iloc[-1]), float(g["z_qs_max_norm"].iloc[-1])
    note = (
        f"experiment {groups[0][0]['experiment']}. The floors (dashed): the hull starts at "
        "rest in the static equilibrium with the load at x0, where z/z_st = theta/theta_st = "
        "1, so no maximum is below 1; wherever the motion never exceeds that initial value "
        "(the pitch at high speeds, and in a dip of the sweep) the maximum is 1 and the ratio "
        "is 1 over the quasi-static envelope (the largest static response over the load "
        f"positions in [x0, L]: {env_t:.4g} for pitch, {env_z:.4g} for heave), i.e. "
        f"1/{env_t:.4g} = {1 / env_t:.3f} for pitch and {1 / env_z:.3f} for heave"
    )
    return fig, note


FAMILY = Family(
    name="comparisons",
    applies=lambda data: len(data.summary) > 0,
    absent="no case of the paper's model (one load at constant speed from t = 0)",
    figures=(
        FigureSpec("cmp_max_pitch_vs_speed", "Maximum |pitch| against speed, mass and force.",
                   cmp_pitch),
        FigureSpec("cmp_mass_over_force", "Ratio of the maxima, moving mass over moving force.",
                   cmp_ratio),
        FigureSpec("cmp_max_heave_map", "Maximum heave of the moving mass over a grid of speed "
                   "and mass ratio (each cell one case).", cmp_map),
        FigureSpec("cmp_min_contact_force_vs_speed", "Minimum contact force; crosses mark loss "
                   "of contact.", cmp_pmin),
        FigureSpec("cmp_dynamic_amplification", "Maxima over the quasi-static envelope (largest "
                   "static response along the deck).", cmp_amp),
    ),
)  # fmt: skip
