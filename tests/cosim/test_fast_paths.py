"""The co-simulation's fast paths give what the slower, plainer forms give.

- the ground node calls the core's functions directly on its own structs: its frames,
  reconstructions, commands and counters equal those of the same tick written with the wrapper
  classes of :mod:`ground.protocol.core` (bit for bit);
- ``EmulatedNode.released()`` equals ``counters()["released"]`` at every tick,
  ``released_report()`` equals ``(released(), released_cycle())``, and the reused
  ``NodeStatus`` equals the node's counters;
- the engine pauses the cyclic garbage collector for its loop and restores the caller's setting.
"""

from __future__ import annotations

import gc
import math

import numpy as np
import pytest

from emulator.cosim.engine import GROUND_NODE, PLANT_NODE, Cosim
from emulator.node.emulated import EmulatedNode
from emulator.radio import RadioNetwork, load_radio_params
from ground.node.ground_node import GroundNode, link_configs
from ground.node.interface import NodeOutput
from ground.protocol.core import Mode, Receiver, Reconstructor, Transmitter
from ground.protocol.node_config import load_node_config

CFG = load_node_config("quadrotor")
NET_DELAY_S = 0.0012  # arrival after the send instant (any value below T_s / r_p)
N_TICKS = 400  # 2 s of ticks: lock, > 3 complete cycles, steady state


def _ticks(t_s: float) -> int:
    return round(t_s * CFG.tick_hz) % (1 << 32)


class _Gain:
    """Deterministic controller: Δu = K ψ_dev + ω."""

    def __init__(self) -> None:
        self.K = np.linspace(-0.5, 0.5, 2 * len(CFG.measured)).reshape(2, -1)

    def step(self, psi: np.ndarray, omega: np.ndarray) -> np.ndarray:
        return self.K @ psi + omega


class _WrapperGround:
    """The ground node's tick written with the wrapper classes (its former form)."""

    def __init__(self, psi_bar: np.ndarray, u_bar: np.ndarray) -> None:
        up, down = link_configs(CFG)
        self.rx = Receiver(up, guard_ticks=round(CFG.guard_s * CFG.tick_hz))
        self.recon = Reconstructor(len(CFG.measured), up.cycle_ticks)
        self.tx = Transmitter(down, t0=0)
        self.ctrl = _Gain()
        self.psi_bar, self.u_bar = psi_bar, u_bar
        self.pushed = 0

    def tick(self, now: int, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray, bytes | None]:
        rel = self.rx.tick(now)
        if rel is not None and rel.complete:
            self.recon.push(rel.t_release, rel.values)
            self.pushed += 1
        if self.pushed >= 3:
            psi = self.recon.eval(Mode.DQI, now)[0].astype(float)
        else:
            psi = self.psi_bar
        u = self.u_bar + self.ctrl.step(psi - self.psi_bar, omega)
        return psi, u, self.tx.tick(now, u)


def _psi(t: float, psi_bar: np.ndarray) -> list[float]:
    return (psi_bar + 0.1 * np.sin(3.0 * t + np.arange(psi_bar.size))).tolist()


def test_ground_node_equals_wrapper_form() -> None:
    psi_bar = np.linspace(0.1, 0.6, len(CFG.measured))
    u_bar = np.array([6.0, 6.5])
    omega = np.array([0.01, -0.02])
    up, _ = link_configs(CFG)
    plant_tx = Transmitter(up, t0=0)  # the measured-signal link's sender
    node = GroundNode(CFG, _Gain(), psi_bar, u_bar, lambda t: omega)
    ref = _WrapperGround(psi_bar, u_bar)
    ref_psi, ref_u, frames, ref_frames = [], [], [], []
    for k in range(1, N_TICKS):
        t = k * CFG.sub_s
        frames += [f for _, f in node.advance(t).radio]
        psi, u, frame = ref.tick(_ticks(t), omega)
        ref_psi.append(psi)
        ref_u.append(u)
        ref_frames += [frame] if frame is not None else []
        up_frame = plant_tx.tick(_ticks(t), _psi(t, psi_bar))
        if up_frame is not None:
            node.advance(t + NET_DELAY_S)
            node.radio_in(up_frame)
            ref.rx.push_bytes(_ticks(t + NET_DELAY_S), up_frame)
    assert len(frames) > 100 and frames == ref_frames
    assert np.array_equal(np.asarray(node.log.psi_r), np.asarray(ref_psi))
    assert np.array_equal(np.asarray(node.log.u), np.asarray(ref_u))
    dec = {f"dec_{k}": v for k, v in ref.rx.decoder_counters.items()}
    assert node.counters() == {**ref.rx.counters, **dec}
    assert node.counters()["released"] > 3  # the reconstruction was exercised, not only ψ̄
    assert not np.array_equal(node.log.psi_r[-1], psi_bar)


def test_emulated_node_released_and_status() -> None:
    node = EmulatedNode(CFG)
    _, down = link_configs(CFG)
    ground_tx = Transmitter(down, t0=0)
    released = []
    for k in range(1, N_TICKS):
        t = k * CFG.sub_s
        out = node.advance(t)
        cnt = node.counters()
        assert node.released() == cnt["released"]
        assert node.released_report() == (node.released(), node.released_cycle())
        assert out.status is not None and out.status.incomplete == cnt["incomplete"]
        assert out.status.have_complete == (cnt["released"] > cnt["incomplete"])
        released.append(node.released())
        frame = ground_tx.tick(_ticks(t), [6.0 + 0.001 * k, 6.0])
        if frame is not None:
            node.advance(t + NET_DELAY_S)
            node.radio_in(frame)
    assert released[-1] > 3 and released == sorted(released)
    assert not node.status().safe  # commands arrived: the node left its safe state


class _DecayPlant:
    """ẋ = −x + u + ξ: a stand-in plant for the engine contract."""

    disturbance_names = ("xi",)

    def f(self, x: np.ndarray, u: np.ndarray, xi: np.ndarray) -> np.ndarray:
        return -x + u[0] + xi[0]

    def measured(self, x: np.ndarray) -> np.ndarray:
        return np.array(x, copy=True)


class _SilentNode:
    def __init__(self) -> None:
        self.time_s = 0.0

    def radio_in(self, frame: bytes) -> None:
        pass

    def sensors_in(self, values: list[float]) -> None:
        pass

    def advance(self, t_s: float) -> NodeOutput:
        self.time_s = t_s
        return NodeOutput()


def _cosim() -> Cosim:
    nets = []
    for seed in (1, 2):
        net = RadioNetwork(load_radio_params(), rng_seed=seed)
        net.add_node(PLANT_NODE, 0.0)
        net.add_node(GROUND_NODE, 10.0)
        nets.append(net)
    return Cosim(_DecayPlant(), [1.0], _SilentNode(), _SilentNode(), *nets, 0.005, 0.005, [0.0])


@pytest.mark.parametrize("enabled", [True, False])
def test_engine_restores_the_gc_setting(enabled: bool) -> None:
    was = gc.isenabled()
    try:
        gc.enable() if enabled else gc.disable()
        res = _cosim().run(0.1, warmup_s=0.01)
        assert gc.isenabled() is enabled
    finally:
        gc.enable() if was else gc.disable()
    # RK4 of ẋ = −x from x = 1 (u = 0): e^{-t} within the method's error (h^4 / 120 per unit time)
    assert res.x[-1, 0] == pytest.approx(math.exp(-0.1), rel=1e-10)
    assert res.cpu_s > 0.0 and res.wall_s > 0.0
