"""Case ids as the keys of the cache's index, and the rows of a chunk as runs of a case.

Case ids are the pipeline's: 16 hex digits (8 bytes of BLAKE2b), kept in the index as a signed
64-bit integer. A chunk keeps each case's rows together (one row of the summary, ``tau_num``
rows of a time series, one a load): the index gives the first row and the count.
"""

from __future__ import annotations

import binascii
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

__all__ = ["Located", "case_keys", "id_array", "runs", "ranges"]


def case_keys(case_ids: pa.Array | pa.ChunkedArray) -> np.ndarray:
    """The index keys of case ids: each id's 16 hex digits as a signed 64-bit integer.

    Raises
    ------
    ValueError
        An id that is not 16 hex digits.
    """
    if isinstance(case_ids, pa.ChunkedArray):
        case_ids = case_ids.combine_chunks()
    n = len(case_ids)
    if not n:
        return np.zeros(0, np.int64)
    if case_ids.null_count or not pc.all(pc.equal(pc.utf8_length(case_ids), 16)).as_py():
        bad = case_ids.filter(pc.invert(pc.equal(pc.utf8_length(case_ids), 16)))
        raise ValueError(f"not a case id (16 hex digits): {bad[0] if len(bad) else None!r}")
    # the ids' characters straight from the Arrow buffers: no Python string per id
    start = int(np.frombuffer(case_ids.buffers()[1], np.int32, 1, case_ids.offset * 4)[0])
    text = memoryview(case_ids.buffers()[2])[start : start + 16 * n]
    try:
        raw = binascii.unhexlify(text)
    except (binascii.Error, ValueError):
        raise ValueError("not a case id (16 hex digits) among the ids") from None
    return np.frombuffer(raw, ">i8").astype(np.int64)


def id_array(case_ids: Iterable[str] | pa.Array | pa.ChunkedArray) -> pa.Array:
    """The ids as one Arrow string array."""
    if isinstance(case_ids, pa.ChunkedArray):
        return case_ids.combine_chunks()
    if isinstance(case_ids, pa.Array):
        return case_ids
    return pa.array(np.asarray(list(case_ids), dtype=object), pa.string())


@dataclass(frozen=True)
class Located:
    """Where the held ones of a query's ids are: ``positions`` into the query (ascending), and
    per position its chunk (the index's chunk id), first row and row count in that chunk."""

    positions: np.ndarray
    chunk: np.ndarray
    first: np.ndarray
    n: np.ndarray

    def __len__(self) -> int:
        return int(self.positions.size)

    def take(self, mask: np.ndarray) -> Located:
        return Located(self.positions[mask], self.chunk[mask], self.first[mask], self.n[mask])

    @staticmethod
    def empty() -> Located:
        z = np.zeros(0, np.int64)
        return Located(z, z, z, z)


def runs(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray] | tuple[None, None]:
    """``(first, n)`` of each case's run of consecutive rows, or ``(None, None)`` when a case's
    rows are not all consecutive."""
    if not keys.size:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    first = np.flatnonzero(np.r_[True, keys[1:] != keys[:-1]])
    if np.unique(keys[first]).size != first.size:
        return None, None
    n = np.diff(np.r_[first, keys.size])
    return first.astype(np.int64), n.astype(np.int64)


def ranges(first: np.ndarray, n: np.ndarray) -> np.ndarray:
    """The rows ``first[i] ... first[i] + n[i] - 1`` of every ``i``, in turn."""
    total = int(n.sum())
    if total == first.size:  # one row a case
        return first.astype(np.int64)
    heads = np.cumsum(n) - n  # where each case's rows start in the output
    return np.arange(total, dtype=np.int64) + np.repeat(first - heads, n)
