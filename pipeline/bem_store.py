"""The panel code's solutions on disk: one file per hull's mesh, so that a rerun, or a sweep that
returns to a hull, solves nothing again.

:class:`DiskStore` is the :class:`shipmodel.hydro.bem.HydroStore` of a run: under
``<results_dir>/.cache/bem/``, one ``<key>.npz`` per key (a digest of the mesh, the lid, the
water and the Capytaine version, computed by ``shipmodel.hydro.bem``), holding every frequency
solved so far (``omega``, capytaine's ``added`` and ``damping`` matrices). A save merges with
what the file holds (the union of the frequencies, the new values winning), written to a
temporary name and renamed, so that a reader never sees half a file and two runs sharing the
cache lose nothing but, at worst, a frequency one of them solves again. A file that cannot be
read counts as absent (it is solved again and replaced).

:class:`RecordingStore` is what a worker process gets: it reads the disk store and keeps what
it would save in memory, for the parent to save (workers write no files).
"""

from __future__ import annotations

import io
import os
import uuid
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .fsio import commit

__all__ = ["DiskStore", "RecordingStore", "merge_entries"]

_KEYS = ("omega", "added", "damping")


def merge_entries(
    old: Mapping[str, Any] | None, new: Mapping[str, Any]
) -> dict[str, np.ndarray]:
    """The union of two entries' frequencies, sorted (``new``'s values where both have one)."""
    rows: dict[float, tuple[np.ndarray, np.ndarray]] = {}
    for entry in (old, new):
        if entry is None:
            continue
        for w, a, b in zip(entry["omega"], entry["added"], entry["damping"], strict=True):
            rows[float(w)] = (np.asarray(a, float), np.asarray(b, float))
    ws = sorted(rows)
    return {
        "omega": np.asarray(ws, dtype=float),
        "added": np.stack([rows[w][0] for w in ws]),
        "damping": np.stack([rows[w][1] for w in ws]),
    }


class DiskStore:
    """A :class:`shipmodel.hydro.bem.HydroStore` of ``.npz`` files in ``folder`` (made when
    first written).

    Parameters
    ----------
    folder : the store's folder (``<results_dir>/.cache/bem``)
    """

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)

    def __repr__(self) -> str:
        return f"DiskStore({str(self.folder)!r})"

    def path(self, key: str) -> Path:
        """The file of ``key`` (a hex digest)."""
        if not key or not all(c in "0123456789abcdef" for c in key):
            raise ValueError(f"not a store key: {key!r}")
        return self.folder / f"{key}.npz"

    def load(self, key: str) -> dict[str, np.ndarray] | None:
        """The entry of ``key``, or None (absent, or unreadable: solved again)."""
        path = self.path(key)
        try:
            with np.load(path, allow_pickle=False) as data:
                entry = {k: np.asarray(data[k]) for k in _KEYS}
        except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError):
            return None
        n = len(entry["omega"])
        if entry["added"].shape != (n, 2, 2) or entry["damping"].shape != (n, 2, 2):
            return None
        return entry

    def save(self, key: str, arrays: Mapping[str, Any]) -> None:
        """Merge ``arrays`` into the entry of ``key`` and write it atomically."""
        merged = merge_entries(self.load(key), arrays)
        path = self.path(key)
        self.folder.mkdir(parents=True, exist_ok=True)
        buf = io.BytesIO()
        np.savez(buf, **merged)
        tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex[:8]}.tmp")
        try:
            with open(tmp, "wb") as fh:
                fh.write(buf.getvalue())
                fh.flush()
                os.fsync(fh.fileno())
            commit(tmp, path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise


class RecordingStore:
    """Reads ``base`` (or nothing), keeps what is saved in :attr:`saved` (key -> entry), and
    answers later loads from it: a worker's store, whose saves the parent writes."""

    def __init__(self, base: DiskStore | None) -> None:
        self.base = base
        self.saved: dict[str, dict[str, np.ndarray]] = {}

    def load(self, key: str) -> Mapping[str, np.ndarray] | None:
        if key in self.saved:
            return self.saved[key]
        return None if self.base is None else self.base.load(key)

    def save(self, key: str, arrays: Mapping[str, Any]) -> None:
        self.saved[key] = merge_entries(self.saved.get(key), arrays)
