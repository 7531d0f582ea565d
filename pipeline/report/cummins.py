"""The report of a study with Cummins cases (``radiation: cummins``): the fitted models against
their data, and constant against frequency-dependent radiation.

From ``radiation_curves.parquet`` and ``radiation_models.parquet`` (written by the run beside
the summary; no solver here): the retardation function ``Kr(t)`` with its fit, ``Bh(w)`` and
``Ah(w)`` with the fit and the constant coefficients the paper's model uses (at the
frequencies of the ship's rows); from the summary and the time series: the peaks of heave,
pitch and contact force over the speed sweep with each model, the time histories of the
experiment that keeps them, and a table of how much the peaks change and where.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from .data import StudyData  # noqa: E402
from .hull import HullReport, save_figure  # noqa: E402

__all__ = ["build", "change_table"]

_ENTRIES = (("11", 0, 0), ("12", 0, 1), ("21", 1, 0), ("22", 1, 1))
_COLOR = {"constant": "k", "cummins": "tab:red"}
_STYLE = {"mass": "-", "force": "--"}
#: The constant model's coefficients of each entry (the paper's signs: Bh_12 = -e) and the
#: frequency they were taken at.
_CONSTANT = {
    "Bh": {"11": ("b", 1.0), "12": ("e", -1.0), "21": ("E", -1.0), "22": ("B", 1.0)},
    "Ah": {"11": ("a", 1.0), "12": ("d", -1.0), "21": ("D", -1.0), "22": ("A", 1.0)},
}
_ROW_OMEGA = {"11": "omega_heave", "12": "omega_heave", "21": "omega_pitch", "22": "omega_pitch"}


def _curves(curves: pd.DataFrame, models: pd.DataFrame, summary: pd.DataFrame, rid: str,
            qty: str) -> plt.Figure:  # fmt: skip
    """One quantity's four entries, data and fit, with the constant model's values."""
    fig, axes = plt.subplots(2, 2, figsize=(7.0, 5.2), squeeze=False)
    c = curves[(curves["radiation_id"] == rid) & (curves["quantity"] == qty)]
    x = "t" if qty == "Kr" else "omega"
    mb = np.asarray(models.loc[models["radiation_id"] == rid, "Mb"].iloc[0]).reshape(2, 2)
    row = summary[summary["radiation_id"] == rid].iloc[0] if "radiation_id" in summary else None
    for name, i, j in _ENTRIES:
        ax = axes[i, j]
        e = c[c["entry"] == name].sort_values(x)
        have = e[np.isfinite(e["data"])]
        ax.plot(have[x], have["data"], "o", ms=2.5, color="0.4", label="data")
        ax.plot(e[x], e["fit"], "-", color="tab:red", lw=1.0, label="fit")
        if qty in _CONSTANT and row is not None and "omega_heave" in row:
            key, sign = _CONSTANT[qty][name]
            value = sign * float(row[key]) - (mb[i, j] if qty == "Ah" else 0.0)
            ax.plot([float(row[_ROW_OMEGA[name]])], [value], "s", color="k", ms=5,
                    label=f"constant ({key} at {_ROW_OMEGA[name]})")  # fmt: skip
        if x == "omega":
            ax.set_xscale("log")
        ax.set_xlabel("t [s]" if x == "t" else "omega [rad/s]")
        ax.set_title(f"{qty}_{name}", fontsize=9)
        ax.legend(fontsize=6)
    return fig


def _peak_groups(df: pd.DataFrame):
    """``(model, radiation) -> rows`` of the speed sweeps (>= 5 speeds), sorted by speed."""
    ok = df[(df["status"] == "ok") & df["v0_norm"].notna()]
    for (exp, model, rad, ratio), g in ok.groupby(
        ["experiment", "model", "radiation", "mass_ratio"], sort=False
    ):
        if g["v0_norm"].nunique() >= 5:
            yield exp, model, rad, ratio, g.sort_values("v0_norm")


def _peaks(data: StudyData) -> plt.Figure | None:
    groups = list(_peak_groups(data.radiation))
    if not groups:
        return None
    fig, axes = plt.subplots(1, 3, figsize=(10.5, 3.6), squeeze=False)
    cols = (("z_peak", "max heave / z_st [-]"), ("theta_peak", "max |theta| / theta_st [-]"),
            ("P_min_ratio", "min contact force / (m g0) [-]"))  # fmt: skip
    for _, model, rad, ratio, g in groups:
        for ax, (col, label) in zip(axes[0], cols, strict=True):
            if col == "P_min_ratio" and model != "mass":
                continue
            ax.plot(g["v0_norm"], g[col], _STYLE.get(model, "-"), color=_COLOR.get(rad, "b"),
                    lw=1.0, label=f"{model}, {rad}, m/M = {ratio:.3g}")  # fmt: skip
            ax.set_xlabel("v0 / sqrt(L g0) [-]")
            ax.set_ylabel(label)
    for ax in axes[0]:
        ax.legend(fontsize=6)
    return fig


def _histories(data: StudyData) -> plt.Figure | None:
    s = data.radiation_series
    if s is None or s["radiation"].nunique() < 2:
        return None
    fig, axes = plt.subplots(1, 3, figsize=(10.5, 3.6), squeeze=False)
    for (model, rad), g in s.groupby(["model", "radiation"], sort=False):
        first = g[g["case_id"] == g["case_id"].iloc[0]].sort_values("tau")
        for ax, col in zip(axes[0], ("z_norm", "theta_norm", "P_ratio"), strict=True):
            if col == "P_ratio" and model != "mass":
                continue
            ax.plot(first["tau"], first[col], _STYLE.get(model, "-"), color=_COLOR.get(rad, "b"),
                    lw=1.0, label=f"{model}, {rad}")  # fmt: skip
            ax.set_xlabel("t / t1 [-]")
            ax.set_ylabel({"z_norm": "z / z_st [-]", "theta_norm": "theta / theta_st [-]",
                           "P_ratio": "P / (m g0) [-]"}[col])  # fmt: skip
    v = float(s["v0_norm"].iloc[0])
    axes[0, 0].set_title(f"v0 / sqrt(L g0) = {v:.3g}", fontsize=9)
    for ax in axes[0]:
        ax.axvline(1.0, color="0.5", lw=0.8, ls=":")
        ax.legend(fontsize=6)
    return fig


def change_table(df: pd.DataFrame) -> pd.DataFrame:
    """Per speed sweep of both models (load model, mass ratio): each peak's largest value and
    its speed with each model, and the largest relative change (Cummins over constant, minus
    1) over the sweep and its speed."""
    rows = []
    by = {}
    for exp, model, rad, ratio, g in _peak_groups(df):
        by[(exp, model, ratio, rad)] = g.set_index("v0_norm")
    for (exp, model, ratio, rad), g in by.items():
        if rad != "constant" or (exp, model, ratio, "cummins") not in by:
            continue
        c = by[(exp, model, ratio, "cummins")]
        both = g.index.intersection(c.index)
        for col in ("z_peak", "theta_peak", "P_min_ratio", "P_max_ratio"):
            if col.startswith("P_") and model != "mass":
                continue
            a, b = g.loc[both, col], c.loc[both, col]
            change = b / a - 1.0
            k = change.abs().idxmax()
            rows.append({
                "experiment": exp, "model": model, "mass_ratio": ratio, "peak": col,
                "constant_max": a.max(), "v0_norm_constant": a.idxmax(),
                "cummins_max": b.max(), "v0_norm_cummins": b.idxmax(),
                "largest_change": change[k], "v0_norm_largest_change": k,
            })  # fmt: skip
    return pd.DataFrame(rows)


def build(data: StudyData, fig_dir: Path, dpi: int = 150) -> HullReport:
    """The Cummins figures and tables of a study (nothing for a study without Cummins
    cases)."""
    rep = HullReport()
    if data.radiation is None or not (data.radiation["radiation"] == "cummins").any():
        return rep
    folder = data.folder
    curves_path, models_path = folder / "radiation_curves.parquet", folder / "radiation_models.parquet"
    if curves_path.is_file() and models_path.is_file():
        curves, models = pd.read_parquet(curves_path), pd.read_parquet(models_path)
        for rid in list(dict.fromkeys(models["radiation_id"])):
            tag = "" if models["radiation_id"].nunique() == 1 else f"_{rid}"
            for qty, what in (("Kr", "retardation function Kr(t)"), ("Bh", "damping Bh(w)"),
                              ("Ah", "added mass Ah(w) (without the body's inertia)")):  # fmt: skip
                fig = _curves(curves, models, data.radiation, rid, qty)
                save_figure(rep, fig, f"cummins_{qty}{tag}", f"The Cummins model {rid}: the {what}, "
                            "its data and its state-space fit; squares: the constant model's "
                            "coefficient at its row's frequency", fig_dir, dpi)  # fmt: skip
        order = models.drop_duplicates("radiation_id").drop(
            columns=["pole", "pole_real", "pole_imag", "M_inf", "Mb", "Ar", "Br", "Cr"]
        )
        rep.tables["radiation_models"] = order
        rep.sections.append(("Cummins models", "Per model: the fit's order and diagnostics "
                             "(errors relative to each entry's scale).", order, None))  # fmt: skip
    fig = _peaks(data)
    if fig is not None:
        save_figure(rep, fig, "cummins_peaks", "Peaks over the speed sweep, constant (black) "
                    "against Cummins (red) radiation; solid: moving mass, dashed: moving force",
                    fig_dir, dpi)  # fmt: skip
    fig = _histories(data)
    if fig is not None:
        save_figure(rep, fig, "cummins_histories", "Time histories with constant (black) and "
                    "Cummins (red) radiation; solid: moving mass, dashed: moving force", fig_dir, dpi)
    changes = change_table(data.radiation)
    if len(changes):
        rep.tables["cummins_changes"] = changes
        rep.sections.append(("Constant against Cummins radiation", "Per speed sweep: each "
                             "peak's largest value and its speed with each model, and the "
                             "largest relative change (Cummins / constant - 1) and where.",
                             changes, None))  # fmt: skip
    return rep
