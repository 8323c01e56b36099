"""The live station's command link under attack, in real time over ptys (issues 12 and 17).

Station and emulated plant side (:class:`~emulator.node.realtime.RealtimePlantSide`, the
firmware's board main loop on the host) run in one process, each on its own pty, joined by a
relay thread that plays the channel: it forwards whole frames and, as configured, forges command
frames (the co-simulation attacker's forger, :func:`emulator.cosim.attack.command_forger`: the
next frame of the schedule with each command's ``max``, sent before the genuine one), replays
genuine command frames it captured earlier, or jams both directions for a while.

Checked: with the same link key at both ends the commands are accepted and the plant flies; a
wrong key, or only one end signing, is counted on the node for every command frame and the
actuators stay at the node's safe values; forged and replayed frames are each counted once and
no actuator ever takes a forged value; a jam raises the station's ``link_lost`` event, the
plant side holds its safe values within ``safe_after_cycles`` command cycles, and the station's
``link_recovered`` follows when the jam ends. The signed frames carry consecutive timestamps from
the session's start value on, and the station stores the next one (ground/station/signing.py).
"""

from __future__ import annotations

import os
import select
import threading
import time
import tty
from collections import deque
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

from ground.controller.runtime import RuntimeController
from ground.station.inputs import StationInputs
from ground.station.loop import Station, StationOptions, StationRun
from ground.station.signing import StationSigning, load_timestamp, start_timestamp

KEY = bytes(range(32))
OTHER_KEY = bytes(range(1, 33))
#: MAVLink 2 framing: header 10 B, CRC 2 B, signature 13 B (incompat flag 0x01).
_HEADER, _CRC, _SIG = 10, 2, 13


def _split(buf: bytearray) -> list[bytes]:
    """Whole MAVLink 2 frames at the start of ``buf`` (consumed); a partial tail stays."""
    out = []
    while buf:
        if buf[0] != 0xFD:  # the ends write whole frames: only a bug gives a stray byte
            raise AssertionError(f"relay lost the framing at byte {buf[0]:#x}")
        if len(buf) < 3:
            break
        n = _HEADER + buf[1] + _CRC + (_SIG if buf[2] & 0x01 else 0)
        if len(buf) < n:
            break
        out.append(bytes(buf[:n]))
        del buf[:n]
    return out


def _sign_timestamp(frame: bytes) -> int:
    return int.from_bytes(frame[-12:-6], "little")


class Relay:
    """The channel between the station's pty (``fd_station``) and the node's (``fd_node``).

    Parameters
    ----------
    fd_station, fd_node : int
        Master ends of the two ptys (non-blocking).
    forge : callable, optional
        ``forge(frame, t_s) -> [(t_send_s, frame)]`` for each command frame seen.
    replay_every_s : float
        Resend the command frame captured ``replay_age_s`` earlier this often (0: never).
    jam : (float, float), optional
        Window of ``time.monotonic()`` in which nothing passes in either direction, s.
    """

    def __init__(
        self,
        fd_station: int,
        fd_node: int,
        forge: Callable[[bytes, float], list[tuple[float, bytes]]] | None = None,
        replay_every_s: float = 0.0,
        replay_age_s: float = 0.2,
        jam: tuple[float, float] | None = None,
    ) -> None:
        self.fds = (fd_station, fd_node)
        self.forge = forge
        self.replay_every_s = replay_every_s
        self.replay_age_s = replay_age_s
        self.jam = jam
        self.forged = 0
        self.replayed = 0
        #: relay time of every command frame forwarded, and of every forged or replayed one
        self.down: list[tuple[float, bytes]] = []
        self.attack_t: list[float] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self.t0 = 0.0

    def __enter__(self) -> Relay:
        self.t0 = time.monotonic()
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=5)

    def _jammed(self) -> bool:
        now = time.monotonic()
        return self.jam is not None and self.jam[0] <= now < self.jam[1]

    def _send(self, fd: int, frame: bytes) -> None:
        try:
            os.write(fd, frame)
        except OSError:
            pass  # nobody reads: lost, as on the air

    def _run(self) -> None:
        bufs = {fd: bytearray() for fd in self.fds}
        pending: list[tuple[float, bytes, str]] = []
        next_replay = self.replay_every_s if self.replay_every_s > 0 else np.inf
        fd_st, fd_nd = self.fds
        while not self._stop.is_set():
            ready, _, _ = select.select(list(self.fds), [], [], 0.001)
            t = time.monotonic() - self.t0
            for fd in ready:
                try:
                    data = os.read(fd, 4096)
                except (BlockingIOError, OSError):
                    continue
                bufs[fd] += data
                for frame in _split(bufs[fd]):
                    if self._jammed():
                        continue
                    if fd == fd_st:
                        self.down.append((t, frame))
                        if self.forge is not None:
                            pending += [(ts, f, "forged") for ts, f in self.forge(frame, t)]
                    self._send(fd_nd if fd == fd_st else fd_st, frame)
            if t >= next_replay:
                old = [f for ts, f in self.down if ts <= t - self.replay_age_s]
                if old:
                    pending.append((t, old[-1], "replayed"))
                next_replay += self.replay_every_s
            due = [p for p in pending if p[0] <= t]
            pending = [p for p in pending if p[0] > t]
            for _, frame, kind in due:
                self._send(fd_nd, frame)
                self.attack_t.append(t)
                if kind == "forged":
                    self.forged += 1
                else:
                    self.replayed += 1


def _pty() -> tuple[int, int]:
    m, s = os.openpty()
    tty.setraw(s)
    os.set_blocking(m, False)
    os.set_blocking(s, False)
    return m, s


@pytest.fixture()
def ptys() -> Iterator[tuple[int, int, int, int]]:
    """(station master, station slave, node master, node slave)."""
    a, b = _pty(), _pty()
    yield a[0], a[1], b[0], b[1]
    for fd in (*a, *b):
        try:
            os.close(fd)
        except OSError:
            pass


class Collect:
    """An Output keeping the events."""

    def __init__(self) -> None:
        self.events: list[dict] = []

    def telemetry(self, msg: dict) -> None:
        pass

    def event(self, msg: dict) -> None:
        self.events.append(msg)

    def close(self) -> None:
        pass


def _live(
    inputs: StationInputs,
    ptys: tuple[int, int, int, int],
    duration_s: float,
    station_key: bytes | None,
    node_key: bytes | None,
    state: Path | None = None,
    **relay_opts: object,
) -> tuple[StationRun, object, Collect, Relay]:
    """Station and plant side for ``duration_s`` over the relay; (station run, node run,
    station events, relay)."""
    from emulator.node.realtime import RealtimePlantSide
    from plants.registry import get_plant

    st_master, st_slave, nd_master, nd_slave = ptys
    plant = get_plant("quadrotor")
    side = RealtimePlantSide(
        inputs.cfg, plant, plant.trim().x, inputs.cfg.sub_s, nd_slave, key=node_key
    )
    signing = None
    if station_key is not None:
        signing = StationSigning(station_key, start_timestamp(state), state)
    ctrl = RuntimeController.from_controller_file(inputs.controller_file, inputs.cfg.sub_s)
    out = Collect()
    station = Station(
        inputs, ctrl, st_slave, StationOptions(start_grace_s=1.5), [out], commands=deque(),
        signing=signing,
    )  # fmt: skip
    done: dict = {}
    jam = relay_opts.pop("jam_after_start_s", None)
    if jam is not None:  # station time: its clock starts after the drain, so about now
        t_start = time.monotonic() + 0.02
        relay_opts["jam"] = (t_start + jam[0], t_start + jam[1])  # type: ignore[index]
    with Relay(st_master, nd_master, **relay_opts) as relay:  # type: ignore[arg-type]
        th = threading.Thread(
            target=lambda: done.setdefault("rec", side.run(duration_s + 0.3)), daemon=True
        )
        th.start()
        run = station.run(duration_s)
        th.join(timeout=15)
    return run, done["rec"], out, relay


def _reached_node(relay: Relay, rec: object, times: list[float]) -> tuple[int, int]:
    """Of the frames sent at relay times ``times``: how many surely reached the node before its
    last tick, and how many may have (sent in its last 50 ms: perhaps not read before it
    stopped). The plant side stops on its own clock, which may have started well before the
    station's under load."""
    end = rec.t0_monotonic_s + rec.t[-1] - relay.t0  # type: ignore[attr-defined]
    t = np.asarray(times)
    return int((t <= end - 0.05).sum()), int((t <= end).sum())


def _safe(inputs: StationInputs) -> np.ndarray:
    """The node's safe values as the firmware holds them (float32)."""
    return np.array([c.safe for c in inputs.cfg.commands], dtype=np.float32).astype(float)


def test_signed_commands_are_accepted_with_consecutive_timestamps(
    inputs: StationInputs, ptys, tmp_path: Path
) -> None:
    state = tmp_path / "link.key.timestamp"
    run, rec, _, _ = _live(inputs, ptys, 3.0, KEY, KEY, state=state)
    assert rec.counters["bad_signature"] == 0
    assert rec.t_release_s is not None and not all(rec.safe)  # the plant flies
    assert run.signing["signed"] and run.signing["link_id"] == inputs.cfg.downlink_id
    frames = [f for _, f in run.down_frames]
    assert all(f[2] & 0x01 for f in frames), "every command frame is signed"
    ts = [_sign_timestamp(f) for f in frames]
    assert ts[0] == run.signing["first_timestamp"]
    assert ts == list(range(ts[0], ts[0] + len(ts)))  # one per frame (wnc_encode_signed)
    assert all(f[-13] == inputs.cfg.downlink_id for f in frames)  # the signature's link id
    # stored for the next session, which starts above every frame of this one
    assert load_timestamp(state) == run.signing["next_timestamp"] == ts[-1] + 1
    assert start_timestamp(state, unix_s=0.0) == ts[-1] + 2  # even if the clock stepped back


@pytest.mark.parametrize(
    ("station_key", "node_key"),
    [(KEY, OTHER_KEY), (None, KEY), (KEY, None)],
    ids=["wrong-key", "station-unsigned", "node-unsigned"],
)
def test_key_mismatch_is_counted_and_the_actuators_stay_safe(
    inputs: StationInputs, ptys, station_key: bytes | None, node_key: bytes | None
) -> None:
    run, rec, _, relay = _live(inputs, ptys, 1.5, station_key, node_key)
    n_sure, n_max = _reached_node(relay, rec, [t for t, _ in relay.down])
    assert n_sure > 100
    # every command frame that reached the node failed the signature check
    assert n_sure <= rec.counters["bad_signature"] <= n_max
    assert rec.counters["released"] == 0
    assert all(rec.safe) and rec.t_release_s is None
    assert np.array_equal(np.asarray(rec.u), np.tile(_safe(inputs), (len(rec.u), 1)))
    assert run.link["complete"] > 5  # the measurement link is not affected


def test_forged_and_replayed_frames_are_rejected_while_the_loop_flies(
    inputs: StationInputs, ptys
) -> None:
    from emulator.cosim.attack import command_forger

    run, rec, _, relay = _live(
        inputs, ptys, 3.0, KEY, KEY, forge=command_forger(inputs.cfg), replay_every_s=0.1
    )
    assert relay.forged > 100 and relay.replayed > 10
    n_sure, n_max = _reached_node(relay, rec, relay.attack_t)
    assert n_sure <= rec.counters["bad_signature"] <= n_max
    t = np.asarray(rec.t) + (rec.t0_monotonic_s - run.t0_monotonic_s)  # station time
    flying = (t > 1.5) & (t < 3.0)  # the plant side outlives the station's 3 s
    assert rec.t_release_s is not None and not np.asarray(rec.safe)[flying].any()
    u = np.asarray(rec.u)
    v_max = np.array([c.max for c in inputs.cfg.commands])
    assert np.all(u < v_max - 1.0), "no actuator took the forger's value"


def test_jam_raises_link_lost_safe_state_then_recovery(inputs: StationInputs, ptys) -> None:
    duration_s = 5.0
    run, rec, out, relay = _live(
        inputs, ptys, duration_s, KEY, KEY, jam_after_start_s=(2.5, 3.5)
    )
    assert relay.jam is not None
    jam = tuple(t - run.t0_monotonic_s for t in relay.jam)  # station time, s
    ev = [(e["event"], e["t_s"]) for e in out.events]
    kinds = [k for k, _ in ev]
    assert "link_up" in kinds, ev
    # the first loss after the jam began (a stall of the loaded host may have made one before)
    i_lost = next(i for i, (k, t) in enumerate(ev) if k == "link_lost" and t > jam[0])
    t_lost = ev[i_lost][1]
    # declared after the jam began, within link_loss_cycles uplink cycles (3 x 70 ms) plus one
    # cycle for the phase of the last complete release
    cycle_up = inputs.cfg.uplink_cycle_s()
    assert jam[0] < t_lost < jam[0] + 4 * cycle_up + 0.05, ev
    rec_after = [t for k, t in ev[i_lost:] if k == "link_recovered"]
    assert rec_after and jam[1] < rec_after[0] < jam[1] + 1.0, ev
    # the plant side: safe within safe_after_cycles command cycles of the jam's start (plus
    # one cycle for the phase), its safe values held through the jam, flying again after it
    t = np.asarray(rec.t) + (rec.t0_monotonic_s - run.t0_monotonic_s)
    safe = np.asarray(rec.safe)
    cycle_down = inputs.cfg.downlink_cycle_s()
    n_safe = inputs.cfg.safe_after_cycles
    bound = jam[0] + (n_safe + 1) * cycle_down + 0.05
    in_jam = (t > bound) & (t < jam[1])
    assert in_jam.sum() > 100 and safe[in_jam].all()
    u = np.asarray(rec.u)
    assert np.allclose(u[in_jam], _safe(inputs))
    # flying before and again after the jam: out of the safe state within 1 s of its end; a
    # stall of the loaded host (> 3 command cycles) may briefly make either end safe again, so
    # the windows before and after need only mostly be commanded
    t_up = ev[kinds.index("link_up")][1]
    before = (t > t_up + 0.3) & (t < jam[0])
    after = (t > jam[1] + 1.0) & (t < duration_s)  # the plant side outlives the station
    assert before.sum() > 20 and safe[before].mean() < 0.1
    assert not safe[(t > jam[1]) & (t < jam[1] + 1.0)].all()
    assert after.sum() > 50 and safe[after].mean() < 0.1
