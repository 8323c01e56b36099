"""The console view (ground/station/console.py) draws signals, commands, link and events."""

from __future__ import annotations

import io

from rich.console import Console

from ground.station.console import ConsoleView


def test_console_view_shows_signals_link_and_events() -> None:
    buf = io.StringIO()
    view = ConsoleView(["theta_rad", "vx_m_s"], ["V_f_V"], Console(file=buf, force_terminal=True,
                                                                  width=120))  # fmt: skip
    view.event({"t_s": 0.3, "event": "link_up", "message": "measurement link up"})
    msg = {
        "node": "quad",
        "t_s": 1.0,
        "y": [0.0123, 1.25],
        "u": [6.03],
        "omega": [0.5],
        "link": "up",
        "complete": 12,
        "incomplete_up": 1,
        "rejected": 0,
        "resyncs": 0,
        "tick_late_p99_s": 0.00042,
        "late_ticks": 3,
        "controller": "climb",
        "stopped": False,
    }
    view.telemetry(msg)
    view.close()
    text = buf.getvalue()
    for part in ("theta_rad", "0.0123", "vx_m_s", "1.25", "V_f_V", "6.03", "12 complete",
                 "0.420 ms", "link_up: measurement link up", "climb", "n/a"):  # fmt: skip
        assert part in text, part
