"""MAVProxy, the ground control software, started non-interactively against the live station's
``--mavlink udpout:`` output, detects the vehicle (its ``Detected vehicle`` log line).

The station runs on a pty with nobody at the other end (the link stays down): its telemetry,
HEARTBEAT included, goes out once per cycle regardless (ground/station/mavlink_out.py).
MAVProxy (test extras, requirements.lock) runs headless with ``--daemon --non-interactive``;
it needs no display (its map and console modules are not loaded by default).
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
import tty
from pathlib import Path

import pytest

_ROOT = Path(__file__).resolve().parents[2]
_MAVPROXY = Path(sys.executable).parent / "mavproxy.py"
#: MAVProxy's and the station's start-up (imports) on a loaded machine, and the wait for the
#: first HEARTBEAT after it (1 Hz) [s].
_TIMEOUT_S = 90.0
DETECTED = "Detected vehicle 1:1 on link 0"


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _wait_for(path: Path, text: str, procs: list[subprocess.Popen[bytes]]) -> bool:
    deadline = time.monotonic() + _TIMEOUT_S
    while time.monotonic() < deadline:
        if text in path.read_text(errors="replace"):
            return True
        if any(p.poll() is not None for p in procs):
            return text in path.read_text(errors="replace")
        time.sleep(0.2)
    return False


@pytest.mark.slow
def test_mavproxy_detects_the_station_as_a_vehicle(climb_controller: Path, tmp_path: Path) -> None:
    assert _MAVPROXY.exists(), f"{_MAVPROXY} missing: MAVProxy is in requirements.lock"
    port = _free_udp_port()
    master, slave = os.openpty()
    tty.setraw(slave)
    radio = os.ttyname(slave)
    os.close(slave)
    mp_out = tmp_path / "mavproxy.out"
    st_err = tmp_path / "station.err"
    procs: list[subprocess.Popen[bytes]] = []
    try:
        with mp_out.open("wb") as out, st_err.open("wb") as err:
            procs.append(subprocess.Popen(
                [sys.executable, str(_MAVPROXY), f"--master=udpin:127.0.0.1:{port}",
                 "--daemon", "--non-interactive", f"--state-basedir={tmp_path}"],
                stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.STDOUT, cwd=tmp_path,
            ))  # fmt: skip
            procs.append(subprocess.Popen(
                [sys.executable, "-m", "ground.cli.main", "station", "run", "--node",
                 "quadrotor", "--controller", str(climb_controller), "--radio",
                 f"serial:{radio}", "--duration", "60", "--json-lines",
                 "--mavlink", f"udpout:127.0.0.1:{port}"],
                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=err, cwd=_ROOT,
            ))  # fmt: skip
            detected = _wait_for(mp_out, DETECTED, procs)
    finally:
        for p in procs:
            if p.poll() is None:
                p.terminate()
        for p in procs:
            try:
                p.wait(timeout=10.0)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        os.close(master)
    log = mp_out.read_text(errors="replace")
    assert detected, f"MAVProxy did not detect the vehicle; its output:\n{log[-2000:]}\n" \
        f"station:\n{st_err.read_text(errors='replace')[-2000:]}"  # fmt: skip
    assert "Traceback" not in log
