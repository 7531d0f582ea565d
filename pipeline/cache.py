"""The result cache: solved cases stored by ``case_id``, so that a rerun solves nothing new.

A cache namespace is keyed by everything besides the case's own inputs that shapes a result:
the solver settings, the package version and, for time series, the ``tau`` grid. Each solved
chunk is one Parquet file, written atomically by the parent process as soon as the chunk
arrives, so a run that is killed keeps what it had finished.
"""

from __future__ import annotations

import hashlib
import json
import uuid
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

import shipmodel
from shipmodel import METRICS, SolverSettings

from .tables import write_table

__all__ = ["ResultCache"]


def _key(settings: SolverSettings, tau: np.ndarray | None) -> str:
    fields = asdict(settings)
    fields.pop("max_entries")  # memory bound only: results do not depend on it
    payload = {"solver": fields, "version": shipmodel.__version__, "columns": list(METRICS)}
    if tau is not None:
        payload["tau"] = hashlib.sha256(np.ascontiguousarray(tau, "<f8").tobytes()).hexdigest()
    text = json.dumps(payload, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class ResultCache:
    """Per-case results under ``<root>/<kind>-<key>/``; ``kind`` is ``summary``, ``series``,
    ``loads`` or ``load_series``."""

    def __init__(
        self,
        root: Path,
        kind: str,
        settings: SolverSettings,
        tau: np.ndarray | None = None,
        enabled: bool = True,
    ) -> None:
        self.folder = root / f"{kind}-{_key(settings, tau)}"
        self.enabled = enabled

    def load(self, case_ids: np.ndarray) -> pd.DataFrame | None:
        """The cached rows of ``case_ids`` (one per id), or None."""
        if not self.enabled or not self.folder.is_dir():
            return None
        files = sorted(p for p in self.folder.glob("*.parquet") if not p.name.startswith("."))
        if not files:
            return None
        wanted = pa.array(pd.unique(np.asarray(case_ids, dtype=object)), pa.string())
        parts = []
        for f in files:
            t = pq.read_table(f)
            t = t.filter(pa.compute.is_in(t["case_id"], value_set=wanted))
            if t.num_rows:
                parts.append(t.to_pandas())
        if not parts:
            return None
        df = pd.concat(parts, ignore_index=True)
        keys = ["case_id"] + [k for k in ("load", "tau") if k in df]  # one row per key
        return df.drop_duplicates(keys, keep="last")

    def store(self, df: pd.DataFrame, schema: pa.Schema) -> None:
        """Add solved rows (a chunk) to the cache, atomically."""
        if not self.enabled or df.empty:
            return
        write_table(df, schema, self.folder / f"{uuid.uuid4().hex}.parquet", {})
