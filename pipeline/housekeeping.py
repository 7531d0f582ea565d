"""What earlier runs of a name left that a new run does not write: found, and removed under
the runs' locks (the single run's own step, and a Hydra callback for a multirun).

A run replaces what an earlier run of the same ``name`` left that it does not write itself
(:func:`stale_outputs`): a multirun, once all its jobs are done (:class:`StaleJobs`), the job
folders of an earlier multirun that it did not write, the index of their reports and a single
run's files; a single run, the job folders of an earlier multirun.
"""

from __future__ import annotations

import contextlib
import shutil
import sys
from collections.abc import Collection
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hydra.core.utils import JobReturn, JobStatus
from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from .fsio import Busy, folder_lock, remove_report_outputs
from .layout import INDEX_OUTPUTS, REPORT_OUTPUTS, RUN_OUTPUTS

__all__ = ["JobFolder", "StaleJobs", "remove_outputs", "replace_stale", "stale_outputs"]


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


def replace_stale(
    results: Path, parent: Path, jobs: Collection[str] | None, hold_parent: bool = False
) -> list[Path]:
    """Remove :func:`stale_outputs` of ``parent`` (``jobs``: the job subfolders a multirun
    wrote, None for a single run), each job folder under its run's lock and, with
    ``hold_parent``, the folder's own files under the folder's (what another run is writing
    is left, and said so); print one line naming what went."""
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
