"""Report figures and the table of a hull solved by both methods: strip theory and the panel code.

Plain functions of DataFrames (``hull_frequencies.parquet``, whose rows carry a ``method``
column, ``strip`` or ``bem``, and ``hull_coefficients.parquet``, the twelve coefficients of
each method at its own frequency rule); nothing here imports ``shipmodel``:

- :func:`fig_method_coefficient`: one of ``a(w)``, ``b(w)``, ``A(w)``, ``B(w)`` by each method
  on one figure, the frequencies each method's coefficients were taken at marked, the
  infinite-frequency values as horizontal lines;
- :func:`methods_table`: the Table 1 hull's eq. (22) beside strip theory and the panel code.
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

__all__ = ["METHOD_COEFFICIENTS", "METHOD_LABELS", "fig_method_coefficient", "methods_table"]

#: The coefficients drawn per method, and the row each belongs to (the frequency marked).
METHOD_COEFFICIENTS = {"a": "heave", "b": "heave", "A": "pitch", "B": "pitch"}
#: How the report names the methods.
METHOD_LABELS = {"strip": "strip theory (2-D)", "bem": "panel code (3-D)"}
_STYLE = {"strip": ("k", "--"), "bem": ("tab:blue", "-")}
_UNITS = {
    "US": {"a": "slug", "b": "lbf s/ft", "A": "slug ft^2", "B": "lbf s ft"},
    "SI": {"a": "kg", "b": "N s/m", "A": "kg m^2", "B": "N s m"},
}


def fig_method_coefficient(freqs: pd.DataFrame, key: str, units: str = "US",
                           L: float | None = None, g0: float | None = None) -> plt.Figure:  # fmt: skip
    """``key`` (``a``, ``b``, ``A`` or ``B``) against frequency by each method of ``freqs``
    (the rows of one hull), each method's frequency of the row marked (a dot and a dotted
    line), its value at ``omega = inf`` as a thin horizontal line (``a``, ``A``: the damping
    is 0 there); with ``L`` and ``g0`` a second axis in ``w sqrt(L / g0)`` [-]."""
    row = METHOD_COEFFICIENTS[key]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for method in ("strip", "bem"):
        f = freqs[freqs["method"] == method].sort_values("omega")
        if not len(f):
            continue
        color, ls = _STYLE[method]
        fin = f[np.isfinite(f["omega"])]
        ax.plot(fin["omega"], fin[key], color=color, ls=ls, lw=1.2, label=METHOD_LABELS[method])
        inf = f[~np.isfinite(f["omega"])]
        if len(inf) and key in ("a", "A"):  # (no damping at w = inf)
            ax.axhline(float(inf[key].iloc[0]), color=color, ls=":", lw=0.8,
                       label=f"{METHOD_LABELS[method]}, w = inf")  # fmt: skip
        w = float(f[f"omega_{row}"].iloc[0])
        if math.isfinite(w) and fin["omega"].min() <= w <= fin["omega"].max():
            ax.axvline(w, color=color, ls=":", lw=0.8)
            ax.plot([w], [np.interp(w, fin["omega"], fin[key])], "o", color=color, ms=4,
                    label=f"{row} row's frequency, {w:.3g} rad/s")  # fmt: skip
    ax.set_xscale("log")
    ax.set_xlabel("w [rad/s]")
    ax.set_ylabel(f"{key} [{_UNITS[units][key]}]")
    if L is not None and g0 is not None:
        scale = math.sqrt(L / g0)
        top = ax.secondary_xaxis("top", functions=(lambda w: w * scale, lambda n: n / scale))
        top.set_xlabel("w sqrt(L / g0) [-]")
    ax.legend(fontsize=7)
    ax.set_title(f"{key}(w): strip theory and the panel code", fontsize=9)
    return fig


def methods_table(eq22: dict[str, float], coefficients: pd.DataFrame,
                  units: dict[str, str]) -> pd.DataFrame:  # fmt: skip
    """Every coefficient of eq. (22) beside strip theory's and the panel code's (the rows of
    ``coefficients`` with ``method`` ``strip`` and ``bem``), with the ratios to eq. (22)
    [-]."""
    by = {str(r["method"]): r for _, r in coefficients.iterrows()}
    rows = []
    for k, v in eq22.items():
        row = {"coefficient": k, "unit": units[k], "eq22": v}
        for method in ("strip", "bem"):
            if method in by:
                row[method] = float(by[method][k])
                row[f"ratio_{method}"] = float(by[method][k]) / v
        rows.append(row)
    return pd.DataFrame(rows)
