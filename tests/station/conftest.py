"""Shared fixtures of the live-station tests: the climb's controller file (written once)."""

from __future__ import annotations

from pathlib import Path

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
