"""The simulated Uno's pacing (hil/live_uno.py) on a fake clock: its clock is a crystal's.

A fake clock moves only in the loop's wait (to the instant asked for, or to a byte's arrival)
and in each run of simavr, by ``cost`` times the simulated time the run covered (the host's
speed). The bounds are the module docstring's: the board runs at most ``lead_s`` ahead, so a
run covers at most half of it after a wake; a frame is written no earlier than the instant its
last byte left the board and at most one run's cost later; a byte read at ``t`` enters the
board at ``t + lead_s``, and is read at most one run's cost after it arrived.
"""

from __future__ import annotations

import math
import socket
from typing import Any

import numpy as np
import pytest

from hil.avr_board import LIB_PATH
from hil.board_node import firmware_elf

pytestmark = pytest.mark.skipif(
    not (LIB_PATH.exists() and firmware_elf("uno", "quadrotor").exists()),
    reason="simavr harness or the Uno image not built (make build)",
)

DURATION_S = 1.5
T0_S = 4096.0  # a monotonic clock's value far from 0
# Arrival of each command frame after the station's tick (radio + ptys); chosen so that R_c
# falls 0.4-0.8 ms before a board tick, far from it: the board's own R_c is the shadow's plus its
# main-loop latency, and one within that latency of a tick is released a tick later.
PHASE_S = 0.0021
#: How far a run of simavr may end past its target: an instruction or an interrupt entry, a few
#: CPU cycles of 62.5 ns (hil/live_uno.py counts more than 1 µs as a late input).
_OVERSHOOT_S = 1e-6


class FakeHost:
    """Fake clock, fake wait and a socket pair as the radio port."""

    def __init__(self, arrivals: list[tuple[float, bytes]]) -> None:
        self.t = T0_S
        self.arrivals = list(arrivals)
        self.delivered: list[tuple[float, float]] = []  # (arrival, wait's return), loop time
        self.port, self._peer = socket.socketpair()
        self.port.setblocking(False)
        self._peer.setblocking(False)

    def clock(self) -> float:
        return self.t

    def wait(self, fd: int, timeout_s: float) -> bool:
        assert timeout_s >= 0.0
        self._drain()
        if self.arrivals and T0_S + self.arrivals[0][0] <= self.t + timeout_s:
            t_a, data = self.arrivals.pop(0)
            self.t = max(self.t, T0_S + t_a)
            self.delivered.append((t_a, self.t - T0_S))
            self._peer.send(data)
            return True
        self.t += timeout_s
        return False

    def _drain(self) -> None:
        try:
            while self._peer.recv(65536):
                pass
        except BlockingIOError:
            pass

    def close(self) -> None:
        self.port.close()
        self._peer.close()


def _command_frames() -> list[tuple[float, bytes]]:
    """The station's command frames at its ticks (trim commands), arriving PHASE_S later."""
    from ground.node.ground_node import link_configs
    from ground.protocol.core import Transmitter
    from ground.protocol.node_config import load_node_config
    from plants.registry import get_plant

    cfg = load_node_config("quadrotor")
    _, down = link_configs(cfg)
    tx = Transmitter(down)
    u = np.asarray(get_plant("quadrotor").trim().u, dtype=float).tolist()
    sub_ticks = down.slot_ticks // down.repeats
    out = []
    for k in range(round(DURATION_S / cfg.sub_s)):
        frame = tx.tick(k * sub_ticks, u)
        if frame:
            out.append((k * cfg.sub_s + PHASE_S, frame))
    return out


def _run(cost: float, arrivals: list[tuple[float, bytes]]) -> tuple[Any, Any, list[Any]]:
    from ground.protocol.node_config import load_node_config
    from hil.live_uno import SimUnoPlantSide
    from plants.registry import get_plant

    cfg = load_node_config("quadrotor")
    model = get_plant("quadrotor")
    host = FakeHost(arrivals)
    side = SimUnoPlantSide(cfg, model, model.trim().x, cfg.sub_s, host.port.fileno(),
                           clock=host.clock, wait=host.wait)  # fmt: skip
    board = side.board
    entered: list[float] = []  # simulated instant each chunk of radio bytes entered at
    advance, radio_in = board.advance, board.radio_in

    def costly_advance(t_s: float) -> Any:
        before = board.time_s
        out = advance(t_s)
        host.t += cost * (t_s - before)
        return out

    def stamped_radio_in(data: bytes) -> None:
        entered.append(board.time_s)
        radio_in(data)

    board.advance = costly_advance  # type: ignore[method-assign]
    board.radio_in = stamped_radio_in  # type: ignore[method-assign]
    try:
        rec = side.run(DURATION_S)
    finally:
        host.close()
    return side, rec, [entered, host.delivered]


def test_frames_leave_at_their_instants_whatever_simavr_costs() -> None:
    """Without radio input the board's frames do not depend on the host's speed, are never
    written before their instant and at most one run's cost after it."""
    _, fast, _ = _run(0.0, [])
    side, slow, _ = _run(0.6, [])
    assert fast.stop == slow.stop == "duration"
    assert len(fast.up_frames) >= DURATION_S / side.cfg.sub_s - 2
    assert fast.up_frames == slow.up_frames
    assert fast.t == slow.t and np.array_equal(fast.u, slow.u)
    assert max(abs(t) for t in fast.write_late_s) < 1e-9
    assert -1e-9 < min(slow.write_late_s)  # never early (but for the clock's rounding)
    assert max(slow.write_late_s) <= 0.6 * side.lead_s / 2 + 1e-9
    assert max(slow.write_late_s) > 0.0  # the cost model did act
    # faster than real time, the board stays ahead: no tick passed after its instant
    assert max(slow.tick_passed_late_s) == 0.0
    # every tick the board passed counted once, whatever instants the runs ended at, so each
    # report's lateness is its own tick's
    sub_s = side.cfg.sub_s
    assert len(slow.tick_passed_late_s) == math.floor((side.board.time_s + 1e-9) / sub_s)
    assert slow.lateness_s == [slow.tick_passed_late_s[round(t / sub_s) - 1] for t in slow.t]


def test_radio_bytes_enter_one_lead_after_they_arrived() -> None:
    cost = 0.3
    frames = _command_frames()
    side, rec, (entered, delivered) = _run(cost, frames)
    assert rec.stop == "duration"
    assert rec.inputs_late == 0
    assert len(entered) == len(delivered) == len(frames)
    lead = side.lead_s
    for t_in, (t_arrival, t_read) in zip(entered, delivered, strict=True):
        assert t_in == pytest.approx(t_read + lead, abs=_OVERSHOOT_S)
        assert -1e-9 < t_read - t_arrival <= cost * lead / 2 + 1e-9
    # the commands got through: the board left its safe state and released cycles, each with
    # the shadow receiver's scheduled instant, at the first board tick at or after it
    assert rec.t_release_s is not None
    assert len(rec.releases) > 20
    for t_tick, _, r_c in rec.releases[1:]:
        assert math.isfinite(r_c)
        assert 0.0 <= t_tick - r_c < side.cfg.sub_s + 1e-9


def test_a_host_slower_than_real_time_still_gives_bytes_their_instant() -> None:
    """simavr at 1.5 times real time: the board falls behind the clock (its frames go out
    late, its ticks count late), but bytes still enter it at their read instant plus the lead
    (the board catches up in steps of one lead between looks at the port)."""
    side, rec, (entered, delivered) = _run(1.5, _command_frames())
    assert rec.inputs_late == 0
    assert len(entered) == len(delivered)
    for t_in, (_, t_read) in zip(entered, delivered, strict=True):
        assert t_in == pytest.approx(t_read + side.lead_s, abs=_OVERSHOOT_S)
    assert max(rec.tick_passed_late_s) > side.cfg.sub_s
    assert max(rec.write_late_s) > side.cfg.sub_s


def test_lead_must_be_positive() -> None:
    from ground.protocol.node_config import load_node_config
    from hil.live_uno import SimUnoPlantSide
    from plants.registry import get_plant

    cfg = load_node_config("quadrotor")
    model = get_plant("quadrotor")
    with pytest.raises(ValueError, match=r"lead 0\.0 s must be positive"):
        SimUnoPlantSide(cfg, model, model.trim().x, cfg.sub_s, 0, lead_s=0.0)


def test_a_tick_just_past_a_run_target_is_counted_once() -> None:
    """A run to ``k T_s/r_p - 10 ns`` ends on the tick's CPU cycle (runs end on whole cycles):
    the tick is passed and counted there, once, not lost by the next run (a lost tick shifted
    every later report's lateness to the report's own completion, ~2 ms, in a live run)."""
    from ground.protocol.node_config import load_node_config
    from ground.protocol.pacing import Pacer
    from hil.live_uno import SimUnoPlantSide, SimUnoRun, _PlantState
    from plants.registry import get_plant

    cfg = load_node_config("quadrotor")
    model = get_plant("quadrotor")
    side = SimUnoPlantSide(cfg, model, model.trim().x, cfg.sub_s, 0)
    side._pacer = Pacer(0, None, lambda: 0.0)
    rec = SimUnoRun()
    state = _PlantState(side.x0.copy(), np.zeros(len(cfg.commands)))
    for k in (1, 2, 3):
        side._advance(rec, side.board, state, k * cfg.sub_s - 1e-8)
        assert len(rec.tick_passed_late_s) == k
    side._advance(rec, side.board, state, 3.5 * cfg.sub_s)
    assert len(rec.tick_passed_late_s) == 3
    assert [round(t / cfg.sub_s) for t in rec.t] == [1, 2]  # the reports that completed
