"""Write the stored oracle of ``tests/shipmodel/test_step_rule_mixtures.py``: the several-loads
reference (:func:`shipmodel.loads.solve_reference_loads`, DOP853 at rtol 1e-12) and the
metrics derived from it alone (:func:`tests.shipmodel.reference_metrics.reference_metrics`)
of the cases that file judges, computed once instead of on every run (about 45 CPU-s: each
case is two or three runs of the reference at rtol 1e-12).

    .venv/bin/python -m tests.oracle.generate_mixtures

Sets (``<set>/<case>/<array>`` in ``mixtures_reference.npz``):

- ``paths`` -- the seven calibration cases of ``test_loads_batch.PATHS`` on the paper's ship;
- ``random`` -- :data:`RANDOM` draws of :func:`tests.strategies.random_mixtures` (seeded; the
  ranges of the Hypothesis strategy ``mixtures``: ships within +-30 % of eq. 22, 1 to 4
  loads of every kind of motion, masses and forces, ``h > 0``, driven or not);
- ``heavy`` -- the heavy fast single loads of ``test_step_rule_mixtures.HEAVY_FAST`` through
  the several-loads integrator.

Each case holds its inputs (:func:`tests.oracle.store.case_rows`, compared bit for bit), the
oracle's series on the test's times (``tau * t1`` up to ``t_end``; ``z`` [ft], ``theta``
[rad], ``P`` [lbf] per load), its metrics (``m/<name>``) and per-load metrics
(``l/<name>``), and the oracle's state in windows of +-:data:`HALF_WIDTH` around the instants
of the batch solver's heave and pitch extrema (``w_t`` [s], ``w_z``, ``w_zdot``, ``w_theta``,
``w_thetadot``): the test reads the oracle's ``z`` and ``theta`` at the solver's instants
there by cubic Hermite interpolation (spacing :data:`SPACING`; checked here against the
reference at points between the samples: within 1e-10 of the scale, a ten-thousandth of the
1e-6 it is compared with) and runs the oracle itself if an instant lies outside its window.
The times ``t1``, ``t_end`` and the instants are the batch solver's (a sample time is an
input of the oracle, not a value it is compared on); the test checks ``t1`` and ``t_end``.
Run this again when the model changes; the file records the commit it came from.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from shipmodel.loads import DeckLoad, solve_reference_loads
from tests.oracle.store import case_rows, same_case, write_oracle

OUT = Path(__file__).with_name("mixtures_reference.npz")
SCRIPT = "tests.oracle.generate_mixtures"
#: the random draws: (number, seed) of tests.strategies.random_mixtures
RANDOM = (24, 20261218)
HALF_WIDTH = 0.01  # [s] the windows around the solver's extrema
SPACING = 2e-4  # [s] their samples
#: the Hermite interpolant's largest error between the samples allowed here, of the scale
HERMITE_TOL = 1e-10


def cases(name: str) -> dict[str, tuple]:
    """The cases of set ``name``: case name -> (ship, loads, general)."""
    if name == "paths":
        from tests.shipmodel.test_loads_batch import PATHS, SHIP

        return {k: (SHIP, loads, False) for k, loads in PATHS.items()}
    if name == "random":
        from tests.strategies import random_mixtures

        return {str(i): (s, ld, False) for i, (s, ld) in enumerate(random_mixtures(*RANDOM))}
    if name == "heavy":
        from tests.shipmodel.test_step_rule_mixtures import HEAVY_FAST

        return {k: (ship, [DeckLoad("mass", ld.m, ld.x0, ld.v0)], True)
                for k, (ship, ld, _) in HEAVY_FAST.items()}  # fmt: skip
    raise KeyError(name)


def _windows(at: np.ndarray, t_end: float) -> list[np.ndarray]:
    """A window of 2 HALF_WIDTH around each instant (one for instants within HALF_WIDTH / 2
    of an earlier one: the same extremum at two rtols), moved inside [0, t_end] at an end."""
    n = int(round(2 * HALF_WIDTH / SPACING)) + 1
    centres: list[float] = []
    for c in at:
        if all(abs(c - x) > 0.5 * HALF_WIDTH for x in centres):
            centres.append(float(c))
    starts = np.clip(np.array(centres) - HALF_WIDTH, 0.0, t_end - 2 * HALF_WIDTH)
    return [np.linspace(lo, lo + 2 * HALF_WIDTH, n) for lo in starts]


def compute_case(ship, loads: list[DeckLoad], general: bool) -> dict[str, np.ndarray]:
    """The arrays of one case."""
    from tests.shipmodel.test_step_rule_mixtures import REF_RTOL, instants, live_oracle, solve_all

    t1, t_end, t, at = instants(solve_all(ship, loads, general))
    ref = live_oracle(ship, loads, t_end, t, at)
    out = {"rows": case_rows(ship, loads), "t1": np.array(t1), "t_end": np.array(t_end),
           "t": t, "z": ref.z, "theta": ref.theta, "P": ref.P}  # fmt: skip
    out.update({f"m/{k}": np.array(float(v)) for k, v in ref.metrics.items()})
    out.update({f"l/{k}": np.asarray(v, float) for k, v in ref.load_metrics.items()})
    wins = _windows(at, t_end)
    rng = np.random.default_rng(0)
    checks = [np.sort(rng.uniform(w[0], w[-1], 16)) for w in wins]
    run = solve_reference_loads(ship, loads, t_end=t_end, rtol=REF_RTOL,
                                times=np.concatenate(wins + checks))  # fmt: skip
    size = wins[0].size
    m = len(wins) * size
    arr = {k: getattr(run, k)[:m].reshape(len(wins), size)
           for k in ("t", "z", "zdot", "theta", "thetadot")}  # fmt: skip
    chk = {k: getattr(run, k)[m:].reshape(len(wins), -1) for k in ("t", "z", "theta")}
    worst = 0.0
    for j in range(len(wins)):  # the interpolant between the samples against the reference
        for key, dkey in (("z", "zdot"), ("theta", "thetadot")):
            h = CubicHermiteSpline(arr["t"][j], arr[key][j], arr[dkey][j])
            scale = np.max(np.abs(ref.z if key == "z" else ref.theta))
            err = np.max(np.abs(h(chk["t"][j]) - chk[key][j])) / scale
            if not err <= HERMITE_TOL:
                raise AssertionError(f"window {j}: Hermite {key} off by {err:.2g} of the scale")
            worst = max(worst, err)
    print(f"  Hermite within {worst:.2g} of the scale", flush=True)
    out.update({f"w_{k}": v for k, v in arr.items()})
    return out


def compute() -> dict[str, np.ndarray]:
    out = {}
    for name in ("paths", "random", "heavy"):
        for case, (ship, loads, general) in cases(name).items():
            out.update({f"{name}/{case}/{k}": v
                        for k, v in compute_case(ship, loads, general).items()})  # fmt: skip
            print(name, case, flush=True)
    return out


def stored_oracle(prefix: str, ship, loads: list[DeckLoad], t1: float, t_end: float,
                  at: np.ndarray):  # fmt: skip
    """The stored oracle of case ``prefix`` (``set/case``) as a
    ``test_step_rule_mixtures.Oracle``, its state at the instants ``at`` [s] interpolated in
    its windows; None if an instant lies outside them. Raises if ``ship`` and ``loads`` are
    not the stored case or its ``t1``, ``t_end`` [s] differ."""
    from tests.shipmodel.test_step_rule_mixtures import Oracle

    with np.load(OUT) as f:
        d = {k[len(prefix) + 1 :]: f[k] for k in f.files if k.startswith(prefix + "/")}
    if not d:
        raise AssertionError(f"{prefix!r} is not stored in {OUT.name}: run python -m {SCRIPT}")
    same_case(d["rows"], ship, loads, prefix, SCRIPT)
    for k, v in (("t1", t1), ("t_end", t_end)):
        if not np.isclose(v, d[k], rtol=1e-12, atol=0):
            raise AssertionError(f"{prefix}: {k} {v!r} is not the stored {d[k]!r}: run {SCRIPT}")
    wt = d["w_t"]
    found = [np.flatnonzero((wt[:, 0] <= c) & (c <= wt[:, -1])) for c in at]
    if any(j.size == 0 for j in found):
        return None
    state = {}
    for key in ("z", "theta"):
        state[key] = np.array([
            float(CubicHermiteSpline(wt[j[0]], d[f"w_{key}"][j[0]],
                                     d[f"w_{key}dot"][j[0]])(c))
            for c, j in zip(at, found, strict=True)
        ])  # fmt: skip
    metrics = {k[2:]: float(v) for k, v in d.items() if k.startswith("m/")}
    load_metrics = {k[2:]: v for k, v in d.items() if k.startswith("l/")}
    load_metrics["separated"] = load_metrics["separated"].astype(bool)
    return Oracle(d["z"], d["theta"], d["P"], metrics, load_metrics, state["z"], state["theta"])


def main() -> None:
    write_oracle(OUT, compute())


if __name__ == "__main__":
    main()
