"""The study's tables, read once from its Parquet files (never the solver), and what its
experiments contain: which keep time series, which sweep speed, mass ratio or load keys.

A report is built from one run: every Parquet file of the folder must carry the summary's
``shipstudy.run_id``; files of another run beside the summary raise :class:`MixedRunsError`.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
from omegaconf import OmegaConf

from ..analysis import speed_sweeps, with_peaks
from ..fsio import ResultsFileError, arrow_reason, read_results
from ..tables import UNITS

__all__ = ["MixedRunsError", "StudyData", "PARQUET_FILES", "summary_digest"]

#: The Parquet files a run writes, summary first.
PARQUET_FILES = ("summary", "timeseries", "loads", "load_timeseries")
_SERIES_INFO = ["model", "m", "mass_ratio", "v0", "v0_norm", "x0", "separated", "tau_sep"]
#: The ship's columns of the summary: rows that differ in them are different ships.
SHIP_COLUMNS = ("a", "b", "c", "d", "e", "g", "A", "B", "C", "D", "E", "G", "L", "Lg", "g0",
                "displacement")  # fmt: skip


class MixedRunsError(ValueError):
    """The folder's Parquet files come from different runs."""


def summary_digest(path: Path) -> str:
    """BLAKE2b (8 bytes, hex) of the bytes of ``summary.parquet``: which summary a report
    was built from."""
    h = hashlib.blake2b(digest_size=8)
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _run_id(path: Path) -> str:
    try:
        meta = pq.read_schema(path).metadata or {}
    except (OSError, pa.ArrowException) as err:
        raise ResultsFileError(path, f"unreadable ({arrow_reason(err)})") from None
    return meta.get(b"shipstudy.run_id", b"").decode()


class StudyData:
    """A study folder's tables: ``summary`` (the paper's model: one constant-speed load) and
    ``several`` (several-loads cases), both with the peak columns of
    :func:`pipeline.analysis.with_peaks`; ``series`` / ``several_series``, ``loads``,
    ``load_series`` (or None); the run's metadata; ``digest`` of the summary file.

    Raises
    ------
    FileNotFoundError
        No ``summary.parquet`` in ``folder``.
    MixedRunsError
        A Parquet file of the folder comes from another run than the summary.
    ResultsFileError
        A Parquet file of the folder cannot be read (:func:`pipeline.fsio.read_results`).
    """

    def __init__(self, folder: Path, peak_window: str = "overall") -> None:
        path = folder / "summary.parquet"
        if not path.is_file():
            raise FileNotFoundError(f"{path} does not exist: run the study first")
        self.folder = folder
        run = _run_id(path)
        for name in PARQUET_FILES[1:]:
            other = folder / f"{name}.parquet"
            if other.is_file() and _run_id(other) != run:
                raise MixedRunsError(
                    f"{other} is from another run than {path} (run ids "
                    f"{_run_id(other) or '?'} and {run or '?'}): rerun the study"
                )
        self.run_id = run
        self.digest = summary_digest(path)
        table = read_results(path)
        meta = table.schema.metadata or {}
        self.config_yaml = meta.get(b"shipstudy.config", b"").decode()
        self.config = OmegaConf.to_container(OmegaConf.create(self.config_yaml or "{}"))
        self.units = meta.get(b"shipstudy.units", b"US").decode()
        self.version = meta.get(b"shipstudy.version", b"?").decode()
        self.commit = meta.get(b"shipstudy.git_commit", b"?").decode()
        self.mass_reference = meta.get(b"shipstudy.mass_reference", b"virtual").decode()
        self.peak_window = peak_window
        u = UNITS.get(self.units, UNITS["US"])
        self.L, self.M, self.F = u["length"], u["mass"], u["force"]
        full = with_peaks(table.to_pandas(), peak_window)
        #: a study with Cummins cases: every row (the Cummins figures' data); the paper's
        #: figures and tables take the rows of one radiation model, the constant one if any
        self.radiation = None
        if "radiation" in full:
            self.radiation = full[full["loads"].fillna("") == ""].reset_index(drop=True)
            kinds = list(dict.fromkeys(full["radiation"]))
            full = full[full["radiation"] == ("constant" if "constant" in kinds else kinds[0])]
        several = (
            full["loads"].fillna("") != "" if "loads" in full else pd.Series(False, full.index)
        )
        self.summary = full[~several].reset_index(drop=True)
        self.several = full[several].reset_index(drop=True)
        self.series = self.several_series = self.radiation_series = None
        ts_table = read_results(folder / "timeseries.parquet", required=False)
        if ts_table is not None:
            series = ts_table.to_pandas()
            if self.radiation is not None:  # every model's, then the chosen model's
                cols = ["radiation", *_SERIES_INFO]
                info = self.radiation.drop_duplicates("case_id").set_index("case_id")[cols]
                self.radiation_series = series.join(info, on="case_id", how="inner")
                series = series[series["case_id"].isin(set(full["case_id"]))]
            info = full.drop_duplicates("case_id").set_index("case_id")
            series = series.join(info[_SERIES_INFO], on="case_id")
            is_several = series["case_id"].isin(set(self.several["case_id"]))
            self.series = series[~is_several] if (~is_several).any() else None
            self.several_series = series[is_several] if is_several.any() else None
        self.loads = self._read("loads")
        self.load_series = self._read("load_timeseries")
        self.sweeps = speed_sweeps(self.summary)

    def _read(self, name: str) -> pd.DataFrame | None:
        table = read_results(self.folder / f"{name}.parquet", required=False)
        return None if table is None else table.to_pandas()

    @property
    def window(self) -> str:
        return "contact and free phase" if self.peak_window == "overall" else "contact phase"

    def peak_label(self, what: str) -> str:
        return f"max {what} ({self.window})"

    def sweep_config(self, experiment: str) -> dict:
        """The sweep of an experiment as configured (``{}`` when unknown)."""
        if self.config.get("study"):
            exp = (self.config["study"].get("experiments") or {}).get(experiment) or {}
            return exp.get("sweep") or {}
        return self.config.get("sweep") or {}

    # --- what the experiments contain ---------------------------------------------------
    def one_ship(self, experiment: str) -> bool:
        """Whether the experiment's cases of the paper's model are all on one ship (not a
        ship sweep, where m/M changes with the ship: a mass-ratio figure or claim would
        compare ships, not loads)."""
        rows = self.summary[self.summary["experiment"] == experiment]
        cols = [c for c in SHIP_COLUMNS if c in rows]
        return len(rows.drop_duplicates(cols)) <= 1

    def speed_sweep_experiments(self) -> list[dict]:
        """Per experiment with speed sweeps of the paper's model (>= 5 speeds): its name,
        ``models``, the ``ratios`` swept per model, the ``groups`` of
        :func:`pipeline.analysis.speed_sweeps`, the number of speeds; in study order."""
        by: dict[str, list] = {}
        for keys, g in self.sweeps:
            by.setdefault(keys["experiment"], []).append((keys, g))
        out = []
        for exp, groups in by.items():
            models = list(dict.fromkeys(k["model"] for k, _ in groups))
            ratios = {m: sorted({k["mass_ratio"] for k, _ in groups if k["model"] == m})
                      for m in models}  # fmt: skip
            speeds = max(len(g) for _, g in groups)
            out.append(
                {"experiment": exp, "models": models, "ratios": ratios, "groups": groups,
                 "speeds": speeds}
            )  # fmt: skip
        return out

    def history_experiments(self) -> list[tuple[str, pd.DataFrame]]:
        """The paper-model experiments that keep time series, in study order."""
        if self.series is None:
            return []
        names = list(dict.fromkeys(self.series["experiment"]))
        return [(n, self.series[self.series["experiment"] == n]) for n in names]


def first_case(s: pd.DataFrame, model: str) -> pd.DataFrame:
    """The rows of the first case of ``model`` in the series ``s``."""
    rows = s[s["model"] == model]
    return rows[rows["case_id"] == rows["case_id"].iloc[0]] if len(rows) else rows
