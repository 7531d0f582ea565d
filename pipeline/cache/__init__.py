"""The result cache: solved cases stored by ``case_id``, so that a rerun solves nothing new.

A cache namespace is keyed by everything besides the case's own inputs that shapes a result:
the solver settings, a fingerprint of the solver's source (:func:`solver_fingerprint`) and,
for time series, the ``tau`` grid. Each solved chunk is one Parquet file, written atomically
by the parent process as soon as the chunk arrives, so a run that is killed keeps what it had
finished. The files are found through an SQLite index of case ids
(:mod:`pipeline.cache.store`), so that a lookup costs what it asks for, whatever else the cache
holds; a chunk that cannot be read is reported in one warning line, moved aside into
``<namespace>/.corrupt/`` and its cases are solved again.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.resources
import json
import logging
from collections.abc import Iterable
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc

import shipmodel
from shipmodel import METRICS, SolverSettings

from .keys import Located, id_array
from .store import ChunkStore

__all__ = ["ResultCache", "solver_fingerprint", "SOLVER_SOURCES"]

log = logging.getLogger("shipstudy")

#: The modules whose source makes up the solver's fingerprint: every ``.py`` file of these
#: packages (recursively) and these single modules of the pipeline (the chunk solver sets
#: ``t_end`` and the status of a case; the chunks' packing makes the solver's inputs).
SOLVER_SOURCES: tuple[tuple[str, str | None], ...] = (
    ("shipmodel", None), ("pipeline", "solve.py"), ("pipeline", "chunks.py")
)  # fmt: skip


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


def _payload(settings: SolverSettings, tau: np.ndarray | None) -> dict:
    """Everything besides a case's own inputs that shapes its cached result."""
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
    return payload


def _digest(payload: dict) -> str:
    text = json.dumps(payload, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _key(settings: SolverSettings, tau: np.ndarray | None) -> str:
    """The namespace's key: the first 16 hex digits of SHA-256 of :func:`_payload`'s JSON."""
    return _digest(_payload(settings, tau))


class ResultCache:
    """Per-case results under ``<root>/<kind>-<key>/``; ``kind`` is ``summary``, ``series``,
    ``loads`` or ``load_series``. A cache with ``folder`` given stores in that folder (the
    run's scratch store when the cache is off). The rows are kept by
    :class:`pipeline.cache.store.ChunkStore`: Parquet chunks found through an SQLite index, so
    that a lookup costs what it asks for, not what the cache holds."""

    def __init__(
        self,
        root: Path,
        kind: str,
        settings: SolverSettings,
        tau: np.ndarray | None = None,
        enabled: bool = True,
        folder: Path | None = None,
    ) -> None:
        payload = _payload(settings, tau)
        key = _digest(payload)
        self.folder = folder if folder is not None else root / f"{kind}-{key}"
        self.enabled = enabled
        self.stored = 0  # rows stored by this object
        meta = {"kind": kind, "key": key, "payload": json.dumps(payload, sort_keys=True)}
        if tau is not None:
            meta["tau"] = json.dumps([float(tau[0]), float(tau[-1]), int(tau.size)])
        self._store = ChunkStore(self.folder, meta)

    def files(self) -> list[Path]:
        """The chunk files (hidden and temporary files excluded), in name order."""
        return self._store.chunk_files() if self.enabled else []

    def locate(self, case_ids: Iterable[str] | pa.Array) -> Located:
        """Where the held ones of ``case_ids`` are, in chunks checked readable (a damaged one
        is moved aside, one warning line, and its cases count as not held)."""
        if not self.enabled:
            return Located.empty()
        return self._store.check(self._store.locate(id_array(case_ids)))

    def read(self, located: Located, columns: list[str] | None = None) -> pa.Table | None:
        """The rows of :meth:`locate`'s cases (only the row groups holding them are read)."""
        return self._store.read(located, columns) if self.enabled else None

    def lookup(self, case_ids: Iterable[str] | pa.Array) -> list[pa.Table]:
        """Rows of ``case_ids`` (none, or one table; an id asked twice, once)."""
        table = self.read(self.locate(pc.unique(id_array(case_ids))))
        return [] if table is None else [table]

    def ids(self, case_ids: Iterable[str] | pa.Array) -> pa.Array:
        """The ids among ``case_ids`` that the cache holds (each once), in chunks whose file
        is there with its size and a readable footer (a damaged one is moved aside here,
        before the cases are counted as cached)."""
        ids = id_array(case_ids)
        found = self.locate(ids)
        if not len(found):
            return pa.array([], pa.string())
        return pc.unique(ids.take(pa.array(found.positions)))

    def load(self, case_ids: Iterable[str] | pa.Array) -> pd.DataFrame | None:
        """The cached rows of ``case_ids`` (one per id, or per id and load / tau), or None."""
        ids = pc.unique(id_array(case_ids))
        table = self.read(self.locate(ids))
        if table is None:
            return None
        return table.to_pandas()

    def store(self, df: pd.DataFrame, schema: pa.Schema) -> None:
        """Add solved rows (a chunk) to the cache, atomically."""
        if not self.enabled or df.empty:
            return
        extra = set(df.columns) - set(schema.names)
        missing = set(schema.names) - set(df.columns)
        if extra or missing:
            raise ValueError(
                f"columns do not match the schema: unexpected {sorted(extra)}, "
                f"missing {sorted(missing)}"
            )
        self.store_table(
            pa.Table.from_pandas(df[schema.names], schema=schema, preserve_index=False)
        )

    def store_table(self, table: pa.Table) -> None:
        """Add solved rows given as an Arrow table (with ``case_id``) to the cache."""
        if not self.enabled or not table.num_rows:
            return
        self._store.store(table)
        self.stored += table.num_rows

    def flush(self) -> None:
        """Commit the index rows of the chunks stored so far (they are on disk already)."""
        self._store.flush()

    def close(self) -> None:
        """Commit what is queued and release the namespace."""
        self._store.close()

    def __enter__(self) -> ResultCache:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
