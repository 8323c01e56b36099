"""Real-time scheduling of a station process (``--rt-priority``).

On a loaded machine the kernel's fair scheduler wakes a sleeping loop milliseconds late: the
station's ticks measured p50 2.8 ms, p99 10.9 ms late with 12 runnable processes on 2 cores,
but 0.10 / 0.15 ms under ``SCHED_FIFO`` on the same machine at the same time
(docs/benchmarks.md). The loops sleep between ticks (a few percent of one core), and the
kernel's real-time throttling (``sched_rt_runtime_us``, 95 % by default) keeps a runaway loop
from starving the machine, so a fixed priority is the standard remedy (as ``chrt -f``).
"""

from __future__ import annotations

import gc
import os
from collections.abc import Iterator
from contextlib import contextmanager

from ground.station.port import StationError

__all__ = ["check_priority", "no_gc", "use_realtime_priority"]


def check_priority(priority: int) -> str | None:
    """The sentence for a bad ``--rt-priority`` value, or None (0 = off, 1 to 99 = SCHED_FIFO).

    Examples
    --------
    >>> check_priority(100)
    '--rt-priority must be 0 (off) or 1 to 99 (SCHED_FIFO priority), got 100'
    """
    if not 0 <= priority <= 99:
        return f"--rt-priority must be 0 (off) or 1 to 99 (SCHED_FIFO priority), got {priority}"
    return None


def use_realtime_priority(priority: int) -> None:
    """Run this process under ``SCHED_FIFO`` at ``priority`` (0: leave the scheduler alone).

    Parameters
    ----------
    priority : int
        0, or 1 to 99.

    Raises
    ------
    StationError
        If the system refuses (no CAP_SYS_NICE, or no real-time scheduling on this system).
    """
    if priority == 0:
        return
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (OSError, AttributeError) as exc:
        why = getattr(exc, "strerror", None) or str(exc)
        raise StationError(
            f"--rt-priority {priority} refused by the system ({why}): run as root or grant "
            "CAP_SYS_NICE, or leave the option out"
        ) from None


@contextmanager
def no_gc() -> Iterator[None]:
    """No garbage-collector pass inside a real-time loop.

    One full collection first, the survivors frozen (:func:`gc.freeze`), the collector off
    until the end: its full passes stalled the HIL bridges for up to 0.2 s (docs/benchmarks.md,
    ``hil.realtime.realtime_section``). The loops create no reference cycles; their objects are
    freed by reference counting.
    """
    gc.collect()
    gc.freeze()
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        gc.unfreeze()
        if was_enabled:
            gc.enable()
