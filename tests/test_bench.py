"""``make bench`` as a user runs it (small sizes: the full bench takes minutes and its figures
are measurements, not assertions): it exits 0, prints the field table with the targets, and
writes ``bench.json`` atomically with the fields that readers of it depend on."""

from __future__ import annotations

import json
import math
import subprocess

import pytest

from pipeline.config import PROJECT_ROOT

#: The bench.json fields named by issue #12 and the README (a contract), in the parts run below.
FIELDS = (
    "speedup_vs_solve_ivp",
    "batch_us_per_case",
    "batch_series_us_per_case",
    "runner_cases_per_s",
    "loads_batch_us_per_case",
    "loads_speedup_vs_reference",
    "loads_max_rel_err_series",
    "loads_runner_cases_per_s",
    "loads_runner_cases_per_s_sequence",
    "loads_runner_cases_per_s_sequence_large",
    "loads_runner_cases_per_s_sequence_1e4",
    "loads_runner_cases_per_s_carrier",
    "loads_runner_compose_s_sequence_1e4",
    "loads_general_us_per_case",
    "cummins_fit_s",
    "cummins_us_per_case",
    "cummins_over_batch",
    "cummins_runner_cases_per_s",
    "sprung_runner_cases_per_s",
    "sprung_runner_wall_s",
    "cache_lookup_s_per_1e5",
    "cache_study_cached_s",
    "cache_study_cached_full_s",
    "cache_study_full_ratio",
    "peak_rss_mb_large",
    "parent_cpu_share_large",
)


@pytest.mark.slow
def test_make_bench_writes_its_fields(tmp_path):
    out = tmp_path / "bench" / "bench.json"
    args = (
        "--only solver series runner large loads loads_runner sprung_runner cummins cache "
        "--speeds 200 --subsample 3 --repeats 1 --loads-side 6 --large 50 --landings 100 "
        "--cache-other 4000 "
        f"--cache-lookup 1000 --cache-study 'sweep=speed sweep.v0_norm.num=30' --out {out}"
    )
    run = subprocess.run(
        ["make", "bench", f"ARGS={args}"],
        cwd=PROJECT_ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    bench = json.loads(out.read_text())
    for k in FIELDS:
        assert isinstance(bench[k], float) and math.isfinite(bench[k]) and bench[k] > 0, k
    # the headline rate is the slower of the two n_side^2-case sweeps
    slower = min(
        bench["loads_runner_cases_per_s_sequence_1e4"], bench["loads_runner_cases_per_s_carrier"]
    )
    assert bench["loads_runner_cases_per_s"] == slower
    assert bench["loads_runner_cases_carrier"] == bench["loads_runner_cases_sequence_1e4"] == 36
    # the table names every target with its verdict
    for k in ("speedup_vs_solve_ivp", "loads_batch_us_per_case", "loads_runner_cases_per_s"):
        line = next(x for x in run.stdout.splitlines() if x.startswith(k + " "))
        assert ("ok" in line) != ("MISSED" in line), line
    assert not list(out.parent.glob("*.tmp"))  # written through a temporary name
    assert bench["cache_study_cases"] == 60 and bench["cache_lookup_cases"] == 1000
    assert bench["sprung_runner_cases"] == 100  # 10 masses x 5 gears x 2 sink rates
    # each part says when it starts and ends
    for part in ("solver", "series", "runner", "large", "loads", "loads_runner", "sprung_runner",
                 "cache"):
        assert f"[bench] {part}: started" in run.stderr
        assert f"[bench] {part}: done in " in run.stderr


def test_a_partial_bench_merges_its_fields_into_bench_json(tmp_path):
    """``make bench ARGS='--only ...'`` replaces the fields of the parts it runs and keeps the
    others (issue #26: a partial run replaced the 52 fields with its 30)."""
    out = tmp_path / "bench.json"
    earlier = {
        "machine": "an earlier machine",
        "speedup_vs_solve_ivp": 460.0,
        "batch_series_us_per_case": -1.0,
        "measured": {"solver": "2025-01-01T00:00:00", "series": "2025-01-01T00:00:00"},
    }
    out.write_text(json.dumps(earlier))
    run = subprocess.run(
        ["make", "bench", f"ARGS=--only series --speeds 20 --repeats 1 --out {out}"],
        cwd=PROJECT_ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    bench = json.loads(out.read_text())
    assert bench["speedup_vs_solve_ivp"] == 460.0  # another part's: kept
    assert bench["batch_series_us_per_case"] > 0  # this part's: replaced
    assert bench["machine"] != "an earlier machine"
    assert bench["measured"]["solver"] == "2025-01-01T00:00:00"
    assert bench["measured"]["series"] != "2025-01-01T00:00:00"
    line = next(x for x in run.stdout.splitlines() if x.startswith("speedup_vs_solve_ivp "))
    assert line.endswith("(an earlier run)")
    assert "[bench] series: started" in run.stderr and "[bench] series: done in " in run.stderr
