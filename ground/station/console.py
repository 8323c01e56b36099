"""The operator's console view of a running station (rich Live, only on a terminal).

Signals as reconstructed, commands sent, external command, link quality, tick lateness,
controller, and the last events; redrawn at most twice a second from the loop, after the tick's
frame was written (rendering costs a few milliseconds: ``--json-lines`` is the machine output).
The per-direction one-way delays are shown as "n/a": they need the plant's clock
(docs/station.md).
"""

from __future__ import annotations

from collections import deque
from typing import Any

__all__ = ["ConsoleView"]

_REDRAW_S = 0.5
_EVENTS_SHOWN = 6


class ConsoleView:
    """An :class:`~ground.station.loop.Output` drawing a rich Live table.

    Parameters
    ----------
    measured, commands : list of str
        Signal names of the node description.
    console : rich.console.Console, optional
        Where to draw (default: stderr).
    """

    def __init__(self, measured: list[str], commands: list[str], console: Any = None) -> None:
        from rich.console import Console
        from rich.live import Live

        self._measured = measured
        self._commands = commands
        self._events: deque[str] = deque(maxlen=_EVENTS_SHOWN)
        self._next_s = 0.0
        self._last: dict[str, Any] | None = None
        self._live: Any = Live(console=console or Console(stderr=True), auto_refresh=False)
        self._live.start()

    def _table(self) -> Any:
        from rich.table import Table

        msg = self._last or {}
        t = Table(title=f"station {msg.get('node', '')}  t = {msg.get('t_s', 0.0):.2f} s")
        t.add_column("signal")
        t.add_column("value", justify="right")
        for name, v in zip(self._measured, msg.get("y", []), strict=False):
            t.add_row(name, f"{v:.5g}")
        for name, v in zip(self._commands, msg.get("u", []), strict=False):
            t.add_row(f"[bold]{name}[/] (command)", f"{v:.5g}")
        t.add_row("omega (external command)", ", ".join(f"{v:.4g}" for v in msg.get("omega", [])))
        p99 = msg.get("tick_late_p99_s")
        t.add_row("link", f"{msg.get('link', '-')}: {msg.get('complete', 0)} complete, "
                  f"{msg.get('incomplete_up', 0)} incomplete, {msg.get('rejected', 0)} rejected, "
                  f"{msg.get('resyncs', 0)} resyncs")  # fmt: skip
        t.add_row("delays up / down", "n/a (one-way: needs the plant's clock)")
        t.add_row("tick lateness p99", "-" if p99 is None else f"{p99 * 1e3:.3f} ms")
        t.add_row("late ticks", str(msg.get("late_ticks", 0)))
        t.add_row("controller", f"{msg.get('controller', '-')}"
                  f"{' (stopped: safe values)' if msg.get('stopped') else ''}")  # fmt: skip
        for e in self._events:
            t.add_row("[yellow]event[/]", e)
        return t

    def telemetry(self, msg: dict[str, Any]) -> None:
        """Keep the latest message; redraw when due.

        Parameters
        ----------
        msg : dict
            The station's telemetry.
        """
        self._last = msg
        if msg["t_s"] >= self._next_s:
            self._next_s = msg["t_s"] + _REDRAW_S
            self._live.update(self._table(), refresh=True)

    def event(self, msg: dict[str, Any]) -> None:
        """Add an event line (shown at the next redraw).

        Parameters
        ----------
        msg : dict
            The event.
        """
        self._events.append(f"{msg['t_s']:.2f} s {msg['event']}: {msg['message']}")

    def close(self) -> None:
        """Draw the last state and stop the live display (idempotent)."""
        if self._live is not None:
            self._live.update(self._table(), refresh=True)
            self._live.stop()
            self._live = None
