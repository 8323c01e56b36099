"""An ideal two-link loop around one plant-side node: the node's self-test harness.

Ground side: the C core through the binding (uplink receiver, downlink transmitter). Links: each
frame is delivered a fixed ``delay_s`` after it was emitted (no loss unless ``cut`` says so).
Sensor values sent to the node every tick: value i = 100·i + tick number, so that a released
vector shows which tick it was sampled at.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ground.node.interface import NodeOutput, NodeStatus, PlantSideNode
from ground.protocol.core import LinkConfig, Receiver, Released, Transmitter
from ground.protocol.node_config import NodeConfig

__all__ = ["LoopRecord", "actuator_arrays", "run_loop"]


@dataclass
class LoopRecord:
    """What the loop recorded: uplink vectors released on the ground, actuator values applied
    by the node (time, values), and the node's status reports (time, status).

    Parameters
    ----------
    released : list of Released
        Uplink vectors released by the ground receiver (``wnc_rx`` through the binding).
    actuators : list of (float, tuple of float)
        Actuator values the node applied, with the tick instant in s.
    statuses : list of (float, NodeStatus)
        The node's status after each ``advance`` that ran at least one tick, stamped with the
        instant of its last tick, in s.
    """

    released: list[Released] = field(default_factory=list)
    actuators: list[tuple[float, tuple[float, ...]]] = field(default_factory=list)
    statuses: list[tuple[float, NodeStatus]] = field(default_factory=list)


def run_loop(
    node: PlantSideNode,
    cfg: NodeConfig,
    duration_s: float,
    command: Callable[[float], list[float]],
    delay_s: float = 0.0012,
    cut: Callable[[float], bool] = lambda t: False,
    step_s: float = 0.0005,
    sensors: bool = True,
) -> LoopRecord:
    """Run ``node`` in the ideal loop for ``duration_s``.

    Parameters
    ----------
    node : PlantSideNode
        The node under test (emulated or a board).
    cfg : NodeConfig
        Its description (link timing, signal counts).
    duration_s : float
        Simulated time.
    command : callable
        ``command(t_s) -> list`` of the n_c command values the ground transmits at ``t_s``.
    delay_s : float
        Network delay of every frame, both directions.
    cut : callable
        ``cut(t_s) -> bool``: drop the downlink frames sent at ``t_s`` (link failure).
    step_s : float
        Host step: deliveries and sensor updates are exact, the rest is polled at this step.
    sensors : bool
        Send sensor values to the node every T_s / r_p (bench link); False for a node that
        reads its own sensors (a real image with ADCs).

    Returns
    -------
    LoopRecord
    """
    tick_hz = cfg.tick_hz
    up = LinkConfig(cfg.slot_ticks, len(cfg.measured), cfg.repeats, cfg.uplink_id,
                    groups=cfg.uplink_link_groups)  # fmt: skip
    down = LinkConfig(cfg.slot_ticks, len(cfg.commands), cfg.repeats, cfg.downlink_id,
                      groups=cfg.downlink_link_groups)  # fmt: skip
    ground_rx = Receiver(up)
    t0_ground_s = 0.0123  # the ground's cycles start at an arbitrary instant
    ground_tx = Transmitter(down, t0=round(t0_ground_s * tick_hz))
    rec = LoopRecord()
    to_node: list[tuple[float, bytes]] = []
    to_ground: list[tuple[float, bytes]] = []
    n_meas = len(cfg.measured)
    sub_s = cfg.sub_s
    next_ground_tick = t0_ground_s
    next_sensor = 0.0
    sensor_tick = 0
    t = 0.0
    while t < duration_s:
        t = round(t + step_s, 9)
        # The node runs to t in pieces, so that each delivery happens at its own instant.
        for t_arr, fr in sorted(to_node):
            if t_arr <= t:
                _collect(rec, node.advance(t_arr), to_ground, delay_s)
                node.radio_in(fr)
        to_node = [(ta, fr) for ta, fr in to_node if ta > t]
        while next_sensor <= t:
            _collect(rec, node.advance(next_sensor), to_ground, delay_s)
            if sensors:
                node.sensors_in([100.0 * i + sensor_tick for i in range(n_meas)])
            sensor_tick += 1
            next_sensor = round(next_sensor + sub_s, 9)
        _collect(rec, node.advance(t), to_ground, delay_s)
        for t_arr, fr in sorted(to_ground):
            if t_arr <= t:
                ground_rx.push_bytes(round(t_arr * tick_hz), fr)
        to_ground = [(ta, fr) for ta, fr in to_ground if ta > t]
        while next_ground_tick <= t:
            now = round(next_ground_tick * tick_hz)
            frame = ground_tx.tick(now, command(next_ground_tick))
            if frame is not None and not cut(next_ground_tick):
                to_node.append((next_ground_tick + delay_s, frame))
            released = ground_rx.tick(now)
            if released is not None:
                rec.released.append(released)
            next_ground_tick = round(next_ground_tick + sub_s, 9)
    return rec


def _collect(
    rec: LoopRecord, out: NodeOutput, to_ground: list[tuple[float, bytes]], delay_s: float
) -> None:
    to_ground += [(t + delay_s, fr) for t, fr in out.radio]
    rec.actuators += out.actuators
    if out.status is not None and out.actuators:
        rec.statuses.append((out.actuators[-1][0], out.status))


def actuator_arrays(rec: LoopRecord) -> tuple[np.ndarray, np.ndarray]:
    """Actuator record as arrays: times (n,) and values (n, n_c).

    Parameters
    ----------
    rec : LoopRecord
        Record of :func:`run_loop`.

    Returns
    -------
    t : ndarray, shape (n,)
        Tick instants, in s.
    values : ndarray, shape (n, n_c)
        Actuator values applied at those ticks (SI units).
    """
    t = np.array([a[0] for a in rec.actuators])
    v = np.array([a[1] for a in rec.actuators])
    return t, v
