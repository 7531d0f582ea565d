"""``shipstudy-cache`` (``python -m pipeline.cache``): see and prune the result cache.

::

    shipstudy-cache info  [results_dir=DIR]
    shipstudy-cache prune [results_dir=DIR] [--namespace NAME ...] [--older-than AGE]
                          [--max-size SIZE] [--foreign] [--all] [--dry-run]

The cache is ``<results_dir>/.cache``; ``results_dir`` (also ``--results-dir DIR``) is
resolved as the run stage resolves it: absolute, or relative to the project root in a checkout
and to the current directory for an installed package; default ``results``.

``info`` lists each namespace (one folder of the cache: one kind of rows, summary, series,
loads or load_series, for one set of solver settings and one solver fingerprint) with its
cases, chunk files, size, last use, solver fingerprint (``installed`` when it is the one of the
installed code, which alone can reuse it) and settings. ``prune`` removes whole namespaces:
those named (``--namespace``, a folder name or a unique prefix of one), those last used longer
ago than ``--older-than`` (a number with ``s``, ``m``, ``h``, ``d`` or ``w``; days without
one), those whose fingerprint is not the installed one (``--foreign``; a namespace made before
the cache kept an index has no recorded fingerprint and counts as foreign: the installed code
would have recorded it on first use), the least recently used until the cache is at most
``--max-size`` (bytes, or with ``K``, ``M``, ``G``, ``T``: powers of 1024), or all of it
(``--all``; ``make clean-cache``). With ``--dry-run`` it says what it would remove and removes
nothing. A namespace that a run is using (it holds the namespace's lock) is never removed:
it is named as skipped.

Exit codes: 0 done (also when a namespace in use was skipped); 2 an invalid argument (one line
on stderr).
"""

from __future__ import annotations

import argparse
import fcntl
import json
import os
import re
import shutil
import sqlite3
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from ..layout import base_dir
from . import solver_fingerprint
from .store import INDEX_NAME

__all__ = [
    "main",
    "run",
    "namespaces",
    "select",
    "parse_size",
    "parse_age",
    "ArgumentError",
    "Busy",
    "NamespaceInfo",
    "namespace_info",
    "remove_namespace",
    "EXIT_ARGS",
]

#: Exit code of an invalid argument.
EXIT_ARGS = 2
_UNITS = {"": 1, "k": 2**10, "m": 2**20, "g": 2**30, "t": 2**40}
_AGES = {"s": 1, "m": 60, "h": 3600, "d": 86400, "w": 7 * 86400}


class ArgumentError(ValueError):
    """An invalid command-line argument (the message is one line)."""


@dataclass(frozen=True)
class NamespaceInfo:
    """What ``shipstudy-cache info`` shows of a namespace: its folder, its meta (empty for a
    namespace made before the index), cases (None: not indexed yet), chunk files, bytes
    (everything in the folder), last use [s since the epoch]."""

    folder: Path
    meta: dict[str, str]
    cases: int | None
    chunks: int
    bytes: int
    last_used: float


def _folder_bytes(folder: Path) -> int:
    total = 0
    for dirpath, _, files in os.walk(folder):
        for f in files:
            try:
                total += os.stat(os.path.join(dirpath, f)).st_size
            except OSError:
                pass
    return total


def namespace_info(folder: Path) -> NamespaceInfo:
    """The :class:`NamespaceInfo` of a namespace folder, read without changing it."""
    index = folder / INDEX_NAME
    chunks = [p for p in folder.glob("*.parquet") if not p.name.startswith(".")]
    size = _folder_bytes(folder)
    mtimes = [p.stat().st_mtime for p in chunks] or [folder.stat().st_mtime]
    if not index.exists():
        return NamespaceInfo(folder, {}, None, len(chunks), size, max(mtimes))
    con = sqlite3.connect(f"file:{index}?mode=ro", uri=True, timeout=120)
    try:
        meta = dict(con.execute("select key, value from meta"))
        (cases,) = con.execute("select count(*) from cases").fetchone()
    finally:
        con.close()
    last = max(float(meta.get("last_used", 0.0)), max(mtimes))
    return NamespaceInfo(folder, meta, int(cases), len(chunks), size, last)


class Busy(RuntimeError):
    """The namespace is in use by another process (its lock is held)."""


def remove_namespace(folder: Path) -> None:
    """Remove a namespace folder, holding its lock exclusively.

    Raises
    ------
    Busy
        A process uses the namespace (holds its lock).
    """
    path = folder / ".lock"
    with open(path, "a+") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise Busy(f"{folder} is in use by a run") from None
        shutil.rmtree(folder)


def parse_size(text: str) -> int:
    """``500M``, ``2G``, ``1.5GiB``, ``1048576`` -> bytes (``K``, ``M``, ``G``, ``T``: powers
    of 1024)."""
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+)\s*([kmgt]?)(i?b)?\s*", text, re.IGNORECASE)
    if not m:
        raise ArgumentError(f"--max-size={text}: expected bytes, or a number with K, M, G or T")
    return int(float(m.group(1)) * _UNITS[m.group(2).lower()])


def parse_age(text: str) -> float:
    """``30`` (days), ``12h``, ``2w``, ``90m``, ``3600s`` -> seconds."""
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+)\s*([smhdw]?)\s*", text, re.IGNORECASE)
    if not m:
        raise ArgumentError(
            f"--older-than={text}: expected a number of days, or a number with s, m, h, d or w"
        )
    return float(m.group(1)) * _AGES[(m.group(2) or "d").lower()]


def _human(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n:.1f} TiB"


@dataclass(frozen=True)
class Namespace:
    """A namespace as ``info`` shows it."""

    info: NamespaceInfo

    @property
    def name(self) -> str:
        return self.info.folder.name

    @property
    def payload(self) -> dict:
        text = self.info.meta.get("payload")
        return json.loads(text) if text else {}

    @property
    def fingerprint(self) -> str | None:
        return self.payload.get("source")

    @property
    def kind(self) -> str:
        return self.info.meta.get("kind") or self.name.rsplit("-", 1)[0]

    def foreign(self, installed: str) -> bool:
        return self.fingerprint != installed

    def settings(self) -> str:
        p = self.payload
        if not p:
            return "unknown (made before the cache's index)"
        solver = ", ".join(f"{k}={v}" for k, v in sorted(p.get("solver", {}).items()))
        out = f"shipstudy {p.get('version', '?')}; {solver}"
        tau = self.info.meta.get("tau")
        if tau:
            lo, hi, num = json.loads(tau)
            out += f"; tau {lo:g} to {hi:g} ({num} samples)"
        elif "tau" in p:
            out += "; tau grid " + str(p["tau"])[:8]
        return out


def namespaces(root: Path) -> list[Namespace]:
    """The namespaces under the cache folder ``root``, by name."""
    if not root.is_dir():
        return []
    return [
        Namespace(namespace_info(p))
        for p in sorted(root.iterdir())
        if p.is_dir() and not p.name.startswith(".")
    ]


def select(
    found: list[Namespace],
    *,
    names: Sequence[str] = (),
    older_than: float | None = None,
    max_size: int | None = None,
    foreign: bool = False,
    everything: bool = False,
    now: float | None = None,
    installed: str | None = None,
) -> list[Namespace]:
    """The namespaces ``prune`` removes: the union of those named, those older than
    ``older_than`` [s], the foreign ones, and then the least recently used of the rest until
    what is left is at most ``max_size`` [bytes] (all with ``everything``)."""
    now = time.time() if now is None else now
    installed = solver_fingerprint() if installed is None else installed
    if everything:
        return list(found)
    chosen: dict[str, Namespace] = {}
    for name in names:
        hits = [ns for ns in found if ns.name == name] or [
            ns for ns in found if ns.name.startswith(name)
        ]
        if len(hits) != 1:
            what = "no namespace" if not hits else f"{len(hits)} namespaces"
            raise ArgumentError(f"--namespace={name}: {what} of that name (see info)")
        chosen[hits[0].name] = hits[0]
    for ns in found:
        if (older_than is not None and now - ns.info.last_used > older_than) or (
            foreign and ns.foreign(installed)
        ):
            chosen[ns.name] = ns
    if max_size is not None:
        left = sorted(
            (ns for ns in found if ns.name not in chosen), key=lambda ns: ns.info.last_used
        )
        total = sum(ns.info.bytes for ns in left)
        for ns in left:  # oldest first
            if total <= max_size:
                break
            chosen[ns.name] = ns
            total -= ns.info.bytes
    return [ns for ns in found if ns.name in chosen]


def _when(t: float) -> str:
    return time.strftime("%Y-%m-%d %H:%M", time.localtime(t))


def _info(root: Path, out) -> None:
    found = namespaces(root)
    installed = solver_fingerprint()
    total = sum(ns.info.bytes for ns in found)
    print(
        f"cache {root}: {len(found)} namespace(s), {_human(total)}; installed solver "
        f"fingerprint {installed}",
        file=out,
    )
    for ns in found:
        cases = "not indexed yet" if ns.info.cases is None else f"{ns.info.cases:,} cases"
        fp = ns.fingerprint
        whose = "unknown" if fp is None else f"{fp} ({'installed' if fp == installed else 'other'})"
        print(
            f"  {ns.name}: {ns.kind}, {cases}, {ns.info.chunks} chunk(s), "
            f"{_human(ns.info.bytes)}, last used {_when(ns.info.last_used)}; "
            f"solver fingerprint {whose}; {ns.settings()}",
            file=out,
        )


def _prune(root: Path, chosen: list[Namespace], dry_run: bool, out) -> None:
    verb = "would remove" if dry_run else "removed"
    freed = 0
    for ns in chosen:
        if not dry_run:
            try:
                remove_namespace(ns.info.folder)
            except Busy:
                print(f"  skipped {ns.name}: in use by a run", file=out)
                continue
        freed += ns.info.bytes
        print(f"  {verb} {ns.name} ({ns.kind}, {_human(ns.info.bytes)})", file=out)
    left = sum(ns.info.bytes for ns in namespaces(root)) if not dry_run else None
    tail = "" if left is None else f"; {_human(left)} left"
    print(f"cache {root}: {verb} {len(chosen)} namespace(s), {_human(freed)}{tail}", file=out)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2 (argparse prints its usage first)
        raise ArgumentError(message)


def _parser() -> argparse.ArgumentParser:
    ap = _Parser(
        prog="shipstudy-cache",
        description="See and prune the result cache (<results_dir>/.cache).",
    )
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, text in (("info", "list the namespaces"), ("prune", "remove namespaces")):
        p = sub.add_parser(name, help=text, description=text)
        p.add_argument("--results-dir", help="the results folder (default: results)")
        p.add_argument("overrides", nargs="*", help="results_dir=DIR, as for shipstudy-run")
        if name == "prune":
            p.add_argument("--namespace", action="append", default=[], help="a namespace")
            p.add_argument("--older-than", help="last used longer ago (days; or s, m, h, d, w)")
            p.add_argument("--max-size", help="remove the least recently used down to this")
            p.add_argument("--foreign", action="store_true", help="other solver fingerprints")
            p.add_argument("--all", action="store_true", help="the whole cache")
            p.add_argument("--dry-run", action="store_true", help="say what, remove nothing")
    return ap


def _results_dir(args: argparse.Namespace) -> Path:
    value = args.results_dir
    for text in args.overrides:
        key, sep, val = text.partition("=")
        if key != "results_dir" or not sep:
            raise ArgumentError(f"{text}: not an argument; expected results_dir=DIR")
        value = val
    path = Path(value or "results").expanduser()
    return path if path.is_absolute() else base_dir() / path


def run(argv: Sequence[str], out: TextIO | None = None) -> int:
    """The command with ``argv`` (without the program's name); returns the exit code.

    Raises
    ------
    ArgumentError
        An invalid argument.
    """
    out = sys.stdout if out is None else out
    args = _parser().parse_args(list(argv))
    root = _results_dir(args) / ".cache"
    if args.command == "info":
        _info(root, out)
        return 0
    criteria = (args.namespace, args.older_than, args.max_size, args.foreign, args.all)
    if not any(criteria):
        raise ArgumentError(
            "prune: say what to remove: --namespace, --older-than, --max-size, --foreign or --all"
        )
    chosen = select(
        namespaces(root),
        names=args.namespace,
        older_than=None if args.older_than is None else parse_age(args.older_than),
        max_size=None if args.max_size is None else parse_size(args.max_size),
        foreign=args.foreign,
        everything=args.all,
    )
    _prune(root, chosen, args.dry_run, out)
    return 0


def main(argv: Sequence[str] | None = None) -> None:
    """Console script ``shipstudy-cache``."""
    try:
        code = run(sys.argv[1:] if argv is None else argv)
    except ArgumentError as err:
        print(f"shipstudy-cache: invalid argument: {err}", file=sys.stderr)
        code = EXIT_ARGS
    sys.exit(code)
