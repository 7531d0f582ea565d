"""The report's figures, by family: the paper's (Figs. 5-10), the comparisons, several loads.

A family (:class:`Family`) is a condition on the study's data and a tuple of
:class:`FigureSpec`; each figure's builder looks at what the experiments contain and draws,
or says why not (the report lists it as skipped). To add a family, for instance the hull
figures: a module with ``FAMILY = Family(name, applies, figures)`` built from
:mod:`pipeline.report.figures.common`, appended to :data:`FAMILIES`.
The hull's figures and tables (:mod:`pipeline.report.hull`) are drawn per hull and per ship
sweep from their own tables, by :func:`pipeline.report.build.build_report`.
"""

from __future__ import annotations

from . import comparisons, landing, paper, several
from .common import Drawn, Family, FigureSpec

__all__ = [
    "EXT_FIGURES", "FAMILIES", "FIGURES", "LANDING_FIGURES", "Drawn", "Family", "FigureSpec"
]  # fmt: skip

FAMILIES: list[Family] = [paper.FAMILY, comparisons.FAMILY, several.FAMILY, landing.FAMILY]

#: The paper's figures and the comparisons (file names under figures/).
FIGURES = tuple(f.name for fam in (paper.FAMILY, comparisons.FAMILY) for f in fam.figures)
#: The several-loads figures.
EXT_FIGURES = several.EXT_FIGURES
#: The sprung loads' (landing) figures.
LANDING_FIGURES = landing.LANDING_FIGURES
