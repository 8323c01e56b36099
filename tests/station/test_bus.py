"""The station on a zenoh bus (ground/station/bus.py), checked with a subscriber written here:
telemetry at the cycle rate with the documented fields, an omega command that the loop then
follows, stop to the node's safe values, the config queryable, two node names kept apart."""

from __future__ import annotations

import json
import os
import socket
import threading
import time
import tty
from collections import deque
from pathlib import Path

import numpy as np
import pytest
from jsonstrict import loads_strict

from ground.controller.runtime import RuntimeController
from ground.station.inputs import load_inputs, summary
from ground.station.loop import Station, StationOptions

# zenoh and the bus are imported inside the tests: loading zenoh's runtime at collection, in
# the whole suite's process, coincided with 0.1-0.45 s stalls of the HIL real-time tests that
# run before these (tests/hil/test_serial_bridge.py, test_can_bench.py).

FIELDS = ("t_s", "y", "u", "delay_up_s", "delay_down_s", "incomplete_up", "incomplete_down",
          "tick_late_p99_s", "controller")  # fmt: skip


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_check_command() -> None:
    from ground.station.bus import check_command

    assert check_command(b'{"stop": true}', 2) == {"stop": True}
    assert check_command(b'{"omega": [1, 2.5]}', 2) == {"omega": [1.0, 2.5]}
    for bad in (b"[1]", b"not json", b'{"omega": [1, NaN]}', b'{"omega": [1, true]}',
                b'{"stop": false}', b'{"omega": [1, 2], "stop": true}'):  # fmt: skip
        assert "invalid" in check_command(bad, 2), bad


def test_bus_telemetry_command_stop_config_and_two_names(climb_controller: Path) -> None:
    pytest.importorskip("zenoh")
    from emulator.node.realtime import RealtimePlantSide
    from ground.station.bus import ZenohBus, open_session
    from plants.registry import get_plant

    inputs = load_inputs("quadrotor", str(climb_controller))
    cfg = inputs.cfg
    endpoint = f"tcp/127.0.0.1:{_free_port()}"
    master, slave = os.openpty()
    tty.setraw(slave)
    os.set_blocking(master, False)
    os.set_blocking(slave, False)
    commands_a: deque = deque()
    commands_b: deque = deque()
    station_session = open_session([endpoint], [])
    client = open_session([], [endpoint])  # the test's own peer
    bus_a = ZenohBus(station_session, "a", summary(inputs, "a"), commands_a, inputs.n_omega)
    bus_b = ZenohBus(station_session, "b", summary(inputs, "b"), commands_b, inputs.n_omega)
    got: dict[str, list] = {"a": [], "b": [], "events": []}
    subs = [
        client.declare_subscriber("wnc/a/telemetry", lambda s: got["a"].append(s)),
        client.declare_subscriber("wnc/b/telemetry", lambda s: got["b"].append(s)),
        client.declare_subscriber("wnc/a/events", lambda s: got["events"].append(s)),
    ]
    plant = get_plant("quadrotor")
    side = RealtimePlantSide(cfg, plant, plant.trim().x, cfg.sub_s, master)
    ctrl = RuntimeController.from_controller_file(inputs.controller_file, cfg.sub_s)
    station = Station(inputs, ctrl, slave, StationOptions(node_name="a"), [bus_a], commands_a)
    result: dict = {}
    threads = [
        threading.Thread(target=lambda: side.run(5.0), daemon=True),
        threading.Thread(target=lambda: result.setdefault("run", station.run(4.5)), daemon=True),
    ]
    try:
        time.sleep(0.5)  # the peers connect
        for th in threads:
            th.start()
        time.sleep(1.5)
        replies = list(client.get("wnc/a/config"))
        client.put("wnc/a/command", json.dumps({"omega": [0.2, 0.1]}))
        client.put("wnc/a/command", json.dumps({"omega": [1.0]}))  # rejected: one sentence
        bus_b.telemetry({"node": "b", "t_s": 0.0})
        time.sleep(1.2)
        client.put("wnc/a/command", json.dumps({"stop": True}))
        for th in threads:
            th.join(timeout=20)
    finally:
        for s in subs:
            s.undeclare()
        client.close()
        bus_a.close()
        bus_b.close()
        os.close(master)
        os.close(slave)
    run = result["run"]
    tele = [loads_strict(s.payload.to_bytes()) for s in got["a"]]
    # once per measurement cycle (70 ms) over the 4.5 s run, give or take the subscription start
    assert 0.8 * 4.5 / cfg.uplink_cycle_s() <= len(tele) <= 4.5 / cfg.uplink_cycle_s() + 2
    for msg in tele:
        assert all(k in msg for k in FIELDS), msg
        assert len(msg["y"]) == 6 and len(msg["u"]) == 2
    # the two names stay apart: b's one message on b, no command reached b
    assert [loads_strict(s.payload.to_bytes()) for s in got["b"]] == [{"node": "b", "t_s": 0.0}]
    assert not commands_b and all(m["node"] == "a" for m in tele)
    config = loads_strict(replies[0].ok.payload.to_bytes())
    assert config["node"] == "a" and [m["name"] for m in config["measured"]][1] == "vx_m_s"
    # the loop followed the bus: omega from the command on, then the safe values after stop
    log = run.gnode.log
    omega = np.asarray(log.omega)
    u = np.asarray(log.u)
    i_cmd = int(np.argmax(np.all(omega == [0.2, 0.1], axis=1)))
    assert i_cmd > 0 and np.all(omega[i_cmd:] == [0.2, 0.1])
    assert not np.allclose(u[i_cmd + 100], u[i_cmd - 1])  # the commands moved after omega
    safe = [c.safe for c in cfg.commands]
    assert np.allclose(u[-50:], safe, rtol=0, atol=1e-12)
    assert any(m["stopped"] for m in tele) and tele[-1]["stopped"]
    events = [loads_strict(s.payload.to_bytes())["event"] for s in got["events"]]
    assert "command" in events and "bad_command" in events and "stop" in events
