"""The result cache: solved cases stored by ``case_id``, so that a rerun solves nothing new.

A cache namespace is keyed by everything besides the case's own inputs that shapes a result:
the solver settings, a fingerprint of the solver's source (:func:`solver_fingerprint`) and,
for time series, the ``tau`` grid. Each solved chunk is one Parquet file, written atomically
by the parent process as soon as the chunk arrives, so a run that is killed keeps what it had
finished. Lookups go through :mod:`pyarrow.dataset` with a ``case_id`` filter, file by file,
so that memory follows the cases asked for, not the size of the cache; a chunk that cannot be
read is reported in one warning line, moved aside into ``<namespace>/.corrupt/`` and its cases
are solved again.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.resources
import json
import logging
import os
import uuid
from collections.abc import Iterable
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.dataset as ds

import shipmodel
from shipmodel import METRICS, SolverSettings

from .fsio import arrow_reason, write_table

__all__ = ["ResultCache", "solver_fingerprint", "SOLVER_SOURCES"]

log = logging.getLogger("shipstudy")

#: The modules whose source makes up the solver's fingerprint: every ``.py`` file of these
#: packages (recursively) and these single modules of the pipeline (the chunk solver sets
#: ``t_end`` and the status of a case).
SOLVER_SOURCES: tuple[tuple[str, str | None], ...] = (("shipmodel", None), ("pipeline", "solve.py"))


def _source_files(package: str, only: str | None) -> list[tuple[str, bytes]]:
    """``(relative path, bytes)`` of the package's ``.py`` files, sorted by path."""
    root = importlib.resources.files(package)
    out: list[tuple[str, bytes]] = []

    def walk(node, prefix: str) -> None:
        for child in node.iterdir():
            rel = f"{prefix}{child.name}"
            if child.is_dir():
                if child.name != "__pycache__":
                    walk(child, rel + "/")
            elif child.name.endswith(".py") and (only is None or rel == only):
                out.append((f"{package}/{rel}", child.read_bytes()))

    walk(root, "")
    return sorted(out)


@functools.cache
def solver_fingerprint(sources: tuple[tuple[str, str | None], ...] = SOLVER_SOURCES) -> str:
    """Fingerprint of the solver's source: SHA-256 over, per file in path order, the file's
    path relative to its package's parent (``shipmodel/batch.py``), a NUL byte, its length as
    8 little-endian bytes and its bytes; the first 16 hex digits.

    Read through :mod:`importlib.resources`, so it is the same from a checkout, an editable
    install or a wheel. Any change to the solver's source (physics, step rule, metrics)
    changes it, and with it every cache key: changed physics never reuses old results.
    """
    files = sorted(f for package, only in sources for f in _source_files(package, only))
    h = hashlib.sha256()
    for rel, data in files:
        h.update(rel.encode() + b"\0" + len(data).to_bytes(8, "little") + data)
    return h.hexdigest()[:16]


def _key(settings: SolverSettings, tau: np.ndarray | None) -> str:
    fields = asdict(settings)
    fields.pop("max_entries")  # memory bound only: results do not depend on it
    payload = {
        "solver": fields,
        "version": shipmodel.__version__,
        "source": solver_fingerprint(),
        "columns": list(METRICS),
    }
    if tau is not None:
        payload["tau"] = hashlib.sha256(np.ascontiguousarray(tau, "<f8").tobytes()).hexdigest()
    text = json.dumps(payload, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _id_array(case_ids: Iterable[str] | pa.Array) -> pa.Array:
    """The distinct ids as an Arrow string array."""
    if not isinstance(case_ids, pa.Array | pa.ChunkedArray):
        case_ids = pa.array(np.asarray(list(case_ids), dtype=object), pa.string())
    return pc.unique(case_ids)


def _quarantine(path: Path, err: BaseException) -> None:
    """Move an unreadable chunk aside into ``.corrupt/`` (one warning line)."""
    target = path.parent / ".corrupt" / path.name
    try:
        target.parent.mkdir(exist_ok=True)
        os.replace(path, target)
        where = f"moved to {target}"
    except OSError:
        where = "could not be moved aside"
    reason = arrow_reason(err)
    log.warning(
        "unreadable cache chunk %s (%s): %s; its cases are solved again", path, reason, where
    )


class ResultCache:
    """Per-case results under ``<root>/<kind>-<key>/``; ``kind`` is ``summary``, ``series``,
    ``loads`` or ``load_series``. A cache with ``folder`` given stores in that folder (the
    run's scratch store when the cache is off)."""

    def __init__(
        self,
        root: Path,
        kind: str,
        settings: SolverSettings,
        tau: np.ndarray | None = None,
        enabled: bool = True,
        folder: Path | None = None,
    ) -> None:
        self.folder = folder if folder is not None else root / f"{kind}-{_key(settings, tau)}"
        self.enabled = enabled
        self.stored = 0  # rows stored by this object
        self._hits: list[Path] = []  # files found holding asked-for ids, then those stored

    def files(self) -> list[Path]:
        """The chunk files (hidden and temporary files excluded), in name order."""
        if not self.enabled or not self.folder.is_dir():
            return []
        return sorted(p for p in self.folder.glob("*.parquet") if not p.name.startswith("."))

    def _scan(
        self,
        case_ids: Iterable[str],
        keep: list[str] | None = None,
        files: list[Path] | None = None,
    ) -> list[pa.Table]:
        """Rows of ``case_ids`` file by file (``dataset`` with an ``is_in`` filter), each
        file read whole and only the ``keep`` columns kept; an unreadable file is moved aside
        and skipped. The files holding some of the ids are remembered for :meth:`lookup`."""
        files = self.files() if files is None else files
        if not files:
            return []
        wanted = _id_array(case_ids)
        if not len(wanted):
            return []
        expr = ds.field("case_id").isin(wanted)
        parts = []
        for f in files:
            try:
                t = ds.dataset(f, format="parquet").to_table(filter=expr)
            except (OSError, pa.ArrowException) as err:
                _quarantine(f, err)
                continue
            if t.num_rows:
                parts.append(t.select(keep) if keep else t)
                if f not in self._hits:
                    self._hits.append(f)
        return parts

    def lookup(self, case_ids: Iterable[str]) -> list[pa.Table]:
        """Rows of ``case_ids`` among the files that :meth:`ids` or :meth:`load` found
        holding asked-for ids and those :meth:`store` wrote: one multi-file dataset scan with
        an ``is_in`` filter (file by file, moving damaged ones aside, if it fails)."""
        files = [f for f in self._hits if f.exists()]
        if not files:
            return []
        wanted = _id_array(case_ids)
        try:
            data = ds.dataset(files, format="parquet")
            return [data.to_table(filter=ds.field("case_id").isin(wanted))]
        except (OSError, pa.ArrowException):
            return self._scan(wanted, files=files)

    def ids(self, case_ids: Iterable[str] | pa.Array) -> pa.Array:
        """The ids among ``case_ids`` that the cache holds (each once). Every file holding
        one of them is read whole once, so that a damaged one is found here, before the
        cases are counted as cached."""
        parts = self._scan(case_ids, keep=["case_id"])
        if not parts:
            return pa.array([], pa.string())
        return pc.unique(pa.concat_tables(parts)["case_id"].combine_chunks())

    def load(self, case_ids: Iterable[str]) -> pd.DataFrame | None:
        """The cached rows of ``case_ids`` (one per id, or per id and load / tau), or None."""
        parts = self._scan(case_ids)
        if not parts:
            return None
        df = pa.concat_tables(parts).to_pandas()
        keys = ["case_id"] + [k for k in ("load", "tau") if k in df]  # one row per key
        return df.drop_duplicates(keys, keep="last", ignore_index=True)

    def store(self, df: pd.DataFrame, schema: pa.Schema) -> None:
        """Add solved rows (a chunk) to the cache, atomically."""
        if not self.enabled or df.empty:
            return
        path = self.folder / f"{uuid.uuid4().hex}.parquet"
        write_table(df, schema, path, {})
        self.stored += len(df)
        self._hits.append(path)
