"""Build a study's report: read its data, draw the figures its experiments fit, compute the
tables and the conclusions, and render one document to ``report.md`` and ``report.html``.

Everything is written into a staging folder first and then moved in place of the previous
``figures/``, ``tables/`` and ``report.*``, so a report never mixes files of two builds.
"""

from __future__ import annotations

import io
import shutil
import uuid
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from ..analysis import critical_speeds  # noqa: E402
from ..fsio import atomic_write_text, remove_report_outputs  # noqa: E402
from ..layout import REPORT_OUTPUTS  # noqa: E402
from .conclusions import conclusions  # noqa: E402
from .cummins import build as build_cummins_report  # noqa: E402
from .data import StudyData  # noqa: E402
from .figures import FAMILIES  # noqa: E402
from .figures.paper import history_case  # noqa: E402
from .hull import build_folder as build_hull_report  # noqa: E402
from .render import Code, Document, Figure, Heading, Paragraph, Table, to_html, to_markdown  # noqa: E402
from .tables import case_peaks, headers, several_cases, several_loads, sprung_loads  # noqa: E402

__all__ = ["Report", "build_report", "REPORT_OUTPUTS"]


@dataclass
class Report:
    """What :func:`build_report` made: figure files, notes on skipped figures, tables,
    captions, and the digest of the summary it was built from."""

    folder: Path
    figures: dict[str, list[Path]] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    captions: dict[str, str] = field(default_factory=dict)
    summary_digest: str = ""
    document: Document | None = None


_DEFINITIONS = [
    (
        "z / z_st",
        "heave of G (positive down) over the static heave with the load at x0 (eq. 21, "
        "corrected: C, not A)",
    ),
    ("theta / theta_st", "pitch over the static pitch with the load at x0"),
    ("t / t1", "time over t1 = (L - x0) / v0, the time the load takes to reach the bow"),
    (
        "P / (M g0)",
        "contact force over the reference weight; M = a (virtual mass, the paper's "
        "choice) or displacement / g0",
    ),
    ("P / (m g0)", "contact force over the load's weight"),
    ("v0 / sqrt(L g0)", "speed over the reference speed"),
    ("m / M", "mass ratio with the reference mass M above"),
    (
        "overall maximum",
        "the larger of the contact-phase and free-phase maxima "
        "(report.peak_window=contact: contact phase only)",
    ),
    (
        "quasi-static envelope",
        "the largest static response over all load positions in [x0, L], K^-1 F along the deck",
    ),
    ("dynamic amplification", "a maximum divided by its quasi-static envelope"),
    (
        "critical speed",
        "the speed at which the maximum heave of a speed sweep peaks (parabola through "
        "the largest grid point)",
    ),
    (
        "threshold speed",
        "the lowest speed above the critical one beyond which the maximum heave stays "
        "at or below a reference up to the sweep's end: the static heave (1) or the "
        "quasi-static envelope; NaN when not reached",
    ),
]
_DEFINITIONS_SEVERAL = [
    ("several loads: z_st, theta_st", "the static response with every load standing at its start"),
    (
        "several loads: t1",
        "the last departure over the bow or stern; the end of the run when a load stays"
        " on the deck",
    ),
    (
        "several loads: contact phase",
        "until the last load is gone (departure or loss of contact); the free phase "
        "follows it for free_periods periods",
    ),
    (
        "P_i / (m_i g0)",
        "a load's contact force (eq. 17 with v0 -> u_i') over its weight; min and max "
        "over its time on the deck",
    ),
    ("interval", "the delay between the starts of successive loads of a sequence"),
]


def _definitions(data: StudyData) -> pd.DataFrame:
    rows = _DEFINITIONS + (_DEFINITIONS_SEVERAL if len(data.several) else [])
    return pd.DataFrame(rows, columns=["quantity", "definition"])


def _swap_in(stage: Path, folder: Path) -> None:
    """Replace the folder's report outputs by the staged ones."""
    remove_report_outputs(folder)
    for name in REPORT_OUTPUTS:
        if (stage / name).exists():
            (stage / name).replace(folder / name)
    shutil.rmtree(stage, ignore_errors=True)


def build_report(folder: Path, peak_window: str = "overall", dpi: int = 150) -> Report:
    """Build every figure, table and the report of the study in ``folder`` from its Parquet.

    Raises
    ------
    FileNotFoundError
        ``folder/summary.parquet`` does not exist.
    pipeline.report.data.MixedRunsError
        The folder's Parquet files come from different runs.
    """
    data = StudyData(folder, peak_window)
    rep = Report(folder=folder, summary_digest=data.digest)
    stage = folder / f".report-{uuid.uuid4().hex}"
    fig_dir, tab_dir = stage / "figures", stage / "tables"
    fig_dir.mkdir(parents=True)
    tab_dir.mkdir()
    try:
        doc = _build(data, rep, fig_dir, tab_dir, dpi)
        atomic_write_text(stage / "report.md", to_markdown(doc))
        atomic_write_text(stage / "report.html", to_html(doc))
        _swap_in(stage, folder)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    rep.figures = {k: [folder / "figures" / p.name for p in v] for k, v in rep.figures.items()}
    rep.document = doc
    return rep


def _build(data: StudyData, rep: Report, fig_dir: Path, tab_dir: Path, dpi: int) -> Document:
    figures: list = []
    for family in FAMILIES:
        if not family.applies(data):  # listed, so that a reader knows what is missing and why
            names = [spec.name for spec in family.figures]
            rep.skipped.update(dict.fromkeys(names, family.absent))
            figures.append(Paragraph(f"- {', '.join(names)}: skipped, {family.absent}"))
            continue
        for spec in family.figures:
            fig, note = spec.draw(data)
            if fig is None:
                rep.skipped[spec.name] = note
                figures.append(Paragraph(f"- {spec.name}: skipped, {note}"))
                continue
            fig.tight_layout()
            buf = io.BytesIO()
            fig.savefig(buf, format="png", dpi=dpi)
            png = buf.getvalue()
            (fig_dir / f"{spec.name}.png").write_bytes(png)
            fig.savefig(fig_dir / f"{spec.name}.pdf")
            plt.close(fig)
            rep.figures[spec.name] = [fig_dir / f"{spec.name}.png", fig_dir / f"{spec.name}.pdf"]
            rep.captions[spec.name] = f"{spec.caption} ({note})"
            figures.append(
                Figure(spec.name, png, f"figures/{spec.name}.png", rep.captions[spec.name])
            )

    doc = Document(f"shipstudy report: {data.folder.name}")
    doc.add(
        Paragraph(
            f"shipstudy {data.version}, commit {data.commit}, units {data.units}, mass "
            f"reference {data.mass_reference}, peaks over the {data.window}. Built from "
            f"summary.parquet of digest {data.digest} (BLAKE2b of the file), run "
            f"{data.run_id or '?'}."
        ),
        Heading("Definitions"),
        Table(_definitions(data)),
    )
    tables: dict[str, pd.DataFrame] = {}
    if len(data.summary):
        crit = critical_speeds(data.summary)
        peaks, case = case_peaks(data)
        concl = conclusions(data, crit)
        tables.update(critical_speeds=crit, paper_case_peaks=peaks, conclusions=concl)
        doc.add(
            Heading("The paper's conclusions, tested"),
            Table(concl),
            Heading("Critical and threshold speeds"),
            Paragraph("Speeds are v0/sqrt(L g0); the peak is normalised by z_st."),
            Table(crit, headers(crit, data)),
            Heading(
                "Peaks of the time-history case, mass and force"
                if history_case(data) is not None
                else "Peaks of one case, mass and force"
            ),
        )
        if case:
            doc.add(Paragraph(case + "."), Table(peaks, headers(peaks, data)))
        else:
            doc.add(Paragraph("No case of both models (mass and force at the same inputs)."))
    if len(data.several):
        cases, loads = several_cases(data), several_loads(data)
        tables.update(several_loads=loads, several_loads_cases=cases)
        doc.add(
            Heading("Several loads (beyond the paper)"),
            Paragraph(
                "Per case, for the experiments with time series: the case's peaks over all "
                "its loads (m is their total mass)."
            ),
            Table(cases, headers(cases, data)),
            Paragraph(
                "Per load: its inputs and its own contact force; t_leave is NaN for a load "
                "that stays on the deck."
            ),
            Table(loads, headers(loads, data)),
        )
        sprung = sprung_loads(data)
        if len(sprung):
            tables["sprung_loads"] = sprung
            doc.add(
                Heading("Sprung loads (landings on a gear)"),
                Paragraph(
                    "Per geared load: its gear stiffness and sink rate, the peak gear force "
                    "over its weight and its time, the peak compression, the lift-offs "
                    "(bounces) and the time in the air, and its case's peaks of heave and pitch "
                    "(z_st, theta_st: the aircraft standing where it touches down)."
                ),
                Table(sprung, headers(sprung, data)),
            )
    # ships from their hull, ship sweeps (pipeline/report/hull.py)
    hull = build_hull_report(data.folder, dpi, data.units, data.peak_window, fig_dir, tab_dir)
    for title, note, table, cols in hull.sections:
        doc.add(Heading(title), Paragraph(note), Table(table, cols))
    figures += [Figure(n, hull.pngs[n], f"figures/{n}.png", hull.captions[n]) for n in hull.pngs]
    rep.figures.update(hull.figures), rep.captions.update(hull.captions)
    tables.update(hull.tables)
    # studies with Cummins cases (pipeline/report/cummins.py)
    cum = build_cummins_report(data, fig_dir, dpi)
    for title, note, table, cols in cum.sections:
        doc.add(Heading(title), Paragraph(note), Table(table, cols))
    figures += [Figure(n, cum.pngs[n], f"figures/{n}.png", cum.captions[n]) for n in cum.pngs]
    rep.figures.update(cum.figures), rep.captions.update(cum.captions)
    tables.update(cum.tables)
    doc.add(Heading("Figures"), *figures)
    doc.add(Heading("Resolved config"), Code(data.config_yaml, "yaml"))
    for name, df in tables.items():
        if len(df.columns):  # an empty table is said in the report, not written as a blank CSV
            df.to_csv(tab_dir / f"{name}.csv", index=False)
    rep.tables = tables
    return doc
