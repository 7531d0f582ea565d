"""Writing a stored oracle: its arrays and the commit whose code computed them, in one
``.npz`` written atomically (through a temporary name), for the generators of this folder."""

from __future__ import annotations

import subprocess
from collections.abc import Mapping
from pathlib import Path

import numpy as np


def head_commit() -> str:
    """The checked-out commit (``git rev-parse HEAD``)."""
    return subprocess.run(
        ["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True
    ).stdout.strip()


#: The fields of a rigid :class:`shipmodel.loads.DeckLoad` in :func:`case_rows`.
LOAD_FIELDS = ("m", "x0", "v0", "a", "t_start", "h")


def case_rows(ship, loads) -> np.ndarray:
    """One row per load of a case of rigid loads: the ship's coefficients, ``L``, ``Lg``,
    ``g0``, then the load's model (1 mass, 2 force), :data:`LOAD_FIELDS` and ``driven`` (0 or
    1). A test compares the rows of the cases it draws with the stored ones bit for bit, so
    that a changed case fails there instead of being compared with another case's oracle."""
    from shipmodel import COEFFICIENTS

    hull = [float(getattr(ship, k)) for k in COEFFICIENTS + ("L", "Lg", "g0")]
    return np.array(
        [hull + [1.0 if ld.model == "mass" else 2.0]
         + [float(getattr(ld, k)) for k in LOAD_FIELDS] + [float(ld.driven)]
         for ld in loads],
        dtype=float,
    )  # fmt: skip


def same_case(stored: np.ndarray, ship, loads, name: str, script: str) -> None:
    """Raise unless ``stored`` (:func:`case_rows` of the stored case ``name``) are the rows of
    ``ship`` and ``loads``, bit for bit (``script``: the generator to rerun)."""
    got = case_rows(ship, loads)
    if got.shape != stored.shape or not np.array_equal(got, stored):
        raise AssertionError(f"case {name!r} is not the stored one: run python -m {script}")


def write_oracle(out: Path, arrays: Mapping[str, np.ndarray], commit: str | None = None) -> None:
    """``arrays`` and ``commit`` (default: :func:`head_commit`) into ``out``, atomically."""
    commit = commit or head_commit()
    tmp = out.with_suffix(".tmp.npz")
    np.savez_compressed(tmp, commit=np.array(commit), **arrays)
    tmp.replace(out)
    print(f"wrote {out} ({len(arrays)} arrays, commit {commit[:10]})")
