"""Files written whole or not at all, read with a one-line error, and the folder lock (a
leaf over :mod:`pipeline.layout`).

A file is written to a temporary name beside its target (staged), synced, and renamed into
place (committed), so that a reader, or a run that fails while writing, never sees half a
file. A temporary file is created with mode ``0o666`` less the process's umask, as ``open``
creates a file, so that a committed file has the usual mode; the umask itself is never
changed. Parquet files are written against an Arrow schema (:mod:`pipeline.tables`):
unexpected columns are rejected rather than written silently.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import secrets
import shutil
import socket
from collections.abc import Iterable, Iterator
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from .layout import REPORT_OUTPUTS

__all__ = [
    "check_columns",
    "write_table",
    "write_arrow",
    "stage_table",
    "stage_text",
    "commit",
    "atomic_write_text",
    "read_results",
    "ResultsFileError",
    "arrow_reason",
    "Busy",
    "folder_lock",
    "remove_report_outputs",
]


def _temp_path(path: Path) -> Path:
    """A new empty file ``.<name>.<random>.tmp`` beside ``path`` (mode 0o666 less the
    umask)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    while True:
        tmp = path.parent / f".{path.name}.{secrets.token_hex(6)}.tmp"
        try:
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
        except FileExistsError:
            continue
        return tmp


def _sync_folder(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError:
        pass


def commit(tmp: Path, path: Path) -> None:
    """Rename a staged file into place (atomic on one filesystem) and sync the folder."""
    os.replace(tmp, path)
    _sync_folder(path.parent)


def check_columns(names: Iterable[str], schema: pa.Schema) -> None:
    """Raise ValueError unless ``names`` are exactly the schema's columns (naming the
    unexpected and the missing ones)."""
    names = set(names)
    extra, missing = names - set(schema.names), set(schema.names) - names
    if extra or missing:
        raise ValueError(
            "columns do not match the schema: "
            f"unexpected {sorted(extra)}, missing {sorted(missing)}"
        )


def _to_arrow(
    df: pd.DataFrame | pa.Table, schema: pa.Schema, metadata: dict[str, str]
) -> pa.Table:
    if isinstance(df, pa.Table):  # already Arrow (the run's summary): its columns, in order
        check_columns(df.column_names, schema)
        table = df.select(schema.names).cast(schema)
    else:
        check_columns(df.columns, schema)
        table = pa.Table.from_pandas(df[schema.names], schema=schema, preserve_index=False)
    return table.replace_schema_metadata({**(schema.metadata or {}), **metadata})


def _dictionary_columns(schema: pa.Schema) -> list[str]:
    """The columns worth dictionary-encoding: text (few distinct values: experiment, model,
    status); trying it on a float column (nearly all values distinct, or one value, which
    zstd packs as small) cost a third of the summary's write."""
    return [
        f.name for f in schema if pa.types.is_string(f.type) or pa.types.is_dictionary(f.type)
    ]


def stage_table(
    parts: pd.DataFrame | pa.Table | Iterable[pd.DataFrame | pa.Table],
    schema: pa.Schema,
    path: Path,
    metadata: dict[str, str],
) -> Path:
    """Write ``parts`` (a frame or an Arrow table, or several written one row group after
    another, so that the whole table is never in memory) as Parquet to a temporary file
    beside ``path``, synced to disk, and return its name; :func:`commit` renames it to
    ``path``. The temporary file is removed if anything fails (a full disk: ``OSError`` with
    ``errno.ENOSPC``). Text columns are dictionary-encoded, numbers not.

    Raises
    ------
    ValueError
        A part has a column the schema does not know, or lacks one it requires.
    """
    if isinstance(parts, pd.DataFrame | pa.Table):
        parts = [parts]
    tmp = _temp_path(path)
    try:
        full = schema.with_metadata({**(schema.metadata or {}), **metadata})
        dictionary = _dictionary_columns(schema)
        with pq.ParquetWriter(tmp, full, compression="zstd", use_dictionary=dictionary) as writer:
            for df in parts:
                writer.write_table(_to_arrow(df, schema, metadata))
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return tmp


def write_table(df: pd.DataFrame, schema: pa.Schema, path: Path, metadata: dict[str, str]) -> None:
    """Write ``df`` as Parquet at ``path`` atomically (temporary file in the same folder, then
    rename), with ``schema`` and file-level ``metadata``.

    Raises
    ------
    ValueError
        ``df`` has a column the schema does not know, or lacks one it requires.
    """
    commit(stage_table(df, schema, path, metadata), path)


def write_arrow(table: pa.Table, path: Path, row_group_size: int | None = None) -> None:
    """Write an Arrow table as Parquet at ``path`` atomically (a temporary name beside it,
    synced, renamed), in row groups of at most ``row_group_size`` rows."""
    tmp = _temp_path(path)
    try:
        pq.write_table(table, tmp, row_group_size=row_group_size, compression="zstd")
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        commit(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def stage_text(path: Path, text: str) -> Path:
    """Write a text file to a temporary name beside ``path``, synced; see :func:`commit`."""
    tmp = _temp_path(path)
    try:
        with open(tmp, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return tmp


def atomic_write_text(path: Path, text: str) -> None:
    """Write a text file atomically."""
    commit(stage_text(path, text), path)


class ResultsFileError(OSError):
    """A results file that is missing or cannot be read; the message is one line naming it."""

    def __init__(self, path: Path, reason: str) -> None:
        self.path, self.reason = path, reason
        super().__init__(f"{path}: {reason}")


def arrow_reason(err: BaseException) -> str:
    """The gist of a pyarrow read error, without the file name it repeats: e.g. ``Parquet
    magic bytes not found in footer...``."""
    text = (str(err).splitlines() or [type(err).__name__])[0]
    return text.rsplit("': ", 1)[-1] or type(err).__name__


def read_results(path: Path, required: bool = True) -> pa.Table | None:
    """Read a results Parquet file whole (``summary.parquet``, ``timeseries.parquet``, ...).

    Returns None for a missing file that is not ``required``.

    Raises
    ------
    ResultsFileError
        The file is missing (and ``required``), or is not a readable Parquet file (truncated,
        overwritten, unreadable); the message gives the first line of pyarrow's reason.
    """
    if not path.is_file():
        if not required:
            return None
        raise ResultsFileError(path, "missing")
    try:
        return pq.read_table(path)
    except (OSError, pa.ArrowException) as err:
        raise ResultsFileError(path, f"unreadable ({arrow_reason(err)})") from None


class Busy(RuntimeError):
    """Another run holds the lock of the results folder."""

    def __init__(self, folder: Path, holder: str) -> None:
        self.folder, self.holder = folder, holder
        super().__init__(f"{folder} is locked by {holder}")


@contextlib.contextmanager
def folder_lock(folder: Path, results: Path) -> Iterator[None]:
    """Hold ``<results_dir>/.locks/<name>.lock`` (``fcntl.flock``, exclusive; a multirun job's
    ``<name>__<job>.lock``) for the run: a second run of the same folder is refused instead of
    interleaving its writes with the first's. The kernel releases the lock on any exit of the
    process, even SIGKILL; the file stays, empty of meaning until the next run takes it.

    Raises
    ------
    Busy
        Another process holds the lock.
    """
    rel = folder.relative_to(results) if folder.is_relative_to(results) else Path(folder.name)
    path = results / ".locks" / ("__".join(rel.parts) + ".lock")
    path.parent.mkdir(parents=True, exist_ok=True)
    folder.mkdir(parents=True, exist_ok=True)
    fh = open(path, "a+")  # noqa: SIM115 - held for the whole run
    try:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.seek(0)
            holder = fh.read().strip() or "another run"
            raise Busy(folder, holder) from None
        fh.seek(0)
        fh.truncate()
        fh.write(f"run pid {os.getpid()} on {socket.gethostname()}\n")
        fh.flush()
        yield
    finally:
        fh.close()  # releases the lock


def remove_report_outputs(folder: Path) -> None:
    """Remove a report built from earlier results (figures/, tables/, report.md, .html)."""
    for name in REPORT_OUTPUTS:
        path = folder / name
        if path.is_dir():
            shutil.rmtree(path)
        else:
            path.unlink(missing_ok=True)
