"""The paced real-time loop of a live link end: loop time on the monotonic clock, a duration
stop, and a wait on the radio port until the next instant the loop has work for.

The live station (:mod:`ground.station.loop`), the emulated plant side
(:mod:`emulator.node.realtime`) and the simulated Uno (:mod:`hil.live_uno`) all run the same
outer loop: take ``t0`` from the monotonic clock, stop once ``duration_s`` has passed, and
between two instants of their own grid sleep in ``select`` on the port so that bytes are read
(and stamped) as soon as they arrive. :class:`Pacer` is that loop's clock; the clock and the
wait are parameters, so that a test drives a loop with a fake clock and no real time.

It lives in the protocol layer because that is the one layer all three may import
(docs/architecture.md).
"""

from __future__ import annotations

import math
import select
import time
from collections.abc import Callable

__all__ = ["Pacer", "next_grid_s", "steps_per_tick", "wait_readable"]

#: Instants closer than this to a grid point count as on it (float rounding of ``k * period``).
_GRID_EPS = 1e-9


def steps_per_tick(part_s: float, tick_s: float, what: str, rtol: float = _GRID_EPS) -> int:
    """How many ``part_s`` steps make one node tick ``tick_s`` (plant steps, pacing slices).

    Parameters
    ----------
    part_s : float
        The step, s.
    tick_s : float
        The node tick ``T_s / r_p``, s.
    what : str
        Name of the step in the message (``"plant step"``).
    rtol : float
        Tolerance on the ratio, relative to it (float rounding of the two periods).

    Returns
    -------
    int
        ``tick_s / part_s``, at least 1.

    Raises
    ------
    ValueError
        If ``part_s`` is not positive or does not divide ``tick_s``.

    Examples
    --------
    >>> steps_per_tick(1e-3, 5e-3, "plant step")
    5
    """
    ratio = tick_s / part_s if part_s > 0 else math.inf
    if not math.isfinite(ratio) or round(ratio) < 1 or abs(ratio - round(ratio)) > rtol * ratio:
        raise ValueError(f"{what} {part_s} s must divide the node tick {tick_s} s")
    return round(ratio)


def wait_readable(fd: int, timeout_s: float) -> bool:
    """Block until ``fd`` is readable or ``timeout_s`` has passed (``select``).

    Parameters
    ----------
    fd : int
        File descriptor (the radio port).
    timeout_s : float
        Longest wait, s (>= 0).

    Returns
    -------
    bool
        True if the descriptor is readable (bytes, or a hang-up the next read reports).
    """
    ready, _, _ = select.select([fd], [], [], timeout_s)
    return bool(ready)


def next_grid_s(now_s: float, period_s: float) -> float:
    """The first instant ``k * period_s`` (k integer) strictly after ``now_s``.

    Parameters
    ----------
    now_s : float
        Loop time, s.
    period_s : float
        Grid period, s (> 0).

    Returns
    -------
    float
        ``k * period_s``; a ``now_s`` within 1e-9 of a grid point counts as on it, so the
        next point is one period later (``k * period`` is rarely exact in binary).

    Examples
    --------
    >>> next_grid_s(0.004999999999, 0.005)
    0.01
    >>> next_grid_s(0.0051, 0.005)
    0.01
    """
    return (math.floor(now_s / period_s + _GRID_EPS) + 1) * period_s


class Pacer:
    """Loop time of a real-time loop on one port: ``t0``, the duration, the wait.

    Parameters
    ----------
    fd : int
        Descriptor the loop waits on (non-blocking radio port).
    duration_s : float or None
        Run time after :meth:`start`, s (None: until the loop stops for its own reasons).
    clock : callable
        Monotonic clock, s (``time.monotonic``; a fake one in tests).
    wait : callable
        ``wait(fd, timeout_s) -> readable`` (:func:`wait_readable`; a fake one in tests, which
        advances the fake clock).
    max_wait_s : float
        Longest single wait, s, so that a stop request (a signal) is seen promptly.

    Examples
    --------
    A fake clock that the fake wait moves on (no bytes ever arrive):

    >>> t = [0.0]
    >>> def wait(fd, timeout_s):
    ...     t[0] += timeout_s
    ...     return False
    >>> p = Pacer(0, 0.01, clock=lambda: t[0], wait=wait)
    >>> p.start()
    0.0
    >>> p.wait_until(0.005)
    (False, 0.005)
    >>> p.expired(p.now_s()), p.expired(0.01)
    (False, True)
    """

    def __init__(
        self,
        fd: int,
        duration_s: float | None,
        clock: Callable[[], float] = time.monotonic,
        wait: Callable[[int, float], bool] = wait_readable,
        max_wait_s: float = math.inf,
    ) -> None:
        self.fd = fd
        self.duration_s = duration_s
        self._clock = clock
        self._wait = wait
        self.max_wait_s = max_wait_s
        #: monotonic instant of loop time 0 (set by :meth:`start`)
        self.t0_s = 0.0

    def start(self) -> float:
        """Take loop time 0 from the clock now.

        Returns
        -------
        float
            The monotonic instant ``t0`` (the records' ``t0_monotonic_s``).
        """
        self.t0_s = self._clock()
        return self.t0_s

    def now_s(self) -> float:
        """Loop time now, s since :meth:`start`."""
        return self._clock() - self.t0_s

    def expired(self, now_s: float) -> bool:
        """True once ``now_s`` (loop time) has reached the duration (never without one)."""
        return self.duration_s is not None and now_s >= self.duration_s

    def wait_until(self, t_s: float) -> tuple[bool, float]:
        """Wait on the port until loop time ``t_s`` (at most ``max_wait_s``) or until readable.

        Parameters
        ----------
        t_s : float
            Loop time of the next instant the loop has work for; in the past: no wait, only a
            look at the port.

        Returns
        -------
        (bool, float)
            Whether the port is readable, and the loop time after the wait (the instant the
            bytes, if any, are stamped with).
        """
        timeout_s = min(max(t_s - self.now_s(), 0.0), self.max_wait_s)
        ready = self._wait(self.fd, timeout_s)
        return ready, self.now_s()
