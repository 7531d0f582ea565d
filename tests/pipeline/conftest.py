"""Helpers: compose the real config tree with Hydra's compose API, and run the real CLI."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from pipeline.config import PROJECT_ROOT, compose_study
from pipeline.config import compose as compose_cfg

CONF = PROJECT_ROOT / "conf"
spec_for = compose_study
__all__ = ["CONF", "compose_cfg", "config_error", "spec_for", "run_cli"]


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
