"""The AVR firmware image in simavr closes the quadrotor loop through the radio emulator, and
agrees with the pure emulation of the same scenario and seed.

Same application and core code on both sides (firmware/app + firmware/core): the differences
are the board's I/O timing, which the emulation does not have:
- downlink frames reach the board's receiver through a UART (~1 ms for a 24-byte frame at
  250 kbaud), so its release constant, hence its reconstruction, is ~1 ms later;
- the board's actuator values reach the plant emulator over the bench link, up to one plant
  step (5 ms) after the tick that computed them.
Both shift the commands by a few milliseconds; on the 0.5 m/s climb of §5.4 the trajectories
then differ by about 1 % of their range (measured, seeds 1 and 3: vx 0.9 %, vz 0.4 %, theta
1.2 %, rotor speeds 1.3 %, voltages 1.5 %; the pitch rate q, the smallest and fastest signal,
3.2 %). Stated tolerances: the controlled outputs vx, vz within 1.5 % of their range, every
state and input within 5 %, final velocities within 0.5 %.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hil.board_node import BoardNode
from scenarios import ScenarioOptions
from scenarios.quadrotor import quadrotor_climb

DURATION_S = 3.0


@pytest.fixture(scope="module")
def traces(tmp_path_factory) -> dict[str, dict[str, np.ndarray]]:
    out = {}
    for kind, factory in (("emulated", None), ("uno", BoardNode.factory("uno"))):
        folder = tmp_path_factory.mktemp(kind)
        quadrotor_climb(folder, ScenarioOptions(3, DURATION_S, node_factory=factory))
        with np.load(Path(folder) / "trace.npz") as z:
            out[kind] = {k: z[k] for k in z.files}
    return out


def test_board_in_the_loop_matches_emulation(traces) -> None:
    emu, uno = traces["emulated"], traces["uno"]
    assert np.array_equal(emu["t"], uno["t"])
    vx_vz = slice(1, 3)
    for key in ("x", "u_applied"):
        scale = np.ptp(emu[key], axis=0)
        rel = np.abs(emu[key] - uno[key]).max(axis=0) / scale
        assert np.all(rel <= 0.05), (key, rel)
        if key == "x":
            assert np.all(rel[vx_vz] <= 0.015), rel
    final_e, final_u = emu["x"][-1, vx_vz], uno["x"][-1, vx_vz]
    assert np.allclose(final_u, final_e, rtol=5e-3)


def test_board_uplink_delay_is_constant_like_the_emulation(traces) -> None:
    for kind in ("emulated", "uno"):
        d = traces[kind]["delay_uplink_sample_to_release_actual_s"]
        assert d.size > 30, kind
        assert np.ptp(d) < 1e-9, kind  # on the ground tick grid: one value
    assert traces["uno"]["delay_uplink_sample_to_release_actual_s"][0] == pytest.approx(
        traces["emulated"]["delay_uplink_sample_to_release_actual_s"][0]
    )


def test_board_downlink_delay_is_constant_like_the_emulation(traces) -> None:
    # The board reports the low byte of its release counter in every STATUS frame, so the
    # downlink's release instants, hence its end-to-end delay, are measured on the board too.
    # Same value as the emulation, to the board's tick stamp jitter (the tick work starts a few
    # timer counts of 4 us after the interrupt): measured 95.024 ms vs 95.000 ms.
    tick_s = 0.005
    e2e = {k: traces[k]["delay_downlink_end_to_end_s"] for k in ("emulated", "uno")}
    for kind, d in e2e.items():
        assert d.size > 50, kind
        assert np.ptp(d) < 1e-4, kind
    assert abs(np.median(e2e["uno"]) - np.median(e2e["emulated"])) < 0.1e-3
    # 3 (n_c + 1) T_s plus the release on the node's next tick: within one tick of nominal.
    assert 0.0 <= np.median(e2e["uno"]) - 0.09 <= tick_s + 1e-4
