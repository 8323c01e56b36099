"""The real-time serial bridge (hil/serial_link.py) against a byte-level board emulator on a pty.

At the far end of a pseudo-terminal, :class:`hil.pty_board.PtyBoard` runs the firmware
application's own C code (``wnc_app.c`` through :class:`EmulatedNode`) in real time and speaks the
HIL image's UART protocol (Uno: radio and bench frames on one UART). The bridge under test,
:class:`SerialBoardNode`, opens the pty as it would open ``/dev/ttyUSB0``.

What must hold (the same properties as the lockstep node tests, tests/node/, now over a real-time
byte stream with host time stamps):
- frames round trip: sensor values sent as bench frames come back in the uplink vectors
  (released by the C receiver of the ground side), each frame whole, nearly all vectors of one
  sampling instant (see :func:`hil.run.frames_whole` for the exception), periodic in the receiver's
  ticks;
- actuators: the command ramp comes out of the delayed quadratic reconstruction with a constant
  delay 3·C + network delay + the link's latency (< one sub-slot);
- every time stamp the bridge returns lies in the advanced interval and never goes back;
- errors are plain words: missing port, no permission, a silent port, an unplugged board.

Real time on a shared machine: this host (2 cores, several users) sometimes stalls a thread for
tens of milliseconds. A stall breaks the real-time condition itself (late sensor updates, a late
frame, even a safe-state dip), not the bridge; the timing properties are therefore asserted for
the large majority of instants (measured: all of them in an unloaded run), with the bound stated.
"""

from __future__ import annotations

import errno
import os
import time
import tty

import numpy as np
import pytest

from emulator.node.ideal_loop import actuator_arrays, run_loop
from ground.node.interface import NodeOutput
from ground.protocol.core import lib as core_lib
from ground.protocol.node_config import load_node_config
from hil.pty_board import PtyBoard
from hil.realtime import HilLinkError, realtime_section, repeat_until_realtime
from hil.run import frames_whole, vector_whole
from hil.serial_link import SerialBoardNode

CFG = load_node_config("quadrotor")
C_DOWN_S = CFG.downlink_cycle_s()  # (n_c + 1) T_s
C_UP_S = CFG.uplink_cycle_s()
DELAY_S = 0.0012  # network delay of the ideal loop (as tests/node)
RUN_S = 2.0
SLOPES = np.array([1.5, -0.5])


def ramp(t: float) -> list[float]:
    return [2.0 + 1.5 * t, 6.0 - 0.5 * t]


class StampChecker:
    """Wraps a node; checks that each advance returns stamps in (previous t, t] that never
    decrease (radio and actuators separately)."""

    def __init__(self, node: SerialBoardNode) -> None:
        self.node = node
        self.t_prev = -np.inf
        self.last = {"radio": -np.inf, "act": -np.inf}
        self.violations: list[str] = []

    @property
    def time_s(self) -> float:
        return self.node.time_s

    def radio_in(self, frame: bytes) -> None:
        self.node.radio_in(frame)

    def sensors_in(self, values) -> None:
        self.node.sensors_in(values)

    def advance(self, t_s: float) -> NodeOutput:
        out = self.node.advance(t_s)
        for kind, stamps in (
            ("radio", [t for t, _ in out.radio]),
            ("act", [t for t, _ in out.actuators]),
        ):
            for t in stamps:
                if t > t_s + 1e-9 or t < self.last[kind]:
                    self.violations.append(f"{kind} stamp {t} after {self.last[kind]}, t={t_s}")
                self.last[kind] = t
        self.t_prev = t_s
        return out


#: A run is a valid real-time run if the host never stalled for a whole downlink cycle (a
#: shorter stall touches one or two cycles; a longer one starves the node into its safe state).
MAX_STALL_S = C_DOWN_S
ATTEMPTS = 3


def realtime_attempts(run_once):
    """The properties below are conditional on real time, which a loaded shared machine
    sometimes breaks: repeat a run whose host stalled longer than ``MAX_STALL_S`` or in which
    the node counted an incomplete command cycle after start-up (at most ``ATTEMPTS`` runs; the
    test fails if none was undisturbed)."""
    return repeat_until_realtime(run_once, MAX_STALL_S, ATTEMPTS, undisturbed)


def undisturbed(result) -> bool:
    """No command cycle counted incomplete after start-up (``result[0]``: the loop record)."""
    inc = [st.incomplete for t, st in result[0].statuses if t > 1.0]
    return bool(inc) and inc[-1] == inc[0]


@pytest.fixture(scope="module")
def ramp_run():
    boards = []

    def once():
        board = PtyBoard(CFG)
        boards.append(board)
        node = SerialBoardNode(CFG, board.port)
        checker = StampChecker(node)
        try:
            with realtime_section():  # as wnc hil run: no full GC passes during the run
                node.start()
                rec = run_loop(checker, CFG, RUN_S, ramp, delay_s=DELAY_S)
        finally:
            node.close()
            board.close()
        return (rec, node, checker, board), node

    yield realtime_attempts(once)


def test_sensor_frames_come_back_whole_and_periodic(ramp_run) -> None:
    rec, node, _, board = ramp_run
    # Every cycle is released (complete or held), one after the other.
    cycles = np.array([r.cycle for r in rec.released])
    assert len(cycles) >= int(1.8 / C_UP_S) and np.all(np.diff(cycles) == 1)
    complete = [r for r in rec.released if r.complete]
    # Unlike the lockstep board, the emulated board runs from its own power-up, before the host
    # opens the port: its first vector may be sampled before any bench frame arrived (the app's
    # initial zeros). Only that one.
    if not any(complete[0].values):
        complete = complete[1:]
    # wnc_rx.h's condition (delay jitter < T_sub) holds for host threads nearly always;
    # measured: all cycles but the first complete in 2 s runs without stalls.
    assert len(complete) >= 0.8 * len(cycles)
    assert all(frames_whole(r.values) for r in complete), [r.values for r in complete]
    assert np.mean([vector_whole(r.values) for r in complete]) >= 0.8
    # Consecutive vectors were sampled one cycle = (n_s + 1)·r_p ticks apart. The host's sensor
    # updates (every T_sub of the host clock) and the board's sampling instants (its own ticks)
    # are not phase-locked here as they are in lockstep: an update landing next to a sampling
    # instant is taken or not, so the index moves by one cycle ± 1 update.
    # (A host stall delays the updates themselves: then the board samples an older value.)
    ticks = np.array([r.values[0] for r in complete])
    n_cycles = np.diff([r.cycle for r in complete])
    per_cycle = (len(CFG.measured) + 1) * CFG.repeats
    assert np.all(np.diff(ticks) > 0)  # never an older sample than the previous vector's
    on_time = np.abs(np.diff(ticks) - n_cycles * per_cycle) <= 1
    assert on_time.mean() >= 0.8, (np.diff(ticks), node.stats)
    assert np.median(np.diff(ticks) / n_cycles) == per_cycle
    # Release instants one cycle apart. Not to the tick as in lockstep: the receiver's lock is a
    # min-filter over a sliding window of arrival offsets, and host-thread jitter moves that
    # minimum by some ticks (measured: up to ~25 ticks = 0.1 ms); bound: the jitter condition,
    # one sub-slot, once the receiver has seen one full lock window (wnc_rx.h).
    settle = int(core_lib.WNC_RX_LOCK_WINDOW) + 1
    t_rel = np.array([r.t_release for r in rec.released], dtype=np.int64)
    cycle_ticks = round(C_UP_S * CFG.tick_hz)
    assert np.all(np.abs(np.diff(t_rel)[settle:] - cycle_ticks) < CFG.sub_s * CFG.tick_hz)
    # Every byte on the pty was part of a frame, and every frame's CRC held.
    split = node.streams[0].splitter
    assert (split.dropped, split.bad_crc) == (0, 0)
    assert board.counts["tx_dropped"] == 0


def test_actuator_ramp_has_constant_delay(ramp_run) -> None:
    rec, _, _, _ = ramp_run
    t, u = actuator_arrays(rec)
    live = t > 1.0  # after start-up (lock, three fresh cycles)
    assert live.sum() >= 0.8 * (RUN_S - 1.0) / CFG.sub_s  # a report for (nearly) every tick
    commanded = np.array([ramp(ti) for ti in t[live]])
    delay = (commanded - u[live]) / SLOPES
    # The board's values are exact in its ticks; the host stamps them with the tick plus the
    # minimum link latency seen so far (hil/realtime.py), which settles within the first
    # second: what remains is float32 rounding (~1e-6 s here) and the rare later minimum
    # (measured spread 4e-5 s). A host stall can starve the node of commands (hold, safe
    # state): those ticks are off the ramp, and must stay rare.
    med = np.median(delay, axis=0)
    on_ramp = np.all(np.abs(delay - med) < 2e-4, axis=1)
    assert on_ramp.mean() >= 0.9, (on_ramp.mean(), rec_stats(rec))
    assert abs(med[0] - med[1]) < 2e-4  # both commands, one delay
    extra = float(np.median(delay)) - 3 * C_DOWN_S
    # Documented constant of wnc_rx.h: the loop's network delay plus the pty/thread latency of
    # the frames, never more than one sub-slot.
    assert DELAY_S - 1e-6 <= extra < DELAY_S + CFG.sub_s, extra


def rec_stats(rec) -> dict:
    """Context for a failure message: how many vectors were released and complete."""
    return {"released": len(rec.released), "complete": sum(r.complete for r in rec.released)}


def test_stamps_monotonic_and_inside_the_advanced_interval(ramp_run) -> None:
    _, node, checker, _ = ramp_run
    assert checker.violations == []
    assert node.stats["radio_frames"] > 0 and node.stats["reports"] > 0


def test_safe_state_reported_before_the_link_locks() -> None:
    with PtyBoard(CFG) as board, SerialBoardNode(CFG, board.port) as node:
        out = node.advance(0.1)
    safe = tuple(float(np.float32(c.safe)) for c in CFG.commands)  # float32 on the board
    assert out.status is not None and out.status.safe and not out.status.have_complete
    assert len(out.actuators) >= 5 and all(v == safe for _, v in out.actuators), out.actuators


def test_missing_port_is_named() -> None:
    with pytest.raises(HilLinkError, match=r"/dev/ttyWNC-missing does not exist: is the board"):
        SerialBoardNode(CFG, "/dev/ttyWNC-missing")


def test_permission_denied_says_dialout(monkeypatch) -> None:
    import serial

    def refuse(port, **kw):
        raise serial.SerialException(errno.EACCES, f"could not open port {port}: denied")

    monkeypatch.setattr(serial, "serial_for_url", refuse)
    denied = r"no permission to open serial port /dev/ttyUSB0.*dialout"
    with pytest.raises(HilLinkError, match=denied):
        SerialBoardNode(CFG, "/dev/ttyUSB0")


def test_silent_port_suggests_flashing() -> None:
    master, slave = os.openpty()
    tty.setraw(slave)
    try:
        t0 = time.monotonic()
        with pytest.raises(HilLinkError, match=r"no data from the board .* HIL image flashed"):
            SerialBoardNode(CFG, os.ttyname(slave), first_data_timeout_s=0.3)
        assert 0.3 <= time.monotonic() - t0 < 1.5
    finally:
        os.close(master)
        os.close(slave)


def test_unplugged_board_is_reported() -> None:
    with PtyBoard(CFG) as board, SerialBoardNode(CFG, board.port) as node:
        node.advance(0.05)
        board.unplug()
        with pytest.raises(HilLinkError, match="lost the connection to the board"):
            for k in range(1, 50):
                node.advance(0.05 + 0.02 * k)


def test_uno_radio_port_is_refused() -> None:
    with pytest.raises(ValueError, match="one UART"):
        SerialBoardNode(CFG, "/dev/ttyUSB0", board="uno", radio_port="/dev/ttyUSB1")


def test_docstring_examples_run() -> None:
    import doctest

    import hil.can_link
    import hil.pty_board
    import hil.serial_link

    for mod in (hil.serial_link, hil.can_link, hil.pty_board):
        res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
        assert res.attempted > 0 and res.failed == 0, mod.__name__


def test_mega_without_radio_port_refuses_radio_frames() -> None:
    # Mega: bench on UART0 (this port), radio on UART1; without --radio-port the host cannot
    # deliver radio frames, and says so.
    with PtyBoard(CFG) as board, SerialBoardNode(CFG, board.port, board="mega2560") as node:
        assert node.advance(0.05).status is not None  # the bench link works
        with pytest.raises(HilLinkError, match=r"radio UART is not connected.*--radio-port"):
            node.radio_in(b"\xfd")
