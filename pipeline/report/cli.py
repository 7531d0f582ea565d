"""``python -m pipeline.report [overrides]`` (console script ``shipstudy-report``).

The report takes the same overrides as the run: they locate ``<results_dir>/<name>/``
(:mod:`pipeline.naming`, the same derivation as the run's). With ``-m`` (a Hydra multirun,
the same overrides as the run's multirun) each job's report is built in its own subfolder,
and ``<results_dir>/<name>/index.md`` and ``index.html`` list the jobs of this multirun with
links to their reports. Exit codes: 0 success, 2 a missing study, a missing or unreadable
results file (the line names it and the run command that regenerates it), files of different
runs in one folder, or an invalid ``report.*`` value (one line on stderr).
"""

from __future__ import annotations

import sys
from pathlib import Path

import hydra
import pandas as pd
from omegaconf import DictConfig

from .. import schema  # noqa: F401  (registers the structured-config schema)
from ..compose import check_command_line
from ..errors import EXIT_CONFIG
from ..fsio import ResultsFileError, atomic_write_text
from ..layout import CONFIG_PATH
from ..naming import job_subdir, rerun_hint, resolve_name, results_dir
from .build import Report, build_report
from .data import MixedRunsError
from .render import Document, Link, Paragraph, Table, to_html, to_markdown

__all__ = ["main", "EXIT_INVALID"]

#: A missing or unreadable input, or an invalid value: the run stage's configuration code.
EXIT_INVALID = EXIT_CONFIG
_JOBS: list[tuple[str, Report]] = []  # the reports of this multirun's jobs so far (in order)


def _fail(message: str) -> None:
    print(f"shipstudy: {message}", file=sys.stderr)
    sys.exit(EXIT_INVALID)


def write_index(parent: Path, jobs: list[tuple[str, Report]]) -> Path:
    """``index.md`` and ``index.html`` in a multirun's folder: one row per job, with links."""
    rows = []
    for sub, rep in jobs:
        summary = pd.read_parquet(rep.folder / "summary.parquet", columns=["status"])
        rows.append({
            "job (overrides)": sub,
            "cases": len(summary),
            "failed": int((summary["status"] != "ok").sum()),
            "figures": len(rep.figures),
            "summary digest": rep.summary_digest,
            "report": Link("report.html", f"{sub}/report.html"),
            "markdown": Link("report.md", f"{sub}/report.md"),
        })  # fmt: skip
    doc = Document(f"shipstudy multirun: {parent.name}")
    doc.add(
        Paragraph(
            f"{len(jobs)} job(s) of this multirun, each with its own report, built from its "
            "own summary.parquet (digest below)."
        ),
        Table(pd.DataFrame(rows)),
    )
    atomic_write_text(parent / "index.md", to_markdown(doc))
    atomic_write_text(parent / "index.html", to_html(doc))
    return parent / "index.html"


# the same config tree as the run stage's: pkg://shipstudy_conf (pipeline.layout.CONFIG_PATH)
@hydra.main(version_base="1.3", config_path=CONFIG_PATH, config_name="config")
def _hydra_main(cfg: DictConfig) -> None:
    if cfg.report.peak_window not in ("overall", "contact"):
        _fail(
            f"invalid configuration: report.peak_window={cfg.report.peak_window!r}: "
            "expected one of ['overall', 'contact']"
        )
    resolve_name(cfg)
    sub = job_subdir()
    parent = results_dir(cfg) / str(cfg.name)
    folder = parent / sub if sub else parent
    try:
        rep = build_report(folder, str(cfg.report.peak_window), int(cfg.report.dpi))
    except FileNotFoundError as err:
        jobs = not sub and any(folder.glob("*/summary.parquet"))
        multirun = "it holds a multirun's jobs: add -m and the run's overrides"
        hint = multirun if jobs else rerun_hint()
        _fail(f"{err}; {hint}")
    except ResultsFileError as err:  # a results file that cannot be read
        _fail(f"cannot read {err}; {rerun_hint()}")
    except MixedRunsError as err:
        _fail(str(err))
    print(
        f"[shipstudy] report: {len(rep.figures)} figures, {len(rep.skipped)} skipped -> "
        f"{folder / 'report.html'}",
        file=sys.stderr,
    )
    by_note: dict[str, list[str]] = {}
    for name, note in rep.skipped.items():  # one line per reason (a family shares one)
        by_note.setdefault(note, []).append(name)
    for note, names in by_note.items():
        print(f"[shipstudy]   skipped {', '.join(names)}: {note}", file=sys.stderr)
    if sub:
        _JOBS.append((sub, rep))
        index = write_index(parent, _JOBS)
        print(f"[shipstudy] index of {len(_JOBS)} job(s) -> {index}", file=sys.stderr)


def main() -> None:
    """Console script ``shipstudy-report``."""
    check_command_line()  # a composition error: one line, exit 2, before Hydra starts
    _hydra_main()
