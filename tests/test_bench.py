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
)


@pytest.mark.slow
def test_make_bench_writes_its_fields(tmp_path):
    out = tmp_path / "bench" / "bench.json"
    args = (
        "--only solver series runner loads loads_runner --speeds 200 --subsample 3 "
        f"--repeats 1 --loads-side 6 --out {out}"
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
