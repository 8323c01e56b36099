"""Progress lines: none for a short job, one per EVERY_S with an ETA, silenced by `wnc -q`."""

from __future__ import annotations

import io

from ground.cli import progress as pg


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_lines_with_eta_and_none_for_short_jobs() -> None:
    clock, out = Clock(), io.StringIO()
    bar = pg.Progress("job", total=100, unit="gains", stream=out, clock=clock)
    clock.t = 0.5
    bar.update(10)
    assert out.getvalue() == ""  # within FIRST_AFTER_S
    clock.t = 2.0
    bar.update(20)  # 20 % after 2 s: 8 s to go
    assert out.getvalue() == "job: 20/100 gains (20 %), 2 s elapsed, ETA 8 s\n"
    clock.t = 3.0
    bar.update(30)
    assert bar.lines == 1  # next line only EVERY_S later
    clock.t = 2.0 + pg.EVERY_S
    bar.update(50)
    assert bar.lines == 2 and out.getvalue().endswith("(50 %), 5 s elapsed, ETA 5 s\n")


def test_quiet_silences() -> None:
    clock, out = Clock(), io.StringIO()
    bar = pg.Progress("job", stream=out, clock=clock)
    pg.set_quiet(True)
    try:
        clock.t = 10.0
        bar.update(1)
    finally:
        pg.set_quiet(False)
    assert out.getvalue() == ""
    bar.update(2)
    assert out.getvalue() == "job: 2, 10 s elapsed\n"
