"""Write the stored references of ``tests/shipmodel/test_loads_batch.py``: the several-loads
reference solver's (:func:`shipmodel.loads.solve_reference_loads`, DOP853 one case at a time)
series of the cases that file holds the batch solver to, computed once instead of on every
run (together about 20 CPU-s).

    .venv/bin/python -m tests.oracle.generate_loads

Sets (each ``<set>/<case>/<array>`` in ``loads_reference.npz``):

- ``paths0``, ``paths1`` -- every kind of case (``test_loads_batch.PATHS``) without and with
  eq. (16)'s term, at rtol 1e-12 on ``test_loads_batch.TAU`` (161 times of tau in [0, 2]);
- ``targets`` -- the same cases at rtol 1e-13 on 121 times (the step rule's calibration);
- ``random1``, ``random2`` -- the ten random mixtures of ``_random_cases(10, seed)``, rtol
  1e-12, 61 times;
- ``dense`` -- the launch sequence's extremes over 20001 samples of its contact phase
  (``z_max_norm``, ``theta_min_norm``, each load's ``P_max_ratio``, ``P_min_ratio``).

Each case holds its inputs (:func:`tests.oracle.store.case_rows`, compared bit for bit by the
tests), the times, ``z`` [ft], ``theta`` [rad], ``P`` [lbf] per load, ``z_st``, ``theta_st``,
``separated``, ``t_sep`` [s], ``t_leave`` [s]. The times are those the tests sample: ``tau *
t1`` up to the run's end ``t_end``, where ``t1`` (the last departure) and ``t_end`` are the
batch solver's; they are stored too, and the tests check that the solver still gives them (a
sample time is an input of the oracle, not a value it is compared on). Run this again when
the model changes; the file records the commit it came from.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shipmodel import LoadCases, SolverSettings, paper_ship, solve
from shipmodel.loads import DeckLoad, LoadsResult, solve_reference_loads
from tests.oracle.store import case_rows, same_case, write_oracle

OUT = Path(__file__).with_name("loads_reference.npz")
SCRIPT = "tests.oracle.generate_loads"
SHIP = paper_ship()
#: set -> (reference rtol, tau of the series, theta_term)
SETS = {
    "paths0": (1e-12, np.linspace(0.0, 2.0, 161), False),
    "paths1": (1e-12, np.linspace(0.0, 2.0, 161), True),
    "targets": (1e-13, np.linspace(0.0, 2.0, 121), False),
    "random1": (1e-12, np.linspace(0.0, 2.0, 61), False),
    "random2": (1e-12, np.linspace(0.0, 2.0, 61), False),
}
DENSE_SAMPLES = 20001


def cases(name: str) -> dict[str, list[DeckLoad]]:
    """The cases of set ``name``, by case name."""
    from tests.shipmodel.test_loads_batch import PATHS, _random_cases

    if name.startswith("random"):
        return {str(i): c for i, c in enumerate(_random_cases(10, int(name[len("random"):])))}
    return dict(PATHS)


def reference(name: str, case: str, loads: list[DeckLoad], t1: float, t_end: float):
    """The reference run of one case of set ``name`` on its times (``tau * t1`` up to
    ``t_end``, the batch solver's)."""
    rtol, tau, theta_term = SETS[name]
    t = tau * t1
    t = t[t <= t_end]
    return solve_reference_loads(
        SHIP, loads, t_end=t_end, rtol=rtol, times=t, theta_term=theta_term
    )


def _arrays(ref: LoadsResult) -> dict[str, np.ndarray]:
    return {
        "t": ref.t, "z": ref.z, "theta": ref.theta, "P": ref.P,
        "z_st": np.array(ref.z_st), "theta_st": np.array(ref.theta_st),
        "separated": np.array(ref.separated), "t_sep": np.array(ref.t_sep, float),
        "t_leave": np.array(ref.t_leave, float),
    }  # fmt: skip


def compute_set(name: str, only: str | None = None) -> dict[str, np.ndarray]:
    """The arrays of set ``name`` (of its case ``only`` if given), keyed ``case/array``."""
    _, tau, theta_term = SETS[name]
    every = cases(name)
    res = solve(LoadCases.from_cases(SHIP, list(every.values())),
                SolverSettings(theta_term=theta_term), tau=tau)  # fmt: skip
    out = {}
    for i, (case, loads) in enumerate(every.items()):
        if only is not None and case != only:
            continue
        t1, t_end = float(res.metrics["t1"][i]), float(res.metrics["t_end"][i])
        arrays = _arrays(reference(name, case, loads, t1, t_end))
        arrays.update(rows=case_rows(SHIP, loads), t1=np.array(t1), t_end=np.array(t_end))
        out.update({f"{case}/{k}": v for k, v in arrays.items()})
    return out


def dense_times(loads: list[DeckLoad], t1: float, t_leave: np.ndarray) -> np.ndarray:
    """The dense grid of the contact phase: :data:`DENSE_SAMPLES` times to ``t1``, both sides
    of each catapult's start (its force jumps) and each departure (which counts as contact)."""
    jumps = np.array([ld.t_start for ld in loads])
    return np.union1d(np.linspace(0, t1, DENSE_SAMPLES),
                      np.r_[jumps - 1e-10, jumps + 1e-10, t_leave])  # fmt: skip


def compute_dense() -> dict[str, np.ndarray]:
    """The launch sequence's extremes over its dense reference (rtol 1e-12)."""
    loads = cases("paths0")["sequence"]
    res = solve(LoadCases.from_cases(SHIP, [loads]))
    t1, leave = float(res.metrics["t1"][0]), np.asarray(res.load_metrics["t_leave"][0], float)
    ref = solve_reference_loads(SHIP, loads, rtol=1e-12, times=dense_times(loads, t1, leave))
    th = ref.theta / ref.theta_st
    ratio = [ref.P[i][ref.P[i] != 0] / (ld.m * SHIP.g0) for i, ld in enumerate(loads)]
    return {
        "rows": case_rows(SHIP, loads), "t1": np.array(t1), "t_leave": leave,
        "z_max_norm": np.array(ref.z.max() / ref.z_st), "theta_min_norm": np.array(th.min()),
        "P_max_ratio": np.array([r.max() for r in ratio]),
        "P_min_ratio": np.array([r.min() for r in ratio]),
    }  # fmt: skip


def compute() -> dict[str, np.ndarray]:
    out = {f"{name}/{k}": v for name in SETS for k, v in compute_set(name).items()}
    out.update({f"dense/{k}": v for k, v in compute_dense().items()})
    return out


def stored(prefix: str, loads: list[DeckLoad], ship=SHIP) -> dict[str, np.ndarray]:
    """The stored arrays under ``prefix`` (``set/case`` or ``dense``), after checking that
    ``loads`` on ``ship`` are its case, bit for bit."""
    with np.load(OUT) as f:
        out = {k[len(prefix) + 1 :]: f[k] for k in f.files if k.startswith(prefix + "/")}
    if not out:
        raise AssertionError(f"{prefix!r} is not stored in {OUT.name}: run python -m {SCRIPT}")
    same_case(out["rows"], ship, loads, prefix, SCRIPT)
    return out


def main() -> None:
    write_oracle(OUT, compute())


if __name__ == "__main__":
    main()
