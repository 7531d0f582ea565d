"""Progress lines off a terminal (``pipeline.progress``), on a clock the test drives: when a
line comes (every 10 s, or 10 % more, never within 2 s of the last), and what it says (counts,
per cent, the rate since the first cases arrived and the ETA, computed here by hand)."""

from __future__ import annotations

import io

from pipeline.progress import Progress, eta_text, progress_line


class Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def _progress(total: int, tty: bool = False, show: bool = True):
    clock, lines = Clock(), []
    p = Progress(
        total,
        lambda line, to_stderr: lines.append((clock.t, line, to_stderr)),
        tty=tty,
        show=show,
        stream=io.StringIO(),
        clock=clock,
    )
    return p, clock, lines


def test_lines_come_every_ten_seconds_and_every_ten_per_cent():
    p, clock, lines = _progress(10_000)
    # 1 % every second from t = 101 s: by time alone a line at 10 s since the start
    for _ in range(30):
        clock.t += 1.0
        p.update(100)
    assert [t for t, _, _ in lines] == [110.0, 120.0, 130.0]
    # then 20 % in one batch: due by per cent, but within 2 s of the last line: held back
    clock.t += 1.0
    p.update(2000)
    assert len(lines) == 3
    clock.t += 1.5  # 2.5 s since the last line, 20 % more since it: a line
    p.update(100)
    assert lines[-1][0] == 132.5
    # the last batch completes the run: no line (the run's closing line follows)
    clock.t += 60.0
    p.update(10_000 - p.done)
    assert len(lines) == 4
    assert all(to_stderr for _, _, to_stderr in lines)


def test_a_line_gives_the_counts_the_rate_since_the_first_cases_and_the_eta():
    p, clock, lines = _progress(1_000_000)
    clock.t += 5.0  # the workers' start: no case yet
    p.update(2_000)  # the first batch, at t = 105 s
    for _ in range(5):
        clock.t += 2.0
        p.update(50_000)
    # 10 % more at t = 109 s (102,000) and at 113 s (202,000): lines; the rate is the one
    # since the first batch (100,000 cases in 4 s, 200,000 in 8 s: 25,000 cases/s) and the
    # ETA what is left at that rate (898,000 / 25,000 = 35.9 s; 798,000 / 25,000 = 31.9 s)
    assert [(t, line) for t, line, _ in lines] == [
        (109.0, "solved 102,000 of 1,000,000 cases (10.2 %), 25,000 cases/s, ETA 36 s"),
        (113.0, "solved 202,000 of 1,000,000 cases (20.2 %), 25,000 cases/s, ETA 32 s"),
    ]


def test_on_a_terminal_the_lines_go_to_the_log_only_and_progress_false_keeps_stderr_quiet():
    for tty, show in ((True, True), (False, False)):
        p, clock, lines = _progress(100, tty=tty, show=show)
        for _ in range(10):
            clock.t += 3.0
            p.update(5)
        p.close()
        assert lines and not any(to_stderr for _, _, to_stderr in lines)


def test_a_short_run_says_nothing_before_its_end():
    p, clock, lines = _progress(1000)
    for _ in range(9):
        clock.t += 0.2
        p.update(100)
    assert lines == []


def test_the_texts():
    assert eta_text(0.4) == "< 1 s" and eta_text(42.4) == "42 s"
    assert eta_text(185) == "3 min 5 s" and eta_text(4320) == "1 h 12 min"
    assert progress_line(5, 200, None) == "solved 5 of 200 cases (2.5 %)"
