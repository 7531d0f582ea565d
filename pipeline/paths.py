"""Where the configs are found and where a study's results live, from the composed config
alone (no physics, no solver).

Shared by the run stage and the report stage, so that ``pipeline.report`` needs nothing of
``shipmodel`` to find its input, and both derive the same folder from the same overrides.

The folder's default name identifies the configuration: the study's name (or
``<load.label>-<sweep.label>``) alone when the result-relevant config is the one its
``study``, ``load`` and ``sweep`` options compose to with every other default; else that
name, ``-`` and the first 8 hex digits of the BLAKE2b digest of the result-relevant config
(:func:`config_digest`). Result-relevant: everything but ``name``, ``results_dir``,
``runner``, ``report`` and ``hydra`` (and, with a study, the top-level ``load``, ``sweep``
and ``timeseries`` that the study replaces). A job of a Hydra
multirun lands in ``<name>/<its overrides>`` (:func:`job_subdir`), ``<name>`` defaulting to
``<base>-multirun``. A run replaces what an earlier run of the same ``name`` left that it
does not write itself (:func:`stale_outputs`): a multirun, once all its jobs are done
(:class:`StaleJobs`), the job folders of an earlier multirun that it did not write, the
index of their reports and a single run's files; a single run, the job folders of an
earlier multirun.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import shutil
import sys
from collections.abc import Collection, Mapping
from dataclasses import dataclass
from importlib.util import find_spec
from pathlib import Path
from typing import Any

from hydra.core.utils import JobReturn, JobStatus
from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

__all__ = [
    "REPORT_OUTPUTS",
    "RUN_OUTPUTS",
    "INDEX_OUTPUTS",
    "JobFolder",
    "StaleJobs",
    "stale_outputs",
    "remove_outputs",
    "CONFIG_MODULE",
    "CONFIG_PATH",
    "PROJECT_ROOT",
    "remove_report_outputs",
    "base_dir",
    "is_checkout",
    "GROUPS",
    "NOT_RESULTS",
    "study_name",
    "results_dir",
    "result_config",
    "config_digest",
    "job_subdir",
    "resolve_name",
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
#: The config groups whose options the base name already says (any other group's option,
#: ``ship=...`` or ``solver=...``, adds the digest like a value override).
GROUPS = ("study", "load", "sweep")
#: Top-level keys that never change a result: they do not enter the folder's name.
NOT_RESULTS = ("name", "results_dir", "runner", "report", "hydra")


def result_config(cfg: DictConfig) -> dict[str, Any]:
    """The resolved config less the keys that cannot change a result (:data:`NOT_RESULTS`;
    with a study, also the top-level ``load``, ``sweep`` and ``timeseries`` it replaces)."""
    tree = OmegaConf.to_container(cfg, resolve=True)
    assert isinstance(tree, dict)
    drop = set(NOT_RESULTS)
    if tree.get("study") is not None:
        drop |= {"load", "sweep", "timeseries"}
    return {k: v for k, v in tree.items() if k not in drop}


def config_digest(cfg: DictConfig) -> str:
    """BLAKE2b (8 bytes, hex) of the canonical JSON of :func:`result_config`."""
    text = json.dumps(result_config(cfg), sort_keys=True, default=str)
    return hashlib.blake2b(text.encode(), digest_size=8).hexdigest()


def _base(cfg: DictConfig) -> str:
    if cfg.study is not None:
        return str(cfg.study.name)
    return f"{cfg.load.label}-{cfg.sweep.label}"


def _hydra_choices() -> Mapping[str, Any] | None:
    """The group options of the running Hydra job, or None outside ``@hydra.main``."""
    from hydra.core.hydra_config import HydraConfig

    if not HydraConfig.initialized():
        return None
    return dict(HydraConfig.get().runtime.choices)


def _multirun() -> bool:
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    return HydraConfig.initialized() and HydraConfig.get().mode == RunMode.MULTIRUN


def _reference(choices: Mapping[str, Any]) -> DictConfig:
    """The config the study, load and sweep options alone compose to."""
    from hydra import compose
    from hydra.core.global_hydra import GlobalHydra

    from .entry import compose as compose_tree

    overrides = [f"{g}={choices[g]}" for g in GROUPS if choices.get(g) is not None]
    if GlobalHydra.instance().is_initialized():
        from hydra.core.hydra_config import HydraConfig

        if HydraConfig.initialized() and HydraConfig.get().searchpath:
            # a user's folder given as hydra.searchpath (--config-dir is in the global one)
            paths = ",".join(f"'{p}'" for p in HydraConfig.get().searchpath)
            overrides.append(f"hydra.searchpath=[{paths}]")
        return compose(config_name="config", overrides=overrides)
    return compose_tree(overrides)


def study_name(
    cfg: DictConfig, choices: Mapping[str, Any] | None = None, multirun: bool | None = None
) -> str:
    """``name``, or else the name that identifies the configuration (the module's docstring).

    Parameters
    ----------
    cfg : the composed config
    choices : the group options it was composed from (``hydra.runtime.choices``); by default
        those of the running Hydra job. Without them the digest is always appended.
    multirun : a job of a Hydra multirun (its subfolder names its overrides, so the name is
        ``<base>-multirun``); by default, whether the running Hydra job is one
    """
    if cfg.name is not None:
        return str(cfg.name)
    base = _base(cfg)
    if _multirun() if multirun is None else multirun:
        return f"{base}-multirun"  # each job's subfolder (job_subdir) names its overrides
    choices = _hydra_choices() if choices is None else choices
    if choices is not None and result_config(_reference(choices)) == result_config(cfg):
        return base
    return f"{base}-{config_digest(cfg)[:8]}"


def resolve_name(
    cfg: DictConfig, choices: Mapping[str, Any] | None = None, multirun: bool | None = None
) -> DictConfig:
    """Set ``cfg.name`` to :func:`study_name` (so that the resolved config records it)."""
    if cfg.name is None:
        cfg.name = study_name(cfg, choices, multirun)
    return cfg


def job_subdir() -> str:
    """A multirun job's subfolder, named by its overrides (``hydra.job.override_dirname``,
    less the run-wide keys of ``config.yaml``); "" outside a multirun."""
    if not _multirun():
        return ""
    from hydra.core.hydra_config import HydraConfig

    hc = HydraConfig.get()
    name = hc.job.override_dirname or f"job{hc.job.num}"
    return name.replace("/", "_")


def is_checkout(root: Path = PROJECT_ROOT) -> bool:
    """Whether ``pipeline`` runs from a checkout (its folder beside ``pyproject.toml`` and
    ``conf/config.yaml``) rather than from an installed wheel (site-packages)."""
    return (root / "pyproject.toml").is_file() and (root / "conf" / "config.yaml").is_file()


def base_dir() -> Path:
    """What a relative ``results_dir`` is relative to: the project root in a checkout (an
    editable install or ``python -m`` from the clone), the current directory for an installed
    package (never site-packages, never Hydra's run folder)."""
    return PROJECT_ROOT if is_checkout() else Path.cwd()


def results_dir(cfg: DictConfig, project_root: Path | None = None) -> Path:
    """``results_dir``, absolute, or relative to ``project_root`` (default :func:`base_dir`)."""
    path = Path(str(cfg.results_dir)).expanduser()
    if path.is_absolute():
        return path
    return (base_dir() if project_root is None else project_root) / path


#: What the report stage writes into a study folder (a run removes them with its results).
REPORT_OUTPUTS = ("figures", "tables", "report.md", "report.html")


def remove_report_outputs(folder: Path) -> None:
    """Remove a report built from earlier results (figures/, tables/, report.md, .html)."""
    for name in REPORT_OUTPUTS:
        path = folder / name
        if path.is_dir():
            shutil.rmtree(path)
        else:
            path.unlink(missing_ok=True)


#: What a run writes into its folder (besides its temporary names, ``.run-*`` and ``.*.tmp``).
RUN_OUTPUTS = (
    "summary.parquet",
    "timeseries.parquet",
    "loads.parquet",
    "load_timeseries.parquet",
    "hull_sections.parquet",
    "hull_frequencies.parquet",
    "config.yaml",
    "run.log",
)
#: What the report of a multirun writes into the multirun's folder, beside the job folders.
INDEX_OUTPUTS = ("index.md", "index.html")


def _is_job_folder(path: Path) -> bool:
    """A folder a multirun's job wrote (its ``summary.parquet`` or ``config.yaml``)."""
    return (
        path.is_dir()
        and not path.name.startswith(".")
        and any((path / name).is_file() for name in ("summary.parquet", "config.yaml"))
    )


def stale_outputs(parent: Path, jobs: Collection[str] | None) -> list[Path]:
    """What earlier runs of the name left in ``parent`` that a run now replacing them does
    not write: for a multirun (``jobs``, the subfolders its jobs wrote), the other job
    folders, the index of an earlier multirun's reports and the files of a single run of the
    same name; for a single run (``jobs`` None), every job folder of an earlier multirun and
    its index. Only what shipstudy writes counts: a folder without a ``summary.parquet`` or
    ``config.yaml``, or a hidden one (``.cache``, ``.locks``), is never part of it."""
    if not parent.is_dir():
        return []
    out = [p for p in sorted(parent.iterdir()) if _is_job_folder(p)]
    if jobs is not None:
        out = [p for p in out if p.name not in set(jobs)]
        out += [parent / n for n in (*RUN_OUTPUTS, *REPORT_OUTPUTS) if (parent / n).exists()]
    out += [parent / n for n in INDEX_OUTPUTS if (parent / n).exists()]
    return out


def remove_outputs(path: Path) -> None:
    """Remove one entry of :func:`stale_outputs`: a file, or a job folder's run and report
    outputs (the folder itself when nothing else is left in it: a file a user put there
    stays)."""
    if not path.is_dir():
        path.unlink(missing_ok=True)
        return
    remove_report_outputs(path)
    for name in RUN_OUTPUTS:
        (path / name).unlink(missing_ok=True)
    for tmp in [*path.glob(".run-*"), *path.glob(".*.tmp")]:
        shutil.rmtree(tmp) if tmp.is_dir() else tmp.unlink(missing_ok=True)
    if not any(path.iterdir()):
        path.rmdir()


@dataclass(frozen=True)
class JobFolder:
    """What a run's Hydra job returns: its study folder ``parent``, its job subfolder ``sub``
    ("" outside a multirun) and the results folder holding the locks."""

    results: Path
    parent: Path
    sub: str


class StaleJobs(Callback):
    """Hydra callback (``hydra.callbacks`` in ``conf/config.yaml``): once every job of a
    multirun of the run stage has completed, remove from each of its study folders the
    outputs of earlier runs of the same ``name`` that it did not write
    (:func:`stale_outputs`), each under the lock a run of that folder takes, and say so on
    stderr. A multirun that fails or is interrupted stops before this: the earlier results
    stay as they were. The report's jobs return no :class:`JobFolder`: nothing to do."""

    def __init__(self) -> None:
        self.jobs: list[JobFolder] = []

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        self.jobs = []

    def on_job_end(self, config: DictConfig, job_return: JobReturn, **kwargs: Any) -> None:
        if job_return.status == JobStatus.COMPLETED:
            value = job_return.return_value
            if isinstance(value, JobFolder) and value.sub:
                self.jobs.append(value)

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        by: dict[Path, list[JobFolder]] = {}
        for job in self.jobs:
            by.setdefault(job.parent, []).append(job)
        for parent, jobs in by.items():
            replace_stale(jobs[0].results, parent, {j.sub for j in jobs}, hold_parent=True)
        self.jobs = []


def replace_stale(
    results: Path, parent: Path, jobs: Collection[str] | None, hold_parent: bool = False
) -> list[Path]:
    """Remove :func:`stale_outputs` of ``parent`` (``jobs``: the job subfolders a multirun
    wrote, None for a single run), each job folder under its run's lock and, with
    ``hold_parent``, the folder's own files under the folder's (what another run is writing
    is left, and said so); print one line naming what went."""
    from .run import Busy, folder_lock  # the run stage's lock (not imported by the report)

    removed: list[Path] = []
    busy: list[str] = []

    def remove(path: Path, lock: Path | None) -> None:
        try:
            with folder_lock(lock, results) if lock else contextlib.nullcontext():
                remove_outputs(path)
        except Busy:
            busy.append(path.name)
            return
        removed.append(path)

    for path in stale_outputs(parent, jobs):
        remove(path, path if path.is_dir() else (parent if hold_parent else None))
    what = "multirun" if jobs is not None else "run"
    if removed:
        names = ", ".join(p.name for p in removed)
        print(
            f"[shipstudy] removed from {parent} what an earlier run of this name left and "
            f"this {what} did not write: {names}",
            file=sys.stderr,
        )
    if busy:
        print(
            f"[shipstudy] left in {parent}, another run is writing them: {', '.join(busy)}",
            file=sys.stderr,
        )
    return removed
