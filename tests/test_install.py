"""The ways in of an installed shipstudy, run as a user runs them: the console scripts from a
folder outside the checkout (the README's own-config example with ``--config-dir``: a run and
its report), a wheel installed into a fresh venv (``--cfg job``, the example, ``shipstudy-cache
info``, a bad input), and the README's DuckDB example. ``--help`` and the ``hydra.searchpath``
rerun by the scripts' ``main()`` in this process (:func:`tests.pipeline.conftest.cli`)."""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pandas as pd
import pytest
import yaml

from pipeline.config import PROJECT_ROOT
from pipeline.run import run_study
from tests.pipeline.conftest import cli, spec_for

#: Every test here starts Python processes or solves tight-tolerance references: make test
#: runs them, make check does not.
pytestmark = pytest.mark.slow

README = (PROJECT_ROOT / "README.md").read_text()
DEV_BIN = Path(sys.executable).parent


def _env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "HYDRA_FULL_ERROR")}
    return env


def _run(cmd: list[str], cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, cwd=cwd, env=_env(), capture_output=True, text=True, timeout=timeout)


def _own_config_example() -> tuple[str, str, list[list[str]]]:
    """The README's "Your own configs": the YAML file's path and text, and its commands."""
    part = README.split("### Your own configs", 1)[1]
    text = part.split("```yaml\n", 1)[1].split("```", 1)[0]
    path = text.splitlines()[0].lstrip("# ").split(":")[0]
    block = part.split("```sh\n", 1)[1].split("```", 1)[0]
    commands = [shlex.split(line.split("#")[0]) for line in block.splitlines() if line.strip()]
    return path, text, commands


def _write_example(folder: Path) -> list[list[str]]:
    path, text, commands = _own_config_example()
    (folder / path).parent.mkdir(parents=True, exist_ok=True)
    (folder / path).write_text(text)
    return commands


def test_console_scripts_and_the_readme_own_config_example_work_from_any_folder(tmp_path):
    """The README's own-config example as written (``--config-dir``), started in a folder
    outside the checkout: its run by the dev install's console script ``shipstudy-run``, its
    report by ``shipstudy-report``'s ``main()`` in this process run in that folder
    (:func:`tests.pipeline.conftest.cli`; the installed ``shipstudy-report`` in a process of
    its own: the wheel's test below), then, the same way, ``--help`` of each and the run again
    with ``hydra.searchpath`` (its cases from the cache). The results go to a temporary folder
    (in a checkout a relative ``results_dir`` would land in the project); nothing else is
    written into the folder. (``--cfg job``: the wheel's test.)"""
    work = tmp_path / "work"
    work.mkdir()
    commands = _write_example(work)
    out = tmp_path / "results"
    assert [c[0] for c in commands] == ["shipstudy-run", "shipstudy-report"]
    run, report = commands
    proc = _run([str(DEV_BIN / run[0]), *run[1:], f"results_dir={out}"], work)
    assert proc.returncode == 0, proc.stderr
    proc = cli([*report[1:], f"results_dir={out}"], "pipeline.report", cwd=work)
    assert proc.returncode == 0, proc.stderr
    summary = pd.read_parquet(out / "mine" / "summary.parquet")
    assert len(summary) == 5 and set(summary["model"]) == {"mass"}
    assert (out / "mine" / "report.html").is_file()
    for module in ("pipeline.run", "pipeline.report"):
        proc = cli(["--help"], module, cwd=work)
        assert proc.returncode == 0, proc.stderr
        assert "study: carrier, cummins, paper" in proc.stdout
        assert "runner: dask, local" in proc.stdout
    searchpath = f"hydra.searchpath=[file://{work / 'myconf'}]"
    proc = cli([searchpath, "study=mine", f"results_dir={out}"], cwd=work)
    assert proc.returncode == 0, proc.stderr
    assert "5 cases (0 solved, 5 cached" in proc.stderr
    assert [p.name for p in work.iterdir()] == ["myconf"]  # nothing written into the folder


@pytest.mark.slow
def test_a_wheel_in_a_fresh_venv_runs_a_study_from_any_folder(tmp_path):
    """Build the wheel from a copy of the checkout, install it (no dependencies) into a new
    venv that reuses the dev venv's packages through a ``.pth`` line, and run the README's
    own-config example verbatim from a temporary folder: a relative ``results_dir`` lands in
    that folder."""
    src = tmp_path / "src"
    shutil.copytree(
        PROJECT_ROOT,
        src,
        ignore=shutil.ignore_patterns(
            ".venv", ".git", "results", "build", "dist", "*.egg-info", "__pycache__", ".*cache"
        ),
    )
    dist = tmp_path / "dist"
    proc = _run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
         "-w", str(dist), str(src)],
        tmp_path,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    (wheel,) = dist.glob("shipstudy-*.whl")
    venv = tmp_path / "venv"
    proc = _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], tmp_path)
    assert proc.returncode == 0, proc.stderr
    py = venv / "bin" / "python"
    site = Path(
        _run(
            [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], tmp_path
        ).stdout.strip()
    )
    # the dev venv's dependencies, after the new venv's own site-packages (the wheel first)
    (site / "_shipstudy_dev_packages.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    proc = _run(
        [sys.executable, "-m", "pip", "--python", str(py), "install", "-q", "--no-deps",
         "--no-index", str(wheel)],
        tmp_path,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    work = tmp_path / "work"
    work.mkdir()
    where = _run(
        [str(py), "-c", "import pipeline, shipstudy_conf; print(pipeline.__file__)"], work
    ).stdout
    assert where.startswith(str(site)), where  # the wheel's code, not the checkout's
    bin_ = venv / "bin"
    # the installed config tree: its study option composes (the options' list, --help: the
    # dev test's, from the same entry point)
    proc = _run([str(bin_ / "shipstudy-run"), "--cfg", "job", "study=paper"], work)
    assert proc.returncode == 0, proc.stderr
    assert yaml.safe_load(proc.stdout)["study"]["name"] == "paper"
    for cmd in _write_example(work):
        proc = _run([str(bin_ / cmd[0]), *cmd[1:]], work)
        assert proc.returncode == 0, proc.stderr
    summary = pd.read_parquet(work / "results" / "mine" / "summary.parquet")
    assert len(summary) == 5 and (summary["status"] == "ok").all()
    assert (work / "results" / "mine" / "report.html").is_file()
    # the cache command finds the cache where the run put it (relative to this folder)
    proc = _run([str(bin_ / "shipstudy-cache"), "info"], work)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith(f"cache {work / 'results' / '.cache'}: 1 namespace(s)")
    assert "(installed)" in proc.stdout  # the wheel's fingerprint is the checkout's
    proc = _run([str(bin_ / "shipstudy-run"), "+sweep.vo=[1,2]", "name=bad"], work)
    assert proc.returncode == 2 and "sweep.vo=" in proc.stderr, proc.stderr
    assert not (work / "results" / "bad").exists()


def test_the_readme_duckdb_example_runs(tmp_path, monkeypatch, capsys):
    """The README's DuckDB query, as written, on a small paper study in ``results/paper``; its
    peaks are the pandas maxima of the same columns."""
    duckdb = pytest.importorskip("duckdb")
    spec = spec_for(
        [
            f"results_dir={tmp_path / 'results'}",
            "study=paper",
            "name=paper",  # the README's folder (a changed grid would add a digest)
            "study.experiments.speed_sweep.sweep.v0_norm.num=6",
            "study.experiments.speed_mass_ratio_map.sweep.v0_norm.num=4",
            "study.experiments.speed_mass_ratio_map.sweep.mass_ratio.num=2",
            "study.experiments.mass_ratio_sweep.sweep.v0_norm.num=6",
            "solver.tau_num=11",
            "runner.n_jobs=1",
        ]
    )
    summary = run_study(spec).summary
    block = README.split("## Reading the results", 1)[1].split("```python", 1)[1]
    code = "import duckdb" + block.split("import duckdb", 1)[1].split("```", 1)[0]
    query = re.search(r'duckdb\.sql\("""(.*?)"""\)', code, re.S).group(1)
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})  # noqa: S102 - our own README
    assert "z_peak" in capsys.readouterr().out
    got = duckdb.sql(query).df().fillna(-1.0)
    summary["z_peak"] = summary[["z_max_norm", "z_max_norm_free"]].max(axis=1)
    want = (
        summary.groupby(["model", "mass_ratio"], dropna=False)["z_peak"]
        .max()
        .reset_index()
        .fillna(-1.0)
        .sort_values(["model", "mass_ratio"])
    )
    got = got.sort_values(["model", "mass_ratio"])
    assert got["model"].tolist() == want["model"].tolist()
    pd.testing.assert_series_equal(  # the same float64 maxima: exact
        got["z_peak"].reset_index(drop=True), want["z_peak"].reset_index(drop=True)
    )
