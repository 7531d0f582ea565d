"""Write the stored references of the production solver's radiation states
(``tests/shipmodel/test_radiation_block_against_references.py``): the three independent
references of :mod:`shipmodel.reference_cummins` on the cases the tests solve, at their
tightest, once (together about 5 CPU-s, more than the tests themselves take).

    .venv/bin/python -m tests.oracle.generate_cummins

Sets (each ``<set>_<array>`` in ``cummins_reference.npz``; times ``t`` [s], series ``z`` [ft],
``theta`` [rad], ``zdot`` [ft/s], ``thetadot`` [rad/s], contact forces ``P`` [lbf] per load):

- ``a_mass``, ``a_force``, ``a_several`` — reference (a), the augmented state by ``solve_ivp``
  (DOP853, rtol 1e-11), on the paper's ship with the exact three-resonator kernel of
  ``tests/shipmodel/test_radiation_closed_forms.py`` (its realisation, six states): the paper's
  moving mass and moving force (contact phase and as long again of free vibration; with their
  refined peaks), and a heavy fast mass that loses contact beside a force running aft from
  near the bow;
- ``b_force`` — reference (b), the frequency domain with the tabulated ``Ah(w)``, ``Bh(w)`` of
  the Table 1 hull by strip theory (``radiation_table1.npz``) and no fit: a moving force;
- ``c_mass`` — reference (c), the direct convolution of the tabulated ``Kr`` of the same table
  (no fit), 1200 and 2400 Newmark steps Richardson-extrapolated: a moving mass (every 15th
  step stored).

The Table 1 ship's stiffness, ``L``, ``Lg``, ``g0`` (strip theory at 3.67 rad/s: only its
hydrostatics are used) are stored with the sets that need them.
"""

from __future__ import annotations

import math
from dataclasses import asdict
from pathlib import Path

import numpy as np

from shipmodel import paper_ship
from shipmodel.loads import DeckLoad
from shipmodel.model import free_duration
from shipmodel.parameters import MovingLoad, ShipParameters
from shipmodel.radiation import COLUMNS, RadiationModel, radiation_data_from_table
from shipmodel.reference_cummins import (
    cummins_metrics,
    cummins_ship,
    moving_force_frequency_domain,
    solve_convolution_reference,
    solve_reference_cummins,
)
from shipmodel.strip import Hull, strip_coefficients
from tests.oracle.store import write_oracle
from tests.shipmodel.test_radiation_closed_forms import AH_INF, MB, exact_realisation

OUT = Path(__file__).with_name("cummins_reference.npz")
TABLE = Path(__file__).with_name("radiation_table1.npz")

#: The refined metrics of (a)'s one-load cases (:func:`shipmodel.reference_cummins.
#: cummins_metrics`), named as the solver's.
METRIC_KEYS = ("z_max_norm", "theta_absmax_norm", "z_max_norm_free", "theta_absmax_norm_free",
               "P_min_ratio", "P_max_ratio")  # fmt: skip

#: tau = t / t1 of the stored series (t1: the last load's departure).
TAU = np.linspace(0.0, 2.0, 81)


def exact_model() -> RadiationModel:
    """The exact kernel's model (no fit)."""
    return RadiationModel(Ah_inf=AH_INF, Mb=MB, realisation=exact_realisation())


def paper_cases() -> dict[str, list[DeckLoad]]:
    """The cases on the paper's ship (ft, slug, s)."""
    ship = paper_ship()
    fast = 3.0 * math.sqrt(ship.L * ship.g0)
    return {
        "mass": [DeckLoad("mass", 10.0, 0.0, v0=20.0)],
        "force": [DeckLoad("force", 10.0, 0.0, v0=20.0)],
        "several": [DeckLoad("mass", 0.4 * ship.a, 0.0, v0=fast),
                    DeckLoad("force", 6.0, 15.0, v0=-12.0)],  # fmt: skip
    }


def last_departure(ship: ShipParameters, loads: list[DeckLoad]) -> float:
    """``t1`` [s]: when the last load passes the bow or the stern (constant speeds)."""
    return max((ship.L - ld.x0) / ld.v0 if ld.v0 > 0 else -ld.x0 / ld.v0 for ld in loads)


def table1():
    """The stored strip table of the Table 1 hull as radiation data, and the hull's ship."""
    with np.load(TABLE) as z:
        stored = {k: z[k] for k in z.files}
    data = radiation_data_from_table(
        {k: stored[k] for k in COLUMNS}, body_mass=float(stored["body_mass"]),
        body_inertia=float(stored["body_inertia"]), source="table1",
    )  # fmt: skip
    return data, strip_coefficients(Hull.table1(), 3.67).ship


#: The Table 1 cases: 10 slug at v0 = 0.5 sqrt(L g0) (near the critical speed).
TABLE1_MASS, TABLE1_V0_NORM = 10.0, 0.5


def compute() -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    ship, model = paper_ship(), exact_model()
    for name, loads in paper_cases().items():
        t1 = last_departure(ship, loads)
        t = TAU * t1
        # the run of the production solver: three periods of the slowest mode of the hull
        # (with M_inf) after the last departure, and no less than 2 t1
        t_end = max(t1 + float(free_duration(cummins_ship(ship, model.M_inf), 3.0)), 2 * t1)
        r = solve_reference_cummins(ship, model, loads, times=t, t_end=t_end, rtol=1e-11)
        out[f"a_{name}_t_end"] = np.array(t_end)
        for k in ("t", "z", "theta", "zdot", "thetadot", "P"):
            out[f"a_{name}_{k}"] = np.asarray(getattr(r, k))
        out[f"a_{name}_separated"] = np.array(r.separated)
        out[f"a_{name}_t_sep"] = np.array(r.t_sep)
        if len(loads) == 1:  # the refined peaks of the contact phase and the free vibration
            ld = loads[0]
            met = cummins_metrics(r, ship, MovingLoad(ld.model, ld.m, ld.x0, ld.v0))
            for k in METRIC_KEYS:
                out[f"a_{name}_{k}"] = np.array(met[k])
    data, ship1 = table1()
    for k, v in asdict(ship1).items():
        if isinstance(v, float):
            out[f"ship1_{k}"] = np.array(v)
    v0 = TABLE1_V0_NORM * math.sqrt(ship1.L * ship1.g0)
    force = MovingLoad("force", TABLE1_MASS, 0.0, v0)
    t = TAU * ship1.L / v0
    inertia, damping = data.interpolants()
    q, qd = moving_force_frequency_domain(ship1, inertia, damping, data.M_inf, force, t)
    out.update(b_force_t=t, b_force_z=q[:, 0], b_force_theta=q[:, 1],
               b_force_zdot=qd[:, 0], b_force_thetadot=qd[:, 1])  # fmt: skip
    mass = MovingLoad("mass", TABLE1_MASS, 0.0, v0)
    conv = solve_convolution_reference(ship1, data, mass, steps=1200, free_periods=1.0)
    keep = slice(0, None, 15)  # tau = k / 80: every 15th of the 1200 steps of the contact
    out.update(c_mass_t=conv.t[keep], c_mass_z=conv.q[keep, 0], c_mass_theta=conv.q[keep, 1],
               c_mass_P=conv.P[keep], c_mass_t1=np.array(conv.t1))  # fmt: skip
    return out


def main() -> None:
    write_oracle(OUT, compute())


if __name__ == "__main__":
    main()
