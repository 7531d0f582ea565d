"""One document model, two renderings: Markdown and a self-contained HTML page.

A report is a :class:`Document`, a list of blocks (:class:`Heading`, :class:`Paragraph`,
:class:`Table`, :class:`Figure`, :class:`Code`); :func:`to_markdown` and :func:`to_html`
render the same blocks, so that the two files never say different things. Figures are
linked from Markdown (``figures/<name>.png``) and embedded in HTML (base64), which makes the
page readable offline and on its own.
"""

from __future__ import annotations

import base64
import html
from dataclasses import dataclass, field

import pandas as pd

__all__ = [
    "Code",
    "Document",
    "Figure",
    "Heading",
    "Link",
    "Paragraph",
    "Table",
    "to_html",
    "to_markdown",
]


@dataclass(frozen=True)
class Heading:
    text: str
    level: int = 2


@dataclass(frozen=True)
class Paragraph:
    text: str


@dataclass(frozen=True)
class Link:
    """A table cell or paragraph part that links to ``href`` (relative to the document)."""

    text: str
    href: str


@dataclass(frozen=True)
class Table:
    """A table; ``headers`` (same length as the columns) are what the reader sees, e.g.
    ``x0 [ft]``; by default the column names."""

    frame: pd.DataFrame
    headers: tuple[str, ...] | None = None

    def header_row(self) -> list[str]:
        return list(self.headers) if self.headers is not None else list(self.frame.columns)


@dataclass(frozen=True)
class Figure:
    """A figure: ``png`` bytes (embedded in HTML), ``path`` relative to the document (linked
    from Markdown), and its caption."""

    name: str
    png: bytes
    path: str
    caption: str


@dataclass(frozen=True)
class Code:
    text: str
    language: str = ""


@dataclass
class Document:
    title: str
    blocks: list = field(default_factory=list)

    def add(self, *blocks) -> Document:
        self.blocks.extend(blocks)
        return self


def _cell(value) -> str:
    if isinstance(value, Link):
        return f"[{value.text}]({value.href})"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _html_cell(value) -> str:
    if isinstance(value, Link):
        return f'<a href="{html.escape(value.href)}">{html.escape(value.text)}</a>'
    if isinstance(value, float):
        return f"{value:.6g}"
    return html.escape(str(value))


def to_markdown(doc: Document) -> str:
    """The document as Markdown (figures linked by their relative path)."""
    out = [f"# {doc.title}\n"]
    for b in doc.blocks:
        if isinstance(b, Heading):
            out.append(f"{'#' * b.level} {b.text}\n")
        elif isinstance(b, Paragraph):
            out.append(b.text + "\n")
        elif isinstance(b, Table):
            if b.frame.empty:
                out.append("_no data_\n")
                continue
            head = b.header_row()
            lines = ["| " + " | ".join(head) + " |", "| " + " | ".join("---" for _ in head) + " |"]
            for row in b.frame.itertuples(index=False):
                lines.append("| " + " | ".join(_cell(v).replace("|", "\\|") for v in row) + " |")
            out.append("\n".join(lines) + "\n")
        elif isinstance(b, Figure):
            out.append(f"![{b.name}]({b.path})\n\n{b.caption}\n")
        elif isinstance(b, Code):
            out.append(f"```{b.language}\n{b.text.rstrip()}\n```\n")
        else:  # pragma: no cover - a new block type must be rendered here
            raise TypeError(f"unknown block {type(b).__name__}")
    return "\n".join(out)


_STYLE = (
    "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}"
    "img{max-width:100%}table{border-collapse:collapse;font-size:90%}"
    "td,th{border-bottom:1px solid #ddd;padding:2px 8px;text-align:left}"
    "pre{background:#f6f6f6;padding:1em;overflow:auto}figcaption{font-size:90%}"
)


def to_html(doc: Document) -> str:
    """The document as one self-contained HTML page (figures embedded as base64 PNG)."""
    parts = [f"<h1>{html.escape(doc.title)}</h1>"]
    for b in doc.blocks:
        if isinstance(b, Heading):
            parts.append(f"<h{b.level}>{html.escape(b.text)}</h{b.level}>")
        elif isinstance(b, Paragraph):
            parts.append(f"<p>{html.escape(b.text)}</p>")
        elif isinstance(b, Table):
            if b.frame.empty:
                parts.append("<p><em>no data</em></p>")
                continue
            head = "".join(f"<th>{html.escape(h)}</th>" for h in b.header_row())
            rows = "".join(
                "<tr>" + "".join(f"<td>{_html_cell(v)}</td>" for v in row) + "</tr>"
                for row in b.frame.itertuples(index=False)
            )
            parts.append(f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>")
        elif isinstance(b, Figure):
            b64 = base64.b64encode(b.png).decode()
            parts.append(
                f'<figure><img alt="{html.escape(b.name)}" src="data:image/png;base64,{b64}"/>'
                f"<figcaption>{html.escape(b.caption)}</figcaption></figure>"
            )
        elif isinstance(b, Code):
            parts.append(f"<pre>{html.escape(b.text)}</pre>")
        else:  # pragma: no cover
            raise TypeError(f"unknown block {type(b).__name__}")
    return (
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(doc.title)}"
        f"</title><style>{_STYLE}</style></head><body>{''.join(parts)}</body></html>"
    )
