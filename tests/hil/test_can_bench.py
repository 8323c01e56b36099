"""The bench link over CAN (hil/can_link.py) on python-can's ``virtual`` bus.

- the DBC text (``bench_database(cfg).as_dbc_string()``, also what
  ``python -m ground.protocol.node_config dbc`` writes and ``CanBench(dbc_out=...)`` writes)
  loaded back by cantools describes the same frames, and its encoding of the sensor frames
  equals the bridge's, the UART codec's payloads and an independent ``struct`` packing
  (little-endian float32 pairs, wnc_bench.h);
- a board played by a small loop on the bus (ACTUATORS_k then STATUS each tick, encoded with the
  DBC loaded from text) round-trips through :class:`CanBoardNode`;
- the firmware app's own code (byte-level board on a pty for the radio, bench on the virtual
  bus) in the ideal loop: uplink vectors whole, the command ramp with a constant delay;
- plain-words errors: a CAN channel that cannot be opened, a silent board.
"""

from __future__ import annotations

import os
import struct
import threading
import time
import tty

import cantools
import numpy as np
import pytest

from emulator.node.ideal_loop import actuator_arrays, run_loop
from ground.protocol.node_config import (
    BENCH_ACTUATOR_BASE_ID,
    BENCH_SENSOR_BASE_ID,
    BENCH_STATUS_ID,
    CONFIG_DIR,
    bench_database,
    load_node_config,
    main,
)
from hil.bench_link import BenchCodec, StreamSplitter
from hil.can_link import CanBench, CanBoardNode
from hil.pty_board import PtyBoard
from hil.realtime import HilLinkError, realtime_section, repeat_until_realtime
from hil.run import frames_whole, vector_whole

CFG_PATH = CONFIG_DIR / "quadrotor.toml"
CFG = load_node_config(CFG_PATH)
BOARD_NAMES = [m.name for m in CFG.measured]
DBC_TEXT = bench_database(CFG).as_dbc_string()
# float32-exact values (so that every encoding compares bit for bit)
VALUES = [0.25, -1.5, 3.0, 0.125, 100.0, -7.75]


@pytest.fixture
def pty_port():
    """A serial port nobody answers on (the radio end of a board that is not there)."""
    master, slave = os.openpty()
    tty.setraw(slave)
    yield os.ttyname(slave)
    os.close(master)
    os.close(slave)


def test_dbc_text_round_trips_through_cantools(tmp_path) -> None:
    bench = CanBench(CFG, "dbc-test", "virtual", dbc_out=tmp_path / "bench.dbc")
    bench.close()
    main(["dbc", str(CFG_PATH), str(tmp_path / "cli.dbc")])
    written = {(tmp_path / f).read_bytes().decode() for f in ("bench.dbc", "cli.dbc")}
    assert written == {DBC_TEXT}
    db = cantools.database.load_string(DBC_TEXT, database_format="dbc")
    ref = bench_database(CFG)
    assert [(m.frame_id, m.name, m.length) for m in db.messages] == [
        (m.frame_id, m.name, m.length) for m in ref.messages
    ]
    for m in db.messages:
        sig = {s.name: (s.start, s.length, s.byte_order, s.is_float) for s in m.signals}
        assert sig == {
            s.name: (s.start, s.length, s.byte_order, s.is_float)
            for s in ref.get_message_by_frame_id(m.frame_id).signals
        }
    n_m, n_c = len(CFG.measured), len(CFG.commands)
    assert {m.frame_id for m in db.messages} == (
        {BENCH_SENSOR_BASE_ID + k for k in range((n_m + 1) // 2)}
        | {BENCH_ACTUATOR_BASE_ID + k for k in range((n_c + 1) // 2)}
        | {BENCH_STATUS_ID}
    )


def test_sensor_frames_equal_across_encoders() -> None:
    bench = CanBench(CFG, "enc-test", "virtual")
    try:
        frames = bench.sensor_messages(VALUES)
    finally:
        bench.close()
    db = cantools.database.load_string(DBC_TEXT, database_format="dbc")
    names = [m.name for m in CFG.measured]
    uart = StreamSplitter().push(BenchCodec(CFG).sensor_frames(VALUES))
    assert [(cid, p) for _, _, cid, p in uart] == frames
    for k, (cid, payload) in enumerate(frames):
        pair = VALUES[2 * k : 2 * k + 2]
        # independent packing: two little-endian IEEE float32 (wnc_bench.h)
        assert payload == struct.pack(f"<{len(pair)}f", *pair)
        assert (
            bytes(db.encode_message(cid, dict(zip(names[2 * k : 2 * k + 2], pair, strict=True))))
            == payload
        )
        assert db.decode_message(cid, payload) == dict(
            zip(names[2 * k : 2 * k + 2], pair, strict=True)
        )
    with pytest.raises(ValueError, match="expected 6 measured values"):
        CanBench.sensor_messages(bench, VALUES[:5])


class BusBoard:
    """A board on the bus: each tick, ACTUATORS_k = f(last sensors) then STATUS (tick instant),
    encoded with the DBC read back from text."""

    def __init__(self, channel: str, tick_hz: int, sub_s: float) -> None:
        import can

        self.db = cantools.database.load_string(DBC_TEXT, database_format="dbc")
        self.bus = can.Bus(interface="virtual", channel=channel)
        self.sensors: dict[str, float] = {m.name: 0.0 for m in CFG.measured}
        self.tick_hz, self.sub_s = tick_hz, sub_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    @staticmethod
    def law(s: dict[str, float]) -> tuple[float, float]:
        return 2.0 * s["theta_rad"], s["vx_m_s"] + 1.0

    def _run(self) -> None:
        import can

        t0 = time.monotonic()
        k = 0
        while not self._stop.is_set():
            k += 1
            while msg := self.bus.recv(timeout=max(t0 + k * self.sub_s - time.monotonic(), 0)):
                if msg.arbitration_id < BENCH_ACTUATOR_BASE_ID:
                    self.sensors.update(self.db.decode_message(msg.arbitration_id, msg.data))
            u = self.law(self.sensors)
            act = self.db.encode_message(BENCH_ACTUATOR_BASE_ID, {"V_f_V": u[0], "V_r_V": u[1]})
            tick = round(k * self.sub_s * self.tick_hz) % (1 << 32)
            # A release every 8th tick, reported by the counter's low byte (it wraps at 256).
            status = {"released": (k // 8) % 256, "safe": 0, "have_complete": 1,
                      "incomplete": 7, "tick": tick}  # fmt: skip
            st = self.db.encode_message(BENCH_STATUS_ID, status)
            for cid, data in ((BENCH_ACTUATOR_BASE_ID, act), (BENCH_STATUS_ID, st)):
                self.bus.send(can.Message(arbitration_id=cid, data=data, is_extended_id=False))

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=1.0)
        self.bus.shutdown()


def test_board_loop_round_trip_on_virtual_bus(pty_port) -> None:
    board = BusBoard("loop-test", CFG.tick_hz, CFG.sub_s)
    try:
        with CanBoardNode(CFG, pty_port, "loop-test", "virtual") as node:
            node.sensors_in(VALUES)
            outs = [node.advance(0.02 * k) for k in range(1, 11)]
    finally:
        board.close()
    acts = [a for o in outs for a in o.actuators]
    stamps = np.array([t for t, _ in acts])
    assert len(acts) >= 20 and np.all(np.diff(stamps) > 0) and stamps[-1] <= 0.2
    expected = tuple(
        np.float32(v) for v in BusBoard.law(dict(zip(BOARD_NAMES, VALUES, strict=True)))
    )
    assert acts[-1][1] == expected  # the sensors went out, the board's answer came back
    st = outs[-1].status
    assert st is not None and (st.safe, st.have_complete, st.incomplete) == (False, True, 7)
    # The release counter's low byte, unwrapped: one release per 8 board ticks of 5 ms.
    assert abs(node.released() - 0.2 / (8 * CFG.sub_s)) <= 2, node.released()


def test_firmware_app_in_the_ideal_loop_over_can() -> None:
    def ramp(t: float) -> list[float]:
        return [2.0 + 1.5 * t, 6.0 - 0.5 * t]

    def once():
        with PtyBoard(CFG, can_channel="app-test") as board:
            with CanBoardNode(CFG, board.port, "app-test", "virtual") as node, realtime_section():
                node.start()
                rec = run_loop(node, CFG, 1.6, ramp, delay_s=0.0012)
                return rec, node

    def undisturbed(rec) -> bool:  # no incomplete command cycle after start-up
        inc = [st.incomplete for t, st in rec.statuses if t > 1.0]
        return bool(inc) and inc[-1] == inc[0]

    # A valid real-time run: no host stall of a whole downlink cycle and no incomplete cycle
    # while measuring (see test_serial_bridge.realtime_attempts).
    rec = repeat_until_realtime(once, CFG.downlink_cycle_s(), 3, undisturbed)
    complete = [r for r in rec.released if r.complete]
    if not any(complete[0].values):  # sampled before the first sensor frame (see serial test)
        complete = complete[1:]
    assert len(complete) >= 0.8 * 1.5 / CFG.uplink_cycle_s()
    # Each frame whole, nearly every vector of one instant (see hil.run.frames_whole).
    assert all(frames_whole(r.values) for r in complete), [r.values for r in complete]
    assert np.mean([vector_whole(r.values) for r in complete]) >= 0.8
    t, u = actuator_arrays(rec)
    live = t > 1.0
    delay = (np.array([ramp(x) for x in t[live]]) - u[live]) / np.array([1.5, -0.5])
    med = np.median(delay, axis=0)
    # Majority bound as in test_serial_bridge.py (host stalls); measured spread 5e-5 s.
    assert np.mean(np.all(np.abs(delay - med) < 2e-4, axis=1)) >= 0.9
    extra = float(np.median(delay)) - 3 * CFG.downlink_cycle_s()
    assert 0.0012 - 1e-6 <= extra < 0.0012 + CFG.sub_s, extra


def test_unopenable_channel_is_explained() -> None:
    with pytest.raises(HilLinkError, match=r"cannot open CAN channel 'wncnone0'.*ip link"):
        CanBench(CFG, "wncnone0", "socketcan")


def test_silent_bus_suggests_flashing(pty_port) -> None:
    with pytest.raises(HilLinkError, match=r"no data from the board on .*CAN channel quiet"):
        CanBoardNode(CFG, pty_port, "quiet", "virtual", first_data_timeout_s=0.2)
