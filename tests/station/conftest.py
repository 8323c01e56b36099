"""Shared fixtures of the live-station tests: the climb's controller file (written once) and the
station's inputs made of it, the real-time priority the three-process runs may use."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pytest


@pytest.fixture(scope="session")
def climb_controller(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The controller file of ``wnc sim quadrotor-climb`` (``wnc station controller``)."""
    from ground.controller.controller_file import save
    from ground.protocol.node_config import load_node_config
    from scenarios.controllers import loop_controller_file, quadrotor_loop

    cfg = load_node_config("quadrotor")
    path = tmp_path_factory.mktemp("station") / "climb.json"
    return save(loop_controller_file(quadrotor_loop(cfg), 1.0 / cfg.sub_s), path)


@pytest.fixture()
def inputs(climb_controller: Path) -> Any:
    """The station's inputs of the climb: quadrotor node description and ``climb_controller``."""
    from ground.station.inputs import load_inputs

    return load_inputs("quadrotor", str(climb_controller))


@pytest.fixture(scope="session")
def rt_priority() -> int:
    """``--rt-priority`` for the live runs: 20 where the system grants SCHED_FIFO, else 0."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
    except (OSError, AttributeError):
        return 0
    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    return 20
