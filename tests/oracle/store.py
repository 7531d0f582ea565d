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


def write_oracle(out: Path, arrays: Mapping[str, np.ndarray], commit: str | None = None) -> None:
    """``arrays`` and ``commit`` (default: :func:`head_commit`) into ``out``, atomically."""
    commit = commit or head_commit()
    tmp = out.with_suffix(".tmp.npz")
    np.savez_compressed(tmp, commit=np.array(commit), **arrays)
    tmp.replace(out)
    print(f"wrote {out} ({len(arrays)} arrays, commit {commit[:10]})")
