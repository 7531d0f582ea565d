"""Reliability: bad input gets one clear line and exit code 2 with nothing written; a killed
run loses nothing; a failing case is recorded while the others complete; ids are stable and
pinned; the cache follows the solver's source; unreadable cache chunks and results files, a
full disk, a second run of the same name and Ctrl-C each get one line and a documented exit
code; a huge grid is refused before it is built; the summary streams in row groups."""

from __future__ import annotations

import errno
import hashlib
import logging
import math
import os
import shlex
import shutil
import signal
import struct
import subprocess
import sys
import time
import tracemalloc
import warnings

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from hydra.errors import HydraException
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from omegaconf.errors import OmegaConfBaseException

from pipeline.config import PROJECT_ROOT, ConfigError
from pipeline.expand import expand_cases
from pipeline.run import run_study
from tests.pipeline.conftest import cli, config_error, run_cli, spec_for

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
# Hydra's composition errors: the same one line and exit 2 (pipeline.compose)
HYDRA_ERRORS = [
    (["load.mass=10"], "load.mass"),  # unknown key
    (["+sweep.vo=[1,2]"], "sweep.vo"),  # unknown key added with +
    (["ship=titanic"], "ship=titanic"),  # unknown option
    (["load.m=heavy"], "load.m"),  # wrong type
    (["runner.n_jobs=two"], "runner.n_jobs"),
]
#: Through the command line, one of each way the CLI says a bad input (a value checked by
#: pipeline.config after composition; a composition error from check_command_line's
#: composition, the closed schema's ``+`` key, a missing option): the first in a process of its
#: own (``python -m pipeline.run``; the console script's composition error: the wheel's test,
#: tests/test_install.py), the others by the command line's ``main()`` in this process
#: (:func:`tests.pipeline.conftest.cli`: its parsing, Hydra, the line and the exit code; a
#: process costs ~2.5 CPU-s in imports). Every entry of BAD_INPUTS + HYDRA_ERRORS goes through
#: the same two code paths in process above (config_error).
CLI_SAMPLE = [
    (["load.m=-1"], "load.m"),  # a value (pipeline.config)
    (["+sweep.vo=[1,2]"], "sweep.vo"),  # the closed schema
    (["runner.backend=mpi"], "runner.backend"),  # an enumeration (composition)
    (["ship=titanic"], "ship=titanic"),  # a missing option
]


@pytest.fixture(scope="module")
def bad_runs(tmp_path_factory):
    """CLI_SAMPLE through the command line: the first in a process of its own."""
    base = tmp_path_factory.mktemp("bad")
    runs = []
    for i, (overrides, _) in enumerate(CLI_SAMPLE):
        results = base / f"r{i}"
        args = [f"results_dir={results}", *overrides]
        runs.append((results, run_cli(args) if i == 0 else cli(args)))
    return runs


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


@pytest.mark.slow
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


FAILING = ["name=fails", "load=moving_mass", "sweep.v0=[1.0e-9,5,20]"]

#: ``python -m pipeline.run`` as the interpreter runs it (runpy, ``run_name="__main__"``,
#: ``alter_sys``), with numpy's error state compared before and after, printed even when the
#: run exits (``finally``): the command line in a fresh interpreter, its imports included.
_RUN_AND_GETERR = (
    "import runpy, sys, numpy as np\n"
    "sys.argv = ['pipeline.run', *sys.argv[1:]]\n"
    "before = np.geterr()\n"
    "try:\n"
    "    runpy.run_module('pipeline.run', run_name='__main__', alter_sys=True)\n"
    "finally:\n"
    "    print(np.geterr() == before, flush=True)\n"
)


@pytest.fixture(scope="module")
def failing_run(tmp_path_factory):
    """One run through the command line in a process of its own whose cases include one that
    fails (a crawling load needs more steps than solver.max_steps: valid input, failing
    numerics), for the two tests below."""
    results = tmp_path_factory.mktemp("fails")
    proc = subprocess.run(
        [sys.executable, "-c", _RUN_AND_GETERR, f"results_dir={results}", *FAILING],
        capture_output=True, text=True, cwd=PROJECT_ROOT, timeout=600,
        env={k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"},
    )  # fmt: skip
    return results, proc


@pytest.mark.slow
def test_a_failing_case_is_recorded_and_the_others_complete(failing_run):
    tmp_path, proc = failing_run
    assert proc.returncode == 3, proc.stderr
    assert "3 cases (3 solved, 0 cached, 1 failed)" in proc.stderr.splitlines()[-1]
    df = pd.read_parquet(tmp_path / "fails" / "summary.parquet")
    bad = df[df["v0"] == 1e-9].iloc[0]
    assert bad["status"] == "failed" and "max_steps" in bad["message"]
    assert math.isnan(bad["z_max_norm"])
    good = df[df["v0"] != 1e-9]
    assert (good["status"] == "ok").all() and good["z_max_norm"].notna().all()
    # the failed case is not cached: a rerun tries it again (in process: the command line's
    # own path, pipeline.run.execute; its exit code 3, its last line in run.log)
    from pipeline.run import execute

    again = spec_for([f"results_dir={tmp_path}", *FAILING])
    assert execute(again) == 3
    assert "(1 solved, 2 cached, 1 failed)" in (again.folder / "run.log").read_text()


@pytest.mark.slow
def test_a_killed_run_leaves_earlier_results_and_the_rerun_reuses_its_cache(tmp_path):
    from pipeline.run import execute

    common = [f"results_dir={tmp_path}", "name=killed", "runner.progress=false"]
    assert execute(spec_for([*common, "sweep=speed", "sweep.v0_norm.num=50"])) == 0
    before = pd.read_parquet(tmp_path / "killed" / "summary.parquet")

    cache = tmp_path / ".cache"
    seen = set(cache.rglob("*.parquet"))
    proc = subprocess.Popen(
        [sys.executable, "-m", "pipeline.run", *common, *STOPPED],
        cwd=PROJECT_ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    stored = _frozen_when(lambda: len(set(cache.rglob("*.parquet")) - seen) >= 2, proc)
    assert stored, "the run finished before it stored two chunks"  # frozen mid-run
    os.killpg(proc.pid, signal.SIGKILL)  # the runner and its workers
    proc.wait()
    assert proc.returncode == -signal.SIGKILL

    after = pd.read_parquet(tmp_path / "killed" / "summary.parquet")
    pd.testing.assert_frame_equal(after, before, check_exact=True)
    rerun = execute(spec_for([*common, *STOPPED]))
    assert rerun == 0
    log = (tmp_path / "killed" / "run.log").read_text().strip().splitlines()[-1]
    cached = int(log.split(" solved, ")[1].split(" cached")[0])
    assert cached >= STOPPED_CHUNK, log
    assert len(pd.read_parquet(tmp_path / "killed" / "summary.parquet")) == STOPPED_CASES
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


#: Each invalid value, added to a drawn valid config: every one is tried (a parameter each),
#: on one drawn config (the valid configs' variety is the test above's).
INVALID_MUTATIONS = [
    "load.m=-1.0", "load.v0=0.0", "load.x0=19.2", "load.x0=-0.5", "ship.Lg=0.0",
    "ship.Lg=19.2", "ship.a=nan", "sweep.v0=[]", "sweep.v0={start:3,stop:1,num:3}",
    "sweep.v0={start:1,stop:3,num:0}", "load.model=boat", "mass_reference=hull",
    "runner.n_jobs=0", "solver.rtol=-1.0", "load.m=x", "load.unknown=1", "sweep.m=[0]",
]  # fmt: skip
#: 20 draws of valid_overrides (a composition each, ~0.2 CPU-s): each of its options (the
#: booleans, three models, two mass references) has a chance of about 1/3 or more a draw.
CONFIG_SETTINGS = settings(
    max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)


@pytest.mark.slow
@CONFIG_SETTINGS
@given(valid_overrides())
def test_random_valid_configs_load(overrides):
    spec = spec_for(overrides)
    assert spec.n_cases >= 1


@pytest.mark.slow
@pytest.mark.parametrize("bad", INVALID_MUTATIONS)
@settings(max_examples=1, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(overrides=valid_overrides())
def test_random_invalid_configs_raise_the_validation_error(bad, overrides):
    key = bad.split("=")[0]
    overrides = [o for o in overrides if not o.startswith(key + "=")] + [bad]
    if key == "sweep.v0":
        overrides = [o for o in overrides if not o.startswith("sweep.v0_norm")]
    if key == "sweep.m":
        overrides = [o for o in overrides if not o.startswith("sweep.mass_ratio")]
    with pytest.raises((ConfigError, HydraException, OmegaConfBaseException)):
        spec_for(overrides)


# --- provenance: case ids, the solver's fingerprint in the cache key and the metadata -------

# The paper's hull (conf/ship/bhattacharyya_9_1.yaml) and load case (10 slug at 20 ft/s from
# the stern), written out by hand in the documented order of the id's bytes.
PAPER_SHIP = [164.4, 106.7, 2588.5, -14.27, -112.73, -1242.5, 3148.7, 2105.9, 48306.24,
              -14.27, -112.73, -1242.5, 19.2, 9.6, 32.2]  # fmt: skip
# BLAKE2b-64 of struct.pack("<19d", model, *PAPER_SHIP, 10.0, 0.0, 20.0), person
# b"shipstudy-case-v", computed once with hashlib alone (model 1 mass, 2 force); and of
# struct.pack("<23d", *PAPER_SHIP, 1.0, 10.0, 2.0, 0.0, 20.0, 0.5, 1.0, 1.0) under
# b"shipstudy-load-1" (one driven mass from x0 = 2 ft, a = 20 ft/s^2, t_start = 0.5 s, h = 1 ft).
PINNED_IDS = {"mass": "82782df8a415e996", "force": "9be4ffa24566bc54"}
PINNED_LOAD_ID = "53d66dd69ccc989b"


def test_case_ids_are_pinned_to_literal_values(tmp_path):
    for model, pinned in PINNED_IDS.items():
        data = struct.pack("<19d", 1.0 if model == "mass" else 2.0, *PAPER_SHIP, 10.0, 0.0, 20.0)
        assert hashlib.blake2b(data, digest_size=8, person=b"shipstudy-case-v").hexdigest() == (
            pinned
        )
    table = expand_cases(spec_for([f"results_dir={tmp_path}"])).cases
    assert dict(zip(table["model"], table["case_id"], strict=True)) == PINNED_IDS
    one = spec_for(
        [
            f"results_dir={tmp_path}",
            "load=moving_mass",
            "+load.loads=[{m:10.0,x0:2.0,v0:0.0,a:20.0,t_start:0.5,h:1.0,driven:true}]",
        ]
    )
    assert list(expand_cases(one).cases["case_id"]) == [PINNED_LOAD_ID]


def test_a_personalisation_longer_than_blake2b_allows_is_refused_not_cut(tmp_path, monkeypatch):
    import pipeline.expand as expand

    spec = spec_for([f"results_dir={tmp_path}"])
    monkeypatch.setattr(expand, "_HASH_VERSION", b"shipstudy-case-v2")  # 17 bytes
    with pytest.raises(ValueError, match="person"):
        expand_cases(spec)


def _documented_fingerprint() -> str:
    """The README's definition, from the files on disk."""
    files = sorted(
        (str(p.relative_to(PROJECT_ROOT)), p)
        for p in [*(PROJECT_ROOT / "shipmodel").rglob("*.py"), PROJECT_ROOT / "pipeline/solve.py",
                  PROJECT_ROOT / "pipeline/chunks.py"]  # fmt: skip
        if "__pycache__" not in p.parts
    )
    h = hashlib.sha256()
    for rel, p in files:
        data = p.read_bytes()
        h.update(rel.encode() + b"\0" + struct.pack("<Q", len(data)) + data)
    return h.hexdigest()[:16]


def test_summary_metadata_records_the_solver_fingerprint(tmp_path):
    spec = spec_for([f"results_dir={tmp_path}", "runner.n_jobs=1"])
    folder = run_study(spec).folder
    meta = pq.read_schema(folder / "summary.parquet").metadata
    assert meta[b"shipstudy.solver_fingerprint"].decode() == _documented_fingerprint()


def test_a_changed_solver_source_changes_the_fingerprint(tmp_path, monkeypatch):
    from pipeline.cache import solver_fingerprint

    pkg = tmp_path / "fakesolver"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "core.py").write_text("K = 1.0\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    compute = solver_fingerprint.__wrapped__  # the uncached function
    before = compute((("fakesolver", None),))
    assert compute((("fakesolver", None),)) == before
    (pkg / "core.py").write_text("K = 1.5\n")
    assert compute((("fakesolver", None),)) != before


@pytest.mark.slow
def test_a_changed_solver_fingerprint_never_reuses_the_cache(tmp_path, monkeypatch):
    import pipeline.cache as cache

    args = [f"results_dir={tmp_path}", "sweep=speed", "sweep.v0_norm.num=5", "runner.n_jobs=1"]
    assert run_study(spec_for(args)).counts["solved"] == 10
    assert run_study(spec_for(args)).counts["cached"] == 10
    monkeypatch.setattr(cache, "solver_fingerprint", lambda: "0123456789abcdef")
    assert run_study(spec_for(args)).counts["solved"] == 10


# --- faults ------------------------------------------------------------------------------------


@pytest.mark.slow
def test_an_unreadable_cache_chunk_is_moved_aside_and_solved_again(tmp_path):
    args = [
        f"results_dir={tmp_path}",
        "name=corrupt",
        "sweep=speed",
        "sweep.v0_norm.num=30",
        "runner.chunk_size=8",
        "runner.n_jobs=1",
    ]
    first = run_study(spec_for(args)).summary
    chunks = sorted((tmp_path / ".cache").glob("summary-*/*.parquet"))
    assert len(chunks) == 8
    lost = len(pq.read_table(chunks[0])) + len(pq.read_table(chunks[1]))
    chunks[0].write_bytes(chunks[0].read_bytes()[:7])  # truncated
    chunks[1].write_bytes(os.urandom(chunks[1].stat().st_size))  # garbage
    records: list[logging.LogRecord] = []
    handler = logging.Handler(logging.WARNING)
    handler.emit = records.append
    logger = logging.getLogger("shipstudy")
    logger.addHandler(handler)
    try:
        again = run_study(spec_for(args))
    finally:
        logger.removeHandler(handler)
    warned = [r.getMessage() for r in records]
    assert len(warned) == 2, warned
    for w, bad in zip(sorted(warned), chunks[:2], strict=True):
        assert w.startswith(f"unreadable cache chunk {bad} (") and "\n" not in w
        assert w.endswith("; its cases are solved again")
    assert again.counts == {"solved": lost, "cached": 60 - lost, "failed": 0}
    corrupt = chunks[0].parent / ".corrupt"
    assert sorted(p.name for p in corrupt.iterdir()) == sorted(c.name for c in chunks[:2])
    pd.testing.assert_frame_equal(again.summary, first, check_exact=True)
    assert run_study(spec_for(args)).counts["solved"] == 0  # the new chunks are good


def _corrupt(path):
    path.write_bytes(path.read_bytes()[:50])


@pytest.fixture(scope="module")
def several_results(tmp_path_factory):
    """A several-loads study's files (all four results tables), run in process (the command
    line's own path, :func:`pipeline.run.execute`)."""
    from pipeline.run import execute

    results = tmp_path_factory.mktemp("rep")
    args = [f"results_dir={results}", "name=two", "load=moving_mass", "+load.loads=[{},{x0:5.0}]"]
    assert execute(spec_for(args)) == 0
    return results


RESULTS_FILES = [
    "summary.parquet", "timeseries.parquet", "loads.parquet", "load_timeseries.parquet"
]  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("name", RESULTS_FILES)
def test_an_unreadable_results_file_is_named_and_no_report_built(several_results, tmp_path, name):
    """In process, every results file: the error the command line turns into its line."""
    from pipeline.fsio import ResultsFileError
    from pipeline.report import build_report

    folder = tmp_path / "two"
    shutil.copytree(several_results / "two", folder)
    _corrupt(folder / name)
    with pytest.raises(ResultsFileError) as info:
        build_report(folder)
    assert info.value.path == folder / name and "\n" not in str(info.value)
    assert not (folder / "report.md").exists() and not (folder / "figures").exists()


@pytest.mark.slow
def test_report_of_an_unreadable_file_names_it_and_the_run_command(several_results, tmp_path):
    """Through the report's command line (one file; each file's error is the test above's; in
    this process, :func:`tests.pipeline.conftest.cli`: the report's command line in a process
    of its own is tests/pipeline/test_report.py's): one line naming the file, exit 2, and the
    run command."""
    name = RESULTS_FILES[-1]  # the last read: a report that got that far writes nothing
    folder = tmp_path / "two"
    shutil.copytree(several_results / "two", folder)
    _corrupt(folder / name)
    args = [f"results_dir={tmp_path}", "name=two", "load=moving_mass", "+load.loads=[{},{x0:5.0}]"]
    proc = cli(args, module="pipeline.report")
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert str(folder / name) in lines[0] and "unreadable" in lines[0]
    assert lines[0].endswith("regenerate it with: python -m pipeline.run " + shlex.join(args))
    assert "Traceback" not in proc.stderr


def _disk_full(monkeypatch, target: str):
    """Every Parquet write into a file whose name contains ``target`` fails: disk full."""
    real = pq.ParquetWriter.write_table

    def full(self, table, *a, **k):
        if target in str(self.where):
            raise OSError(errno.ENOSPC, "No space left on device", str(self.where))
        return real(self, table, *a, **k)

    monkeypatch.setattr(pq.ParquetWriter, "write_table", full)


def _snapshot(folder):
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}


@pytest.mark.slow
@pytest.mark.parametrize("target", ["summary", "timeseries"])
def test_disk_full_leaves_the_previous_results_intact(tmp_path, monkeypatch, capsys, target):
    from pipeline.run import EXIT_WRITE, execute

    spec = spec_for([f"results_dir={tmp_path}", "name=full", "runner.n_jobs=1"])
    assert execute(spec) == 0
    folder = tmp_path / "full"
    before = _snapshot(folder)
    assert {"summary.parquet", "timeseries.parquet", "config.yaml", "run.log"} <= set(before)
    other = spec_for([f"results_dir={tmp_path}", "name=full", "load.m=12", "runner.n_jobs=1"])
    _disk_full(monkeypatch, target)
    capsys.readouterr()
    assert execute(other) == EXIT_WRITE == 1
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("shipstudy: disk full"), lines
    assert f"the previous results in {folder} are intact" in lines[0]
    after = _snapshot(folder)
    assert after == before  # run.log too: the log of the results that are there
    assert not [p for p in folder.iterdir() if p.name.startswith((".run", ".summary", ".time"))]


@pytest.mark.slow
def test_the_run_leaves_numpy_error_handling_as_it_found_it(failing_run):
    # the command line's own module run in a fresh interpreter (a run with a failing case:
    # its numerics too), then numpy's error state
    _, proc = failing_run
    assert proc.returncode == 3, proc.stderr
    assert proc.stdout.strip() == "True"  # no process-wide np.seterr


@pytest.mark.slow
def test_a_run_raises_no_floating_point_warning(tmp_path):
    # every expected 0/0 or overflow is silenced where it happens (np.errstate); the threading
    # backend runs the solver in this process, so any other warning would be recorded here
    common = [f"results_dir={tmp_path}", "runner.backend=threading", "runner.cache=false"]
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        for extra in (
            ["name=a", "load=heavy_fast"],
            ["name=b", "load=moving_mass", "sweep.v0=[1.0e-9,5,20]"],
            ["name=c", "load=moving_mass", "+load.loads=[{},{x0:5.0,v0:0.0,t_start:0.3,a:4.0}]"],
        ):
            run_study(spec_for([*common, *extra]))
    assert not [w for w in seen if issubclass(w.category, RuntimeWarning)], seen


@pytest.mark.slow
def test_a_billion_case_grid_is_refused_quickly_in_small_memory(tmp_path):
    tracemalloc.start()
    start = time.perf_counter()
    try:
        with pytest.raises(ConfigError, match=r"runner\.max_cases=1000000: the study has"):
            spec_for([f"results_dir={tmp_path}", "sweep.v0_norm={start:0.1,stop:2,num:500000000}"])
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert time.perf_counter() - start < 10.0  # composing alone takes about 0.5 s
    assert peak < 50 * 2**20  # the axis alone would be 4 GB
    assert not list(tmp_path.iterdir())


#: 160 cases solved in this process (the threading backend, one job): a summary of more rows
#: than a row group stops loky's workers after a run (pipeline.runner), and the next run of
#: this test process would start them again (~3 CPU-s); the row groups are the writer's.
SMALL_GRID = ["sweep.v0_norm={start:0.05,stop:3.0,num:40}", "sweep.mass_ratio=[0.05,0.2]",
              "load.m=null", "runner.cache=false", "name=groups", "runner.backend=threading",
              "runner.n_jobs=1"]  # fmt: skip


@pytest.mark.slow
def test_summary_in_many_row_groups_equals_one(tmp_path, monkeypatch):
    import pipeline.run

    one = run_study(spec_for([f"results_dir={tmp_path / 'one'}", *SMALL_GRID])).folder
    monkeypatch.setattr(pipeline.run, "SUMMARY_ROWS", 7)
    many = run_study(spec_for([f"results_dir={tmp_path / 'many'}", *SMALL_GRID])).folder
    files = [pq.ParquetFile(f / "summary.parquet") for f in (one, many)]
    assert [f.num_row_groups for f in files] == [1, -(-160 // 7)]
    a, b = (f.read() for f in files)
    assert a.equals(b) and a.schema.equals(b.schema, check_metadata=True) is False
    meta_a, meta_b = dict(a.schema.metadata), dict(b.schema.metadata)
    assert meta_a.pop(b"shipstudy.config") != meta_b.pop(b"shipstudy.config")  # results_dir
    assert meta_a.pop(b"shipstudy.run_id") != meta_b.pop(b"shipstudy.run_id")
    assert meta_a == meta_b


# --- concurrent runs, Ctrl-C: real processes ----------------------------------------------------

# A run stopped mid-solve: 3,000 cases (2 models x 3 ratios x 500 speeds) in chunks of 32
# (94 chunks; from the second chunk stored to the run's end 6.6 s on the loaded machine, 10.4 s
# for 6,000 cases, measured 2026-12-18; over a second idle): long enough to be caught while it
# solves -- where a signal must find it mid-run it is frozen with SIGSTOP first, checked
# frozen, so that only that window, polled every 10 ms, is timing -- and small enough that a
# rerun costs little (the reruns solve what the stopped run had not: most of the cases).
STOPPED_CASES, STOPPED_CHUNK = 3000, 32
STOPPED = ["sweep=speed", "sweep.v0_norm.num=500", "sweep.mass_ratio=[0.03,0.06,0.1]",
           "load.m=null", f"runner.chunk_size={STOPPED_CHUNK}",
           "runner.progress=false"]  # fmt: skip


def _start(args, **kw):
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    return subprocess.Popen(
        [sys.executable, "-m", "pipeline.run", *args],
        cwd=PROJECT_ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        **kw,
    )


def _frozen_when(predicate, proc, timeout=120.0) -> bool:
    """Wait until ``predicate()`` holds for the running ``proc``, and leave it frozen there
    (SIGSTOP; the caller sends SIGCONT or SIGKILL). The predicate is checked with the process
    stopped, so that it cannot run on (to the end of its run, on a loaded machine where this
    process waits for a core) between the check and the stop: no timing decides the outcome.
    False if it ended first or the timeout passed."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        os.kill(proc.pid, signal.SIGSTOP)
        if predicate() and proc.poll() is None:
            return True
        os.kill(proc.pid, signal.SIGCONT)
        time.sleep(0.01)
    return False


@pytest.mark.slow
def test_a_second_run_of_the_same_name_is_refused_while_the_first_writes(tmp_path):
    from pipeline.run import execute

    common = [f"results_dir={tmp_path}", "name=busy"]
    first = _start([*common, *STOPPED, "runner.n_jobs=1", "runner.cache=false"])
    lock = tmp_path / ".locks" / "busy.lock"
    # it holds the lock, frozen, while the second tries
    assert _frozen_when(lambda: lock.exists() and lock.read_text().startswith("run pid"), first)
    try:
        assert first.poll() is None, "the first run ended before the second started"
        # the second by the command line's main() in this process (another process than the
        # first's, which holds the lock: what is tested); a process of its own costs ~2.5 CPU-s
        second = cli([*common, "runner.n_jobs=1"])
    finally:
        os.kill(first.pid, signal.SIGCONT)
    lines = second.stderr.strip().splitlines()
    assert second.returncode == 4 and len(lines) == 1, second.stderr
    assert "another run is writing" in lines[0] and f"pid {first.pid}" in lines[0]
    assert first.wait(timeout=300) == 0, first.stderr.read()
    first.stderr.close()
    assert len(pd.read_parquet(tmp_path / "busy" / "summary.parquet")) == STOPPED_CASES
    assert f"{STOPPED_CASES} cases" in (tmp_path / "busy" / "run.log").read_text()  # its own log
    # the lock goes with the process: the next run proceeds
    assert execute(spec_for([*common, "runner.n_jobs=1"])) == 0


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_ctrl_c_keeps_the_cache_stops_the_workers_and_says_how_to_resume(tmp_path, sig):
    from pipeline.run import execute

    psutil = pytest.importorskip("psutil")
    common = [f"results_dir={tmp_path}", "name=stop"]
    spec = spec_for([*common, "sweep=speed", "sweep.v0_norm.num=20", "runner.n_jobs=1"])
    assert execute(spec) == 0
    before = _snapshot(tmp_path / "stop")
    cache = tmp_path / ".cache"
    seen = set(cache.rglob("*.parquet"))
    proc = _start([*common, *STOPPED])
    # frozen mid-run: the signal below finds it solving
    assert _frozen_when(lambda: len(set(cache.rglob("*.parquet")) - seen) >= 2, proc)
    workers = psutil.Process(proc.pid).children(recursive=True)
    os.kill(proc.pid, sig)  # the parent only: the workers must be stopped by it
    os.kill(proc.pid, signal.SIGCONT)
    assert workers, "no worker processes"
    err = proc.communicate(timeout=60)[1]
    assert proc.returncode == 128 + sig, err
    lines = err.strip().splitlines()
    assert "Traceback" not in err and lines[-1].startswith("shipstudy: interrupted: "), err
    kept = int(lines[-1].split("interrupted: ")[1].split(f" of {STOPPED_CASES}")[0])
    assert kept >= STOPPED_CHUNK and "run the same command again to resume" in lines[-1]
    gone = psutil.wait_procs(workers, timeout=10)[1]
    assert not gone, f"workers left running: {gone}"
    after = _snapshot(tmp_path / "stop")
    assert after["summary.parquet"] == before["summary.parquet"]
    assert execute(spec_for([*common, *STOPPED])) == 0  # the rerun resumes
    # at least what the line said (a chunk stored as the signal arrived may not be counted)
    log = (tmp_path / "stop" / "run.log").read_text().strip().splitlines()[-1]
    cached = int(log.split(" solved, ")[1].split(" cached")[0])
    assert cached >= kept, log
