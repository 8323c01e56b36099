"""The estimator stage per released cycle: start, partial update, pure prediction, reset; the
UKF's propagation run ahead of the release gives the same estimate bit for bit."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from ground.node.estimation import KfFilter, estimator_stage
from ground.protocol.node_config import load_node_config
from plants.registry import get_plant

SUB_TICKS = 1250  # T_s / r_p at 250 kHz (quadrotor node)
N_SUB = 14  # (6 + 1) T_s / T_sub
FULL = (1 << 6) - 1
SAFE = np.array([c.safe for c in load_node_config("quadrotor").commands])


class FakeReceiver:
    """Stands in for the C receiver: the slots of the cycle due at the next release."""

    def __init__(self) -> None:
        self.due = False
        self.mask = 0
        self.values = np.zeros(6)

    def slots_due(self, now: int, values: np.ndarray) -> int:
        if not self.due:
            return -1
        for i in range(6):
            if self.mask >> i & 1:
                values[i] = self.values[i]
        return self.mask


@pytest.fixture()
def setup():
    cfg = load_node_config("quadrotor")
    plant = get_plant("quadrotor")
    lm = plant.linearize(plant.trim(vx_m_s=1.0, vz_m_s=0.0))
    sigma = [0.03, 0.2, 0.2, 0.1, 10.0, 10.0]
    stage = estimator_stage(
        "kf", cfg, lm, xi_bound=[0.1, 0.1], sigma=sigma, quant_step=[0.0] * 6, reset_cycles=3
    )
    return stage, lm, FakeReceiver()


def _cycle(stage, rx, cycle: int, mask: int, z: np.ndarray) -> bool:
    """Run the ground ticks of one cycle and release it at the last one."""
    released = None
    for j in range(N_SUB):
        k = cycle * N_SUB + j + 1
        now = k * SUB_TICKS
        rx.due = j == N_SUB - 1
        rx.mask, rx.values = mask, z
        stage.before_release(rx, now)
        if rx.due:
            # R_c = (c + 1) C + a floor below one tick: the sample was at the grid point C earlier
            released = stage.released(now, cycle, now - 300, 1 if mask == FULL else 2)
        stage.sent(now, None)
    assert released is not None
    return released


def test_starts_on_a_complete_vector_only(setup) -> None:
    stage, lm, rx = setup
    z = lm.op.psi + 0.01
    assert not _cycle(stage, rx, 1, 0b000111, z)
    assert _cycle(stage, rx, 2, FULL, z)
    np.testing.assert_allclose(stage.values, z, atol=1e-12)
    assert stage.stats.complete == 1 and stage.stats.pushed == 1


def test_partial_update_equals_full_update_with_missing_rows_uninformative(setup) -> None:
    stage, lm, rx = setup
    rng = np.random.default_rng(1)
    for c in range(1, 6):
        _cycle(stage, rx, c, FULL, lm.op.psi + rng.normal(size=6) * 0.05)
    ref = copy.deepcopy(stage.filter)
    assert isinstance(ref, KfFilter)
    z = lm.op.psi + rng.normal(size=6) * 0.05
    mask = 0b101010
    assert _cycle(stage, rx, 6, mask, z)
    # independent form: all six rows, the missing ones with a variance 1e12 times larger
    ref.predict(np.tile(SAFE, (N_SUB, 1)))  # no command frame: the plant's safe values
    big = copy.deepcopy(ref._m)
    rows = np.arange(6)
    R = big.R.copy()
    R[[0, 2, 4]] *= 1e12
    object.__setattr__(big, "R", R)
    ref._m = big
    z_full = z.copy()
    z_full[[0, 2, 4]] = ref.psi[[0, 2, 4]]  # any value: its weight is ~0
    ref.update(z_full, rows)
    np.testing.assert_allclose(stage.values, ref.psi, rtol=0, atol=1e-6 * np.abs(z).max())
    assert stage.stats.partial == 1


def test_empty_cycle_is_a_pure_prediction(setup) -> None:
    stage, lm, rx = setup
    for c in range(1, 4):
        _cycle(stage, rx, c, FULL, lm.op.psi + 0.02)
    ref = copy.deepcopy(stage.filter)
    assert _cycle(stage, rx, 4, 0, lm.op.psi + 5.0)  # values of absent slots are never read
    ref.predict(np.tile(SAFE, (N_SUB, 1)))  # no command frame: the plant's safe values
    np.testing.assert_allclose(stage.values, ref.psi, rtol=0, atol=1e-12)
    np.testing.assert_allclose(stage.filter.P, ref.P, rtol=0, atol=1e-15)
    assert stage.stats.empty == 1


def test_reset_after_a_long_outage(setup) -> None:
    stage, lm, rx = setup
    for c in range(1, 4):
        _cycle(stage, rx, c, FULL, lm.op.psi)
    pushed = [_cycle(stage, rx, c, 0, lm.op.psi) for c in range(4, 9)]
    assert pushed == [True, True, True, False, False]  # reset_cycles = 3
    assert stage.stats.resets == 1
    assert not _cycle(stage, rx, 9, 0b000011, lm.op.psi + 0.1)  # partial: still waiting
    z = lm.op.psi + 0.1
    assert _cycle(stage, rx, 10, FULL, z)  # restarted from the measurement
    np.testing.assert_allclose(stage.values, z, atol=1e-12)


def test_a_gap_in_the_cycle_numbers_restarts_the_filter(setup) -> None:
    stage, lm, rx = setup
    for c in range(1, 4):
        _cycle(stage, rx, c, FULL, lm.op.psi)
    # the transmitter restarted: cycle numbers jump, the release instants do not
    assert _cycle(stage, rx, 4, FULL, lm.op.psi)
    k = stage._k_last
    stage._anchor = (stage._anchor[0] + 7, stage._anchor[1])
    assert _cycle(stage, rx, 5, FULL, lm.op.psi)
    assert stage._k_last == k + N_SUB


def test_none_builds_no_stage_and_bad_kinds_are_rejected(setup) -> None:
    _, lm, _ = setup
    cfg = load_node_config("quadrotor")
    assert estimator_stage("none", cfg, lm, xi_bound=[0.1, 0.1]) is None
    with pytest.raises(ValueError, match="one of"):
        estimator_stage("ekf", cfg, lm, xi_bound=[0.1, 0.1])
    with pytest.raises(ValueError, match="plant"):
        estimator_stage("ukf", cfg, lm, xi_bound=[0.1, 0.1])


# -- the UKF's propagation run ahead of the release (EstimatorStage.idle, the live station) --


def _run(stage, cycles, idle: bool) -> tuple[list[np.ndarray], list[int]]:
    rx = FakeReceiver()
    out, staged = [], []
    for c, (mask, z) in enumerate(cycles, start=1):
        for j in range(N_SUB):
            now = (c * N_SUB + j + 1) * SUB_TICKS
            rx.due, rx.mask, rx.values = j == N_SUB - 1, mask, z
            stage.before_release(rx, now)
            if rx.due:
                staged.append(stage.filter.staged_ticks or 0)
                if stage.released(now, c, now - 300, 1 if mask == FULL else 2):
                    out.append(stage.values.copy())
            stage.sent(now, None)
            if idle:
                stage.idle()
    return out, staged


def test_staged_ukf_prediction_equals_the_prediction_at_the_release() -> None:
    cfg = load_node_config("quadrotor")
    plant = get_plant("quadrotor")
    lm = plant.linearize(plant.trim(vx_m_s=1.0, vz_m_s=0.0))

    def make():  # a fresh stage (the C receiver inside does not copy)
        return estimator_stage(
            "ukf", cfg, lm, xi_bound=[0.1, 0.1], plant=plant,
            sigma=[0.03, 0.2, 0.2, 0.1, 10.0, 10.0], quant_step=[0.0] * 6, reset_cycles=3,
        )  # fmt: skip

    assert make().filter.stages
    rng = np.random.default_rng(3)
    masks = [FULL, FULL, 0b000111, FULL, 0, FULL, FULL, 0b110000, FULL]
    cycles = [(m, lm.op.psi + rng.normal(size=6) * 0.02) for m in masks]
    a, staged_a = _run(make(), cycles, idle=False)
    b, staged_b = _run(make(), cycles, idle=True)
    assert len(a) == len(b) >= len(cycles) - 1  # the first cycle may be before the history
    for va, vb in zip(a, b, strict=True):
        assert np.array_equal(va, vb)  # same floating-point operations, same order
    assert set(staged_a) == {0}
    # with idle() after every tick (two units each: the sigma points, then ticks) the whole
    # cycle's propagation is done before every release after the filter's start
    first = len(cycles) - len(b)  # the release that started the filter
    assert staged_b[first] == 0 and all(n == N_SUB for n in staged_b[first + 1 :]), staged_b


def test_kf_does_not_stage() -> None:
    cfg = load_node_config("quadrotor")
    plant = get_plant("quadrotor")
    lm = plant.linearize(plant.trim())
    stage = estimator_stage("kf", cfg, lm, xi_bound=[0.1, 0.1])
    assert stage is not None and not stage.filter.stages and stage.idle() == 0
