"""Board images are picked by node description, not by plant (issue 16 review): the grouped
quadrotor description (``firmware/config/quadrotor-grouped.toml``) shares the quadrotor plant
with the thesis layout but has its own AVR images, and :class:`hil.board_node.BoardNode` runs
them by default. A short ideal loop on the simulated Uno shows the image is the grouped one: its
uplink cycles are released whole every (n_g + 1) T_s, which the thesis-layout image cannot do.
"""

from __future__ import annotations

import numpy as np
import pytest

from emulator.node.ideal_loop import run_loop
from ground.protocol.node_config import load_node_config
from hil.bench_run import bench_command
from hil.board_node import BoardNode, firmware_elf

CFG = load_node_config("quadrotor-grouped")


def test_default_image_is_the_node_descriptions() -> None:
    node = BoardNode(CFG, "uno")
    assert node.image == firmware_elf("uno", "quadrotor-grouped")
    assert node.image != firmware_elf("uno", CFG.plant)
    assert node.image.is_file()
    assert firmware_elf("mega2560", "quadrotor-grouped", hil=False).is_file()


def test_grouped_quadrotor_image_releases_whole_uplink_cycles() -> None:
    rec = run_loop(BoardNode(CFG, "uno"), CFG, 1.0, bench_command(CFG), delay_s=0.0012)
    c_up_s = CFG.uplink_cycle_s()
    assert c_up_s == pytest.approx((len(CFG.measured_groups) + 1) * CFG.slot_s)
    complete = [r for r in rec.released if r.complete]
    assert len(complete) >= int(0.5 / c_up_s)
    t_rel = np.array([r.t_release for r in complete], dtype=np.int64)
    period_error = np.diff(t_rel)[1:] - round(c_up_s * CFG.tick_hz)
    assert np.all(np.abs(period_error) <= 1), period_error
