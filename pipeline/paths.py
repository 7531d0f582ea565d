"""Where the configs are found and where a study's results live, from the composed config alone
(no physics, no solver).

Shared by the run stage and the report stage, so that ``pipeline.report`` needs nothing of
``shipmodel`` to find its input.
"""

from __future__ import annotations

from importlib.util import find_spec
from pathlib import Path

from omegaconf import DictConfig

__all__ = [
    "CONFIG_MODULE",
    "CONFIG_PATH",
    "PROJECT_ROOT",
    "base_dir",
    "is_checkout",
    "study_name",
    "results_dir",
]

#: The config tree as a package: the checkout's ``conf/`` is installed as ``shipstudy_conf``
#: (package data, see ``setup.py``), in an editable install and in a wheel alike.
CONFIG_MODULE = "shipstudy_conf"
#: The project root of a checkout (the folder holding ``pyproject.toml`` and ``conf/``).
PROJECT_ROOT = Path(__file__).resolve().parents[1]

#: ``config_path`` of the entry points: Hydra's package search path, which resolves however
#: the app is started (``python -m``, a console script, a wheel run from any folder); in a
#: checkout that was never installed (no ``shipstudy_conf`` to import), ``conf/`` itself.
CONFIG_PATH = f"pkg://{CONFIG_MODULE}" if find_spec(CONFIG_MODULE) else str(PROJECT_ROOT / "conf")


def is_checkout(root: Path = PROJECT_ROOT) -> bool:
    """Whether ``pipeline`` runs from a checkout (its folder beside ``pyproject.toml`` and
    ``conf/config.yaml``) rather than from an installed wheel (site-packages)."""
    return (root / "pyproject.toml").is_file() and (root / "conf" / "config.yaml").is_file()


def base_dir() -> Path:
    """What a relative ``results_dir`` is relative to: the project root in a checkout (an
    editable install or ``python -m`` from the clone), the current directory for an installed
    package (never site-packages, never Hydra's run folder)."""
    return PROJECT_ROOT if is_checkout() else Path.cwd()


def study_name(cfg: DictConfig) -> str:
    """``name``, or else the study's name, or else ``<load.label>-<sweep.label>``."""
    if cfg.name is not None:
        return str(cfg.name)
    if cfg.study is not None:
        return str(cfg.study.name)
    return f"{cfg.load.label}-{cfg.sweep.label}"


def results_dir(cfg: DictConfig, base: Path | None = None) -> Path:
    """``results_dir``, absolute, or relative to ``base`` (default :func:`base_dir`)."""
    path = Path(str(cfg.results_dir)).expanduser()
    if path.is_absolute():
        return path
    return (base_dir() if base is None else base) / path
