"""``make bench``: the batch solver against a per-case solve_ivp loop, the runner's throughput,
memory on a large grid, and the whole paper study's wall time.

Prints a table and writes ``results/bench/bench.json``. Every number is measured here, in this
run; see the README's "Performance" section for what each field means.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import shipmodel  # noqa: E402
from pipeline.bem_store import DiskStore  # noqa: E402
from pipeline.layout import PROJECT_ROOT  # noqa: E402
from shipmodel import (  # noqa: E402
    DEFAULT_TAU,
    CaseArrays,
    LoadCases,
    MovingLoad,
    paper_ship,
    solve,
    solve_reference,
)
from shipmodel.hydro import BemUnavailable, Hull, hydrodynamics, panel_mesh  # noqa: E402
from shipmodel.loads import DeckLoad, solve_reference_loads  # noqa: E402

COMPARED = ("z_max_norm", "theta_absmax_norm", "P_min_ratio")
TARGET_ERR = 1e-6


def _median_time(fn, repeats: int) -> float:
    fn()  # warm-up
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def _max_rel_err(got: list[dict], truth: list[dict]) -> float:
    err = 0.0
    for g, t in zip(got, truth, strict=True):
        for k in COMPARED:
            err = max(err, abs(g[k] - t[k]) / max(abs(t[k]), 1e-12))
    return err


def bench_solver(n_speeds: int, n_sub: int, repeats: int) -> dict:
    ship = paper_ship()
    v_ref = float(np.sqrt(ship.L * ship.g0))
    v_norm = np.linspace(0.02, 4.0, n_speeds)
    m = 0.06 * ship.a
    models = np.repeat(["mass", "force"], n_speeds)
    cases = CaseArrays.broadcast(ship, models, m, 0.0, np.tile(v_norm, 2) * v_ref).to_load_cases()
    sub_idx = np.unique(np.linspace(0, n_speeds - 1, n_sub).round().astype(int))
    sub = [(model, i) for model in ("mass", "force") for i in sub_idx]
    loads = [MovingLoad(model, m, 0.0, v_norm[i] * v_ref) for model, i in sub]
    print(f"reference (DOP853, rtol 1e-12) on {len(loads)} cases ...", file=sys.stderr)
    truth = [solve_reference(ship, ld, rtol=1e-12).metrics for ld in loads]

    # the baseline's tolerance: the loosest RK45 rtol whose own error meets the target
    baseline_rtol, baseline_err = None, None
    for rtol in (1e-6, 1e-7, 1e-8, 1e-9, 1e-10):
        got = [solve_reference(ship, ld, rtol=rtol, method="RK45").metrics for ld in loads]
        err = _max_rel_err(got, truth)
        print(f"  RK45 rtol={rtol:.0e}: max rel err {err:.2e}", file=sys.stderr)
        if err <= TARGET_ERR:
            baseline_rtol, baseline_err = rtol, err
            break

    def baseline():
        for ld in loads:
            solve_reference(ship, ld, rtol=baseline_rtol, method="RK45")

    # both sides timed alternately in this process, after a warm-up: the medians, and the
    # median of the per-repeat ratios (robust to the machine's speed drifting during the run)
    baseline()
    solve(cases)
    t_bases, t_batches = [], []
    for _ in range(repeats):
        t = time.perf_counter()
        baseline()
        t_bases.append((time.perf_counter() - t) / len(loads))
        t = time.perf_counter()
        solve(cases)
        t_batches.append((time.perf_counter() - t) / len(cases))
    t_base, t_batch = statistics.median(t_bases), statistics.median(t_batches)
    ratio = statistics.median(b / s for b, s in zip(t_bases, t_batches, strict=True))
    res = solve(cases)
    rows = [i if model == "mass" else n_speeds + i for model, i in sub]
    got = [{k: float(res.metrics[k][r]) for k in COMPARED} for r in rows]
    return {
        "workload": f"speed sweep v0/sqrt(L g0) 0.02..4, {n_speeds} speeds, m/M = 0.06, "
        "mass and force",
        "cases_batch": len(cases),
        "cases_baseline": len(loads),
        "baseline_method": "solve_ivp RK45, one call per case",
        "baseline_rtol": baseline_rtol,
        "baseline_us_per_case": t_base * 1e6,
        "batch_us_per_case": t_batch * 1e6,
        "speedup_vs_solve_ivp": ratio,
        "repeats": repeats,
        "max_rel_err_batch": _max_rel_err(got, truth),
        "max_rel_err_baseline": baseline_err,
    }


def bench_series(n_speeds: int, repeats: int) -> dict:
    """The solver with its time series: ``solve`` on the speed sweep of
    :func:`bench_solver` (mass and force) with the default grid ``DEFAULT_TAU`` (401 samples
    of ``tau`` from 0 to 2), one core; the median over repeats."""
    ship = paper_ship()
    v_norm = np.linspace(0.02, 4.0, n_speeds)
    models = np.repeat(["mass", "force"], n_speeds)
    v0 = np.tile(v_norm, 2) * np.sqrt(ship.L * ship.g0)
    cases = CaseArrays.broadcast(ship, models, 0.06 * ship.a, 0.0, v0).to_load_cases()
    t = _median_time(lambda: solve(cases, tau=DEFAULT_TAU), repeats)
    return {"batch_series_us_per_case": t / len(cases) * 1e6}


def bench_runner(repeats: int) -> dict:
    from pipeline.config import compose_study
    from pipeline.run import run_study

    with tempfile.TemporaryDirectory() as tmp:
        spec = compose_study(
            [
                f"results_dir={tmp}",
                "name=bench",
                "sweep=speed",
                "load.m=null",
                "sweep.mass_ratio=[0.06]",
                "runner.n_jobs=2",
                "runner.cache=false",
                "runner.progress=false",
            ]
        )
        t = _median_time(lambda: run_study(spec), repeats=repeats)
    n = spec.n_cases
    return {"runner_cases": n, "runner_wall_s": t, "runner_cases_per_s": n / t}


def _tree_rss_mb(pid: int) -> float:
    import psutil

    try:
        proc = psutil.Process(pid)
        procs = [proc, *proc.children(recursive=True)]
    except psutil.NoSuchProcess:
        return 0.0
    total = 0
    for p in procs:
        try:
            total += p.memory_info().rss
        except psutil.NoSuchProcess:
            pass
    return total / 2**20


def _run_measured(args: list[str]) -> tuple[float, float, subprocess.CompletedProcess]:
    """Wall time and peak resident memory (the process and all its workers, summed)."""
    peak = [0.0]
    t = time.perf_counter()
    proc = subprocess.Popen(
        args, cwd=PROJECT_ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    stop = threading.Event()

    def poll():
        while not stop.is_set():
            peak[0] = max(peak[0], _tree_rss_mb(proc.pid))
            stop.wait(0.05)

    th = threading.Thread(target=poll, daemon=True)
    th.start()
    out, err = proc.communicate()
    wall = time.perf_counter() - t
    stop.set()
    th.join()
    done = subprocess.CompletedProcess(args, proc.returncode, out, err)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(args)} failed:\n{err}")
    return wall, peak[0], done


def _large_run(num: int) -> tuple[float, float]:
    """``python -m pipeline.run`` on ``num`` speeds x 5 mass ratios x 2 models, no cache:
    wall time [s] and peak resident memory of the run and its workers [MB]."""
    with tempfile.TemporaryDirectory() as tmp:
        args = [
            sys.executable,
            "-m",
            "pipeline.run",
            f"results_dir={tmp}",
            "name=large",
            "load=paper_case",
            "load.m=null",
            "sweep=speed",
            f"sweep.v0_norm.num={num}",
            "sweep.mass_ratio=[0.02,0.04,0.06,0.08,0.1]",
            "runner.cache=false",
            "runner.progress=false",
            "runner.n_jobs=2",
        ]
        wall, peak, _ = _run_measured(args)
    return wall, peak


def bench_large(num: int) -> dict:
    wall, peak = _large_run(num)
    return {"cases_large": 2 * 5 * num, "peak_rss_mb_large": peak, "large_wall_s": wall}


def bench_1e6() -> dict:
    """The same grid at 10^6 cases (100,000 speeds): the summary is written in row groups
    and the results looked up by ``case_id``, so memory stays bounded."""
    wall, peak = _large_run(100_000)
    return {"cases_1e6": 1_000_000, "peak_rss_mb_1e6": peak, "wall_s_1e6": wall}


def bench_loads(repeats: int, n_ref: int = 3) -> dict:
    """Several loads: the launch-sequence interval sweep (3 driven loads per case) through
    ``solve``, against the per-case ``solve_ivp`` reference of ``shipmodel.loads``
    at the same target (rtol 1e-8) for speed and at rtol 1e-12 for the error of the series;
    and the paper's speed sweep with the several-loads calibration (``general=True``), one
    core."""
    ship = paper_ship()
    intervals = np.linspace(0.1, 3.0, 240)
    cases = [
        [
            DeckLoad("mass", 10.0, 2.0, a=20.0, t_start=0.5 + k * iv, h=1.0, driven=True)
            for k in range(3)
        ]
        for iv in intervals
    ]
    lc = LoadCases.from_cases(ship, cases)
    tau = np.linspace(0.0, 2.0, 81)
    t_batch = _median_time(lambda: solve(lc, tau=tau), max(1, repeats // 2))
    # the paper's speed sweep (2,000 cases, mass and force) with the several-loads
    # calibration: its rounds mix 16 to 725 steps, which the launch sweep's do not
    v0 = np.linspace(0.02, 4.0, 1000) * np.sqrt(ship.L * ship.g0)
    sweep = [[DeckLoad(model, 0.06 * ship.a, 0.0, v0=v)] for model in ("mass", "force") for v in v0]
    lg = LoadCases.from_cases(ship, sweep)
    t_general = _median_time(lambda: solve(lg, general=True), max(1, repeats // 2))
    res = solve(lc, tau=tau)
    picks = np.unique(np.linspace(0, len(cases) - 1, n_ref).round().astype(int))
    err, t_ref = 0.0, 0.0
    for i in picks:
        times = tau * res.metrics["t1"][i]
        start = time.perf_counter()
        solve_reference_loads(ship, cases[i], rtol=1e-8, times=times)
        t_ref += time.perf_counter() - start
        ref = solve_reference_loads(ship, cases[i], rtol=1e-12, times=times)
        err = max(err, float(np.max(np.abs(res.series["z"][i] - ref.z)) / abs(ref.z_st)))
    return {
        "loads_workload": "launch sequence, 3 driven masses, 240 intervals 0.1..3 s, 81 samples",
        "loads_cases": len(cases),
        "loads_batch_us_per_case": t_batch / len(cases) * 1e6,
        "loads_general_us_per_case": t_general / len(sweep) * 1e6,
        "loads_reference_us_per_case": t_ref / picks.size * 1e6,
        "loads_speedup_vs_reference": (t_ref / picks.size) / (t_batch / len(cases)),
        "loads_max_rel_err_series": err,
    }


def bench_loads_runner(n_interval: int, n_side: int, repeats: int) -> dict:
    """Several loads through the whole run stage (``run_study``, 2 workers, no cache): the
    launch-sequence interval sweep (3 driven masses) of ``n_interval`` intervals, the same
    with ten times the intervals (``_sequence_large``) and with ``n_side^2`` intervals
    (``_sequence_1e4``), and a carrier launch sweep over the catapult acceleration ``a`` and
    the aircraft mass ``m`` (``n_side^2`` cases, masses). ``loads_runner_cases_per_s`` is the
    slower of the two sweeps of ``n_side^2`` cases (10^4 by default, the scale of issue #12):
    throughput; the small sweep's rate is bounded by the run's fixed costs (expansion, the
    chunks' round trips, the fsynced Parquet files), which it shows. Besides the wall time,
    the run's own CPU time [s] (the parent process: expansion, chunking, collecting, Parquet;
    the workers' not included), a figure that a loaded machine disturbs less than the wall
    time; and the time [s] to compose and check the study's config (``compose_study``, before
    the run stage: every case's loads are built and checked there)."""
    from pipeline.config import compose_study
    from pipeline.run import run_study

    common = ["runner.n_jobs=2", "runner.cache=false", "runner.progress=false"]
    workloads = {
        "sequence": [
            "load=launch_sequence",
            f"sweep.interval={{start:0.1,stop:3.0,num:{n_interval}}}",
        ],
        "sequence_large": [
            "load=launch_sequence",
            f"sweep.interval={{start:0.1,stop:3.0,num:{10 * n_interval}}}",
        ],
        "sequence_1e4": [
            "load=launch_sequence",
            f"sweep.interval={{start:0.1,stop:3.0,num:{n_side * n_side}}}",
        ],
        "carrier": [
            "load=carrier_launch",
            "load.model=mass",
            f"sweep.a={{start:5.0,stop:40.0,num:{n_side}}}",
            f"sweep.m={{start:2.0,stop:40.0,num:{n_side}}}",
        ],
    }
    out: dict = {}
    rates = []
    for name, args in workloads.items():
        cpu: list[float] = []

        def run(spec, cpu: list[float] = cpu) -> None:
            t = time.process_time()
            run_study(spec)
            cpu.append(time.process_time() - t)

        with tempfile.TemporaryDirectory() as tmp:
            t_compose = time.perf_counter()
            spec = compose_study([f"results_dir={tmp}", f"name=bench_{name}", *args, *common])
            out[f"loads_runner_compose_s_{name}"] = time.perf_counter() - t_compose
            t = _median_time(lambda spec=spec: run(spec), repeats=repeats)
        out[f"loads_runner_cases_{name}"] = spec.n_cases
        out[f"loads_runner_wall_s_{name}"] = t
        out[f"loads_runner_cases_per_s_{name}"] = spec.n_cases / t
        out[f"loads_runner_parent_cpu_s_{name}"] = statistics.median(cpu[1:])  # not the warm-up
        if name in ("sequence_1e4", "carrier"):
            rates.append(spec.n_cases / t)
    out["loads_runner_cases_per_s"] = min(rates)  # the slower of the two 10^4-case sweeps
    return out


def bench_bem() -> dict:
    """The panel code on the Table 1 hull at the default mesh: the 30 frequencies of its grid
    and ``inf`` on two workers, from an empty store, then again from the store (the cached
    rerun); skipped (no fields) without the optional extra ``bem``."""
    hull = Hull.table1()
    mesh = panel_mesh(hull)
    omega = np.append(np.geomspace(0.8, mesh.max_frequency(hull.g0), 30), math.inf)
    with tempfile.TemporaryDirectory() as tmp:
        store = DiskStore(Path(tmp) / "bem")
        try:
            t = time.perf_counter()
            hydrodynamics(hull, omega, method="bem", mesh=mesh, n_jobs=2, store=store)
        except BemUnavailable as err:
            print(f"bem: skipped ({err})")
            return {}
        wall = time.perf_counter() - t
        t = time.perf_counter()
        hydrodynamics(hull, omega, method="bem", store=store)
        cached = time.perf_counter() - t
    return {"bem_table1_31_frequencies_s": wall, "bem_table1_cached_s": cached,
            "bem_table1_panels": mesh.panels, "bem_table1_lid_panels": mesh.lid_panels}  # fmt: skip


def bench_study() -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        common = [f"results_dir={tmp}", "study=paper", "runner.progress=false"]
        t = time.perf_counter()
        _run_measured([sys.executable, "-m", "pipeline.run", *common])
        _run_measured([sys.executable, "-m", "pipeline.report", *common])
        wall = time.perf_counter() - t
    return {"study_wall_s": wall}


TARGETS = {
    "speedup_vs_solve_ivp": (">=", 300),
    "max_rel_err_batch": ("<=", 1e-6),
    "runner_cases_per_s": (">=", 10_000),
    "peak_rss_mb_large": ("<=", 1024),
    "peak_rss_mb_1e6": ("<=", 1024),
    "cases_large": (">=", 100_000),
    "study_wall_s": ("<=", 60),
    "loads_max_rel_err_series": ("<=", 1e-6),
    "loads_batch_us_per_case": ("<=", 500),
    "loads_runner_cases_per_s": (">=", 3000),
    "bem_table1_31_frequencies_s": ("<=", 60),
    "bem_table1_cached_s": ("<=", 1),
}
#: The parts of the benchmark, in order (``--only`` picks some).
PARTS = ("solver", "series", "runner", "large", "1e6", "study", "loads", "loads_runner", "bem")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--speeds", type=int, default=2000, help="speeds of the sweep (>= 2000)")
    ap.add_argument("--subsample", type=int, default=50, help="speeds timed with solve_ivp")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument(
        "--large", type=int, default=10_000, help="speeds of the large grid (x10 cases)"
    )
    ap.add_argument(
        "--loads-side", type=int, default=100, help="a and m values of the carrier sweep"
    )
    ap.add_argument(
        "--only",
        nargs="+",
        choices=PARTS,
        default=list(PARTS),
        help="run only these parts (a partial bench.json)",
    )
    ap.add_argument("--out", type=Path, default=PROJECT_ROOT / "results" / "bench" / "bench.json")
    args = ap.parse_args()
    out: dict = {
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}",
        "shipstudy": shipmodel.__version__,
    }
    parts = {
        "solver": lambda: bench_solver(args.speeds, args.subsample, args.repeats),
        "series": lambda: bench_series(args.speeds, args.repeats),
        "runner": lambda: bench_runner(max(3, args.repeats // 2)),
        "large": lambda: bench_large(args.large),
        "1e6": bench_1e6,
        "study": bench_study,
        "loads": lambda: bench_loads(args.repeats),
        "loads_runner": lambda: bench_loads_runner(240, args.loads_side, max(1, args.repeats // 2)),
        "bem": bench_bem,
    }
    for name in PARTS:
        if name in args.only:
            out.update(parts[name]())
    print(f"\n{'field':28s} {'measured':>14s}  target")
    for k, v in out.items():
        if isinstance(v, float):
            t = TARGETS.get(k)
            mark = ""
            if t:
                ok = v >= t[1] if t[0] == ">=" else v <= t[1]
                mark = f"{t[0]} {t[1]:g}  {'ok' if ok else 'MISSED'}"
            print(f"{k:28s} {v:14.4g}  {mark}")
        elif k in TARGETS:
            print(f"{k:28s} {v:14}  {TARGETS[k][0]} {TARGETS[k][1]}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(out, indent=2) + "\n")
    tmp.replace(args.out)
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    main()
