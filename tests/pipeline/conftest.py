"""Helpers: compose the real config tree with Hydra's compose API, and run the real CLI (in a
process of its own, :func:`run_cli`, or in this one, :func:`cli`)."""

from __future__ import annotations

import contextlib
import importlib
import io
import os
import signal
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

import pytest

from pipeline.config import PROJECT_ROOT, compose_study
from pipeline.config import compose as compose_cfg

CONF = PROJECT_ROOT / "conf"
spec_for = compose_study
__all__ = ["CONF", "cli", "compose_cfg", "config_error", "spec_for", "run_cli"]


def run_cli(
    args: list[str], module: str = "pipeline.run", cwd: Path | None = None, timeout: float = 600
) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    env.pop("HYDRA_FULL_ERROR", None)
    return subprocess.run(
        [sys.executable, "-m", module, *args],
        capture_output=True,
        text=True,
        cwd=cwd or PROJECT_ROOT,
        env=env,
        timeout=timeout,
    )


#: The console scripts' entry points, by the module ``python -m`` runs.
_MAINS = {
    "pipeline.run": "pipeline.run",
    "pipeline.report": "pipeline.report.cli",
    "pipeline.cache": "pipeline.cache.cli",
}


def cli(
    args: Sequence[str], module: str = "pipeline.run", cwd: Path | None = None
) -> subprocess.CompletedProcess:
    """``python -m <module> <args>`` run in this process: the command line's own ``main()``
    (its argument parsing, :func:`pipeline.compose.check_command_line`, ``@hydra.main`` with
    its multirun launcher and callbacks, the one-line errors and exit codes) with ``sys.argv``
    set as the interpreter sets it, stdout and stderr (the run's ``[shipstudy]`` log lines
    too) captured, and the exit code of its ``SystemExit`` (0 when it returns). What only a
    process of its own shows -- the interpreter's start, the imports, signals, the console
    scripts -- is the subject of the tests that use :func:`run_cli` or the scripts (one per
    way in); a process costs ~2.5 CPU-s in imports alone, this ~0.1-0.5 CPU-s a composition.

    Hydra's process-wide state is left as it was found (GlobalHydra cleared, HydraConfig
    unset), and so are ``sys.argv``, the SIGTERM handler, the working folder and the report's
    list of a multirun's jobs."""
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.hydra_config import HydraConfig

    main = importlib.import_module(_MAINS[module]).main
    run = sys.modules.get("pipeline.run")  # imported by the run's main, or not used
    # the run's log handler on stderr, made once per process: pointed at this call's stderr
    handler = run.stderr_handler() if run is not None else None
    jobs = getattr(sys.modules.get("pipeline.report.cli"), "_JOBS", [])  # a multirun's reports
    out, err = io.StringIO(), io.StringIO()
    saved = (sys.argv, signal.getsignal(signal.SIGTERM), os.getcwd())
    stream = handler.setStream(err) if handler is not None else None
    full_error = os.environ.pop("HYDRA_FULL_ERROR", None)
    sys.argv = [f"{module.replace('.', '/')}.py", *args]
    jobs.clear()
    code = 0
    try:
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                main()
            except SystemExit as exit_:
                code = exit_.code if isinstance(exit_.code, int) else (exit_.code is not None)
    finally:
        sys.argv = saved[0]
        signal.signal(signal.SIGTERM, saved[1])
        os.chdir(saved[2])
        if handler is not None:
            handler.setStream(stream)
        if full_error is not None:
            os.environ["HYDRA_FULL_ERROR"] = full_error
        jobs.clear()
        GlobalHydra.instance().clear()
        HydraConfig.instance().cfg = None
    return subprocess.CompletedProcess(
        ["python", "-m", module, *args], int(code), out.getvalue(), err.getvalue()
    )


@pytest.fixture
def results(tmp_path: Path) -> Path:
    return tmp_path / "results"


def config_error(overrides: list[str]) -> str | None:
    """What the command line says of ``overrides``, in-process: the one line after
    ``shipstudy: invalid configuration: `` (composition and the closed schema as
    ``pipeline.compose`` checks them, then the values), or None when the configuration is valid.
    One composition: the values are checked on it without resolving the folder's name first
    (which needs a second; the name only names a folder, and every value is checked before it)."""
    from pipeline.compose import compose_checked
    from pipeline.config import ConfigError, load_study

    found = compose_checked(overrides)
    if isinstance(found, str):
        return found
    try:
        load_study(found.cfg)
    except ConfigError as err:
        return str(err)
    return None
