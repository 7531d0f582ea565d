"""``python -m pipeline.run [overrides]``: compose, check, expand, solve, write.

Thin Hydra entry point over :func:`run_study`, which tests call without Hydra. Exit codes:
0 success; 1 a Hydra composition error, or the results could not be written (a full disk:
the previous results stay intact); 2 invalid configuration (one line on stderr, nothing
written); 3 the run completed but some cases failed (the closing log line gives their
number); 4 another run of the same ``name`` holds its folder (refused); 5 the Dask scheduler
of ``runner.address`` could not be reached (nothing solved); 130 Ctrl-C (143 SIGTERM): every
chunk that had arrived is kept in the cache (the message says how many cases the cache holds),
the workers are stopped.
"""

from __future__ import annotations

import ctypes
import errno
import functools
import gc
import logging
import os
import shutil
import signal
import subprocess
import sys
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

import hydra
import pandas as pd
import pyarrow as pa
from omegaconf import DictConfig

import shipmodel

from . import schema  # noqa: F401  (registers the structured-config schema)
from .bem_store import DiskStore
from .cache import solver_fingerprint
from .compose import check_command_line
from .config import load_study
from .cummins import radiation_outputs
from .errors import (
    EXIT_BUSY,
    EXIT_CONFIG,
    EXIT_FAILED_CASES,
    EXIT_SCHEDULER,
    EXIT_WRITE,
    ConfigError,
)
from .expand import expand_cases
from .fsio import Busy, commit, folder_lock, remove_report_outputs, stage_table, stage_text
from .housekeeping import JobFolder, replace_stale
from .hull import hull_outputs
from .layout import CONFIG_PATH, HULL_FILES, PROJECT_ROOT, RADIATION_FILES, REPORT_OUTPUTS
from .naming import job_subdir, resolve_name, results_dir
from .runner import Interrupted, SchedulerUnreachable, Solving, hull_pool, solve_cases
from .spec import StudySpec
from .tables import load_series_schema, loads_schema, summary_schema, timeseries_schema

__all__ = [
    "Busy",
    "folder_lock",
    "RunResult",
    "run_study",
    "execute",
    "main",
    "remove_report_outputs",
    "REPORT_OUTPUTS",
    "EXIT_CONFIG",
    "EXIT_FAILED_CASES",
    "EXIT_BUSY",
    "EXIT_WRITE",
    "EXIT_SCHEDULER",
    "bem_store",
    "git_commit",
    "hull_pool",
    "stderr_handler",
]

log = logging.getLogger("shipstudy")


@dataclass
class RunResult:
    """What a run produced: the folder, the counts (``solved``, ``cached``, ``failed``), the
    wall time [s] and the smaller tables; :attr:`summary` is read from ``summary.parquet``
    when asked for (a large study's summary is never held in memory by the run)."""

    folder: Path
    counts: dict[str, int]
    wall_s: float
    timeseries: pd.DataFrame | None = None
    loads: pd.DataFrame | None = None
    load_timeseries: pd.DataFrame | None = None

    @functools.cached_property
    def summary(self) -> pd.DataFrame:
        """``summary.parquet`` of the run, as a DataFrame."""
        return pd.read_parquet(self.folder / "summary.parquet")


def stderr_handler() -> logging.Handler:
    """The run's log handler on stderr (``[shipstudy] ...`` lines), made once per process;
    progress lines marked ``file_only`` (a terminal shows the bar; ``runner.progress=false``)
    go to ``run.log`` only."""
    for h in log.handlers:
        if getattr(h, "_shipstudy", False):
            return h
    stream = logging.StreamHandler(sys.stderr)
    stream.setFormatter(logging.Formatter("[shipstudy] %(message)s"))
    stream.addFilter(lambda record: not getattr(record, "file_only", False))
    stream._shipstudy = True  # type: ignore[attr-defined]
    log.addHandler(stream)
    return stream


def bem_store(results: Path, cache: bool) -> DiskStore | None:
    """The panel code's store of a run: ``<results_dir>/.cache/bem`` (None with
    ``runner.cache=false``: every hull solved again)."""
    return DiskStore(results / ".cache" / "bem") if cache else None


def _setup_logging(folder: Path, path: Path) -> logging.Handler:
    log.setLevel(logging.INFO)
    log.propagate = False
    stderr_handler()
    folder.mkdir(parents=True, exist_ok=True)
    fh = logging.FileHandler(path, mode="w")  # renamed to run.log once the run succeeds
    fh.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
    log.addHandler(fh)
    return fh


def git_commit() -> str:
    """The project's git commit, or ``unknown``."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=PROJECT_ROOT,
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        )
        return out.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _metadata(spec: StudySpec, run_id: str) -> dict[str, str]:
    return {
        "shipstudy.run_id": run_id,
        "shipstudy.config": spec.config_yaml,
        "shipstudy.version": shipmodel.__version__,
        "shipstudy.git_commit": git_commit(),
        "shipstudy.solver_fingerprint": solver_fingerprint(),
        "shipstudy.units": spec.ship.units,
        "shipstudy.mass_reference": spec.mass_reference,
        "shipstudy.study": spec.name,
    }


#: Case rows per row group of ``summary.parquet``, each written as soon as its cases are in
#: (:mod:`pipeline.windows`): the memory of the write stage.
SUMMARY_ROWS = 65536


def _release_memory() -> None:
    """Hand the memory freed by the expansion (many small temporaries) back to the system,
    so that the workers' memory adds to a smaller parent (glibc's ``malloc_trim``, and the
    pages Arrow's allocator keeps for reuse: over 100 MB after 10^6 cases' string columns)."""
    gc.collect()
    pa.default_memory_pool().release_unused()
    try:
        ctypes.CDLL(None).malloc_trim(0)
    except (AttributeError, OSError):  # not glibc
        pass


def _light_workers() -> None:
    """Send this package's functions to the workers by value (cloudpickle, which loky and Dask
    pickle with), so that a worker imports what the chunk solver uses (numpy, scipy,
    :mod:`shipmodel`) and not what the package imports besides (pandas, pyarrow, Hydra):
    about 110 MB less per worker. The function is pickled once a run (``pipeline.chunks``)."""
    import importlib

    for name in ("joblib.externals.cloudpickle", "cloudpickle"):
        try:
            importlib.import_module(name).register_pickle_by_value(sys.modules[__package__])
        except ImportError:
            continue


def run_study(spec: StudySpec, job_subdir: str = "") -> RunResult:
    """Expand the study into cases, solve them, and write ``summary.parquet``,
    ``timeseries.parquet`` (when an experiment keeps series), ``loads.parquet`` and
    ``load_timeseries.parquet`` (several-loads cases), ``config.yaml`` and ``run.log`` into
    ``<results_dir>/<name>[/<job_subdir>]``.

    Every file is first written under a temporary name; they are renamed into place only
    when all are written, so that a failure (a full disk, Ctrl-C) leaves the previous results
    of the folder as they were.

    Raises
    ------
    Busy
        Another run holds the folder's lock.
    Interrupted
        Ctrl-C once the cases were expanded (every chunk that had arrived is in the cache).
    SchedulerUnreachable
        ``runner=dask`` with a ``runner.address`` that does not answer.
    OSError
        A file could not be written (``errno.ENOSPC``: the disk is full).
    """
    start = time.perf_counter()
    folder = spec.folder / job_subdir if job_subdir else spec.folder
    with folder_lock(folder, spec.results_dir):
        table, load_table = expand_cases(spec)
        # the log is staged like every other file: a run that fails leaves the run.log of
        # the results it leaves intact (its own lines went to stderr)
        log_tmp = folder / f".run.log.{uuid.uuid4().hex[:12]}.tmp"
        handler = _setup_logging(folder, log_tmp)
        staged: list[tuple[Path, Path]] = []
        try:
            result = _run_locked(spec, folder, table, load_table, staged, start)
            handler.flush()
            os.replace(log_tmp, folder / "run.log")  # its handle follows: nothing is lost
            return result
        finally:
            for tmp, _ in staged:
                tmp.unlink(missing_ok=True)
            log.removeHandler(handler)
            handler.close()
            log_tmp.unlink(missing_ok=True)


def _run_locked(
    spec: StudySpec,
    folder: Path,
    table: pd.DataFrame,
    load_table: pd.DataFrame,
    staged: list[tuple[Path, Path]],
    start: float,
) -> RunResult:
    log.info(
        "study %s: %d experiment(s), %d cases -> %s",
        spec.name,
        len(spec.experiments),
        len(table),
        folder,
    )
    # left by a run killed mid-write (the lock says no other run is writing here)
    for stale in folder.glob(".*.parquet.*.tmp"):
        stale.unlink(missing_ok=True)
    for stale in folder.glob(".run.log.*.tmp"):
        if not any(getattr(h, "baseFilename", None) == str(stale) for h in log.handlers):
            stale.unlink(missing_ok=True)  # another's, killed; not this run's own
    for stale in folder.glob(".run-*"):  # an earlier version's scratch store
        shutil.rmtree(stale, ignore_errors=True)
    series_ids = set(table.loc[table["timeseries"], "case_id"])
    if len(table) > SUMMARY_ROWS:  # a small expansion frees little; a full gc costs ~0.1 s
        _release_memory()
    _light_workers()
    solving = solve_cases(table, spec, series_ids, load_table, SUMMARY_ROWS)
    try:
        return _write_results(spec, folder, table, load_table, solving, series_ids, staged, start)
    except KeyboardInterrupt as err:  # anywhere in the run: what arrived is kept, and said
        if isinstance(err, Interrupted):
            raise
        raise solving.interrupted() from None
    finally:
        solving.close()


def _write_results(
    spec: StudySpec,
    folder: Path,
    table: pd.DataFrame,
    load_table: pd.DataFrame,
    solved: Solving,
    series_ids: set[str],
    staged: list[tuple[Path, Path]],
    start: float,
) -> RunResult:
    # every file of this run carries its id: the report refuses files of different runs
    meta = _metadata(spec, uuid.uuid4().hex)
    units = spec.ship.units
    remove: list[Path] = []

    def stage(name: str, parts, arrow_schema) -> None:
        path = folder / name
        staged.append((stage_table(parts, arrow_schema, path, meta), path))

    # the summary first: its row groups are written as the cases arrive (the solve runs
    # while it is staged); the other tables are complete once it is
    columns = summary_schema(units, hull="hull_id" in table, radiation="radiation" in table)
    stage("summary.parquet", solved.summary_parts(columns), columns)
    counts = solved.counts
    for _, row in solved.failed.head(10).iterrows():
        log.warning("case %s failed: %s", row["case_id"], row["message"])

    ts = loads = load_ts = None
    if series_ids:
        pairs = table.loc[table["timeseries"], ["case_id", "experiment"]]
        ts = pairs.merge(solved.series, on="case_id", how="left")
        stage("timeseries.parquet", ts, timeseries_schema(units))
    else:
        remove.append(folder / "timeseries.parquet")
    if solved.loads is not None:
        loads = load_table.merge(solved.loads, on=["case_id", "load"], how="left")
        stage("loads.parquet", loads, loads_schema(units))
    else:
        remove.append(folder / "loads.parquet")
    if solved.load_series is not None:
        several = table["case_id"].isin(load_table["case_id"])
        pairs = table.loc[table["timeseries"] & several, ["case_id", "experiment"]]
        load_ts = pairs.merge(solved.load_series, on="case_id", how="inner")
        stage("load_timeseries.parquet", load_ts, load_series_schema(units))
    else:
        remove.append(folder / "load_timeseries.parquet")
    # ships from their hull: sections, a(w) ... E(w) (the panel code's through its store)
    hull = hull_outputs(spec, bem_store(spec.results_dir, spec.runner.cache),
                        hull_pool(spec.runner.n_jobs))  # fmt: skip
    for name, df, arrow_schema in hull:
        stage(name, df, arrow_schema)
    if not hull:
        remove += [folder / name for name in HULL_FILES]
    radiation = radiation_outputs(spec)  # the Cummins models: realisations and curves
    for name, df, arrow_schema in radiation:
        stage(name, df, arrow_schema)
    if not radiation:
        remove += [folder / name for name in RADIATION_FILES]
    # the config asked for, and a comment when it was not followed (runner=dask, all cached)
    said = f"# every case was in the cache: {solved.no_scheduler}\n" if solved.no_scheduler else ""
    config = spec.config_yaml + said
    staged.append((stage_text(folder / "config.yaml", config), folder / "config.yaml"))
    # every file is written: now put them in place (renames, which a full disk cannot stop);
    # a report of the results replaced here would be stale
    remove_report_outputs(folder)
    for tmp, path in staged:
        commit(tmp, path)
    staged.clear()
    for path in remove:
        path.unlink(missing_ok=True)
    if folder == spec.folder:  # a single run replaces the job folders of a multirun
        replace_stale(spec.results_dir, folder, None)
    wall = time.perf_counter() - start
    n = len(table)
    log.info(
        "done: %d cases (%d solved, %d cached, %d failed) in %.2f s, %.0f cases/s",
        n,
        counts["solved"],
        counts["cached"],
        counts["failed"],
        wall,
        n / max(wall, 1e-9),
    )
    return RunResult(folder, counts, wall, ts, loads, load_ts)


def _on_sigterm(signum: int, frame: object) -> None:
    global _SIGNAL
    _SIGNAL = signum
    raise KeyboardInterrupt


_SIGNAL = signal.SIGINT


def execute(spec: StudySpec, job_subdir: str = "") -> int:
    """Run the study as the command line does: failures become one line on stderr and an
    exit code (see the module's docstring), never a traceback."""
    folder = spec.folder / job_subdir if job_subdir else spec.folder
    intact = f"the previous results in {folder} are intact"
    try:
        result = run_study(spec, job_subdir)
    except Busy as err:
        _say(
            f"another run is writing {err.folder} ({err.holder}): this one is refused; "
            "wait for it to finish or choose another name="
        )
        return EXIT_BUSY
    except Interrupted as err:
        kept = (
            f"{err.kept} of {err.total} cases are kept in the cache ({err.stored} solved by "
            "this run: every chunk that had arrived); run the same command again to resume"
            if err.cache
            else "nothing is kept (runner.cache=false); run again with the cache on to resume"
        )
        _say(f"interrupted: {kept}; {intact}")
        return 128 + _SIGNAL
    except KeyboardInterrupt:  # while the cases were expanded: nothing solved yet
        _say(f"interrupted before any case was solved: nothing new is in the cache; {intact}")
        return 128 + _SIGNAL
    except SchedulerUnreachable as err:
        _say(
            f"cannot reach the Dask scheduler at {err.address} ({err.reason}): nothing was "
            f"solved; {intact}; start the scheduler, or leave runner.address null for a local "
            "cluster"
        )
        return EXIT_SCHEDULER
    except OSError as err:
        if err.errno == errno.ENOSPC:
            where = f" ({err.filename})" if err.filename else ""
            _say(f"disk full while writing the results{where}: {intact}; free space, run again")
        else:
            _say(f"cannot write the results: {err}; {intact}")
        return EXIT_WRITE
    return EXIT_FAILED_CASES if result.counts["failed"] else 0


def _say(line: str) -> None:
    print(f"shipstudy: {line}", file=sys.stderr)


@hydra.main(version_base="1.3", config_path=CONFIG_PATH, config_name="config")
def _hydra_main(cfg: DictConfig) -> JobFolder:
    try:
        cfg = resolve_name(cfg)
        store = bem_store(results_dir(cfg), bool(cfg.runner.cache))
        spec = load_study(cfg, mapper=hull_pool(max(1, int(cfg.runner.n_jobs))), store=store)
    except ConfigError as err:
        print(f"shipstudy: invalid configuration: {err}", file=sys.stderr)
        sys.exit(EXIT_CONFIG)
    sub = job_subdir()
    code = execute(spec, sub)
    if code:
        sys.exit(code)
    # a multirun's jobs are collected by pipeline.housekeeping.StaleJobs (hydra.callbacks)
    return JobFolder(spec.results_dir, spec.folder, sub)


def main() -> None:
    """Console script ``shipstudy-run``."""
    signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        check_command_line()  # a composition error: one line, exit 2, before Hydra starts
        _hydra_main()
    except KeyboardInterrupt:  # before the run started (composing the config)
        _say("interrupted before the run started: nothing written")
        sys.exit(128 + _SIGNAL)


if __name__ == "__main__":
    main()
