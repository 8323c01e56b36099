"""Progress of long jobs on stderr: a plain line every few seconds, with an ETA when the total is
known; also when stderr is piped (a log file shows that the job is alive). ``wnc -q`` silences it.

Usage in a command::

    from ground.cli.progress import Progress

    bar = Progress("pmsm-margins", total=n_points, unit="points")
    for i in range(n_points):
        ...
        bar.update(i + 1)
    bar.close()

A job that ends within :data:`FIRST_AFTER_S` prints nothing.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["EVERY_S", "FIRST_AFTER_S", "Progress", "set_quiet"]

#: Nothing is printed for a job shorter than this (s).
FIRST_AFTER_S = 1.0
#: Seconds between two progress lines.
EVERY_S = 3.0

_quiet = False


def set_quiet(quiet: bool) -> None:
    """Silence (or re-enable) every progress line of this process (``wnc -q``).

    Parameters
    ----------
    quiet : bool
    """
    global _quiet
    _quiet = bool(quiet)


class Progress:
    """Plain progress lines ``label: done/total unit (p %), e s elapsed, ETA r s``.

    Parameters
    ----------
    label : str
        What runs (the command).
    total : float, optional
        Amount of work (samples, points, simulated seconds); without it no ETA is shown.
    unit : str
        Unit of ``done`` and ``total``.
    stream : file, optional
        Where to write (default ``sys.stderr`` at the time of each line).
    clock : callable, optional
        Monotonic clock in s (tests pass a fake).
    """

    def __init__(
        self,
        label: str,
        total: float | None = None,
        unit: str = "",
        stream: TextIO | None = None,
        clock: object = None,
    ) -> None:
        self.label = label
        self.total = total
        self.unit = unit
        self._stream = stream
        self._clock = clock if callable(clock) else time.monotonic
        self._start = self._clock()
        self._next = self._start + FIRST_AFTER_S
        self.lines = 0

    def _line(self, done: float) -> str:
        elapsed = self._clock() - self._start
        u = f" {self.unit}" if self.unit else ""
        if self.total:
            frac = min(max(done / self.total, 0.0), 1.0)
            eta = f", ETA {elapsed * (1.0 - frac) / frac:.0f} s" if frac > 0 else ""
            return (
                f"{self.label}: {done:.6g}/{self.total:.6g}{u} ({100 * frac:.0f} %), "
                f"{elapsed:.0f} s elapsed{eta}"
            )
        return f"{self.label}: {done:.6g}{u}, {elapsed:.0f} s elapsed"

    def update(self, done: float) -> None:
        """Report ``done`` units; prints at most one line per :data:`EVERY_S`.

        Parameters
        ----------
        done : float
        """
        if _quiet or self._clock() < self._next:
            return
        stream = self._stream or sys.stderr
        stream.write(self._line(done) + "\n")
        stream.flush()
        self.lines += 1
        self._next = self._clock() + EVERY_S

    def close(self) -> None:
        """End of the job (nothing more is printed)."""
        self._next = float("inf")
