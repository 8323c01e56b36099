"""The grouped benchmark node (issue 16) on a simulated Uno, board-in-the-loop image, in the
ideal loop: the firmware built from ``firmware/config/bench6x3-grouped.toml`` (one WNC_GROUP frame
of 6 measured values up, one of 3 commands down, T_s = 20 ms) against the ground side of the
binding configured from the same description.

- uplink: every released vector holds the values of one sampling instant, released exactly every
  cycle C = (n_g + 1) T_s = 2 T_s;
- downlink: a command ramp comes out of the reconstruction delayed by the formula's
  tau = 3 (n_g + 1) T_s = 0.12 s plus the documented receiver constant (the network delay floor).
"""

from __future__ import annotations

import numpy as np
import pytest

from emulator.node.ideal_loop import actuator_arrays, run_loop
from ground.protocol.node_config import load_node_config
from hil.board_node import BoardNode, firmware_elf

CFG = load_node_config("bench6x3-grouped")
DELAY_S = 0.0012
SLOPES = np.array([0.5, 0.3, -0.4])


def ramp(t: float) -> list[float]:
    return [1.0 + 0.5 * t, -2.0 + 0.3 * t, 0.5 - 0.4 * t]


@pytest.fixture(scope="module")
def rec():
    node = BoardNode(CFG, "uno", firmware_elf("uno", "bench6x3-grouped", hil=True))
    return run_loop(node, CFG, 2.0, ramp, delay_s=DELAY_S)


def test_grouped_uplink_vectors_are_whole_and_periodic(rec) -> None:
    c_up_s = CFG.uplink_cycle_s()
    assert c_up_s == pytest.approx(2 * CFG.slot_s)
    complete = [r for r in rec.released if r.complete]
    assert len(complete) >= int(1.5 / c_up_s)
    for r in complete:
        stamps = np.array(r.values) - 100.0 * np.arange(len(r.values))
        assert np.all(stamps == stamps[0]), r.values
    t_rel = np.array([r.t_release for r in complete], dtype=np.int64)
    period_error = np.diff(t_rel)[1:] - round(c_up_s * CFG.tick_hz)
    assert np.all(np.abs(period_error) <= 1), period_error
    ticks = np.array([r.values[0] for r in complete])
    assert np.all(np.diff(ticks)[1:] == 2 * CFG.repeats)  # (n_g + 1) r_p ticks per cycle


def test_grouped_downlink_delay_is_the_formula(rec) -> None:
    t, u = actuator_arrays(rec)
    live = t > 1.0
    commanded = np.array([ramp(ti) for ti in t[live]])
    delay = (commanded - u[live]) / SLOPES
    assert np.ptp(delay) < 1e-5, np.ptp(delay)
    expected = CFG.downlink_tau_s()
    assert expected == pytest.approx(0.12)
    extra = float(np.median(delay)) - expected
    assert DELAY_S - 1e-6 <= extra < DELAY_S + CFG.sub_s, extra
