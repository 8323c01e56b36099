"""The station's real-time loop (ground/station/loop.py) on a pty, in one process: the
emulated plant side on the other end (link up, then silent: loss), a radio sending garbage,
a silent radio through the CLI (one sentence, exit 1, the record readable and reportable)."""

from __future__ import annotations

import json
import os
import random
import threading
import time
import tty
from collections import deque
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from jsonstrict import loads_strict
from typer.testing import CliRunner

from ground.cli.main import app
from ground.controller.runtime import RuntimeController
from ground.station.inputs import StationInputs
from ground.station.loop import Station, StationOptions, StationRun


@pytest.fixture()
def pty_pair() -> Iterator[tuple[int, int]]:
    m, s = os.openpty()
    tty.setraw(s)
    os.set_blocking(m, False)
    os.set_blocking(s, False)
    yield m, s
    for fd in (m, s):
        try:
            os.close(fd)
        except OSError:
            pass


class Collect:
    """An Output keeping what it is given."""

    def __init__(self) -> None:
        self.telemetry_msgs: list[dict] = []
        self.events: list[dict] = []

    def telemetry(self, msg: dict) -> None:
        self.telemetry_msgs.append(msg)

    def event(self, msg: dict) -> None:
        self.events.append(msg)

    def close(self) -> None:
        pass


def _station(inputs: StationInputs, fd: int, **opts: object) -> tuple[Station, Collect]:
    ctrl = RuntimeController.from_controller_file(inputs.controller_file, inputs.cfg.sub_s)
    out = Collect()
    return Station(inputs, ctrl, fd, StationOptions(**opts), [out], commands=deque()), out


def _run(
    inputs: StationInputs, fd: int, duration_s: float, **opts: object
) -> tuple[StationRun, Collect]:
    station, out = _station(inputs, fd, **opts)
    return station.run(duration_s), out


def test_link_up_then_silent_plant_side_raises_loss(inputs: StationInputs, pty_pair) -> None:
    from emulator.node.realtime import RealtimePlantSide
    from plants.registry import get_plant

    master, slave = pty_pair
    plant = get_plant("quadrotor")
    side = RealtimePlantSide(inputs.cfg, plant, plant.trim().x, inputs.cfg.sub_s, master)
    station, out = _station(inputs, slave, start_grace_s=1.5)  # imports done before the start
    done: dict = {}
    th = threading.Thread(target=lambda: done.setdefault("rec", side.run(2.0)), daemon=True)
    th.start()
    run = station.run(3.5)
    th.join(timeout=10)
    kinds = [e["event"] for e in out.events]
    assert "link_up" in kinds, out.events
    assert "link_lost" in kinds[kinds.index("link_up") :], out.events
    assert run.link["complete"] >= 10  # 2 s of 70 ms cycles, minus the lock
    # telemetry once per measurement cycle (70 ms), with the documented fields, strict JSON
    assert abs(len(out.telemetry_msgs) - 3.5 / 0.07) <= 2
    msg = out.telemetry_msgs[-1]
    for key in ("t_s", "y", "u", "delay_up_s", "delay_down_s", "incomplete_up",
                "incomplete_down", "tick_late_p99_s", "controller"):  # fmt: skip
        assert key in msg
    assert len(msg["y"]) == 6 and len(msg["u"]) == 2
    json.dumps(msg, allow_nan=False)
    # the plant side saw complete command cycles: it left its safe state and flew
    rec = done["rec"]
    assert rec.t_release_s is not None
    assert not all(rec.safe)


def test_garbage_radio_gives_events_not_a_traceback(inputs: StationInputs, pty_pair) -> None:
    master, slave = pty_pair
    stop = threading.Event()

    def noise() -> None:
        rng = random.Random(7)
        while not stop.is_set():
            # bytes and the protocol's start byte 0xFD, so the decoder also sees broken frames
            data = bytes(rng.choice((0xFD, rng.randrange(256))) for _ in range(40))
            try:
                os.write(master, data)
                os.read(master, 4096)
            except (BlockingIOError, OSError):
                pass
            time.sleep(0.003)

    th = threading.Thread(target=noise, daemon=True)
    th.start()
    try:
        run, out = _run(inputs, slave, 2.5, start_grace_s=1.0)
    finally:
        stop.set()
        th.join(timeout=5)
    kinds = {e["event"] for e in out.events}
    assert "link_not_up" in kinds
    assert kinds & {"rejected_frames", "discarded_bytes"}, out.events
    assert run.link["complete"] == 0
    assert run.link["rejected"] + run.link["discarded_bytes"] > 0
    assert run.stop == "duration"


def test_silent_radio_cli_exit_1_and_a_readable_record(
    climb_controller: Path, pty_pair, tmp_path: Path
) -> None:
    _master, slave = pty_pair
    rec = tmp_path / "rec"
    args = ["station", "run", "--node", "quadrotor", "--controller", str(climb_controller),
            "--radio", f"serial:{os.ttyname(slave)}", "--duration", "2.5", "--record", str(rec),
            "--json-lines"]  # fmt: skip
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 1, result.output
    assert "Traceback" not in result.output
    lines = result.output.strip().splitlines()
    errors = [line for line in lines if line.startswith("error:")]
    assert errors == [f"error: no complete measurement cycle arrived on {os.ttyname(slave)}"]
    parsed = [loads_strict(line) for line in lines if line.startswith("{")]  # strict JSON lines
    assert any(p.get("event", {}).get("event") == "link_not_up" for p in parsed)
    assert "summary" in parsed[-1]
    metrics = loads_strict((rec / "metrics.json").read_text())
    assert metrics["link"]["state"] == "waiting" and metrics["ticks"] > 400
    with np.load(rec / "trace.npz") as npz:
        assert npz["psi_r"].shape == (metrics["ticks"], 6)
        # no complete vector: the controller saw the operating point, the commands are the trim
        assert np.allclose(npz["u_cmd"], npz["u_cmd"][0])
    events = [loads_strict(x) for x in (rec / "events.jsonl").read_text().splitlines()]
    assert "link_not_up" in [e["event"] for e in events]
    report = CliRunner().invoke(app, ["report", str(rec)])
    assert report.exit_code == 0, report.output
    assert (rec / "report_vx_m_s.png").stat().st_size > 1000
    assert "holds no record" in CliRunner().invoke(app, ["report", str(tmp_path)]).output
