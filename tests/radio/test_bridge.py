"""`wnc radio bridge` (emulator/radio/bridge.py): the radio model between two ptys in real time.

Timing checks use strict lower bounds derived from the model's constants (the bridge may be
late, never early: bytes are stamped after the test wrote them) and an upper slack for the
bridge's lateness on this loaded 2-core machine (``SLACK_S``, on the best of several frames).
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import threading
import time
import tty
import zlib
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest
import serial
from jsonstrict import loads_strict
from typer.testing import CliRunner

from emulator.radio.bridge import (
    BridgeConfig,
    BridgeError,
    Packetizer,
    RadioBridge,
    load_link,
    open_serial,
    parse_link_overrides,
)
from emulator.radio.phy import link_per
from ground.cli.main import app

ROOT = Path(__file__).resolve().parents[2]
# Upper slack on the best of several frames: scheduling of the bridge's thread under a load
# average of 5-7 (measured lateness p99 of a few ms, bench/radio/bench_bridge.py).
SLACK_S = 2e-3


# --------------------------------------------------------------------------- framing (no clock)
def test_packetizer_closes_on_timeout_and_on_max_payload() -> None:
    p = Packetizer(max_payload_bytes=4, timeout_s=1e-3)
    assert p.feed(0.0, b"ab") == []
    assert p.deadline_s == 1e-3
    assert p.feed(0.5e-3, b"c") == []  # inside the timeout: same frame, deadline moves
    assert p.deadline_s == 1.5e-3
    assert p.due(1.4e-3) == []
    assert p.due(1.5e-3) == [(1.5e-3, b"abc", 0.0)]
    # 10 bytes in one read: two full frames at the read, 2 bytes wait for the timeout.
    assert p.feed(2e-3, b"0123456789") == [(2e-3, b"0123", 2e-3), (2e-3, b"4567", 2e-3)]
    # Bytes read after the deadline start a new frame; the old one closes at its deadline.
    assert p.feed(4e-3, b"x") == [(3e-3, b"89", 2e-3)]
    assert p.buffered_bytes == 1
    assert p.due(math.inf) == [(5e-3, b"x", 4e-3)]
    assert p.deadline_s == math.inf


def test_link_options_use_the_radio_parameter_names() -> None:
    assert parse_link_overrides(["ge_p_good_to_bad=0.05", "mac_min_be = 0"]) == {
        "ge_p_good_to_bad": 0.05,
        "mac_min_be": 0.0,
    }
    for bad in ("nope=1", "ge_loss_bad", "ge_loss_bad=x", "ge_loss_bad=nan"):
        with pytest.raises(BridgeError):
            parse_link_overrides([bad])
    with pytest.raises(BridgeError, match="probability"):
        load_link({"ge_loss_bad": 2.0})


# --------------------------------------------------------------------------- real time
@contextmanager
def _bridge(duration_s: float, links: dict[str, float], **cfg: object) -> Iterator[dict]:
    """Two pty pairs (the test holds the masters), the bridge on the slaves, in a thread."""
    masters, ends = [], []
    for _ in range(2):
        m, s = os.openpty()
        tty.setraw(m)
        masters.append((m, s))
        ends.append(open_serial(os.ttyname(s), 115_200))
    config = BridgeConfig(radio=load_link(links), **cfg)  # type: ignore[arg-type]
    bridge = RadioBridge(config, ends[0], ends[1])
    out: dict = {"config": config, "masters": (masters[0][0], masters[1][0]), "closed": set()}
    th = threading.Thread(target=lambda: out.update(report=bridge.run(duration_s)))
    th.start()
    try:
        time.sleep(0.05)  # the loop is in select
        yield out
    finally:
        th.join()
        for end in ends:
            end.close()
        for m, s in masters:
            for fd in {m, s} - out["closed"]:
                os.close(fd)


def _read_exactly(fd: int, n: int, timeout_s: float = 2.0) -> bytes:
    got = b""
    t_end = time.monotonic() + timeout_s
    while len(got) < n and time.monotonic() < t_end:
        import select

        if select.select([fd], [], [], 0.05)[0]:
            got += os.read(fd, n - len(got))
    return got


def _one_frame_s(cfg: BridgeConfig, payload_bytes: int) -> float:
    """Write → delivery of a frame on an idle link with macMinBE = 0 (no random backoff).

    Packetization timeout, one CCA, RX-to-TX turnaround, airtime of SHR+PHR+MHR+payload+FCS.
    """
    p = cfg.radio
    return (
        cfg.packet_timeout_s
        + p.cca_s
        + p.turnaround_s
        + p.frame_airtime_s(p.psdu_bytes(payload_bytes))
    )


def _two_way(links: dict[str, float], n_frames: int, size: int, **cfg: object) -> tuple:
    """Both directions at once: each side writes a frame, waits for it on the other side."""
    lat: dict[str, list[float]] = {"ab": [], "ba": []}
    with _bridge(1.5, links, **cfg) as b:
        ma, mb = b["masters"]

        def talk(src: int, dst: int, key: str, tag: int) -> None:
            for i in range(n_frames):
                payload = bytes([tag, i]) + os.urandom(size - 2)
                t_w = time.monotonic()
                os.write(src, payload)
                got = _read_exactly(dst, size)
                lat[key].append(time.monotonic() - t_w)
                assert got == payload
                time.sleep(0.02)

        other = threading.Thread(target=talk, args=(mb, ma, "ba", 2))
        other.start()
        talk(ma, mb, "ab", 1)
        other.join()
    rep = b["report"]
    for key in ("a_to_b", "b_to_a"):
        assert rep[key]["frames_offered"] == rep[key]["frames_delivered"] == n_frames
        assert rep[key]["bytes_delivered"] == n_frames * size
        assert rep[key]["lateness"]["p50_s"] >= 0.0
    return b["config"], lat


def test_bytes_cross_unchanged_with_the_model_latency_both_directions() -> None:
    n_frames, size = 12, 30
    cfg, lat = _two_way({"mac_min_be": 0}, n_frames, size)
    expected_s = _one_frame_s(cfg, size)  # 0.260 + 0.128 + 0.192 + 1.504 = 2.084 ms
    assert expected_s == pytest.approx(2.084e-3, abs=1e-6)
    for key in ("ab", "ba"):
        assert len(lat[key]) == n_frames
        assert min(lat[key]) >= expected_s  # never earlier than the model
        assert min(lat[key]) <= expected_s + SLACK_S


def test_one_shared_channel_carries_both_directions() -> None:
    # Standard backoff (BE = 3: 0..7 periods of 320 us) so that simultaneous frames resolve.
    n_frames, size = 10, 30
    cfg, lat = _two_way({}, n_frames, size, channels=1)
    lo_s = _one_frame_s(cfg, size)
    hi_s = lo_s + (2**cfg.radio.mac_min_be - 1) * cfg.radio.backoff_period_s
    for key in ("ab", "ba"):
        assert min(lat[key]) >= lo_s
        assert min(lat[key]) <= hi_s + SLACK_S


@pytest.mark.parametrize("ack", [True, False])
def test_a_queued_frame_waits_for_the_ack_and_the_ifs(ack: bool) -> None:
    # max_payload = size: each write is a full frame, queued at the MAC when it is read.
    size, gap_s, reps = 30, 1e-3, 6
    best = math.inf
    with _bridge(1.0, {"mac_min_be": 0}, ack_request=ack, max_payload_bytes=size) as b:
        cfg, (ma, mb) = b["config"], b["masters"]
        for _ in range(reps):
            t_w = time.monotonic()
            os.write(ma, b"1" * size)
            time.sleep(gap_s)  # the second frame is queued while the first is on the air
            os.write(ma, b"2" * size)
            assert _read_exactly(mb, 2 * size) == b"1" * size + b"2" * size
            best = min(best, time.monotonic() - t_w)
            time.sleep(0.02)
    p = cfg.radio
    psdu = p.psdu_bytes(size)
    on_air_s = p.cca_s + p.turnaround_s + p.frame_airtime_s(psdu)  # CCA idle: no backoff
    # The MAC releases frame 1 at its ACK's end (turnaround + 11 B ACK), or at its own end
    # without ACK request; frame 2 then waits the IFS of a 41 B MPDU (> 18 B: LIFS). Frame 2
    # is read 1 ms after the write of frame 1 at the earliest, before that release.
    done_s = on_air_s + (p.turnaround_s + p.ack_airtime_s if ack else 0.0)
    second_s = done_s + p.ifs_s(psdu) + on_air_s
    assert second_s == pytest.approx(4.832e-3 if ack else 4.288e-3, abs=1e-6)
    assert second_s <= best <= second_s + SLACK_S
    assert b["report"]["a_to_b"]["frames_delivered"] == 2 * reps


def test_lossy_link_loses_whole_frames_at_the_configured_rate() -> None:
    # Per-transmission loss 0.3 (Gilbert-Elliott "good" state only) and no retry: a frame is
    # lost with 1 - 0.7 (1 - PER) (the PER of the 20 m link is ~0, computed by the PHY model).
    n, size, p_ge = 120, 24, 0.3
    links = {"ge_loss_good": p_ge, "max_frame_retries": 0}
    frames = [
        i.to_bytes(2, "big") + zlib.crc32(bytes([i, 7])).to_bytes(4, "big") * 5 + b".."
        for i in range(n)
    ]
    received = bytearray()
    with _bridge(1.4, links, seed=3) as b:
        ma, mb = b["masters"]
        stop = threading.Event()

        def reader() -> None:
            import select

            while not stop.is_set():
                if select.select([mb], [], [], 0.02)[0]:
                    received.extend(os.read(mb, 4096))

        th = threading.Thread(target=reader)
        th.start()
        for f in frames:
            os.write(ma, f)
            time.sleep(0.007)  # > service time of a frame (≈ 5.5 ms worst case with BE = 3)
        time.sleep(0.1)
        stop.set()
        th.join()
    rep = b["report"]["a_to_b"]
    # Whole frames only, in order: the stream cuts into valid 24 B frames, indices increasing.
    assert len(received) % size == 0
    got = [bytes(received[k : k + size]) for k in range(0, len(received), size)]
    idx = [int.from_bytes(g[:2], "big") for g in got]
    assert all(g == frames[i] for g, i in zip(got, idx, strict=True))
    assert idx == sorted(set(idx))
    assert rep["frames_in_flight"] == 0 and rep["bytes_unframed"] == 0
    assert rep["frames_offered"] == rep["frames_delivered"] + rep["frames_lost"]
    assert rep["bytes_offered"] == n * size
    assert rep["bytes_offered"] - rep["bytes_delivered"] == (n - len(got)) * size
    cfg = b["config"]
    per = float(link_per(cfg.distance_m, cfg.radio.psdu_bytes(size), cfg.radio))
    p_loss = 1.0 - (1.0 - p_ge) * (1.0 - per)
    m = rep["frames_offered"]
    sd = math.sqrt(m * p_loss * (1 - p_loss))
    assert abs(rep["frames_lost"] - m * p_loss) <= 4 * sd  # binomial, 4 sigma


def test_a_port_closed_by_its_other_end_stops_the_bridge() -> None:
    t_start = time.monotonic()
    with _bridge(10.0, {}) as b:
        ma, _ = b["masters"]
        os.write(ma, b"x")
        time.sleep(0.05)
        os.close(ma)  # the slave side of A now reads EIO (hang-up)
        b["closed"].add(ma)
    assert time.monotonic() - t_start < 5.0
    assert b["report"]["stop"].endswith(" closed")


# --------------------------------------------------------------------------- CLI
def test_cli_make_ptys_bridges_and_stops_at_the_duration() -> None:
    duration_s = 1.5
    t_start = time.monotonic()
    proc = subprocess.Popen(
        [sys.executable, "-m", "ground.cli.main", "radio", "bridge", "--make-ptys",
         "--duration", str(duration_s), "--json"],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    assert proc.stdout is not None
    names = dict(proc.stdout.readline().split() for _ in range(2))
    with (
        serial.Serial(names["A"], timeout=1.0) as pa,
        serial.Serial(names["B"], timeout=1.0) as pb,
    ):
        pa.write(b"hello over the air")
        assert pb.read(18) == b"hello over the air"
        pb.write(b"and back")
        assert pa.read(8) == b"and back"
    out, err = proc.communicate(timeout=30)
    wall_s = time.monotonic() - t_start
    assert proc.returncode == 0, err
    rep = loads_strict(out.strip().splitlines()[-1])
    assert rep["stop"] == "duration"
    assert duration_s <= rep["elapsed_s"] <= duration_s + 0.1
    assert wall_s < duration_s + 15.0  # interpreter start-up on a loaded machine
    assert rep["a_to_b"]["frames_delivered"] == rep["b_to_a"]["frames_delivered"] == 1


def test_cli_without_duration_stops_on_sigterm_with_its_report() -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "ground.cli.main", "radio", "bridge", "--make-ptys", "--json"],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    assert proc.stdout is not None
    names = dict(proc.stdout.readline().split() for _ in range(2))
    assert set(names) == {"A", "B"}
    time.sleep(1.5)  # idle longer than the 1 s cap of the loop's sleep
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, err
    assert loads_strict(out.strip().splitlines()[-1])["stop"] == "interrupted"


@pytest.fixture()
def pty_path() -> Iterator[str]:
    m, s = os.openpty()
    yield os.ttyname(s)
    os.close(m)
    os.close(s)


def _bad(args: list[str]) -> str:
    result = CliRunner().invoke(app, ["radio", "bridge", *args])
    assert result.exit_code != 0
    assert "Traceback" not in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)
    lines = result.output.strip().splitlines()
    assert len(lines) == 1, result.output
    return lines[0]


def test_bad_input_gives_one_sentence(pty_path: str, tmp_path: Path) -> None:
    regular = tmp_path / "file"
    regular.write_text("x")
    assert "does not exist" in _bad(["/dev/no-such-tty", pty_path, "--duration", "1"])
    assert "not a tty" in _bad([pty_path, "/dev/null", "--duration", "1"])
    assert "not a tty" in _bad([str(regular), pty_path, "--duration", "1"])
    assert "unknown link option 'bogus'" in _bad([pty_path, pty_path + "x", "--link", "bogus=1"])
    assert "KEY=NUMBER" in _bad([pty_path, pty_path, "--radio", "ge_loss_bad"])
    assert "probability" in _bad([pty_path, pty_path, "--link", "ge_loss_bad=3"])
    assert "duration" in _bad([pty_path, pty_path, "--duration", "-1"])
    assert "duration" in _bad(["--make-ptys", "--duration", "nan"])
    assert "same device" in _bad([pty_path, pty_path, "--duration", "1"])
    assert "PTY_A PTY_B" in _bad([pty_path])
    assert "maximum payload" in _bad(["--make-ptys", "--max-payload", "117"])


def test_busy_port_is_refused(pty_path: str) -> None:
    m, s = os.openpty()
    try:
        with serial.Serial(pty_path, exclusive=True):
            assert "busy" in _bad([pty_path, os.ttyname(s), "--duration", "1"])
    finally:
        os.close(m)
        os.close(s)
