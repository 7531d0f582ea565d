"""The paper's conclusions, each tested on the study's data: a claim, the quantity that
tests it, its value, and whether it holds (or "n/a" when the study lacks the data)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..analysis import pair_models
from .data import StudyData

__all__ = ["conclusions", "THRESHOLD_CLAIM"]

#: The paper's claim on speed (its section 4 and conclusions): at some speeds the maxima
#: exceed the static values, and beyond a threshold speed they are no larger than them.
THRESHOLD_CLAIM = (
    "At some speeds the maximum heave exceeds the static value; beyond a threshold speed it "
    "is no larger than the static value"
)
_THRESHOLD_QUANTITY = (
    "max z/z_st at the critical speed against 1; the threshold speed beyond which max z/z_st "
    "stays at or below the static heave: the quasi-static envelope (the static heave with the "
    "load anywhere on its path) and z/z_st = 1 (the static heave with the load at x0, "
    "where the hull starts, so no maximum is below it)"
)


def conclusions(data: StudyData, crit: pd.DataFrame) -> pd.DataFrame:
    """The paper's conclusions tested on ``data``; ``crit`` is
    :func:`pipeline.analysis.critical_speeds` of its summary."""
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
            f"heave {fz:.1%}, pitch {ft:.1%} of {len(sw)} (speed, m/M) pairs of the two models",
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
            f"{worst['P_max_ratio']:.4f} (at v0/sqrt(L g0) = {worst['v0_norm']:.3g}, "
            f"m/M = {worst['mass_ratio']:.3g})",
            bool(worst["P_max_ratio"] <= 1.0 + 1e-9),
        )
    else:
        add("The contact force stays below the load's weight", "needs moving-mass cases", "", None)
    cm = crit[crit["model"] == "mass"] if len(crit) else crit
    if len(cm):
        rows.append(_threshold(cm.iloc[0], _first_mass_sweep(data)))
    else:
        add(THRESHOLD_CLAIM, "needs a speed sweep of the moving mass", "", None)
    multi = (
        cm.groupby(["experiment", "x0"]).filter(
            lambda g: g["mass_ratio"].nunique() >= 2 and data.one_ship(g.name[0])
        )
        if len(cm)
        else cm
    )  # on one ship: in a ship sweep m/M changes with the ship, not with the load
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
            add(claim, "needs speed sweeps at two or more mass ratios on one ship", "", None)
    if data.series is not None:
        s = data.series[(data.series["model"] == "mass")]
        by = s.groupby("experiment")["mass_ratio"].nunique()
        exps = [e for e in dict.fromkeys(s["experiment"]) if by[e] >= 2]
        if exps:
            exp = exps[0]  # the first experiment with series at two or more mass ratios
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


def _first_mass_sweep(data: StudyData) -> pd.DataFrame:
    """The rows of the first speed sweep of the moving mass (that of ``crit``'s first row)."""
    return next(g for keys, g in data.sweeps if keys["model"] == "mass")


def _threshold(r: pd.Series, sweep: pd.DataFrame) -> dict:
    """The threshold claim on the first moving-mass speed sweep (``r``, its row of
    :func:`pipeline.analysis.critical_speeds`; ``sweep``, its rows): it holds when the peak at
    the critical speed exceeds 1 and the maximum falls back to the quasi-static envelope
    before the sweep's end (the value says whether it also falls back to 1); n/a when the sweep does not reach beyond its largest maximum."""
    v = sweep["v0_norm"].to_numpy()
    lo, hi = float(v.min()), float(v.max())
    vc, zc = float(r["v_crit_norm"]), float(r["z_peak_at_v_crit"])
    qs, st = float(r["v_threshold_quasi_static_norm"]), float(r["v_threshold_static_norm"])
    peak = f"max z/z_st {zc:.4f} at v_crit = {vc:.4f}"
    row = {"conclusion": THRESHOLD_CLAIM, "quantity": _THRESHOLD_QUANTITY}
    if vc >= hi or vc <= lo:
        where = "end" if vc >= hi else "start"
        row["value"] = (
            f"{peak}, the sweep's {where} ({lo:.4g} to {hi:.4g}): no critical speed inside it"
        )
        row["verdict"] = "n/a (the sweep does not bracket the critical speed)"
        return row
    exceeds = zc > 1.0
    back = (
        f"at or below the quasi-static envelope from v0/sqrt(L g0) = {qs:.4f} to the sweep's "
        f"end ({hi:.4g})"
        if np.isfinite(qs)
        else f"still above the quasi-static envelope at the sweep's end ({hi:.4g})"
    )
    at_x0 = (
        f"at or below z/z_st = 1 from {st:.4f}"
        if np.isfinite(st)
        else f"never back to z/z_st = 1 up to {hi:.4g}"
    )
    row["value"] = f"{peak} ({'above' if exceeds else 'not above'} 1); {back}; {at_x0}"
    row["verdict"] = "holds" if exceeds and np.isfinite(qs) else "does not hold"
    return row
