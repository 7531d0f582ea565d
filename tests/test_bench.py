"""``make bench`` as a user runs it, once, on its smallest workloads (``--quick``: the full bench
takes minutes and its figures are measurements, not assertions): it exits 0, prints the field
table with the targets, writes ``bench.json`` atomically with the fields that readers of it
depend on, and merges them into an earlier ``bench.json`` (the fields of the parts not run
stay)."""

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
    "sprung_us_per_case",
    "sprung_loads_batch_us_per_case",
    "sprung_over_loads_batch",
)


#: The parts run by the test: all but ``1e6`` and ``study`` (full-size runs by definition: 10^6
#: cases, the paper study) and ``bem`` (the panel code on its default mesh, tens of CPU-s even
#: at one frequency; its solves are tested in tests/shipmodel/test_bem_*.py).
PARTS = ("solver", "series", "runner", "large", "loads", "loads_runner", "sprung",
         "sprung_runner", "cummins", "cache")  # fmt: skip


@pytest.mark.slow
def test_make_bench_writes_its_fields_and_merges_them_into_bench_json(tmp_path):
    """One ``make bench ARGS='--quick --only ...'`` over an earlier ``bench.json``: its parts'
    fields are written (a given size, ``--cache-lookup``, overrides ``--quick``'s), those of
    a part not run (``study``) are kept and marked "(an earlier run)" in the table (issue
    #26: a partial run replaced the 52 fields with its 30)."""
    out = tmp_path / "bench" / "bench.json"
    out.parent.mkdir()
    earlier = {
        "machine": "an earlier machine",
        "study_wall_s": 42.0,  # a part not run now: kept
        "batch_series_us_per_case": -1.0,  # a part run now: replaced
        "measured": {"study": "2025-01-01T00:00:00", "series": "2025-01-01T00:00:00"},
    }
    out.write_text(json.dumps(earlier))
    args = f"--quick --only {' '.join(PARTS)} --cache-lookup 200 --out {out}"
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
    assert bench["loads_runner_cases_carrier"] == bench["loads_runner_cases_sequence_1e4"] == 25
    # the table names every target with its verdict
    for k in ("speedup_vs_solve_ivp", "loads_batch_us_per_case", "loads_runner_cases_per_s"):
        line = next(x for x in run.stdout.splitlines() if x.startswith(k + " "))
        assert ("ok" in line) != ("MISSED" in line), line
    assert not list(out.parent.glob("*.tmp"))  # written through a temporary name
    assert bench["cache_study_cases"] == 20 and bench["cache_lookup_cases"] == 200
    assert bench["sprung_cases"] == 2 and bench["sprung_bounces_max"] >= 0
    assert bench["sprung_runner_cases"] == 20  # --quick: 2 masses x 5 gears x 2 sink rates
    # merged: the part not run keeps its field and time, the parts run replace theirs
    assert bench["study_wall_s"] == 42.0 and bench["measured"]["study"] == "2025-01-01T00:00:00"
    assert bench["batch_series_us_per_case"] > 0
    assert bench["measured"]["series"] != "2025-01-01T00:00:00"
    assert bench["machine"] != "an earlier machine"
    line = next(x for x in run.stdout.splitlines() if x.startswith("study_wall_s "))
    assert line.endswith("(an earlier run)")
    # each part says when it starts and ends
    for part in PARTS:
        assert f"[bench] {part}: started" in run.stderr
        assert f"[bench] {part}: done in " in run.stderr
