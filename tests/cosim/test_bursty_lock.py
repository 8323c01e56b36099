"""The receiver's lock on a bursty Gilbert–Elliott link keeps the delay the formula (rx-lock).

On this link every frame of a run of cycles arrives after MAC retransmissions and queueing
(the uplink's frame delays reach 76 ms, one cycle). The receiver used to take the rising
minimum of its window for a moved clock offset and released later: uplink end-to-end delays of
0.2115 … 0.2346 s against the formula's 0.21 s. Its estimate now rises at most at the bounded
drift rate (``firmware/core/wnc_rx.h``), so late frames are missed copies (incomplete cycles,
held) and every measured end-to-end delay is the formula plus the link's delay floor, within one
receiver tick.

The downlink of this scenario is not checked here: its channel is overloaded (signed command
frames every 5 ms; frame delays grow to 0.34 s, many cycles), frames arrive more than two cycles
behind, which the receiver cannot tell from a transmitter restart, so it re-locks (documented in
``firmware/core/README.md``).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from scenarios.registry import ScenarioOptions, get_scenario

#: The link of the defect report: every transmission in the bad state is lost, mean burst 5.
BURSTY = {"ge_p_good_to_bad": 0.05, "ge_p_bad_to_good": 0.2}


@pytest.fixture(scope="module")
def uplink(tmp_path_factory: pytest.TempPathFactory) -> dict:
    out: Path = tmp_path_factory.mktemp("bursty")
    res = get_scenario("quadrotor-climb").run(out, ScenarioOptions(write=False, radio=BURSTY))
    return res.metrics["delays"]["uplink"]


def test_uplink_end_to_end_is_the_formula_within_one_tick(uplink: dict) -> None:
    e2e, tick_s = uplink["end_to_end"], uplink["tick_s"]
    nominal_s = uplink["nominal_end_to_end_s"]  # 3 (n_s + 1) T_s = 0.21 s, guard 0
    assert uplink["end_to_end_source"] == "scheduled release"
    assert e2e["n"] >= 20
    # formula + d_floor (the smallest frame delay, 1.47 ms: airtime of one frame) ...
    assert e2e["min_s"] >= nominal_s
    # ... within one receiver tick: no release moved by the bursts (before: up to 24.6 ms late)
    assert e2e["max_s"] < nominal_s + tick_s
    assert uplink["constant_within_one_tick"]


def test_late_frames_are_incomplete_cycles(uplink: dict) -> None:
    # The bursts cost cycles (held by the incomplete-cycle policy), not delay: 42 % of this
    # run's uplink cycles are incomplete (33 % before the fix, when releases moved later).
    share = uplink["incomplete_fraction"]
    assert 0.2 < share < 0.6
    sched = uplink["sample_to_release_scheduled"]
    assert sched["max_s"] - sched["min_s"] < uplink["tick_s"]
