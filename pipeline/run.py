"""``python -m pipeline.run [overrides]``: compose, check, expand, solve, write.

Thin Hydra entry point over :func:`run_study`, which tests call without Hydra. Exit codes:
0 success, 2 invalid configuration (one line on stderr, nothing written), 3 the run completed
but some cases failed (the closing log line gives their number).
"""

from __future__ import annotations

import logging
import shutil
import sys
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

import hydra
import numpy as np
import pandas as pd
from omegaconf import DictConfig

import shipmodel

from . import schema  # noqa: F401  (registers the structured-config schema)
from .config import ConfigError, StudySpec, load_study
from .entry import check_command_line
from .expand import DECK_LOAD_FIELDS, expand_cases, parse_loads
from .paths import CONFIG_PATH, job_subdir, resolve_name
from .solve import solve_cases
from .tables import (
    atomic_write_text,
    git_commit,
    load_series_schema,
    loads_schema,
    summary_schema,
    timeseries_schema,
    write_table,
)

__all__ = [
    "RunResult",
    "run_study",
    "main",
    "remove_report_outputs",
    "REPORT_OUTPUTS",
    "EXIT_CONFIG",
    "EXIT_FAILED_CASES",
]

log = logging.getLogger("shipstudy")
EXIT_CONFIG = 2
EXIT_FAILED_CASES = 3


@dataclass
class RunResult:
    """What a run produced: the folder, the tables, the counts (``solved``, ``cached``,
    ``failed``) and the wall time [s]."""

    folder: Path
    summary: pd.DataFrame
    timeseries: pd.DataFrame | None
    counts: dict[str, int]
    wall_s: float
    loads: pd.DataFrame | None = None
    load_timeseries: pd.DataFrame | None = None


def _load_rows(table: pd.DataFrame) -> pd.DataFrame:
    """One row per (case row, load) of the several-loads cases: experiment and description."""
    rows = []
    for case_id, experiment, text in table[["case_id", "experiment", "loads"]].itertuples(
        index=False
    ):
        if not text:
            continue
        for i, ld in enumerate(parse_loads(text)):
            row = {"case_id": case_id, "experiment": experiment, "load": i}
            row.update({k: getattr(ld, k) for k in DECK_LOAD_FIELDS})
            rows.append(row)
    return pd.DataFrame(rows)


def _setup_logging(folder: Path) -> logging.Handler:
    log.setLevel(logging.INFO)
    log.propagate = False
    if not any(
        isinstance(h, logging.StreamHandler) and getattr(h, "_shipstudy", False)
        for h in log.handlers
    ):
        stream = logging.StreamHandler(sys.stderr)
        stream.setFormatter(logging.Formatter("[shipstudy] %(message)s"))
        stream._shipstudy = True  # type: ignore[attr-defined]
        log.addHandler(stream)
    folder.mkdir(parents=True, exist_ok=True)
    fh = logging.FileHandler(folder / "run.log", mode="w")
    fh.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
    log.addHandler(fh)
    return fh


#: What a report writes into a study folder: removed when a run replaces the folder's results.
REPORT_OUTPUTS = ("figures", "tables", "report.md", "report.html")


def remove_report_outputs(folder: Path) -> None:
    """Remove a report built from earlier results (figures/, tables/, report.md, .html)."""
    for name in REPORT_OUTPUTS:
        path = folder / name
        if path.is_dir():
            shutil.rmtree(path)
        else:
            path.unlink(missing_ok=True)


def _metadata(spec: StudySpec, run_id: str) -> dict[str, str]:
    return {
        "shipstudy.run_id": run_id,
        "shipstudy.config": spec.config_yaml,
        "shipstudy.version": shipmodel.__version__,
        "shipstudy.git_commit": git_commit(),
        "shipstudy.units": spec.ship.units,
        "shipstudy.mass_reference": spec.mass_reference,
        "shipstudy.study": spec.name,
    }


def run_study(spec: StudySpec, job_subdir: str = "") -> RunResult:
    """Expand the study into cases, solve them, and write ``summary.parquet``,
    ``timeseries.parquet`` (when an experiment keeps series), ``loads.parquet`` and
    ``load_timeseries.parquet`` (several-loads cases), ``config.yaml`` and ``run.log`` into
    ``<results_dir>/<name>[/<job_subdir>]``."""
    start = time.perf_counter()
    folder = spec.folder / job_subdir if job_subdir else spec.folder
    table = expand_cases(spec)
    handler = _setup_logging(folder)
    try:
        log.info(
            "study %s: %d experiment(s), %d cases -> %s",
            spec.name,
            len(spec.experiments),
            len(table),
            folder,
        )
        unique = table.drop_duplicates("case_id")
        series_ids = set(table.loc[table["timeseries"], "case_id"])
        for stale in folder.glob(".*.parquet.*.tmp"):  # left by a run killed mid-write
            stale.unlink(missing_ok=True)
        solved = solve_cases(unique, spec, series_ids)
        metrics, series, counts = solved.metrics, solved.series, solved.counts
        failed = metrics[metrics["status"] != "ok"]
        for _, row in failed.head(10).iterrows():
            log.warning("case %s failed: %s", row["case_id"], row["message"])
        summary = table.drop(columns=["timeseries"]).merge(metrics, on="case_id", how="left")
        summary["mass_reference"] = spec.mass_reference
        # every file of this run carries its id: the report refuses files of different runs
        meta = _metadata(spec, uuid.uuid4().hex)
        remove_report_outputs(folder)  # a report of the results replaced here would be stale
        ts = None
        if series_ids:
            pairs = table.loc[table["timeseries"], ["case_id", "experiment"]]
            ts = pairs.merge(series, on="case_id", how="left")
            write_table(ts, timeseries_schema(spec.ship.units), folder / "timeseries.parquet", meta)
        else:
            (folder / "timeseries.parquet").unlink(missing_ok=True)
        loads = load_ts = None
        if solved.loads is not None:
            loads = _load_rows(table).merge(solved.loads, on=["case_id", "load"], how="left")
            write_table(loads, loads_schema(spec.ship.units), folder / "loads.parquet", meta)
        else:
            (folder / "loads.parquet").unlink(missing_ok=True)
        if solved.load_series is not None:
            pairs = table.loc[
                table["timeseries"] & (table["loads"] != ""), ["case_id", "experiment"]
            ]
            load_ts = pairs.merge(solved.load_series, on="case_id", how="inner")
            path = folder / "load_timeseries.parquet"
            write_table(load_ts, load_series_schema(spec.ship.units), path, meta)
        else:
            (folder / "load_timeseries.parquet").unlink(missing_ok=True)
        write_table(summary, summary_schema(spec.ship.units), folder / "summary.parquet", meta)
        atomic_write_text(folder / "config.yaml", spec.config_yaml)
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
        return RunResult(folder, summary, ts, counts, wall, loads, load_ts)
    finally:
        log.removeHandler(handler)
        handler.close()


@hydra.main(version_base="1.3", config_path=CONFIG_PATH, config_name="config")
def _hydra_main(cfg: DictConfig) -> None:
    try:
        spec = load_study(resolve_name(cfg))
    except ConfigError as err:
        print(f"shipstudy: invalid configuration: {err}", file=sys.stderr)
        sys.exit(EXIT_CONFIG)
    try:
        result = run_study(spec, job_subdir())
    except OSError as err:
        print(f"shipstudy: cannot write the results: {err}", file=sys.stderr)
        sys.exit(1)
    if result.counts["failed"]:
        sys.exit(EXIT_FAILED_CASES)


def main() -> None:
    """Console script ``shipstudy-run``."""
    np.seterr(all="ignore")
    check_command_line()  # a composition error: one line, exit 2, before Hydra starts
    _hydra_main()


if __name__ == "__main__":
    main()
