"""The transmission scheme switched off: plain periodic sends, zero-order hold at the receivers.

The baseline the thesis argues against (§3.2.8): every node tick ``T_sub = T_s/r_p`` each end
sends *one* frame carrying the current value of the next signal (round robin), so the radio load
equals the scheme's (one frame per tick) and each signal is refreshed every ``n_s·T_sub``. A
receiver applies a value as soon as it is decoded and holds it (ZOH) until the next one: the
delay of each signal varies between the network delay and the network delay plus the refresh
period. Frames are encoded and decoded by the C codec (``wnc_codec``); their ``cycle`` field
counts rounds, ``slot`` names the signal.

Both nodes have the interface of :class:`ground.node.interface.PlantSideNode`; the ground node
runs the same controller runtime as :class:`~ground.node.ground_node.GroundNode`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from emulator.cosim.delays import summary_stats
from ground.node.ground_node import GroundLog, link_configs
from ground.node.interface import NodeOutput, NodeStatus
from ground.protocol.core import Decoder, Frame, FrameKind, LinkConfig, encode_frame
from ground.protocol.node_config import NodeConfig

__all__ = ["BaselineGround", "BaselinePlantNode"]

Array = NDArray[np.float64]


class _Periodic:
    """Round-robin sender and ZOH receiver of one node (shared by both ends)."""

    def __init__(self, tx_cfg: LinkConfig, rx_cfg: LinkConfig, t0_s: float, sub_s: float) -> None:
        self.tx_cfg, self.rx_cfg = tx_cfg, rx_cfg
        self._t0, self._sub = t0_s, sub_s
        self._k = 1
        self.t = t0_s
        self._dec = Decoder()
        self.rx_values = np.zeros(rx_cfg.n_signals)
        self.rx_have = np.zeros(rx_cfg.n_signals, dtype=bool)
        #: (round, slot) -> sample instant of the frames this end sent
        self.sent_at: dict[tuple[int, int], float] = {}
        #: (arrival, round, slot) of the frames this end received
        self.arrivals: list[tuple[float, int, int]] = []
        self.rx_sample_t = np.full(rx_cfg.n_signals, np.nan)  # sample instant of held values

    def due(self, t_s: float) -> list[float]:
        out = []
        while self._t0 + self._k * self._sub <= t_s + 1e-12:
            out.append(self._t0 + self._k * self._sub)
            self._k += 1
        return out

    def frame(self, t: float, tick_index: int, values: Array) -> bytes:
        n = self.tx_cfg.n_signals
        rnd, slot = divmod(tick_index, n)
        self.sent_at[(rnd, slot)] = t
        return encode_frame(
            Frame(
                kind=FrameKind.SLOT,
                cycle=rnd % (1 << 32),
                link_id=self.tx_cfg.link_id,
                n_slots=n,
                slot=slot,
                value=float(values[slot]),
                seq=tick_index % 256,
                sysid=self.tx_cfg.sysid,
                compid=self.tx_cfg.compid,
            )
        )

    def receive(self, data: bytes, sample_time: Callable[[int, int], float] | None) -> None:
        for fr in self._dec.push(data):
            if fr.link_id != self.rx_cfg.link_id or fr.kind != FrameKind.SLOT:
                continue
            if fr.slot >= self.rx_cfg.n_signals:
                continue
            self.rx_values[fr.slot] = fr.value
            self.rx_have[fr.slot] = True
            self.arrivals.append((self.t, fr.cycle, fr.slot))
            if sample_time is not None:
                self.rx_sample_t[fr.slot] = sample_time(fr.cycle, fr.slot)


class BaselinePlantNode:
    """Plant side without the scheme (see module docstring).

    Parameters
    ----------
    cfg : NodeConfig
        Node description (timing, link ids, command ranges and safe values).
    t0_s : float
        Power-up instant.
    """

    def __init__(self, cfg: NodeConfig, t0_s: float = 0.0) -> None:
        up, down = link_configs(cfg)
        self.cfg = cfg
        self._p = _Periodic(up, down, t0_s, cfg.sub_s)
        self._meas = np.zeros(len(cfg.measured))
        self._lo = np.array([c.min for c in cfg.commands])
        self._hi = np.array([c.max for c in cfg.commands])
        self._safe = np.array([c.safe for c in cfg.commands])
        self._n_tick = 0
        self.peer: Any = None  # the ground end, for the sample instants of commands
        #: (tick, age of each held command value) for the delay report
        self.ages: list[Array] = []

    @property
    def time_s(self) -> float:
        """Current instant."""
        return self._p.t

    def radio_in(self, frame: bytes) -> None:
        """Command frames: decoded, applied at once (ZOH).

        Parameters
        ----------
        frame : bytes
            Received bytes of the command link (any chunking).
        """
        peer = self.peer
        st = None if peer is None else (lambda r, s: peer._p.sent_at.get((r, s), np.nan))
        self._p.receive(frame, st)

    def sensors_in(self, values: list[float] | tuple[float, ...]) -> None:
        """Latest sensor values.

        Parameters
        ----------
        values : sequence of float
            One value per measured signal, in SI units; sent round robin, one per tick.
        """
        self._meas[:] = values

    def advance(self, t_s: float) -> NodeOutput:
        """Run the ticks due up to ``t_s``: send one measured value, apply the held commands.

        Parameters
        ----------
        t_s : float
            Timeline instant to advance to, in s.

        Returns
        -------
        NodeOutput
            Frames sent, actuator values applied (clipped to the command ranges, or the safe
            values while a command has never arrived) and the node status.
        """
        out = NodeOutput()
        for t in self._p.due(t_s):
            self._p.t = t
            out.radio.append((t, self._p.frame(t, self._n_tick, self._meas)))
            self._n_tick += 1
            ok = bool(self._p.rx_have.all())
            u = np.clip(self._p.rx_values, self._lo, self._hi) if ok else self._safe
            out.actuators.append((t, tuple(float(v) for v in u)))
            if ok:
                self.ages.append(t - self._p.rx_sample_t)
        self._p.t = max(self._p.t, t_s)
        out.status = NodeStatus(
            safe=not bool(self._p.rx_have.all()),
            have_complete=bool(self._p.rx_have.all()),
            incomplete=0,
        )
        return out


class BaselineGround:
    """Ground side without the scheme: ZOH of the latest ψ values, controller, one frame a tick.

    Parameters
    ----------
    cfg : NodeConfig
        Node description shared with the firmware (timing, link ids, signal order).
    controller : object
        Anything with ``step(psi_dev, omega) -> du`` ticking at ``cfg.sub_s``.
    psi_bar, u_bar : array_like
        Operating point of the measured signals and of the commands (the controller works in
        deviations); ``psi_bar`` is also what the controller sees until every ψ has arrived.
    omega_fn : callable
        External command ``ω(t)`` (deviation), ``t`` in timeline seconds.
    t0_s : float
        Power-up instant on the timeline, in s.

    Notes
    -----
    The same parameters as :class:`~ground.node.ground_node.GroundNode` without ``mode`` and
    ``record``: there is no reconstruction, and the per-tick log (:attr:`log`) is always kept.
    """

    def __init__(
        self,
        cfg: NodeConfig,
        controller: Any,
        psi_bar: ArrayLike,
        u_bar: ArrayLike,
        omega_fn: Callable[[float], ArrayLike],
        t0_s: float = 0.0,
    ) -> None:
        up, down = link_configs(cfg)
        self.cfg = cfg
        self.up_cfg, self.down_cfg = up, down
        self._p = _Periodic(down, up, t0_s, cfg.sub_s)
        self._ctrl = controller
        self._psi_bar = np.asarray(psi_bar, dtype=float).copy()
        self._u_bar = np.asarray(u_bar, dtype=float).copy()
        self._omega_fn = omega_fn
        self._n_tick = 0
        self.peer: BaselinePlantNode | None = None
        self.log = GroundLog()
        self.ages: list[Array] = []

    @property
    def time_s(self) -> float:
        """Current instant."""
        return self._p.t

    def radio_in(self, frame: bytes) -> None:
        """Measured-value frames: decoded, held (ZOH).

        Parameters
        ----------
        frame : bytes
            Received bytes of the measured-value link (any chunking).
        """
        peer = self.peer
        st = None if peer is None else (lambda r, s: peer._p.sent_at.get((r, s), np.nan))
        self._p.receive(frame, st)

    def advance(self, t_s: float) -> NodeOutput:
        """Run the ticks due: controller on the held ψ, one command frame per tick.

        Parameters
        ----------
        t_s : float
            Timeline instant to advance to, in s; every tick at or before it runs.

        Returns
        -------
        NodeOutput
            The command frames sent, as ``(t_s, bytes)`` in ``radio``.
        """
        out = NodeOutput()
        for t in self._p.due(t_s):
            self._p.t = t
            have = bool(self._p.rx_have.all())
            psi = self._p.rx_values if have else self._psi_bar
            omega = np.asarray(self._omega_fn(t), dtype=float)
            u = self._u_bar + self._ctrl.step(psi - self._psi_bar, omega)
            if have:
                self.ages.append(t - self._p.rx_sample_t)
            log = self.log
            log.t_tick.append(t)
            log.psi_r.append(np.array(psi, dtype=float))
            log.stale.append(not have)
            log.u.append(u.copy())
            log.omega.append(omega)
            out.radio.append((t, self._p.frame(t, self._n_tick, u)))
            self._n_tick += 1
        self._p.t = max(self._p.t, t_s)
        return out

    def counters(self) -> dict[str, int]:
        """Frames received and decoder rejections of the measured-value link."""
        return {"frames_received": len(self._p.arrivals), **self._p._dec.counters}

    def delay_report(self, res: Any, plant_node: BaselinePlantNode) -> dict[str, Any]:
        """Network delay of each frame and age of the held values at each use, per link.

        The *age* is the effective delay of a ZOH receiver: the time since the held value was
        sampled, at each tick that uses it; it varies over ``[d_net, d_net + n_s·T_sub]``.

        Parameters
        ----------
        res : CosimResult
            Result of the run (its ``t_release_s`` and ``node_ticks``); only frames and ticks
            at or after the release instant are counted.
        plant_node : BaselinePlantNode
            The plant end of the same run (its send instants and ages).

        Returns
        -------
        dict
            ``{"uplink": ..., "downlink": ...}``, each with ``network_delay``, ``age_at_use``
            (:func:`~emulator.cosim.delays.summary_stats`, in s), ``age_at_use_per_signal``,
            ``constant_within_one_tick`` and the raw ``samples`` (ndarray, s).
        """
        t_rel = res.t_release_s

        def link(
            arrivals: list[tuple[float, int, int]],
            sent_at: dict,
            ages: list[Array],
            n: int,
            tick_times: list[float],
        ) -> dict[str, Any]:
            net = [a - sent_at[(r, s)] for a, r, s in arrivals if a >= t_rel and (r, s) in sent_at]
            age = np.array([a for a, t in zip(ages, tick_times, strict=False) if t >= t_rel])
            per_signal = {str(i): summary_stats(age[:, i]) for i in range(n)} if age.size else {}
            flat = age.ravel() if age.size else np.array([])
            return {
                "network_delay": summary_stats(net),
                "age_at_use": summary_stats(flat),
                "age_at_use_per_signal": per_signal,
                "constant_within_one_tick": bool(flat.size and np.ptp(flat) < self.cfg.sub_s),
                "samples": {"network_delay_s": np.asarray(net), "end_to_end_s": flat},
            }

        ground_ticks = self.log.t_tick[len(self.log.t_tick) - len(self.ages) :]
        plant_ticks = [t for t, *_ in res.node_ticks][len(res.node_ticks) - len(plant_node.ages) :]
        return {
            "uplink": link(
                self._p.arrivals,
                plant_node._p.sent_at,
                self.ages,
                self.up_cfg.n_signals,
                ground_ticks,
            ),
            "downlink": link(
                plant_node._p.arrivals,
                self._p.sent_at,
                plant_node.ages,
                self.down_cfg.n_signals,
                plant_ticks,
            ),
        }
