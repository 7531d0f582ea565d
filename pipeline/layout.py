"""Where things are: the project root, the config tree, and the names of the files a study
folder holds (a leaf: it imports nothing of the pipeline, nor Hydra).

The run stage and the report stage find the same folders and write the same names from here;
:mod:`pipeline.naming` derives a study's folder from the composed config.
"""

from __future__ import annotations

from importlib.util import find_spec
from pathlib import Path

__all__ = [
    "PROJECT_ROOT",
    "CONFIG_MODULE",
    "CONFIG_PATH",
    "is_checkout",
    "base_dir",
    "RUN_OUTPUTS",
    "REPORT_OUTPUTS",
    "INDEX_OUTPUTS",
    "HULL_FILES",
    "RADIATION_FILES",
]

#: The project root of a checkout (the folder holding ``pyproject.toml`` and ``conf/``).
PROJECT_ROOT = Path(__file__).resolve().parents[1]
#: The config tree as a package: the checkout's ``conf/`` is installed as ``shipstudy_conf``
#: (package data, see ``setup.py``), in an editable install and in a wheel alike.
CONFIG_MODULE = "shipstudy_conf"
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


#: The hull tables' file names, beside ``summary.parquet`` (ships given by their hull).
HULL_FILES: tuple[str, str, str] = (
    "hull_sections.parquet",
    "hull_frequencies.parquet",
    "hull_coefficients.parquet",
)
#: The Cummins models' file names, beside ``summary.parquet`` (studies with Cummins cases).
RADIATION_FILES: tuple[str, str] = ("radiation_models.parquet", "radiation_curves.parquet")
#: What a run writes into its folder (besides its temporary names, ``.run-*`` and ``.*.tmp``).
RUN_OUTPUTS: tuple[str, ...] = (
    "summary.parquet",
    "timeseries.parquet",
    "loads.parquet",
    "load_timeseries.parquet",
    *HULL_FILES,
    *RADIATION_FILES,
    "config.yaml",
    "run.log",
)
#: What the report stage writes into a study folder (a run removes them with its results).
REPORT_OUTPUTS: tuple[str, ...] = ("figures", "tables", "report.md", "report.html")
#: What the report of a multirun writes into the multirun's folder, beside the job folders.
INDEX_OUTPUTS: tuple[str, ...] = ("index.md", "index.html")
