"""The estimator in the live station (--estimator): filtered vectors reach the loop, the UKF's
propagation runs after the frames, telemetry and record name the estimator; the telemetry's
delay_up_s is the scheme's delay while it holds and null before."""

from __future__ import annotations

import os
import threading
import tty
from pathlib import Path
from typing import Any

import pytest

from ground.cli.station_setup import build_estimator
from ground.controller.runtime import RuntimeController
from ground.station.inputs import link_delays_s, load_inputs
from ground.station.loop import Station, StationOptions
from ground.station.record import run_record


class _Tele:
    def __init__(self) -> None:
        self.msgs: list[dict[str, Any]] = []

    def telemetry(self, msg: dict[str, Any]) -> None:
        self.msgs.append(msg)

    def event(self, msg: dict[str, Any]) -> None:
        pass

    def close(self) -> None:
        pass


def test_ukf_in_the_station(climb_controller: Path) -> None:
    from emulator.node.realtime import RealtimePlantSide
    from plants.registry import get_plant

    inputs = load_inputs("quadrotor", str(climb_controller))
    cfg = inputs.cfg
    stage = build_estimator("ukf", cfg, inputs.controller_file)
    assert stage is not None and stage.kind == "ukf"
    master, slave = os.openpty()
    tty.setraw(slave)
    os.set_blocking(master, False)
    os.set_blocking(slave, False)
    plant = get_plant("quadrotor")
    side = RealtimePlantSide(cfg, plant, plant.trim().x, cfg.sub_s, master)
    ctrl = RuntimeController.from_controller_file(inputs.controller_file, cfg.sub_s)
    out = _Tele()
    opts = StationOptions(node_name="e")
    station = Station(inputs, ctrl, slave, opts, [out], estimator=stage)
    result: dict = {}
    threads = [
        threading.Thread(target=lambda: side.run(3.5), daemon=True),
        threading.Thread(target=lambda: result.setdefault("run", station.run(3.0)), daemon=True),
    ]
    try:
        for th in threads:
            th.start()
        for th in threads:
            th.join(timeout=30)
    finally:
        os.close(master)
        os.close(slave)
    run = result["run"]
    assert run.link["complete"] > 10
    assert stage.stats.pushed > 10 and stage.stats.complete > 10
    assert (run.idle_s > 0).sum() > 10 * 14  # the propagation ran after the frames
    assert all(m["estimator"] == "ukf" for m in out.msgs)
    ups = [m["delay_up_s"] for m in out.msgs]
    assert ups[0] is None  # before the first complete release
    tau_up = link_delays_s(cfg)[1] + cfg.guard_s
    assert tau_up == pytest.approx(0.21)
    assert sum(u == tau_up for u in ups) > 0.5 * len(ups)
    assert all(u in (None, tau_up) for u in ups)
    assert all(m["delay_down_s"] is None for m in out.msgs)
    late = [m["delay_up_late_s"] for m in out.msgs if m["delay_up_s"] is not None]
    assert all(0.0 <= v < 1.0 for v in late)
    metrics, arrays, _ = run_record(run, opts, inputs.name, 3.0)
    assert metrics["estimator"]["kind"] == "ukf" and metrics["estimator"]["pushed"] > 10
    assert metrics["estimator_idle"]["p50_s"] is not None
    assert arrays["estimator_idle_s"].shape == arrays["tick_cost_s"].shape
