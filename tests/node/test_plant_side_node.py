"""The plant-side node — firmware/app/wnc_app.c — in the ideal loop, emulated on the host and as
the real image on a simulated Arduino Uno (board-in-the-loop mode).

What must hold for both (the same application and core code):
- uplink: every released vector holds the values of one sampling instant (never mixed), released
  exactly periodically;
- downlink: a command ramp comes out of the delayed quadratic reconstruction exactly (a ramp is a
  quadratic), so the applied value equals the command delayed by a constant: 3·C plus the
  documented receiver constant (network delay floor);
- safe state: actuators at their safe values at start, within safe_after_cycles cycles after the
  command link is cut, and back after it returns.
"""

from __future__ import annotations

import numpy as np
import pytest

from emulator.node.emulated import EmulatedNode
from emulator.node.ideal_loop import actuator_arrays, run_loop
from ground.protocol.node_config import load_node_config
from hil.board_node import BoardNode, firmware_elf

CFG = load_node_config("quadrotor")
C_DOWN_S = CFG.downlink_cycle_s()  # (n_c + 1) T_s
C_UP_S = CFG.uplink_cycle_s()
DELAY_S = 0.0012  # network delay of the ideal loop


def ramp(t: float) -> list[float]:
    return [2.0 + 1.5 * t, 6.0 - 0.5 * t]


SLOPES = np.array([1.5, -0.5])


def make_node(kind: str):
    if kind == "emulated":
        return EmulatedNode(CFG)
    return BoardNode(CFG, "uno", firmware_elf("uno", "quadrotor", hil=True))


@pytest.fixture(scope="module")
def ramp_runs() -> dict:
    return {kind: run_loop(make_node(kind), CFG, 2.0, ramp, delay_s=DELAY_S) for kind in KINDS}


KINDS = ("emulated", "uno")


@pytest.fixture(params=KINDS)
def ramp_run(request, ramp_runs):
    return request.param, ramp_runs[request.param]


def test_uplink_vectors_are_whole_and_periodic(ramp_run) -> None:
    kind, rec = ramp_run
    complete = [r for r in rec.released if r.complete]
    assert len(complete) >= int(1.5 / C_UP_S)
    for r in complete:
        stamps = np.array(r.values) - 100.0 * np.arange(len(r.values))
        assert np.all(stamps == stamps[0]), r.values  # one sampling instant per vector
    t_rel = np.array([r.t_release for r in complete], dtype=np.int64)
    # Periodic once the receiver's lock has seen its first cycle, to one receiver tick (the
    # guarantee of wnc_rx.h): exactly for the emulated node, whose frames leave at the tick;
    # the board's leave its UART a few microseconds later or earlier from tick to tick.
    period_error = np.diff(t_rel)[1:] - round(C_UP_S * CFG.tick_hz)
    assert np.all(np.abs(period_error) <= (0 if kind == "emulated" else 1)), period_error
    # Consecutive vectors were sampled one cycle = (n_s + 1)·r_p ticks apart. (The very first
    # cycle starts at power-up, before the first timer tick, so its sample is one tick late.)
    ticks = np.array([r.values[0] for r in complete])
    assert np.all(np.diff(ticks)[1:] == (len(CFG.measured) + 1) * CFG.repeats)


def test_downlink_ramp_is_reconstructed_with_constant_delay(ramp_run) -> None:
    kind, rec = ramp_run
    t, u = actuator_arrays(rec)
    live = t > 1.0  # after start-up (lock, three fresh cycles)
    commanded = np.array([ramp(ti) for ti in t[live]])
    delay = (commanded - u[live]) / SLOPES
    # float32 on the wire and in the reconstruction: values ~6 V carry ~5e-7 V of rounding.
    assert np.ptp(delay) < 2e-6 / 0.5, (kind, np.ptp(delay))
    expected = 3 * C_DOWN_S
    # Documented constant (firmware/core/wnc_rx.h): the delay floor the receiver's clock lock
    # cannot tell from a clock offset, here the loop's network delay plus, on the board, the
    # UART time of a frame; never more than one sub-slot.
    extra = float(np.median(delay)) - expected
    assert DELAY_S - 1e-6 <= extra < DELAY_S + CFG.sub_s, (kind, extra)


T_CUT_S, T_BACK_S = 1.0, 1.6


def link_cut(t: float) -> bool:
    return T_CUT_S <= t < T_BACK_S


@pytest.mark.parametrize("kind", KINDS)
def test_safe_state_on_link_loss_and_recovery(kind: str) -> None:
    rec = run_loop(make_node(kind), CFG, 2.6, ramp, delay_s=DELAY_S, cut=link_cut)
    t, u = actuator_arrays(rec)
    safe = np.array([c.safe for c in CFG.commands], dtype=np.float32)  # float32 on the node
    assert np.all(u[t < 0.05] == safe)  # safe from the start
    # The last vector before the cut is released about one cycle later; then at most
    # safe_after_cycles downlink cycles may pass without a complete vector.
    deadline = T_CUT_S + (CFG.safe_after_cycles + 2) * C_DOWN_S
    in_safe = (t > deadline) & (t < T_BACK_S)
    assert in_safe.any() and np.all(u[in_safe] == safe)
    assert not np.any(np.all(u[(t > T_CUT_S) & (t < T_CUT_S + C_DOWN_S)] == safe, axis=1))
    recovered = t > T_BACK_S + 6 * C_DOWN_S
    assert np.all(u[recovered] != safe)
    statuses = [s for ts, s in rec.statuses if deadline < ts < T_BACK_S]
    assert statuses and all(s.safe for s in statuses)


def test_emulated_and_board_apply_the_same_commands(ramp_runs) -> None:
    # Same application code on both: after start-up the applied values of the two differ only by
    # the board's extra UART latency in the release instant (a pure time shift of the ramp).
    shifts = {}
    for kind, rec in ramp_runs.items():
        t, u = actuator_arrays(rec)
        live = t > 1.0
        shifts[kind] = np.median((np.array([ramp(x) for x in t[live]]) - u[live]) / SLOPES)
    assert 0.0 <= shifts["uno"] - shifts["emulated"] < CFG.sub_s
