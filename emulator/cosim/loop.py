"""Assemble and run one co-simulated loop: plant, plant-side node, radios, ground node.

:func:`run_loop` wires a designed loop (:class:`GroundLoop`: the ground node's controller and
operating point) to the emulated firmware (:class:`emulator.node.emulated.EmulatedNode`) or,
with the scheme off, to the baseline nodes of :mod:`emulator.cosim.baseline`, runs the timeline
and measures the delays. Every scenario, the PMSM's included, runs through it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from emulator.cosim.delays import cycle_sample_times, fitted_delay_s, link_report
from emulator.cosim.engine import GROUND_NODE, PLANT_NODE, Cosim, CosimResult
from ground.node.ground_node import GroundNode
from ground.protocol.node_config import NodeConfig
from plants.base import Plant

__all__ = [
    "GroundLoop",
    "LoopRun",
    "factory_verifies_signatures",
    "radio_networks",
    "run_counters",
    "run_loop",
    "scheme_delays",
]

Array = NDArray[np.float64]


class GroundLoop(Protocol):
    """What :func:`run_loop` needs of a designed loop: the ground node's controller and the
    operating point it works around (e.g. :class:`scenarios.controllers.LoopDesign`; the PMSM's
    loop of ch. 2 works on absolute values, ``ψ̄ = 0``, ``ū = 0``)."""

    @property
    def psi_bar(self) -> Array:
        """Measured signals at the operating point."""
        ...

    @property
    def u_bar(self) -> Array:
        """Commands at the operating point."""
        ...

    def controller(self, dt_s: float, delayless: bool = False) -> Any:
        """A fresh controller ``step(psi_dev, omega) -> du``.

        Parameters
        ----------
        dt_s : float
            Its tick, in s (the node tick ``T_s/r_p``).
        delayless : bool
            The delayless variant (§3.2.11 comparison), where the loop has one.
        """
        ...


@dataclass
class LoopRun:
    """A finished run: trajectories, ground-side log, delays and run statistics.

    Parameters
    ----------
    result : CosimResult
        The engine's result (plant grid, frames, node ticks).
    t_ground : ndarray, shape (n,)
        Ground ticks from the release on, in s since the release.
    psi_r : ndarray, shape (n, n_psi)
        ψ as the ground node used it at those ticks (reconstructed, or held by the baseline).
    u_cmd : ndarray, shape (n, n_u)
        Absolute commands the ground node computed at those ticks.
    omega : ndarray, shape (n, n_omega)
        External command (deviation) at those ticks.
    y : ndarray, shape (len(result.t), n_y)
        Plant performance outputs on the plant grid.
    delays : dict
        Measured delays of both links (scheme: release and fitted delays; baseline: network
        delay and age of the held values).
    counters : dict
        Receiver and decoder counters of both nodes and the number of frames sent per link.
    scheme : bool
        ``True`` for the transmission scheme, ``False`` for the periodic ZOH baseline.
    rtf : float
        Real-time factor: ``duration_s`` (after the release) over the wall-clock time of the
        whole timeline loop, warm-up included (``inf`` if that time is 0).
    """

    result: CosimResult
    t_ground: Array
    psi_r: Array
    u_cmd: Array
    omega: Array
    y: Array
    delays: dict[str, Any]
    counters: dict[str, Any]
    scheme: bool
    rtf: float


def radio_networks(seed: int, distance_m: float, radio_params: Any | None) -> tuple[Any, Any]:
    """The two networks of a loop: uplink (seed ``2·seed``) and downlink (``2·seed + 1``).

    Parameters
    ----------
    seed : int
        Scenario seed.
    distance_m : float
        Plant–ground distance.
    radio_params : RadioParams or None
        Radio parameters (None: the TrueTime set of ``emulator/radio/data``).

    Returns
    -------
    (RadioNetwork, RadioNetwork)
        Uplink and downlink, each with the plant node at 0 m and the ground node at
        ``distance_m``.
    """
    from emulator.radio import RadioNetwork, load_radio_params

    params = radio_params if radio_params is not None else load_radio_params()
    nets = []
    for k in range(2):
        net = RadioNetwork(params, rng_seed=seed * 2 + k)
        net.add_node(PLANT_NODE, 0.0)
        net.add_node(GROUND_NODE, float(distance_m))
        nets.append(net)
    return nets[0], nets[1]


def factory_verifies_signatures(node_factory: Callable[..., Any] | None) -> bool:
    """Whether the plant-side nodes of ``node_factory`` verify signed commands.

    The default node (``None``: the emulated firmware) does; a factory says so with a true
    ``verifies_signatures`` attribute and then accepts ``key=`` (e.g.
    :func:`scenarios.estimation.noisy_factory` around the emulated firmware). Any other factory
    (a board's ``-hil`` image, the binding's ZOH node) gets unsigned commands.

    Parameters
    ----------
    node_factory : callable or None
        The ``node_factory`` argument of :func:`run_loop`.

    Returns
    -------
    bool
    """
    return node_factory is None or bool(getattr(node_factory, "verifies_signatures", False))


def run_loop(
    loop: GroundLoop,
    cfg: NodeConfig,
    plant: Plant,
    x0: ArrayLike,
    omega_fn: Callable[[float], ArrayLike],
    duration_s: float,
    dt_s: float,
    *,
    xi_fn: Callable[[float], ArrayLike] | None = None,
    xi_half_steps: ArrayLike | None = None,
    warmup_s: float = 1.0,
    seed: int = 1,
    distance_m: float = 20.0,
    radio_params: Any | None = None,
    scheme: bool = True,
    delayless: bool = False,
    zoh: bool = False,
    node_factory: Callable[..., Any] | None = None,
    progress: Callable[[float], None] | None = None,
    estimator: Any | None = None,
    key: bytes | None = None,
    attack: Any | None = None,
    supervisor: Any | None = None,
) -> LoopRun:
    """Run one closed loop end to end.

    Parameters
    ----------
    loop : GroundLoop
        Controller and operating point.
    cfg : NodeConfig
        Node description (link timing, signal order, command ranges).
    plant : Plant
        Plant integrated in the loop (nonlinear, or :class:`~emulator.cosim.affine.AffinePlant`).
    x0 : array_like
        Initial (and warm-up) state.
    omega_fn : callable
        External command deviation ``ω(t)``; should be 0 for ``t < 0``.
    duration_s, dt_s : float
        Horizon after release and plant step.
    xi_fn : callable, optional
        Disturbance (absolute) ``ξ(t)``.
    xi_half_steps : array_like, optional
        Or the disturbance precomputed at every half step (see :class:`Cosim`).
    warmup_s : float
        Locking time with the plant held at ``x0``.
    seed : int
        Seed of the two radio networks (uplink ``2·seed``, downlink ``2·seed + 1``).
    distance_m : float
        Plant–ground distance.
    radio_params : RadioParams, optional
        Radio parameters (default: the TrueTime set of ``emulator/radio/data``).
    scheme : bool
        Synchronized transmission + delayed interpolation (the firmware) or the baseline (plain
        periodic sends, ZOH).
    delayless : bool
        Use the delayless controller ``G(s, 1, 1)`` (§3.2.11 comparison).
    zoh : bool
        With the scheme: reconstruct by ZOH at both ends instead of delayed interpolation
        (:class:`~emulator.cosim.zoh_node.ZohPlantNode`); the loop must be designed for the ZOH
        delays (one cycle per direction).
    node_factory : callable, optional
        ``node_factory(cfg, t0_s)`` returns the plant-side node (any
        :class:`~ground.node.interface.PlantSideNode`, e.g. a
        :class:`hil.board_node.BoardNode` for a board in the loop); default: the emulated
        firmware (:class:`~emulator.node.emulated.EmulatedNode`).
    progress : callable, optional
        Progress callback (simulated time).
    estimator : EstimatorStage, optional
        State estimator of the ground node (:func:`ground.node.estimation.estimator_stage`);
        None: none (the scheme's ground node as it is). Needs the scheme.
    key : bytes, optional
        32-byte link key: the ground node signs its commands (MAVLink 2) and the emulated
        firmware accepts only signed ones (authenticated commands, issue 12). ``None``: unsigned,
        as with the Uno. The signing timestamps start at a fixed value (the run is reproducible
        byte for byte). With a ``node_factory``, used only if the factory verifies signatures
        (:func:`factory_verifies_signatures`: it is then called as ``node_factory(cfg, t0_s,
        key=key)``); otherwise the commands go unsigned (a board's ``-hil`` image verifies
        nothing).
    attack : AttackSpec, optional
        An attacker on the command channel (:mod:`emulator.radio.attacker`: ``inject`` forges
        commands of each command's ``max``, ``replay``, ``jam``, ``jam-reactive``); its report is
        ``counters["attack"]``. With the scheme on only. If the radio parameters charge 802.15.4
        link-layer security (``mac_security_bytes > 0``), the plant's radio discards the
        attacker's frames (it lacks the network key).
    supervisor : object, optional
        Passed to the ground node (:class:`~ground.node.ground_node.GroundNode`, scheme only):
        the switching supervisor of ch. 6, told of cycle starts and link completeness.

    Returns
    -------
    LoopRun

    Raises
    ------
    ValueError
        For an estimator without the scheme.
    """
    if estimator is not None and not scheme:
        raise ValueError("the state estimator needs the transmission scheme (not --no-scheme)")
    up, down = radio_networks(seed, distance_m, radio_params)
    channel: Any = None
    if attack is not None:
        if not scheme:
            raise ValueError("an attack needs the transmission scheme (not --no-scheme)")
        from emulator.cosim.attack import command_forger
        from emulator.radio.attacker import AttackedChannel

        forge = command_forger(cfg) if attack.kind == "inject" else None
        channel = down = AttackedChannel(
            down, attack, GROUND_NODE, PLANT_NODE, t_offset_s=float(warmup_s), forge=forge,
            link_security=down.params.mac_security_bytes > 0,
        )  # fmt: skip
    ctrl = loop.controller(cfg.sub_s, delayless=delayless)
    psi_bar, u_bar = loop.psi_bar, loop.u_bar
    t0 = 0.0
    t_rel = float(warmup_s)

    def omega_timeline(t: float) -> ArrayLike:
        return omega_fn(t - t_rel)

    safe = np.array([c.safe for c in cfg.commands])
    pnode: Any  # a PlantSideNode (emulated, board, ZOH or baseline)
    gnode: Any  # the ground node (C core) or the baseline's ground end
    if scheme and zoh:
        from emulator.cosim.zoh_node import ZohPlantNode
        from ground.protocol.core import Mode

        pnode = ZohPlantNode(cfg, t0_s=t0)
        key = None  # the binding's ZOH node verifies no signature
        gnode = GroundNode(
            cfg, ctrl, psi_bar, u_bar, omega_timeline, t0_s=t0, mode=Mode.ZOH, estimator=estimator
        )
    elif scheme:
        from emulator.node.emulated import EmulatedNode

        if node_factory is not None:
            key = key if factory_verifies_signatures(node_factory) else None
            pnode = node_factory(cfg, t0, key=key) if key is not None else node_factory(cfg, t0)
        else:
            pnode = EmulatedNode(cfg, t0, key=key)
        gnode = GroundNode(
            cfg,
            ctrl,
            psi_bar,
            u_bar,
            omega_timeline,
            t0_s=t0,
            key=key,
            sign_timestamp=1,
            estimator=estimator,
            supervisor=supervisor,
        )
    else:
        from emulator.cosim.baseline import BaselineGround, BaselinePlantNode

        pnode = BaselinePlantNode(cfg, t0_s=t0)
        gnode = BaselineGround(cfg, ctrl, psi_bar, u_bar, omega_timeline, t0_s=t0)
        pnode.peer, gnode.peer = gnode, pnode
    sim = Cosim(plant, x0, pnode, gnode, up, down, dt_s, cfg.sub_s, safe, xi_fn, xi_half_steps)
    res = sim.run(duration_s, warmup_s, progress)
    log = gnode.log
    tg = np.asarray(log.t_tick) - t_rel
    keep = tg >= 0.0
    psi_r = np.asarray(log.psi_r)[keep]
    u_cmd = np.asarray(log.u)[keep]
    omega = np.asarray(log.omega)[keep]
    tg = tg[keep]
    delays = (
        scheme_delays(
            cfg,
            res,
            gnode,
            log,
            tg,
            psi_r,
            u_cmd,
            np.asarray(plant.measured(res.x)),
            0 if zoh else 2,
        )
        if scheme
        else gnode.delay_report(res, pnode)
    )
    counters = run_counters(res, gnode, pnode)
    counters["signed_commands"] = key is not None and scheme and not zoh
    if channel is not None:
        counters["attack"] = channel.report()
    return LoopRun(
        result=res,
        t_ground=tg,
        psi_r=psi_r,
        u_cmd=u_cmd,
        omega=omega,
        y=np.asarray(plant.outputs(res.x)),
        delays=delays,
        counters=counters,
        scheme=scheme,
        rtf=float(duration_s / res.wall_s) if res.wall_s > 0 else float("inf"),
    )


def run_counters(res: Any, gnode: Any, pnode: Any) -> dict[str, Any]:
    """Protocol counters of a finished run: both nodes' and the frames sent each way.

    Parameters
    ----------
    res : CosimResult
        The engine's result.
    gnode, pnode : object
        Ground and plant-side node (a plant-side node without ``counters()``, e.g. a board,
        reports ``{}``).

    Returns
    -------
    dict
        ``ground``, ``plant_node`` (counter dicts), ``uplink_frames``, ``downlink_frames``.
    """
    return {
        "ground": gnode.counters(),
        "plant_node": pnode.counters() if hasattr(pnode, "counters") else {},
        "uplink_frames": len(res.uplink_sent),
        "downlink_frames": len(res.downlink_sent),
    }


def scheme_delays(
    cfg: NodeConfig,
    res: CosimResult,
    gnode: GroundNode,
    log: Any,
    tg: Array,
    psi_r: Array,
    u_cmd: Array,
    psi_true: Array,
    extra_cycles: int = 2,
) -> dict[str, Any]:
    """Measured delays of both links with the scheme on (:mod:`emulator.cosim.delays`).

    Parameters
    ----------
    cfg : NodeConfig
        Node description.
    res : CosimResult
        The engine's result (frames sent, node ticks, plant grid).
    gnode : GroundNode
        Ground node (its clock converts release ticks to timeline instants).
    log : GroundLog
        The ground node's log (release instants).
    tg : ndarray
        Ground tick instants (s, since the release).
    psi_r, u_cmd : ndarray
        Reconstructed measurements and commands at the ground ticks.
    psi_true : ndarray
        True measured signals on the plant grid (for the fitted delays).
    extra_cycles : int
        Cycles the reconstruction adds (2 for delayed quadratic interpolation).

    Returns
    -------
    dict
        ``{"uplink": report, "downlink": report}``, each with ``fitted_delay_s`` per signal.
    """
    up_cycle = gnode.up_cfg.cycle_ticks / cfg.tick_hz
    down_cycle = gnode.down_cfg.cycle_ticks / cfg.tick_hz
    # Uplink: ground node (ours) knows the scheduled release instants.
    rel_up = [
        (t, c, gnode.ticks_to_time(tr, t), bool(flags & 1)) for t, c, tr, flags in log.releases
    ]
    up = link_report(
        cycle_sample_times(res.uplink_sent),
        rel_up,
        up_cycle,
        cfg.sub_s,
        extra_cycles,
        t_from_s=res.t_release_s,
    )
    # Downlink: the firmware reports counters; a release is a tick where `released` moved, of
    # the cycle the node names (the release count is the cycle only without resynchronization).
    rel_down = []
    prev_rel = prev_inc = 0
    for t, _, rel, inc, cyc in res.node_ticks:
        if rel > prev_rel:
            rel_down.append((t, cyc if cyc >= 0 else rel - 1, None, inc == prev_inc))
        prev_rel, prev_inc = rel, inc
    down = link_report(
        cycle_sample_times(res.downlink_sent, gnode.key),
        rel_down,
        down_cycle,
        cfg.sub_s,
        extra_cycles,
        t_from_s=res.t_release_s,
    )
    # Independent check: fitted delay of each signal against the true one.
    fits_up = {}
    for i, m in enumerate(cfg.measured):
        fits_up[m.name] = fitted_delay_s(
            res.t,
            psi_true[:, i],
            tg,
            psi_r[:, i],
            (0.5 + extra_cycles) * up_cycle,
            (1.5 + extra_cycles) * up_cycle,
        )
    fits_down = {}
    for i, c in enumerate(cfg.commands):
        fits_down[c.name] = fitted_delay_s(
            tg,
            u_cmd[:, i],
            res.t,
            res.u_applied[:, i],
            (0.5 + extra_cycles) * down_cycle,
            (1.5 + extra_cycles) * down_cycle,
        )
    up["fitted_delay_s"] = fits_up
    down["fitted_delay_s"] = fits_down
    return {"uplink": up, "downlink": down}
