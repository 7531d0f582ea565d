"""Report figures and tables of ships given by their hull, and of ship sweeps.

Plain functions of DataFrames (the run's ``summary.parquet``, ``hull_sections.parquet``,
``hull_frequencies.parquet``); nothing here imports the solver or ``shipmodel``:

- :func:`fig_sections`: m'(x'), N'(x') and B1(x') along the hull, at the frequencies used;
- :func:`fig_frequencies`: the hull's a(w), b(w), A(w), B(w), the frequencies used marked;
- :func:`eq22_table`: the paper's eq. (22) against the strip-theory coefficients;
- :func:`ship_sweep_peaks` and :func:`fig_ship_sweep`: peaks against a swept ship or hull key;
- :func:`build`: all of them for a study folder, as sections and figures of the report's
  document model (:mod:`pipeline.report.render` renders them, with the rest).
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from ..analysis import HULL_KEYS as _HULL_KEYS  # noqa: E402
from ..analysis import SHIP_KEYS as _SHIP_KEYS  # noqa: E402
from ..analysis import swept_keys, with_peaks  # noqa: E402
from .hull_methods import METHOD_LABELS, fig_method_coefficient, methods_table  # noqa: E402

__all__ = [
    "EQ22",
    "TABLE1",
    "HullReport",
    "SHIP_UNITS",
    "build",
    "eq22_table",
    "fig_frequencies",
    "fig_sections",
    "key_unit",
    "fig_ship_sweep",
    "ship_sweep_headers",
    "ship_sweep_peaks",
    "swept_keys",
]

#: The paper's eq. (22) (Bhattacharyya's Example 9-1), US units, signs as printed.
EQ22 = {
    "a": 164.4, "b": 106.7, "c": 2588.5, "d": -14.27, "e": -112.73, "g": -1242.5,
    "A": 3148.7, "B": 2105.9, "C": 48306.24, "D": -14.27, "E": -112.73, "G": -1242.5,
}  # fmt: skip
#: The paper's Table 1 dimensions (US): length, beam, draft [ft], block coefficient [-].
TABLE1 = {"hull_L": 19.2, "hull_beam": 2.592, "hull_draft": 1.114, "hull_Cb": 0.8}
_UNITS = {
    "US": dict(a="slug", b="lbf s/ft", c="lbf/ft", d="slug ft", e="lbf s", g="lbf/rad",
               A="slug ft^2", B="lbf s ft", C="lbf ft/rad", D="slug ft", E="lbf s", G="lbf",
               length="ft", mass="slug", force="lbf"),
    "SI": dict(a="kg", b="N s/m", c="N/m", d="kg m", e="N s", g="N/rad", A="kg m^2",
               B="N s m", C="N m/rad", D="kg m", E="N s", G="N", length="m", mass="kg",
               force="N"),
}  # fmt: skip
_STYLE = {"mass": "-", "force": "--"}


def _omega_text(w: float) -> str:
    return "inf" if not math.isfinite(w) else f"{w:.3g} rad/s"


def fig_sections(sections: pd.DataFrame, units: str = "US") -> plt.Figure:
    """m'(x'), N'(x') (at the heave and the pitch row's frequencies) and B1(x') of one hull
    (the rows of ``sections`` with one ``hull_id``)."""
    u = _UNITS[units]
    s = sections.sort_values("x_prime")
    wz, wt = float(s["omega_heave"].iloc[0]), float(s["omega_pitch"].iloc[0])
    fig, axes = plt.subplots(3, 1, figsize=(6.4, 7.0), sharex=True)
    axes[0].plot(s["x_prime"], s["m_prime_heave"], "k-", lw=1.0, label=f"w = {_omega_text(wz)}")
    axes[0].plot(s["x_prime"], s["m_prime_pitch"], "k--", lw=1.0, label=f"w = {_omega_text(wt)}")
    axes[0].set_ylabel(f"m' [{u['mass']}/{u['length']}]")
    axes[1].plot(s["x_prime"], s["N_prime_heave"], "k-", lw=1.0, label=f"w = {_omega_text(wz)}")
    axes[1].plot(s["x_prime"], s["N_prime_pitch"], "k--", lw=1.0, label=f"w = {_omega_text(wt)}")
    axes[1].set_ylabel(f"N' [{u['force']} s/{u['length']}^2]")
    axes[2].plot(s["x_prime"], s["B1"], "k-", lw=1.0)
    axes[2].set_ylabel(f"B1 [{u['length']}]")
    axes[2].set_xlabel(f"x' from G, towards the bow [{u['length']}]")
    for ax in axes[:2]:
        ax.legend(fontsize=8)
    axes[0].set_title("Sectional added mass, damping and waterline beam (eq. 3)", fontsize=9)
    return fig


def fig_frequencies(freqs: pd.DataFrame, units: str = "US") -> plt.Figure:
    """The hull's a(w), b(w), A(w), B(w) of eq. (3), with the frequencies used marked (heave
    row: a, b at omega_heave; pitch row: A, B at omega_pitch)."""
    u = _UNITS[units]
    f = freqs[np.isfinite(freqs["omega"])].sort_values("omega")
    wz, wt = float(f["omega_heave"].iloc[0]), float(f["omega_pitch"].iloc[0])
    fig, axes = plt.subplots(2, 2, figsize=(7.5, 5.5), sharex=True)
    for ax, k, w in zip(axes.ravel(), ("a", "b", "A", "B"), (wz, wz, wt, wt), strict=True):
        ax.plot(f["omega"], f[k], "k-", lw=1.0)
        if math.isfinite(w) and f["omega"].min() <= w <= f["omega"].max():
            ax.axvline(w, color="0.4", ls=":", lw=1.0)
            ax.plot([w], [np.interp(w, f["omega"], f[k])], "ko", ms=4)
        ax.set_ylabel(f"{k} [{u[k]}]")
        ax.set_xscale("log")
    for ax in axes[1]:
        ax.set_xlabel("w [rad/s]")
    fig.suptitle(
        f"Eq. (3) against frequency; used: heave {_omega_text(wz)}, pitch {_omega_text(wt)}",
        fontsize=9,
    )
    return fig


def is_table1(row: pd.Series, units: str) -> bool:
    """Whether a summary row's hull has Table 1's dimensions (US units)."""
    return units == "US" and all(
        k in row and np.isclose(float(row[k]), v, rtol=1e-9) for k, v in TABLE1.items()
    )


def eq22_table(row: pd.Series, units: str = "US") -> pd.DataFrame:
    """Every coefficient of eq. (22) beside the strip-theory value of the hull of ``row`` (a
    summary row), with their ratio strip / eq. (22) [-]. US units (eq. 22's)."""
    if units != "US":
        raise ValueError("eq. (22) is in US units")
    rows = [
        {
            "coefficient": k,
            "unit": _UNITS["US"][k],
            "eq22": v,
            "strip": float(row[k]),
            "ratio": float(row[k]) / v,
        }
        for k, v in EQ22.items()
    ]
    return pd.DataFrame(rows)


def ship_sweep_peaks(
    summary: pd.DataFrame, peak_window: str = "overall"
) -> list[tuple[str, str, pd.DataFrame]]:
    """Per experiment with a ship sweep: ``(experiment, key, peaks)`` where ``peaks`` holds,
    per model and value of the swept ``key`` (the first, if several are swept; the others
    group the rows), the largest ``z_peak`` [-], ``z_peak_dim`` [length], ``theta_peak`` [-]
    and the smallest ``P_min_ratio`` [-] over the experiment's load cases, and the speed
    ``v0_norm`` of the largest ``z_peak``."""
    df = with_peaks(summary[summary["status"] == "ok"], peak_window)
    out = []
    for exp, rows in df.groupby("experiment", sort=False):
        keys = swept_keys(rows)
        if not keys:
            continue
        by = ["model", *keys]
        idx = rows.groupby(by, sort=True)["z_peak"].idxmax()
        peaks = rows.groupby(by, sort=True).agg(
            z_peak=("z_peak", "max"),
            z_peak_dim=("z_peak_dim", "max"),
            theta_peak=("theta_peak", "max"),
            P_min_ratio=("P_min_ratio", "min"),
        )
        peaks["v0_norm_at_z_peak"] = rows.loc[idx.to_numpy(), "v0_norm"].to_numpy()
        out.append((str(exp), keys[0], peaks.reset_index()))
    return out


def fig_ship_sweep(peaks: pd.DataFrame, key: str, units: str = "US") -> plt.Figure:
    """Peak heave (normalised and in length units) and peak pitch against the swept ``key``,
    one line per model (and per value of any other swept key)."""
    u = _UNITS[units]
    others = [c for c in peaks.columns[: list(peaks.columns).index("z_peak")] if c not in
              ("model", key)]  # fmt: skip
    fig, axes = plt.subplots(3, 1, figsize=(6.4, 7.0), sharex=True)
    for keys, g in peaks.groupby(["model", *others], sort=True):
        keys = keys if isinstance(keys, tuple) else (keys,)
        label = f"moving {keys[0]}" + "".join(
            f", {o} = {v:.4g}" for o, v in zip(others, keys[1:], strict=True)
        )
        g = g.sort_values(key)
        ls = _STYLE.get(keys[0], "-")
        axes[0].plot(g[key], g["z_peak"], ls, marker=".", lw=1.0, label=label)
        axes[1].plot(g[key], g["z_peak_dim"], ls, marker=".", lw=1.0, label=label)
        axes[2].plot(g[key], g["theta_peak"], ls, marker=".", lw=1.0, label=label)
    axes[0].set_ylabel("peak z / z_st [-]")
    axes[1].set_ylabel(f"peak z [{u['length']}]")
    axes[2].set_ylabel("peak |theta| / theta_st [-]")
    axes[2].set_xlabel(f"{key} [{key_unit(key, units)}]")
    axes[0].legend(fontsize=7)
    axes[0].set_title(f"Peaks over the load cases against {key}", fontsize=9)
    return fig


def key_unit(key: str, units: str) -> str:
    """The unit of a swept ship or hull column, e.g. ``hull_beam``: ft (US), m (SI)."""
    u = _UNITS[units]
    if key in ("hull_Cb", "hull_Cwp"):
        return "-"
    if key == "hull_rho_w":
        return f"{u['mass']}/{u['length']}^3"
    if key.startswith("hull_") or key in ("L", "Lg"):
        return u["length"]
    if key == "g0":
        return f"{u['length']}/s^2"
    if key == "displacement":
        return u["force"]
    return u.get(key, "-")


_PEAK_UNITS = {"z_peak": "-", "theta_peak": "-", "P_min_ratio": "-", "v0_norm_at_z_peak": "-"}


def ship_sweep_headers(peaks: pd.DataFrame, units: str = "US") -> tuple[str, ...]:
    """The headers of a :func:`ship_sweep_peaks` table as the report shows them: every numeric
    column with its unit, e.g. ``hull_beam [ft]``, ``z_peak_dim [ft]`` (``model`` as it is)."""
    out = []
    for c in peaks.columns:
        if c == "model":
            out.append(c)
        elif c == "z_peak_dim":
            out.append(f"{c} [{_UNITS[units]['length']}]")
        else:
            out.append(f"{c} [{_PEAK_UNITS.get(c) or key_unit(c, units)}]")
    return tuple(out)


#: The unit of each ship coefficient column, per unit system (``SHIP_UNITS["b"]("US")``).
SHIP_UNITS = {k: (lambda units, k=k: key_unit(k, units)) for k in (*_SHIP_KEYS, *_HULL_KEYS)}


@dataclass
class HullReport:
    """What :func:`build` made: figure files, PNG bytes, captions, tables, and the report's
    sections ``(title, note, table)``."""

    figures: dict[str, list[Path]] = field(default_factory=dict)
    pngs: dict[str, bytes] = field(default_factory=dict)
    captions: dict[str, str] = field(default_factory=dict)
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    #: ``(title, note, table, headers)`` of each section, for the document model (headers:
    #: the columns with their units, or None for the column names)
    sections: list[tuple[str, str, pd.DataFrame, tuple[str, ...] | None]] = field(
        default_factory=list
    )


def save_figure(
    rep: HullReport, fig: plt.Figure, name: str, caption: str, fig_dir: Path, dpi: int
) -> None:
    """Save ``fig`` as ``name``.png and .pdf in ``fig_dir`` and record it, with its caption, in
    ``rep``."""
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    rep.pngs[name] = buf.getvalue()
    (fig_dir / f"{name}.png").write_bytes(rep.pngs[name])
    fig.savefig(fig_dir / f"{name}.pdf")
    plt.close(fig)
    rep.figures[name] = [fig_dir / f"{name}.png", fig_dir / f"{name}.pdf"]
    rep.captions[name] = caption


_METHOD_FIGURES = {"a": "hull_methods_heave_inertia", "b": "hull_methods_heave_damping",
                   "A": "hull_methods_pitch_inertia", "B": "hull_methods_pitch_damping"}  # fmt: skip


def _eq22_section(rep: HullReport, row: pd.Series, units: str, coeffs: pd.DataFrame | None,
                  own: str) -> None:  # fmt: skip
    """The eq. (22) table of the study's own hull: strip theory's column, and the panel code's
    when it solved the hull (``hull_coefficients.parquet``)."""
    mine = coeffs[coeffs["hull_id"] == own] if coeffs is not None else None
    both = mine is not None and set(mine["method"]) >= {"bem"}
    if both:
        table = methods_table(EQ22, mine, _UNITS["US"]).rename(columns={"ratio_strip": "ratio"})
    else:
        table = eq22_table(row, units)
    rep.tables["eq22_vs_strip"] = table
    dims = "Table 1's dimensions" if is_table1(row, units) else "this hull's dimensions (not Table 1's)"
    if both:
        used = mine.set_index("method")
        names = " and ".join(
            t for m, t in (("strip", "strip theory"), ("bem", "the panel code")) if m in used.index
        )
        title = f"Eq. (22) against {names} from {dims}"
        note = "; ".join(
            f"{METHOD_LABELS[m]}: heave row {_omega_text(float(used.loc[m, 'omega_heave']))}, "
            f"pitch row {_omega_text(float(used.loc[m, 'omega_pitch']))}"
            for m in ("strip", "bem") if m in used.index
        ) + f" (rule {row['frequency']}); " + (
            "ratio = strip / eq. (22), " if "strip" in used.index else ""
        ) + "ratio_bem = bem / eq. (22) [-]."
    else:
        title = f"Eq. (22) against strip theory from {dims}"
        note = (
            f"Frequencies: heave row {_omega_text(float(row['omega_heave']))}, pitch row "
            f"{_omega_text(float(row['omega_pitch']))} (rule {row['frequency']}); ratio = "
            "strip / eq. (22) [-]."
        )
    rep.sections.append((title, note, table, None))  # its own unit column


def build(
    summary: pd.DataFrame,
    sections: pd.DataFrame | None,
    freqs: pd.DataFrame | None,
    fig_dir: Path,
    dpi: int = 150,
    units: str = "US",
    peak_window: str = "overall",
    coeffs: pd.DataFrame | None = None,
) -> HullReport:
    """The hull figures (``hull_sections``, ``hull_frequencies``; for a hull solved by both
    methods ``hull_methods_heave_inertia``, ``..._heave_damping``, ``hull_methods_pitch_inertia``,
    ``..._pitch_damping``), the eq. (22) table (with the panel code's column from ``coeffs``,
    ``hull_coefficients.parquet``) and, per experiment with a ship sweep,
    ``ship_sweep_<experiment>`` figures and tables; writes the figures (PNG and PDF) into
    ``fig_dir``. Returns what it drew."""
    rep = HullReport()
    fig_dir.mkdir(parents=True, exist_ok=True)
    if freqs is not None and len(freqs):
        own = str(freqs["hull_id"].iloc[0])  # the study's own hull has the frequency grid
        rows = summary[summary["hull_id"] == own] if "hull_id" in summary else summary[:0]
        method = str(rows["hull_method"].iloc[0]) if "hull_method" in rows and len(rows) else (
            "strip")  # fmt: skip
        by = dict(tuple(freqs.groupby("method"))) if "method" in freqs else {"strip": freqs}
        name = METHOD_LABELS.get(method, method)
        save_figure(rep, fig_frequencies(by.get(method, freqs), units), "hull_frequencies",
              f"a, b, A, B against frequency by {name}, the study's own hull; dots: the "
              "frequencies the coefficients were taken at", fig_dir, dpi)  # fmt: skip
        if len(by) > 1 and len(rows):
            r = rows.iloc[0]
            for key, fig_name in _METHOD_FIGURES.items():
                save_figure(rep, fig_method_coefficient(freqs, key, units, float(r["L"]),
                                                  float(r["g0"])),
                      fig_name, f"{key}(w) of the study's own hull by strip theory and by the "
                      "panel code; dots: each method's frequencies used; dotted "
                      "horizontal lines: the panel code's w = inf", fig_dir, dpi)  # fmt: skip
        if sections is not None and len(sections) and (sections["hull_id"] == own).any():
            save_figure(rep, fig_sections(sections[sections["hull_id"] == own], units),
                  "hull_sections", "m'(x'), N'(x') and B1(x') along the study's own hull",
                  fig_dir, dpi)  # fmt: skip
        if len(rows) and units == "US":
            _eq22_section(rep, rows.iloc[0], units, coeffs, own)
    for exp, key, peaks in ship_sweep_peaks(summary, peak_window):
        name = f"ship_sweep_{exp}"
        save_figure(rep, fig_ship_sweep(peaks, key, units), name,
              f"experiment {exp}: peaks against the swept {key}", fig_dir, dpi)  # fmt: skip
        rep.tables[name] = peaks
        note = (
            f"Experiment {exp}: per model and swept {key}, the largest maxima and the smallest "
            f"P/(m g0) over its load cases, and the speed of the largest heave "
            f"(tables/{name}.csv)."
        )
        rep.sections.append(
            ("Ship sweeps: peaks against the swept key", note, peaks,
             ship_sweep_headers(peaks, units))
        )  # fmt: skip
    return rep


def build_folder(
    folder: Path,
    dpi: int = 150,
    units: str = "US",
    peak_window: str = "overall",
    fig_dir: Path | None = None,
    tab_dir: Path | None = None,
) -> HullReport:
    """:func:`build` from the study folder's Parquet files (figures into ``fig_dir``, default
    ``folder/figures``; tables as CSV into ``tab_dir``, default ``folder/tables``)."""
    summary = pd.read_parquet(folder / "summary.parquet")
    sec, frq = folder / "hull_sections.parquet", folder / "hull_frequencies.parquet"
    coe = folder / "hull_coefficients.parquet"
    rep = build(
        summary,
        pd.read_parquet(sec) if sec.exists() else None,
        pd.read_parquet(frq) if frq.exists() else None,
        fig_dir or folder / "figures",
        dpi,
        units,
        peak_window,
        pd.read_parquet(coe) if coe.exists() else None,
    )
    tab_dir = tab_dir or folder / "tables"
    tab_dir.mkdir(exist_ok=True)
    for name, df in rep.tables.items():
        df.to_csv(tab_dir / f"{name}.csv", index=False)
    return rep
