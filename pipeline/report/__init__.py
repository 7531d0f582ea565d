"""The report stage: figures, tables and a report from a study's Parquet files.

Reads only ``<results_dir>/<name>/*.parquet`` (never the solver): the paper's Figs. 5-10, the
moving-mass vs moving-force comparisons, the several-loads figures, the critical and threshold
speeds, and the paper's conclusions tested against the data; writes ``figures/`` (PNG and
PDF), ``tables/`` (CSV), ``report.md`` and a self-contained ``report.html`` into the study
folder. Which figures a study gets follows from what its experiments contain; a figure whose
data are absent is skipped with a note.

Modules: :mod:`.data` (loading), :mod:`.conclusions` (the paper's claims tested),
:mod:`.tables`, :mod:`.figures` (by family), :mod:`.render` (one document model, Markdown and
HTML), :mod:`.build` (all of it for one folder), :mod:`.cli` (``python -m pipeline.report``).
"""

from __future__ import annotations

from .build import REPORT_OUTPUTS, Report, build_report
from .cli import main
from .data import MixedRunsError, StudyData
from .figures import EXT_FIGURES, FAMILIES, FIGURES

__all__ = [
    "EXT_FIGURES",
    "FAMILIES",
    "FIGURES",
    "REPORT_OUTPUTS",
    "MixedRunsError",
    "Report",
    "StudyData",
    "build_report",
    "main",
]
