"""Where a study's results live, from the composed config alone (no physics, no solver).

Shared by the run stage and the report stage, so that ``pipeline.report`` needs nothing of
``shipmodel`` to find its input.
"""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

__all__ = ["PROJECT_ROOT", "study_name", "results_dir"]

#: The project root (the folder holding ``conf/``): relative ``results_dir`` resolve here.
PROJECT_ROOT = Path(__file__).resolve().parents[1]


def study_name(cfg: DictConfig) -> str:
    """``name``, or else the study's name, or else ``<load.label>-<sweep.label>``."""
    if cfg.name is not None:
        return str(cfg.name)
    if cfg.study is not None:
        return str(cfg.study.name)
    return f"{cfg.load.label}-{cfg.sweep.label}"


def results_dir(cfg: DictConfig, project_root: Path = PROJECT_ROOT) -> Path:
    """``results_dir``, absolute or relative to the project root (never to Hydra's folder)."""
    path = Path(str(cfg.results_dir)).expanduser()
    return path if path.is_absolute() else project_root / path
