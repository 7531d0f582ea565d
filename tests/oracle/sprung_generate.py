"""Write the sprung-load oracle: the reference solver's (:func:`shipmodel.reference_sprung.
solve_reference_sprung`, DOP853 with events at rtol 1e-11) series and metrics of the cases of
:mod:`tests.oracle.sprung_cases`, so that the tests of the production solver do not rerun it
(a few seconds).

    .venv/bin/python -m tests.oracle.sprung_generate

The series' times are ``TAU * t1``, ``t1`` the last departure over the bow or the stern (from
the loads' kinematics, :func:`shipmodel.loads.kinematic_instants`), or, when a load stays on
the deck, the end of the solver's run: the last kinematic instant plus
:func:`shipmodel.model.free_duration` of the solver's default ``free_periods``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shipmodel import SolverSettings, paper_ship
from shipmodel.loads import kinematic_instants
from shipmodel.model import free_duration
from shipmodel.reference_sprung import solve_reference_sprung

from .sprung_cases import CASES, TAU

OUT = Path(__file__).with_name("sprung_oracle.npz")
METRICS = ("gear_force_max", "t_gear_force_max", "compression_max", "bounces", "airborne_time")


def t_scale(ship, loads) -> tuple[float, float]:
    """``t1`` [s] of the series' grid and the end of the run [s]."""
    inst = np.array([kinematic_instants(ld.x0, ld.v0, ld.a, ld.motion_start, ship.L)
                     for ld in loads], float)  # fmt: skip
    last = float(np.max(np.where(np.isfinite(inst), inst, 0.0)))
    window = float(free_duration(ship, SolverSettings().free_periods))
    leave = inst[:, 2]
    if np.isfinite(leave).all():
        return float(leave.max()), max(last + window, 2.0 * last)
    return last + window, last + window


def main() -> None:
    ship = paper_ship()
    out = {}
    for name, loads in CASES.items():
        t1, t_end = t_scale(ship, loads)
        ts = TAU * t1
        ref = solve_reference_sprung(ship, loads, t_end=t_end, times=ts, rtol=1e-11)
        at = ref.at(ts)
        out[f"{name}/t1"] = np.array(t1)
        out[f"{name}/t"] = ts
        out[f"{name}/z"], out[f"{name}/theta"] = ref.z, ref.theta
        for k in ("w", "s", "P", "N"):
            out[f"{name}/{k}"] = at[k]
        out[f"{name}/mode"] = at["mode"]
        for k in METRICS:
            out[f"{name}/{k}"] = np.asarray(ref.metrics[k], float)
        # the gear force's curvature at its peak [lbf/s^2] (central differences): how well
        # the peak's time is defined by its value
        tp, dt = ref.metrics["t_gear_force_max"], 1e-4
        curv = np.full(len(loads), np.nan)
        for j in np.nonzero(np.isfinite(tp))[0]:
            p = [ref.at(np.array([tp[j] + x * dt]))["P"][j, 0] for x in (-1, 0, 1)]
            curv[j] = (p[0] - 2 * p[1] + p[2]) / dt**2
        out[f"{name}/gear_force_curvature"] = curv
        for k in ("z_max", "theta_max", "theta_min"):
            out[f"{name}/{k}"] = np.asarray(ref.metrics[k], float)
        out[f"{name}/events"] = np.array(
            [(e.t, e.load, ["touchdown", "liftoff", "recontact", "separation",
                            "departure"].index(e.kind)) for e in ref.events], float
        ).reshape(-1, 3)  # fmt: skip
        print(name, {k: out[f"{name}/{k}"] for k in ("bounces", "gear_force_max")})
    np.savez_compressed(OUT, **out)


if __name__ == "__main__":
    main()
