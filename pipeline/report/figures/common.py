"""What every figure family shares: the figure spec, line styles, and the markers of the
events of a time history (the end of the deck, every loss of contact)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..data import StudyData

__all__ = [
    "Drawn",
    "FigureSpec",
    "Family",
    "MASS_STYLE",
    "RATIO_STYLES",
    "LOAD_GREYS",
    "SEPARATION",
    "mark_deck_end",
    "mark_separation",
    "new_figure",
]

MASS_STYLE = {"mass": "-", "force": "--"}  # the paper: solid moving mass, dashed moving force
RATIO_STYLES = ["-", "--", "-.", ":"]  # Figs. 9-10: m/M = 0.03, 0.06, 0.1
LOAD_GREYS = ["k", "0.45", "0.7", "0.2", "0.6"]  # load 0, 1, 2, ...
SEPARATION = {"color": "tab:red", "lw": 0.9, "ls": "-."}  # a loss of contact

#: What a figure's builder returns: the figure and a note for its caption (which data), or
#: None and why it was skipped.
Drawn = tuple[Figure | None, str]


@dataclass(frozen=True)
class FigureSpec:
    """A figure of the report: its file name (``figures/<name>.png`` and ``.pdf``), its
    caption, and the builder that draws it from the study's data or says why it cannot."""

    name: str
    caption: str
    draw: Callable[[StudyData], Drawn]


@dataclass(frozen=True)
class Family:
    """A family of figures, the condition under which a study gets it at all, and why a
    study that does not gets none of them (the report lists them as skipped with it)."""

    name: str
    applies: Callable[[StudyData], bool]
    figures: tuple[FigureSpec, ...]
    absent: str = "the study has no experiment of this kind"


def new_figure(ncols: int = 1, nrows: int = 1, width: float = 6.4, height: float = 4.0):
    import matplotlib.pyplot as plt

    return plt.subplots(nrows, ncols, figsize=(width, height), squeeze=False)


def mark_deck_end(ax: Axes, what: str = "load at the bow") -> None:
    """A dotted line at t/t1 = 1, named in the legend (never as text over the ticks)."""
    ax.axvline(1.0, color="0.5", lw=0.8, ls=":", label=f"t/t1 = 1 ({what})")


def mark_separation(ax: Axes, tau_sep: float, who: str = "") -> bool:
    """A dash-dot line at a loss of contact (t_sep / t1), named in the legend; False when
    ``tau_sep`` is NaN (no loss of contact)."""
    if not np.isfinite(tau_sep):
        return False
    who = f", {who}" if who else ""
    ax.axvline(tau_sep, **SEPARATION, label=f"loss of contact{who}, t/t1 = {tau_sep:.3g}")
    return True


def case_tau_sep(rows: pd.DataFrame) -> float:
    """The loss of contact of a case's series rows (NaN when none)."""
    if not len(rows) or not bool(rows["separated"].iloc[0]):
        return float("nan")
    return float(rows["tau_sep"].iloc[0])
