"""``make bench``: the batch solver against a per-case solve_ivp loop, the runner's throughput,
memory on a large grid, and the whole paper study's wall time.

Prints a table and writes ``results/bench/bench.json``; see the README's "Performance" section
for what each field means. ``--only`` runs some parts: their fields replace those of an
earlier ``bench.json``, whose other fields stay (``measured`` gives the time each part was
last measured). Each part says on stderr when it starts and ends. ``--quick`` runs every part on
the smallest workloads that still write all its fields (for the test suite, which checks the
fields and not their values: its figures are not measurements).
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
import pyarrow as pa  # noqa: E402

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


def bench_runner(repeats: int, n_speeds: int = 2000) -> dict:
    """The whole run stage (``run_study``, two workers, no cache) on the speed sweep of
    ``n_speeds`` speeds (the default: ``sweep=speed`` as it is), mass and force at m/M = 0.06;
    the median over ``repeats``."""
    from pipeline.config import compose_study
    from pipeline.run import run_study

    with tempfile.TemporaryDirectory() as tmp:
        spec = compose_study(
            [
                f"results_dir={tmp}",
                "name=bench",
                "sweep=speed",
                f"sweep.v0_norm.num={n_speeds}",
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


def _run_measured(
    args: list[str], parent_cpu: list[float] | None = None
) -> tuple[float, float, subprocess.CompletedProcess]:
    """Wall time and peak resident memory (the process and all its workers, summed); the
    child's stderr (its log and progress lines) is passed on as it comes, indented. The
    process's own CPU time (user + system, not its workers'; sampled every 0.05 s, so the
    last 0.05 s may be missed) is appended to ``parent_cpu`` if given."""
    import psutil

    peak, cpu = [0.0], [0.0]
    t = time.perf_counter()
    proc = subprocess.Popen(
        args, cwd=PROJECT_ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    stop = threading.Event()
    err_lines: list[str] = []

    def poll():
        me = psutil.Process(proc.pid)
        while not stop.is_set():
            peak[0] = max(peak[0], _tree_rss_mb(proc.pid))
            try:
                t = me.cpu_times()
                cpu[0] = t.user + t.system
            except psutil.Error:  # it has ended
                pass
            stop.wait(0.05)

    def relay():
        for line in proc.stderr:
            err_lines.append(line)
            print(f"    {line.rstrip()}", file=sys.stderr, flush=True)

    th = threading.Thread(target=poll, daemon=True)
    th.start()
    tr = threading.Thread(target=relay, daemon=True)
    tr.start()
    out = proc.stdout.read()
    proc.wait()
    tr.join()
    wall = time.perf_counter() - t
    stop.set()
    th.join()
    err = "".join(err_lines)
    if parent_cpu is not None:
        parent_cpu.append(cpu[0])
    done = subprocess.CompletedProcess(args, proc.returncode, out, err)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(args)} failed:\n{err}")
    return wall, peak[0], done


def _large_run(num: int) -> tuple[float, float, float]:
    """``python -m pipeline.run`` on ``num`` speeds x 5 mass ratios x 2 models, no cache:
    wall time [s], peak resident memory of the run and its workers [MB], and the share of
    the wall time the run's own process spent on a CPU [-] (its workers' not counted)."""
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
            "runner.n_jobs=2",
        ]
        cpu: list[float] = []
        wall, peak, _ = _run_measured(args, cpu)
    return wall, peak, cpu[0] / wall


def bench_large(num: int) -> dict:
    wall, peak, share = _large_run(num)
    return {
        "cases_large": 2 * 5 * num,
        "peak_rss_mb_large": peak,
        "large_wall_s": wall,
        "parent_cpu_share_large": share,
    }


def bench_1e6() -> dict:
    """The same grid at 10^6 cases (100,000 speeds): the summary is written in row groups
    and the results looked up by ``case_id``, so memory stays bounded."""
    wall, peak, share = _large_run(100_000)
    return {
        "cases_1e6": 1_000_000,
        "peak_rss_mb_1e6": peak,
        "wall_s_1e6": wall,
        "parent_cpu_share_1e6": share,
    }


def bench_loads(repeats: int, n_ref: int = 3, n_interval: int = 240, n_speeds: int = 1000) -> dict:
    """Several loads: the launch-sequence interval sweep (3 driven loads per case) through
    ``solve``, against the per-case ``solve_ivp`` reference of ``shipmodel.loads``
    at the same target (rtol 1e-8) for speed and at rtol 1e-12 for the error of the series
    (``n_ref`` of the ``n_interval`` cases); and the paper's speed sweep (``n_speeds`` speeds,
    mass and force) with the several-loads calibration (``general=True``), one core."""
    ship = paper_ship()
    intervals = np.linspace(0.1, 3.0, n_interval)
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
    v0 = np.linspace(0.02, 4.0, n_speeds) * np.sqrt(ship.L * ship.g0)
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
        "loads_workload": f"launch sequence, 3 driven masses, {n_interval} intervals 0.1..3 s, "
        "81 samples",
        "loads_cases": len(cases),
        "loads_batch_us_per_case": t_batch / len(cases) * 1e6,
        "loads_general_us_per_case": t_general / len(sweep) * 1e6,
        "loads_reference_us_per_case": t_ref / picks.size * 1e6,
        "loads_speedup_vs_reference": (t_ref / picks.size) / (t_batch / len(cases)),
        "loads_max_rel_err_series": err,
    }


def bench_sprung(repeats: int, quick: bool = False) -> dict:
    """Sprung loads (#24): the carrier landing (touch-down on a gear, arrested, driven) over
    12 sink rates x 5 gear stiffnesses x 4 masses (240 cases, 81 samples) through ``solve``,
    timed alternately with the launch-sequence sweep of :func:`bench_loads` (its
    ``loads_batch_us_per_case``) in the same process, one core: the target is a ratio.
    ``quick``: 2 sink rates x 1 stiffness x 1 mass against 2 launches."""
    ship = paper_ship()
    landings = [
        [DeckLoad("mass", m, 0.5, v0=25.0, a=-30.0, h=1.0, driven=True,
                  gear=dict(k=k, c=360.0), touchdown=dict(t=0.0, sink_rate=vs))]
        for m in ((10.0,) if quick else (5.0, 10.0, 15.0, 20.0))
        for k in ((2.0e4,) if quick else (5.0e3, 1.0e4, 2.0e4, 4.0e4, 8.0e4))
        for vs in np.linspace(0.0, 4.95, 2 if quick else 12)
    ]  # fmt: skip
    launches = [
        [DeckLoad("mass", 10.0, 2.0, a=20.0, t_start=0.5 + k * iv, h=1.0, driven=True)
         for k in range(3)]
        for iv in np.linspace(0.1, 3.0, 2 if quick else 240)
    ]  # fmt: skip
    tau = np.linspace(0.0, 2.0, 81)
    ls, ll = LoadCases.from_cases(ship, landings), LoadCases.from_cases(ship, launches)
    t_s, t_l = [], []
    for _ in range(max(1, repeats // 2)):  # alternately: the same load on the machine
        t_s.append(_median_time(lambda: solve(ls, tau=tau), 1))
        t_l.append(_median_time(lambda: solve(ll, tau=tau), 1))
    res = solve(ls, tau=tau)
    us_s = float(np.median(t_s)) / len(landings) * 1e6
    us_l = float(np.median(t_l)) / len(launches) * 1e6
    return {
        "sprung_workload": "carrier landing on a gear, "
        + ("2 sink rates x 1 k x 1 mass" if quick else "12 sink rates x 5 k x 4 masses")
        + ", 81 samples",
        "sprung_cases": len(landings),
        "sprung_us_per_case": us_s,
        "sprung_loads_batch_us_per_case": us_l,
        "sprung_over_loads_batch": us_s / us_l,
        "sprung_bounces_max": float(np.nanmax(res.load_metrics["bounces"])),
    }


def bench_sprung_runner(n_landings: int, n_masses: int = 10) -> dict:
    """The landing sweep through the whole run stage (``run_study``, 2 workers, no cache):
    ``load=carrier_landing sweep=landing`` with ``n_masses`` aircraft masses (5 to 20 slug; 10)
    x the sweep's 5 gear stiffnesses x ``n_landings / (5 n_masses)`` sink rates (0 to 4.95
    ft/s, at least 2): issue #24's 10^4-case throughput target by default. One run, no warm-up
    (it would double the part's minutes; the pool's start is a user's cost too)."""
    from pipeline.config import compose_study
    from pipeline.run import run_study

    n_sink = max(2, round(n_landings / (5 * n_masses)))  # one point needs start == stop
    masses = ",".join(f"{m:.6g}" for m in np.linspace(5.0, 20.0, n_masses))
    with tempfile.TemporaryDirectory() as tmp:
        spec = compose_study([f"results_dir={tmp}", "name=bench_sprung_runner",
                              "load=carrier_landing", "sweep=landing", f"sweep.m=[{masses}]",
                              f"sweep.touchdown.sink_rate.num={n_sink}", "runner.n_jobs=2",
                              "runner.cache=false", "runner.progress=false"])  # fmt: skip
        t = time.perf_counter()
        run_study(spec)
        t = time.perf_counter() - t
    return {
        "sprung_runner_cases": spec.n_cases,
        "sprung_runner_wall_s": t,
        "sprung_runner_cases_per_s": spec.n_cases / t,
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


def bench_cummins(n_speeds: int, repeats: int) -> dict:
    """The Cummins equation (issue #22) on the Table 1 hull by strip theory: the fit of its
    strip table (the minimum of ``repeats`` fits), the paper's speed sweep of the moving mass
    (``n_speeds`` speeds, 10 slug) with the fitted model and with the constant coefficients
    on the same hull, timed alternately in this process on one core (medians), and the run
    stage's throughput on that sweep with ``ship.radiation=cummins`` (two workers)."""
    from shipmodel.radiation import default_frequencies, radiation_data, radiation_model
    from shipmodel.radiation_block import with_radiation
    from shipmodel.strip import strip_coefficients

    hull = Hull.table1()
    data = radiation_data(hydrodynamics(hull, default_frequencies(hull)))
    fits = []
    for _ in range(max(1, repeats)):
        t = time.perf_counter()
        model = radiation_model(data)
        fits.append(time.perf_counter() - t)
    ship = strip_coefficients(hull).ship
    v0 = np.linspace(0.02, 4.0, n_speeds) * np.sqrt(ship.L * ship.g0)
    constant = LoadCases.from_cases(ship, [[DeckLoad("mass", 10.0, 0.0, v0=v)] for v in v0])
    cummins = with_radiation(constant, model)
    solve(constant), solve(cummins)
    t_const, t_cum = [], []
    for _ in range(repeats):
        t = time.perf_counter()
        solve(constant)
        t_const.append((time.perf_counter() - t) / n_speeds)
        t = time.perf_counter()
        solve(cummins)
        t_cum.append((time.perf_counter() - t) / n_speeds)
    from pipeline.config import compose_study
    from pipeline.run import run_study

    with tempfile.TemporaryDirectory() as tmp:
        spec = compose_study([f"results_dir={tmp}", "name=bench_cummins", "ship=table1_hull",
                              "ship.radiation=cummins", "sweep=speed", "load.model=mass",
                              f"sweep.v0_norm.num={n_speeds}", "runner.n_jobs=2",
                              "runner.cache=false", "runner.progress=false"])  # fmt: skip
        t_run = _median_time(lambda: run_study(spec), repeats=1)
    return {
        "cummins_fit_s": min(fits),
        "cummins_order": model.order,
        "cummins_us_per_case": statistics.median(t_cum) * 1e6,
        "cummins_constant_us_per_case": statistics.median(t_const) * 1e6,
        "cummins_over_constant": statistics.median(
            c / k for c, k in zip(t_cum, t_const, strict=True)
        ),
        "cummins_runner_cases_per_s": spec.n_cases / t_run,
    }


def bench_study() -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        common = [f"results_dir={tmp}", "study=paper", "runner.progress=false"]
        t = time.perf_counter()
        _run_measured([sys.executable, "-m", "pipeline.run", *common])
        _run_measured([sys.executable, "-m", "pipeline.report", *common])
        wall = time.perf_counter() - t
    return {"study_wall_s": wall}


def _fill_cache(cache, ids: list[str], rng: np.random.Generator, rows: int = 2048) -> None:
    """Store metrics rows of ``ids`` (random numbers: the lookup does not look at them) in
    chunks of ``rows``, as a run's chunks arrive."""
    from pipeline.windows import METRICS_SCHEMA

    for lo in range(0, len(ids), rows):
        part = ids[lo : lo + rows]
        cols = []
        for f in METRICS_SCHEMA:
            if f.name == "case_id":
                cols.append(pa.array(part, f.type))
            elif f.name in ("status", "message"):
                cols.append(pa.array(["ok" if f.name == "status" else ""] * len(part), f.type))
            elif pa.types.is_boolean(f.type):
                cols.append(pa.array(rng.random(len(part)) < 0.1))
            elif pa.types.is_integer(f.type):
                cols.append(pa.array(rng.integers(10, 800, len(part)), f.type))
            else:
                cols.append(pa.array(rng.standard_normal(len(part)), f.type))
        cache.store_table(pa.Table.from_arrays(cols, schema=METRICS_SCHEMA))


def bench_cache(n_other: int, n_lookup: int, repeats: int, study: list[str]) -> dict:
    """The cache at scale (issue #26): a study's run stage (``study``, its overrides:
    ``study=paper`` by default; ``run_study``, in this process) fully cached, with only its own
    cases in the cache and then with ``n_other`` unrelated cases besides (the same namespace:
    the same solver settings); and a lookup of ``n_lookup`` cached cases among them all (a
    fresh ``ResultCache.lookup``: the index query and every row read), scaled to 10^5 cases.
    Medians over ``repeats``."""
    from pipeline.cache import ResultCache
    from pipeline.config import compose_study
    from pipeline.run import run_study

    rng = np.random.default_rng(26)

    def hexids(k: int) -> list[str]:
        return [f"{x:016x}" for x in rng.integers(0, 2**63, k, dtype=np.int64)]

    with tempfile.TemporaryDirectory() as tmp:
        spec = compose_study([f"results_dir={tmp}", *study, "runner.progress=false"])
        run_study(spec)  # solves it: the cache holds the study's cases
        cached = _median_time(lambda: run_study(spec), repeats)
        cache = ResultCache(Path(tmp) / ".cache", "summary", spec.solver)
        wanted = hexids(n_lookup)
        print(f"  filling the cache with {n_other + n_lookup:,} cases ...", file=sys.stderr)
        _fill_cache(cache, hexids(n_other), rng)
        _fill_cache(cache, wanted, rng)
        cache.close()
        full = _median_time(lambda: run_study(spec), repeats)
        lookups = []
        for _ in range(repeats):
            fresh = ResultCache(Path(tmp) / ".cache", "summary", spec.solver)
            t = time.perf_counter()
            (table,) = fresh.lookup(wanted)
            lookups.append(time.perf_counter() - t)
            fresh.close()
            assert table.num_rows == n_lookup
    return {
        "cache_cases_other": n_other,
        "cache_lookup_cases": n_lookup,
        "cache_lookup_s_per_1e5": statistics.median(lookups) * 1e5 / n_lookup,
        "cache_study_cached_s": cached,
        "cache_study_cached_full_s": full,
        "cache_study_full_ratio": full / cached,
        "cache_study_cases": spec.n_cases,
    }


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
    "sprung_over_loads_batch": ("<=", 2.0),
    "sprung_runner_cases_per_s": (">=", 2000),
    "bem_table1_31_frequencies_s": ("<=", 60),
    "bem_table1_cached_s": ("<=", 1),
    "cummins_fit_s": ("<=", 1),
    "cummins_over_batch": ("<=", 4),
    "cache_lookup_s_per_1e5": ("<=", 1.0),
    "parent_cpu_share_1e6": ("<=", 0.2),
    "cache_study_full_ratio": ("<=", 1.5),
}
#: The parts of the benchmark, in order (``--only`` picks some).
PARTS = (
    "solver", "series", "runner", "large", "1e6", "study", "loads", "loads_runner", "sprung",
    "sprung_runner", "bem", "cummins", "cache",
)  # fmt: skip


#: The sizes of the workloads: (default, with ``--quick``). A size given on the command line
#: is used as given, with or without ``--quick``. ``--quick``'s runs have at most 32 cases
#: (``pipeline.runner.PARENT_CASES``): they are solved in the run's process, no worker is
#: started (the few CPU-s of their imports would be most of a quick bench); ``sprung_runner``'s
#: 20 landings too (2 masses x 5 gears x 2 sink rates: QUICK_FIXED's ``landing_masses``).
SIZES = {
    "speeds": (2000, 20),
    "subsample": (50, 2),
    "repeats": (5, 1),
    "large": (10_000, 3),
    "loads_side": (100, 5),
    "cache_other": (1_000_000, 2000),
    "cache_lookup": (100_000, 100),
    "cache_study": ("study=paper", "sweep=speed sweep.v0_norm.num=10"),
    "landings": (10_000, 20),  # the sprung_runner part's landings (at least 2 sink rates)
}
#: The fixed workloads of some parts: (default, with ``--quick``).
QUICK_FIXED = {
    "runner_speeds": (2000, 10),  # the runner's speed sweep (sweep=speed as it is)
    "runner_repeats": (3, 1),  # at least, with --repeats
    "loads_interval": (240, 6),  # the launch-sequence sweep of the loads part
    "loads_speeds": (1000, 20),  # its paper speed sweep (general=True)
    "loads_ref": (3, 1),  # its cases against the reference
    "loads_runner_interval": (240, 3),  # the loads runner's sequence (x10 for _large)
    "landing_masses": (10, 2),  # the sprung_runner part's aircraft masses
}


def _sizes(args: argparse.Namespace) -> dict:
    """The fixed workloads' sizes (the full ones, or those of ``--quick``), and the sizes
    not given on the command line set in ``args``."""
    pick = 1 if args.quick else 0
    for k, values in SIZES.items():
        if getattr(args, k) is None:
            setattr(args, k, values[pick])
    return {k: v[pick] for k, v in QUICK_FIXED.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--speeds", type=int, help="speeds of the sweep (>= 2000; default 2000)")
    ap.add_argument("--subsample", type=int, help="speeds timed with solve_ivp (default 50)")
    ap.add_argument("--repeats", type=int, help="repeats of each timing (default 5)")
    ap.add_argument("--large", type=int, help="speeds of the large grid (x10 cases; 10,000)")
    ap.add_argument("--loads-side", type=int, help="a and m values of the carrier sweep (100)")
    ap.add_argument(
        "--quick",
        action="store_true",
        help="the smallest workloads that still write every field of the parts run, e.g. "
        "--speeds 20 (the test suite's: its figures are not measurements)",
    )
    ap.add_argument(
        "--only",
        nargs="+",
        choices=PARTS,
        default=list(PARTS),
        help="run only these parts (their fields replace those in bench.json, the rest stay)",
    )
    ap.add_argument("--cache-other", type=int, help="unrelated cases in the cache part (10^6)")
    ap.add_argument("--cache-lookup", type=int, help="cases of its lookup (10^5)")
    ap.add_argument("--landings", type=int, help="cases of the landing sweep (10^4)")
    ap.add_argument(
        "--cache-study", help="its study (overrides, space-separated; default study=paper)"
    )
    ap.add_argument("--out", type=Path, default=PROJECT_ROOT / "results" / "bench" / "bench.json")
    args = ap.parse_args()
    fixed = _sizes(args)
    out: dict = {
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}",
        "shipstudy": shipmodel.__version__,
    }
    parts = {
        "solver": lambda: bench_solver(args.speeds, args.subsample, args.repeats),
        "series": lambda: bench_series(args.speeds, args.repeats),
        "runner": lambda: bench_runner(
            max(fixed["runner_repeats"], args.repeats // 2), fixed["runner_speeds"]
        ),
        "large": lambda: bench_large(args.large),
        "1e6": bench_1e6,
        "study": bench_study,
        "loads": lambda: bench_loads(
            args.repeats, fixed["loads_ref"], fixed["loads_interval"], fixed["loads_speeds"]
        ),
        "loads_runner": lambda: bench_loads_runner(
            fixed["loads_runner_interval"], args.loads_side, max(1, args.repeats // 2)
        ),
        "sprung": lambda: bench_sprung(args.repeats, args.quick),
        "sprung_runner": lambda: bench_sprung_runner(args.landings, fixed["landing_masses"]),
        "bem": bench_bem,
        "cummins": lambda: bench_cummins(args.speeds, args.repeats),
        "cache": lambda: bench_cache(
            args.cache_other, args.cache_lookup, max(1, args.repeats // 2), args.cache_study.split()
        ),
    }
    measured: dict[str, str] = {}
    for name in PARTS:
        if name in args.only:
            print(f"[bench] {name}: started", file=sys.stderr, flush=True)
            t = time.perf_counter()
            out.update(parts[name]())
            wall = time.perf_counter() - t
            print(f"[bench] {name}: done in {wall:.1f} s", file=sys.stderr, flush=True)
            measured[name] = time.strftime("%Y-%m-%dT%H:%M:%S")
    if "cummins_us_per_case" in out and "batch_us_per_case" in out:  # the same run's
        out["cummins_over_batch"] = out["cummins_us_per_case"] / out["batch_us_per_case"]
    now = set(out)
    previous = _previous(args.out)
    out = {**previous, **out, "measured": {**previous.get("measured", {}), **measured}}
    print(f"\n{'field':28s} {'measured':>14s}  target")
    for k, v in out.items():
        earlier = "" if k in now else "  (an earlier run)"
        if isinstance(v, float):
            t = TARGETS.get(k)
            mark = ""
            if t:
                ok = v >= t[1] if t[0] == ">=" else v <= t[1]
                mark = f"{t[0]} {t[1]:g}  {'ok' if ok else 'MISSED'}"
            print(f"{k:28s} {v:14.4g}  {mark}{earlier}")
        elif k in TARGETS:
            print(f"{k:28s} {v:14}  {TARGETS[k][0]} {TARGETS[k][1]}{earlier}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(out, indent=2) + "\n")
    tmp.replace(args.out)
    print(f"\nwrote {args.out}")


def _previous(path: Path) -> dict:
    """The fields of an earlier ``bench.json`` at ``path`` (those of the parts not run now
    stay), or none when there is none or it cannot be read (said in one line)."""
    if not path.exists():
        return {}
    try:
        previous = json.loads(path.read_text())
        if not isinstance(previous, dict):
            raise ValueError("not a JSON object")
    except (OSError, ValueError) as err:
        print(f"[bench] {path} unreadable ({err}): written anew", file=sys.stderr)
        return {}
    return previous


if __name__ == "__main__":
    main()
