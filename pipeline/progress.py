"""Progress of a long solve, where it can be seen: a bar on a terminal, log lines elsewhere.

On a terminal, :class:`Progress` draws tqdm's bar on stderr. Off a terminal (a log file, a
batch job, CI) a bar would be one line rewritten in place, unreadable and written at the end
only, so it emits lines instead::

    solved 245,760 of 1,000,000 cases (24.6 %), 12,010 cases/s, ETA 1 min 3 s

one when :data:`EVERY_S` seconds have passed since the last, or another :data:`EVERY_PCT` per
cent of the cases are done, never two within :data:`MIN_GAP_S` seconds, and none in the first
:data:`MIN_GAP_S` seconds (a short run prints only its closing line). The rate is the one since
the first cases arrived (the workers' start-up is not counted against it) and the ETA is what
is left at that rate. The lines go to a callback, ``say(line, to_stderr)``: the run stage logs
them into ``run.log`` always, and on stderr off a terminal.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO

from tqdm import tqdm

__all__ = ["Progress", "progress_line", "eta_text", "EVERY_S", "EVERY_PCT", "MIN_GAP_S"]

#: A line at least this often [s] ...
EVERY_S = 10.0
#: ... or each time this many more per cent of the cases are done ...
EVERY_PCT = 10.0
#: ... but never two lines, nor the first, within this many seconds [s].
MIN_GAP_S = 2.0


def eta_text(seconds: float) -> str:
    """``42 s``, ``3 min 5 s``, ``1 h 12 min``; ``< 1 s`` below a second."""
    if seconds < 1:
        return "< 1 s"
    s = int(round(seconds))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60} s"
    return f"{s // 3600} h {s % 3600 // 60} min"


def progress_line(done: int, total: int, rate: float | None) -> str:
    """``solved <done> of <total> cases (<per cent> %), <rate> cases/s, ETA <time>``; the rate
    and the ETA are left out while unknown (``rate`` None)."""
    pct = 100.0 * done / total if total else 100.0
    line = f"solved {done:,} of {total:,} cases ({pct:.1f} %)"
    if rate is not None and rate > 0:
        line += f", {rate:,.0f} cases/s, ETA {eta_text((total - done) / rate)}"
    return line


class Progress:
    """Progress of ``total`` cases; :meth:`update` with each batch done.

    Parameters
    ----------
    total : cases to solve
    say : ``say(line, to_stderr)`` for each progress line (see the module's docstring)
    tty : whether stderr is a terminal (default: ``stream.isatty()``)
    show : progress wanted on stderr at all (``runner.progress``); the lines still go to
        ``say`` with ``to_stderr`` false
    stream : the bar's stream (stderr)
    clock : seconds, monotonic (tests give their own)
    """

    def __init__(
        self,
        total: int,
        say: Callable[[str, bool], None],
        *,
        tty: bool | None = None,
        show: bool = True,
        stream: TextIO | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        stream = sys.stderr if stream is None else stream
        tty = stream.isatty() if tty is None else tty
        self.total, self.say, self.clock = total, say, clock
        self.done = 0
        self.to_stderr = show and not tty
        self.bar = tqdm(
            total=total,
            unit="case",
            disable=not (show and tty),
            file=stream,
            delay=1.0,
            mininterval=0.5,
        )
        self.start = clock()
        self.first: tuple[float, int] | None = None  # when the first cases arrived, how many
        self.last_t = self.start
        self.last_pct = 0.0

    def rate(self, now: float) -> float | None:
        """Cases a second since the first ones arrived (None until a second batch)."""
        if self.first is None or now <= self.first[0] or self.done <= self.first[1]:
            return None
        return (self.done - self.first[1]) / (now - self.first[0])

    def update(self, n: int) -> None:
        """``n`` more cases are done."""
        self.bar.update(n)
        now = self.clock()
        self.done += n
        if self.first is None:
            self.first = (now, self.done)
        pct = 100.0 * self.done / self.total if self.total else 100.0
        due = now - self.last_t >= EVERY_S or pct - self.last_pct >= EVERY_PCT
        if due and now - self.last_t >= MIN_GAP_S and self.done < self.total:
            self.say(progress_line(self.done, self.total, self.rate(now)), self.to_stderr)
            self.last_t, self.last_pct = now, pct

    def close(self) -> None:
        self.bar.close()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
