"""Helpers: compose the real config tree with Hydra's compose API, and run the real CLI."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

from pipeline import schema  # noqa: F401  (registers the structured-config schema)
from pipeline.config import PROJECT_ROOT, load_study

CONF = PROJECT_ROOT / "conf"


def compose_cfg(overrides: list[str]):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(config_name="config", overrides=overrides)


def spec_for(overrides: list[str]):
    return load_study(compose_cfg(overrides))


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
