"""Reliability: bad input gets one clear line and exit code 2 with nothing written; a killed
run loses nothing; a failing case is recorded while the others complete; ids are stable."""

from __future__ import annotations

import hashlib
import math
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hydra.errors import HydraException
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from omegaconf.errors import OmegaConfBaseException

from pipeline.config import PROJECT_ROOT, ConfigError
from pipeline.run import run_study
from tests.pipeline.conftest import config_error, run_cli, spec_for

# (overrides, the key the message must name); each is invalid
BAD_INPUTS = [
    (["load.m=-1"], "load.m"),
    (["load.m=0"], "load.m"),
    (["load.v0=0"], "load.v0"),
    (["load.v0=-3"], "load.v0"),
    (["load.v0=null", "load.v0_norm=-0.5"], "load.v0_norm"),
    (["load.x0=-1"], "load.x0"),
    (["load.x0=19.2"], "load.x0"),
    (["sweep.x0=[0,25]"], "sweep.x0"),
    (["ship.Lg=0"], "ship.Lg"),
    (["ship.Lg=20"], "ship.Lg"),
    (["ship.L=-1"], "ship.L"),
    (["ship.a=nan"], "ship.a"),
    (["ship.b=inf"], "ship.b"),
    (["ship.C=0", "ship.g=0"], "ship.C"),
    (["ship.A=1"], "ship.A"),
    (["sweep.v0=[]"], "sweep.v0"),
    (["sweep.v0=[5,10]", "sweep.v0_norm=[0.5]"], "sweep.v0_norm"),
    (["sweep.m=[5]", "sweep.mass_ratio=[0.1]"], "sweep.mass_ratio"),
    (["sweep.v0={start:1,stop:5,num:0}"], "sweep.v0.num"),
    (["sweep.v0={start:5,stop:1,num:4}"], "sweep.v0"),
    (["sweep.v0={start:1,stop:5}"], "sweep.v0"),
    (["sweep.m=[-2,3]"], "sweep.m"),
    (["load.model=rocket"], "load.model"),
    (["sweep.model=[mass,rocket]"], "sweep.model"),
    (["mass_reference=hull"], "mass_reference"),
    (["runner.n_jobs=0"], "runner.n_jobs"),
    (["runner.chunk_size=0"], "runner.chunk_size"),
    (["runner.backend=mpi"], "runner.backend"),
    (["sweep=speed", "runner.max_cases=100"], "runner.max_cases"),
    (["solver.rtol=0"], "solver.rtol"),
    (["solver.free_periods=-1"], "solver.free_periods"),
    (["solver.tau_num=1"], "solver.tau_num"),
    (["name=../escape"], "name"),
    (["report.peak_window=middle"], "report.peak_window"),
]
# Hydra's composition errors: the same one line and exit 2 (pipeline.entry)
HYDRA_ERRORS = [
    (["load.mass=10"], "load.mass"),  # unknown key
    (["+sweep.vo=[1,2]"], "sweep.vo"),  # unknown key added with +
    (["ship=titanic"], "ship=titanic"),  # unknown option
    (["load.m=heavy"], "load.m"),  # wrong type
    (["runner.n_jobs=two"], "runner.n_jobs"),
]
# A handful through the real command line (exit code, one line, nothing written); every one
# of BAD_INPUTS + HYDRA_ERRORS is checked in-process below, by the functions the CLI calls.
CLI_SAMPLE = [
    (["load.m=-1"], "load.m"),  # a value (pipeline.config)
    (["sweep=speed", "runner.max_cases=100"], "runner.max_cases"),
    (["runner.backend=mpi"], "runner.backend"),  # an enumeration (composition)
    (["+sweep.vo=[1,2]"], "sweep.vo"),  # the closed schema
    (["load.mass=10"], "load.mass"),
    (["ship=titanic"], "ship=titanic"),
]


@pytest.fixture(scope="module")
def bad_runs(tmp_path_factory):
    """CLI_SAMPLE through the real command line, two at a time (2 cores), half of them by the
    console script."""
    base = tmp_path_factory.mktemp("bad")
    script = str(Path(sys.executable).parent / "shipstudy-run")

    def one(i_case):
        i, (overrides, _) = i_case
        results = base / f"r{i}"
        args = [f"results_dir={results}", *overrides]
        if i % 2:
            env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
            proc = subprocess.run(
                [script, *args], capture_output=True, text=True, env=env, timeout=300
            )
            return results, proc
        return results, run_cli(args)

    with ThreadPoolExecutor(max_workers=2) as pool:
        return list(pool.map(one, enumerate(CLI_SAMPLE)))


def test_there_are_at_least_25_bad_inputs():
    assert len(BAD_INPUTS) >= 25


@pytest.mark.parametrize(
    ("overrides", "key"),
    BAD_INPUTS + HYDRA_ERRORS,
    ids=[" ".join(o) for o, _ in BAD_INPUTS + HYDRA_ERRORS],
)
def test_bad_input_gives_one_line_naming_its_key(overrides, key):
    line = config_error(overrides)
    assert line is not None and "\n" not in line
    assert line.startswith(key if "=" in key else f"{key}="), line


@pytest.mark.parametrize("i", range(len(CLI_SAMPLE)), ids=[" ".join(o) for o, _ in CLI_SAMPLE])
def test_bad_input_on_the_command_line_exits_2_with_one_line_and_writes_nothing(bad_runs, i):
    results, proc = bad_runs[i]
    overrides, key = CLI_SAMPLE[i]
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1, proc.stderr
    assert lines[0] == "shipstudy: invalid configuration: " + config_error(overrides)
    assert f"{key}" in lines[0] and "Traceback" not in proc.stderr and not proc.stdout
    assert not results.exists()


def test_a_failing_case_is_recorded_and_the_others_complete(tmp_path):
    # a crawling load needs more steps than solver.max_steps: valid input, failing numerics
    proc = run_cli(
        [f"results_dir={tmp_path}", "name=fails", "load=moving_mass", "sweep.v0=[1.0e-9,5,20]"]
    )
    assert proc.returncode == 3, proc.stderr
    assert "3 cases (3 solved, 0 cached, 1 failed)" in proc.stderr.splitlines()[-1]
    df = pd.read_parquet(tmp_path / "fails" / "summary.parquet")
    bad = df[df["v0"] == 1e-9].iloc[0]
    assert bad["status"] == "failed" and "max_steps" in bad["message"]
    assert math.isnan(bad["z_max_norm"])
    good = df[df["v0"] != 1e-9]
    assert (good["status"] == "ok").all() and good["z_max_norm"].notna().all()
    # the failed case is not cached: a rerun tries it again
    again = run_cli(
        [f"results_dir={tmp_path}", "name=fails", "load=moving_mass", "sweep.v0=[1.0e-9,5,20]"]
    )
    assert "(1 solved, 2 cached, 1 failed)" in again.stderr


@pytest.mark.slow
def test_a_killed_run_leaves_earlier_results_and_the_rerun_reuses_its_cache(tmp_path):
    common = [f"results_dir={tmp_path}", "name=killed", "runner.progress=false"]
    first = run_cli([*common, "sweep=speed", "sweep.v0_norm.num=50"])
    assert first.returncode == 0, first.stderr
    before = pd.read_parquet(tmp_path / "killed" / "summary.parquet")

    big = [
        *common,
        "sweep=speed",
        "sweep.v0_norm.num=6000",
        "sweep.mass_ratio=[0.03,0.06,0.1]",
        "load.m=null",
        "runner.chunk_size=256",
    ]
    cache = tmp_path / ".cache"
    seen = set(cache.rglob("*.parquet"))
    proc = subprocess.Popen(
        [sys.executable, "-m", "pipeline.run", *big],
        cwd=PROJECT_ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if len(set(cache.rglob("*.parquet")) - seen) >= 2:  # it has stored solved chunks
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the run finished before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)  # the runner and its workers
    proc.wait()
    assert proc.returncode == -signal.SIGKILL

    after = pd.read_parquet(tmp_path / "killed" / "summary.parquet")
    pd.testing.assert_frame_equal(after, before, check_exact=True)
    rerun = run_cli(big)
    assert rerun.returncode == 0, rerun.stderr
    last = rerun.stderr.strip().splitlines()[-1]
    cached = int(last.split(" solved, ")[1].split(" cached")[0])
    assert cached >= 256, last
    assert len(pd.read_parquet(tmp_path / "killed" / "summary.parquet")) == 36000
    assert not list((tmp_path / "killed").glob(".*.tmp"))


def test_case_id_is_the_documented_content_hash(tmp_path):
    spec = spec_for([f"results_dir={tmp_path}", "runner.cache=false", "runner.n_jobs=1"])
    df = run_study(spec).summary
    ship = ["a", "b", "c", "d", "e", "g", "A", "B", "C", "D", "E", "G", "L", "Lg", "g0"]
    for _, row in df.iterrows():
        values = [1.0 if row["model"] == "mass" else 2.0] + [row[k] for k in ship]
        values += [row["m"], row["x0"], row["v0"]]
        digest = hashlib.blake2b(
            np.array(values, "<f8").tobytes(), digest_size=8, person=b"shipstudy-case-v"
        ).hexdigest()
        assert row["case_id"] == digest


# --- property-based: random configs through config loading -----------------------------------

POS = st.floats(0.05, 80.0, allow_nan=False)
SPEEDS = st.lists(st.floats(0.5, 120.0), min_size=1, max_size=4)


@st.composite
def valid_overrides(draw):
    o = [
        f"load.m={draw(POS)!r}",
        f"load.v0={draw(st.floats(0.5, 120.0))!r}",
        f"load.x0={draw(st.floats(0.0, 19.0))!r}",
    ]
    if draw(st.booleans()):
        o.append("sweep.v0=[" + ",".join(repr(v) for v in draw(SPEEDS)) + "]")
    if draw(st.booleans()):
        start = draw(st.floats(0.05, 2.0))
        stop = start + draw(st.floats(0.0, 2.0))
        num = draw(st.integers(2, 30)) if stop > start else 1
        o.append(f"sweep.v0_norm={{start:{start!r},stop:{stop!r},num:{num}}}")
        o = [x for x in o if not x.startswith("sweep.v0=")]
    if draw(st.booleans()):
        o.append(f"sweep.mass_ratio=[{draw(st.floats(0.001, 0.5))!r}]")
    o.append(f"load.model={draw(st.sampled_from(['mass', 'force', '[mass,force]']))}")
    o.append(f"mass_reference={draw(st.sampled_from(['virtual', 'displacement']))}")
    o.append(f"ship.b={draw(st.floats(10.0, 500.0))!r}")
    return o


INVALID_MUTATIONS = st.sampled_from([
    "load.m=-1.0", "load.v0=0.0", "load.x0=19.2", "load.x0=-0.5", "ship.Lg=0.0",
    "ship.Lg=19.2", "ship.a=nan", "sweep.v0=[]", "sweep.v0={start:3,stop:1,num:3}",
    "sweep.v0={start:1,stop:3,num:0}", "load.model=boat", "mass_reference=hull",
    "runner.n_jobs=0", "solver.rtol=-1.0", "load.m=x", "load.unknown=1", "sweep.m=[0]",
])  # fmt: skip
CONFIG_SETTINGS = settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)


@CONFIG_SETTINGS
@given(valid_overrides())
def test_random_valid_configs_load(overrides):
    spec = spec_for(overrides)
    assert spec.n_cases >= 1


@CONFIG_SETTINGS
@given(valid_overrides(), INVALID_MUTATIONS)
def test_random_invalid_configs_raise_the_validation_error(overrides, bad):
    key = bad.split("=")[0]
    overrides = [o for o in overrides if not o.startswith(key + "=")] + [bad]
    if key == "sweep.v0":
        overrides = [o for o in overrides if not o.startswith("sweep.v0_norm")]
    if key == "sweep.m":
        overrides = [o for o in overrides if not o.startswith("sweep.mass_ratio")]
    with pytest.raises((ConfigError, HydraException, OmegaConfBaseException)):
        spec_for(overrides)
