"""Stepwise safe switching in the live station (ground/station/switching.py): operator trim
requests on the zenoh bus, seen by a client written here.

One real-time run (about 5 s) over a pty pair with the plant side in a thread: a request queued
before the link is up is deferred until the link is complete, then switches controller at a
command-cycle start and steps; a request while it runs is refused (busy), one outside every
target area is refused with the reason, and a later one is planned and done. The settling wait
is shortened to 1 s (the equation's 6 s is the method's; the mechanics are the same)."""

from __future__ import annotations

import json
import os
import socket
import threading
import time
import tty
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from jsonstrict import loads_strict

from ground.controller.switching.areas import overlap_point
from ground.controller.switching.planner import containing
from ground.station.loop import Station, StationOptions
from ground.station.switching import StationSwitching, bank_wait_s, load_bank_inputs

BANK = str(Path(__file__).resolve().parents[2] / "scenarios/data/switching/quadrotor_bank.json")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _bank_start() -> tuple[Any, Any, np.ndarray]:
    from ground.protocol.node_config import load_node_config

    cfg = load_node_config("quadrotor")
    _, bank, _ = load_bank_inputs(cfg, BANK, None)
    c = bank.centres
    g = [p.gamma_star for p in bank.points]
    y_ov = np.asarray(overlap_point(c[0], c[1], g[0], g[1], float(bank.settings["mu"])))
    return cfg, bank, y_ov


def test_bank_inputs_and_wait() -> None:
    from ground.protocol.node_config import load_node_config
    from ground.station.port import StationError

    cfg, bank, y_ov = _bank_start()
    assert containing(bank, y_ov) == [0, 1]
    inputs, _, y0 = load_bank_inputs(cfg, BANK, y_ov)
    assert inputs.name == "chi_1" and np.allclose(y0, y_ov)  # the first area holding it
    # Step 14's wait: the settling-time equation as printed, the value wnc sim
    # quadrotor-switching waits (docs/reproduction.md: 6.307378 s; the thesis prints 6.0075 s)
    assert bank_wait_s(bank, 0.01) == pytest.approx(6.307378, abs=1e-6)
    assert bank_wait_s(bank, 0.05) < bank_wait_s(bank, 0.01)
    with pytest.raises(StationError, match="outside every target area"):
        load_bank_inputs(cfg, BANK, (40.0, 40.0))
    with pytest.raises(StationError, match="--bank"):
        load_bank_inputs(load_node_config("quadrotor"), "no-such-bank.json", None)


def test_trim_requests_on_the_bus() -> None:
    pytest.importorskip("zenoh")
    from emulator.node.realtime import RealtimePlantSide
    from ground.station.bus import ZenohBus, open_session
    from ground.station.inputs import summary
    from plants.registry import get_plant

    cfg, bank, y_ov = _bank_start()
    inputs, bank, y0 = load_bank_inputs(cfg, BANK, y_ov)
    sw = StationSwitching(bank, inputs, y0, t_wait_s=1.0)
    only_2 = bank.points[1].controller.y_bar + np.array([0.3, 0.2])  # in chi_2's area, not chi_1's
    assert containing(bank, only_2) == [1]
    endpoint = f"tcp/127.0.0.1:{_free_port()}"
    master, slave = os.openpty()
    tty.setraw(slave)
    os.set_blocking(master, False)
    os.set_blocking(slave, False)
    # queued before the link is up: the first is planned, the second finds it running
    commands: deque = deque([{"trim": [float(v) for v in only_2]}, {"trim": [1.0, 0.0]}])
    station_session = open_session([endpoint], [])
    client = open_session([], [endpoint])
    bus = ZenohBus(station_session, "q", summary(inputs, "q"), commands, inputs.n_omega)
    got: dict[str, list] = {"events": [], "tele": []}
    subs = [
        client.declare_subscriber("wnc/q/events", lambda s: got["events"].append(s)),
        client.declare_subscriber("wnc/q/telemetry", lambda s: got["tele"].append(s)),
    ]
    plant = get_plant("quadrotor")
    x0 = plant.trim(vx_m_s=float(y_ov[0]), vz_m_s=float(y_ov[1])).x
    side = RealtimePlantSide(cfg, plant, x0, cfg.sub_s, master)
    station = Station(inputs, sw.sup, slave, StationOptions(node_name="q"), [bus], commands,
                      switching=sw)  # fmt: skip
    result: dict = {}
    threads = [
        threading.Thread(target=lambda: side.run(5.5), daemon=True),
        threading.Thread(target=lambda: result.setdefault("run", station.run(5.0)), daemon=True),
    ]
    try:
        time.sleep(0.5)  # the peers connect
        for th in threads:
            th.start()
        time.sleep(2.5)  # the first request runs (its wait is 1 s)
        client.put("wnc/q/command", json.dumps({"trim": [40.0, 40.0]}))  # outside every area
        client.put("wnc/q/command", json.dumps({"trim": [float(v) for v in y_ov]}))
        for th in threads:
            th.join(timeout=20)
    finally:
        for s in subs:
            s.undeclare()
        client.close()
        bus.close()
        os.close(master)
        os.close(slave)
    run = result["run"]
    evs = [loads_strict(s.payload.to_bytes()) for s in got["events"]]
    kinds = [e["event"] for e in evs]
    # the queued request: planned, deferred while the link was incomplete, then switched
    first = evs[kinds.index("plan")]
    assert first["plan"]["points"] == ["chi_2"], kinds
    i_up, i_sw = kinds.index("link_up"), kinds.index("controller_switch")
    assert "switch_deferred" in kinds[:i_up] and i_up < i_sw
    sw_ev = evs[i_sw]
    assert (sw_ev["from"], sw_ev["to"], sw_ev["controller"]) == ("chi_1", "chi_2", "chi_2")
    down_cycle_s = cfg.downlink_cycle_s()
    assert sw_ev["t_s"] == pytest.approx(sw_ev["cycle"] * down_cycle_s, abs=1e-9)
    for t in sw.sup.switch_times:  # the supervisor's own instants: command-cycle starts
        assert abs(t / down_cycle_s - round(t / down_cycle_s)) < 1e-9
    step = evs[kinds.index("switching_step")]
    assert step["wait_s"] == 1.0 and step["controller"] == "chi_2"
    done = [e for e in evs if e["event"] == "switching_done"]
    assert len(done) == 2
    # the plant followed: after the 1 s wait on its way from y_ov to the requested trim (the
    # loop settles in ~6 s; at rest the noiseless plant would stay exactly at y_ov)
    gap = np.linalg.norm(np.asarray(done[0]["rho_star"]) - only_2)
    assert gap < 0.95 * np.linalg.norm(y_ov - only_2)
    # refusals: busy, and outside every area (with the planner's reason); nothing changed
    refused = [e for e in evs if e["event"] == "refused"]
    assert refused[0]["reason"] == "busy"
    assert "outside every target area" in refused[1]["reason"]
    plans = [e for e in evs if e["event"] == "plan"]
    assert len(plans) == 2 and plans[1]["plan"]["trims"][-1]["vx_m_s"] == pytest.approx(y_ov[0])
    # telemetry names the controller in use: chi_1 at the start, chi_2 after the switch
    tele = [loads_strict(s.payload.to_bytes()) for s in got["tele"]]
    names = [m["controller"] for m in tele]
    assert names[0] == "chi_1" and "chi_2" in names
    assert all(m["estimator"] == "none" for m in tele)
    assert run.link["complete"] > 0


def test_cli_bank_and_estimator_options(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from ground.cli.main import app

    regular = tmp_path / "f"
    regular.write_text("x")

    def bad(*extra: str) -> str:
        args = ["station", "run", "--node", "quadrotor", "--radio", f"serial:{regular}",
                "--duration", "1", *extra]  # fmt: skip
        result = CliRunner().invoke(app, args)
        assert result.exit_code == 2, result.output
        lines = result.output.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), result.output
        return lines[0]

    assert "one of --controller FILE or --bank FILE" in bad()
    assert "one of --controller" in bad("--bank", BANK, "--controller", "c.json")
    assert "--trim and --eps-s apply with --bank only" in bad(
        "--controller", "c.json", "--trim", "1,0"
    )
    assert "--eps-s must be a number in (0, 1)" in bad("--bank", BANK, "--eps-s", "1")
    assert "--estimator must be one of none, kf, ukf" in bad("--bank", BANK, "--estimator", "ekf")
    assert "outside every target area" in bad("--bank", BANK, "--trim", "40,40")
    assert "--trim must be VX,VZ" in bad("--bank", BANK, "--trim", "1")
    assert "cannot read the bank file" in bad("--bank", str(tmp_path / "none.json"))
    # every check passed up to the port: the bank and the kf estimator were built
    assert "not a serial device" in bad("--bank", BANK, "--trim", "1,0", "--estimator", "kf")
    assert "not a serial device" in bad("--bank", BANK, "--estimator", "ukf")
