"""The ground node: C receiver + reconstruction of ψ, the controller runtime, C transmitter of u.

It has the interface of the plant-side node (:class:`ground.node.interface.PlantSideNode`:
``radio_in`` at the current instant, ``advance(t_s)`` returning what it sent), so the timeline
treats both ends alike. Its periodic task runs every ``T_sub = T_s / r_p`` of its own clock,
first one ``T_sub`` after power-up (as the plant-side board). At each tick ``now``:

1. ``wnc_rx_tick``: release the measured vector of the cycle whose instant ``R_c`` has come; a
   complete vector is pushed into the reconstructor at its *scheduled* instant ``R_c``
   (``t_release``), an incomplete one is not pushed (the reconstruction goes stale and holds,
   the policy of the plant-side application ``firmware/app/wnc_app.c``);
2. ``ψ_r = wnc_recon_eval(mode, now)`` (delayed quadratic interpolation by default); before three
   complete vectors arrived, ``ψ_r = ψ̄`` (the controller sees the operating point);
3. ``u = ū + Δu`` with ``Δu = controller.step(ψ_r − ψ̄, ω(t))`` (the controller runtime of
   :mod:`ground.controller.runtime`, ticking at ``T_sub``);
4. ``wnc_tx_tick(now, u)``: the transmitter samples ``u`` at its cycle start and emits the due
   frame of the command link.

All protocol work is the C core through :mod:`ground.protocol.core`, its one Python API;
nothing is re-implemented. The per-tick calls use its in-place methods
(:meth:`~ground.protocol.core.Receiver.tick_in_place`,
:meth:`~ground.protocol.core.Reconstructor.push_released`,
:meth:`~ground.protocol.core.Reconstructor.eval_in_place`), which build no Python object per
call (a released vector, a numpy copy of the reconstruction would cost as much as the C work at
200 ticks/s).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ground.node.interface import NodeOutput
from ground.protocol.core import (
    RX_FLAG_COMPLETE,
    LinkConfig,
    Mode,
    Receiver,
    Reconstructor,
    Transmitter,
)
from ground.protocol.node_config import NodeConfig

if TYPE_CHECKING:
    from ground.node.estimation import EstimatorStage

__all__ = ["Controller", "GroundLog", "GroundNode", "link_configs"]

Array = NDArray[np.float64]

_TICK_MOD = 1 << 32
#: 2015-01-01T00:00:00Z in Unix seconds: the epoch of MAVLink 2 signing timestamps.
_MAVLINK_EPOCH_S = 1420070400


def _mavlink_now() -> int:
    """The wall clock as a MAVLink 2 signing timestamp (10 µs units since 2015-01-01)."""
    import time

    return max(int((time.time() - _MAVLINK_EPOCH_S) * 1e5), 1)


class Controller(Protocol):
    """What the ground node runs every tick (e.g.
    :class:`~ground.controller.runtime.RuntimeController`)."""

    def step(self, psi_dev: Array, omega: Array) -> Array:
        """One tick: command deviation ``Δu`` from ``ψ − ψ̄`` and the external command ``ω``.

        Parameters
        ----------
        psi_dev : ndarray
            Reconstructed measured signals minus the operating point.
        omega : ndarray
            External command (deviation).
        """
        ...


def link_configs(cfg: NodeConfig) -> tuple[LinkConfig, LinkConfig]:
    """``(uplink, downlink)`` configurations of the node description (same on both ends).

    Parameters
    ----------
    cfg : NodeConfig
        ``firmware/config/<plant>.toml``.

    Returns
    -------
    tuple of LinkConfig
        Measured-signal link (plant → ground) and command link (ground → plant).
    """
    common = {
        "slot_ticks": cfg.slot_ticks,
        "repeats": cfg.repeats,
        "sysid": cfg.sysid,
        "compid": cfg.compid,
    }
    up = LinkConfig(n_signals=len(cfg.measured), link_id=cfg.uplink_id,
                    groups=cfg.uplink_link_groups, **common)  # fmt: skip
    down = LinkConfig(n_signals=len(cfg.commands), link_id=cfg.downlink_id,
                      groups=cfg.downlink_link_groups, **common)  # fmt: skip
    return up, down


@dataclass
class GroundLog:
    """What the ground node did, one entry per tick or per release (times on the timeline, s).

    Parameters
    ----------
    t_tick : list of float
        Instant of each tick, in s.
    psi_r : list of ndarray
        Reconstructed ψ at each tick (absolute; ``ψ̄`` before three complete vectors arrived).
    stale : list of bool
        The reconstruction was stale (``wnc_recon_eval`` returned 1) or had not started.
    u : list of ndarray
        Absolute commands ``ū + Δu`` computed at each tick.
    omega : list of ndarray
        External command ``ω(t)`` (deviation) at each tick.
    releases : list of (float, int, int, int)
        Per released vector: tick instant (s), cycle, scheduled release instant ``R_c``
        (receiver ticks) and the ``WNC_RX_FLAG_*`` flags.
    """

    t_tick: list[float] = field(default_factory=list)
    psi_r: list[Array] = field(default_factory=list)
    stale: list[bool] = field(default_factory=list)
    u: list[Array] = field(default_factory=list)
    omega: list[Array] = field(default_factory=list)
    #: (tick instant [s], cycle, scheduled release [receiver ticks], flags) per released vector
    releases: list[tuple[float, int, int, int]] = field(default_factory=list)


class GroundNode:
    """Ground station of one loop (see module docstring).

    Parameters
    ----------
    cfg : NodeConfig
        Node description shared with the firmware (timing, link ids, signal order).
    controller : object
        Anything with ``step(psi_dev, omega) -> du`` (e.g.
        :class:`~ground.controller.runtime.RuntimeController`) ticking at ``cfg.sub_s``.
    psi_bar, u_bar : array_like
        Operating point of the measured signals and of the commands (the controller works in
        deviations, eq. 5.6 / 3.11).
    omega_fn : callable
        External command ``ω(t)`` (deviation), ``t`` in timeline seconds.
    t0_s : float
        Power-up instant on the timeline.
    mode : Mode
        Reconstruction of ψ (DQI per the thesis; ZOH for the comparison of §3.2.11).
    record : bool
        Keep the per-tick log (:attr:`log`).
    estimator : EstimatorStage, optional
        State estimator between release and reconstruction
        (:func:`ground.node.estimation.estimator_stage`); None (default): released vectors go
        to the reconstruction as they are.
    key : bytes, optional
        32-byte link key: the command frames are MAVLink 2 signed with it (the firmware of the
        Mega, the PIC32 and the emulated node verifies them). ``None``: unsigned commands.
    sign_timestamp : int, optional
        First signing timestamp (10 µs units since 2015-01-01); default the wall clock, as
        MAVLink 2 asks (a fixed value makes a co-simulation's frames reproducible).
    supervisor : object, optional
        Told before every controller step ``supervisor.observe(t_s, cycle_start,
        link_complete)``: whether a cycle of the command link starts at this tick and whether
        the last released measured vector was complete with a fresh reconstruction (e.g.
        :class:`~ground.controller.switching.supervisor.SwitchingSupervisor`, which is then also
        the ``controller``). ``None``: nothing is told (the behaviour without switching).
    """

    def __init__(
        self,
        cfg: NodeConfig,
        controller: Controller,
        psi_bar: ArrayLike,
        u_bar: ArrayLike,
        omega_fn: Callable[[float], ArrayLike],
        t0_s: float = 0.0,
        mode: Mode = Mode.DQI,
        record: bool = True,
        estimator: EstimatorStage | None = None,
        key: bytes | None = None,
        sign_timestamp: int | None = None,
        supervisor: Any | None = None,
    ) -> None:
        self.cfg = cfg
        self.up_cfg, self.down_cfg = link_configs(cfg)
        self._t0 = float(t0_s)
        self._t = float(t0_s)
        self._sub_s = cfg.sub_s
        self._tick_hz = cfg.tick_hz
        self._k = 1  # index of the next tick
        n_psi = len(cfg.measured)
        guard = round(cfg.guard_s * cfg.tick_hz)
        self._rx = Receiver(self.up_cfg, guard)
        self._recon = Reconstructor(n_psi, self.up_cfg.cycle_ticks)
        self._tx = Transmitter(self.down_cfg, 0, 0)
        #: the link key its commands are signed with (``None``: unsigned)
        self.key = None if key is None else bytes(key)
        if key is not None:
            ts = _mavlink_now() if sign_timestamp is None else int(sign_timestamp)
            self._tx.set_signing(key, link_id=cfg.downlink_id, timestamp=ts)
        self._mode = mode
        self._need = {Mode.ZOH: 1, Mode.FOH: 2, Mode.LIN_DELAYED: 2, Mode.DQI: 3}[mode]
        self._pushed = 0
        self._ctrl = controller
        self._psi_bar = np.asarray(psi_bar, dtype=float).copy()
        self._u_bar = np.asarray(u_bar, dtype=float).copy()
        self._omega_fn = omega_fn
        self._record = record
        self.estimator = estimator
        if estimator is not None:
            estimator.inputs.set_key(self.key)  # it rebuilds the commands the plant verified
        self.log = GroundLog()
        self._supervisor = supervisor
        self._last_complete = False

    @property
    def time_s(self) -> float:
        """Current instant of the node on the timeline."""
        return self._t

    def ticks(self, t_s: float) -> int:
        """The node's clock at timeline instant ``t_s`` [ticks of ``cfg.tick_hz``, mod 2^32].

        Parameters
        ----------
        t_s : float
            Timeline instant, in s.

        Returns
        -------
        int
            Ticks since power-up, rounded, modulo 2^32.
        """
        return round((t_s - self._t0) * self.cfg.tick_hz) % _TICK_MOD

    def ticks_to_time(self, ticks: int, near_s: float) -> float:
        """Timeline instant of the clock reading ``ticks`` nearest to ``near_s`` (unwrapped).

        Parameters
        ----------
        ticks : int
            A reading of the node's 32-bit clock (e.g. a release instant ``R_c``).
        near_s : float
            Timeline instant, in s, within half a wrap period (2^31 ticks) of the answer.

        Returns
        -------
        float
            Timeline instant, in s.
        """
        base = round((near_s - self._t0) * self.cfg.tick_hz)
        d = (ticks - base) % _TICK_MOD
        if d >= _TICK_MOD // 2:
            d -= _TICK_MOD
        return self._t0 + (base + d) / self.cfg.tick_hz

    def radio_in(self, frame: bytes) -> None:
        """Bytes delivered by the radio at the current instant (stamped with the node's clock).

        Parameters
        ----------
        frame : bytes
            Received bytes of the measured-signal link (any chunking; ``wnc_rx`` decodes them).

        Raises
        ------
        WncError
            If the C receiver rejects the call (not for bad frames, which it counts).
        """
        self._rx.push_bytes(self.ticks(self._t), frame)

    def advance(self, t_s: float) -> NodeOutput:
        """Run the ticks due up to ``t_s``; return the command frames sent meanwhile.

        Parameters
        ----------
        t_s : float
            Timeline instant, non-decreasing.

        Returns
        -------
        NodeOutput
            ``radio``: ``(t, frame)`` of the command link; ``actuators`` is empty.
        """
        out = NodeOutput()
        t0, sub_s = self._t0, self._sub_s
        while True:
            t = t0 + self._k * sub_s
            if t > t_s + 1e-12:
                break
            self._t = t
            frame = self._tick(t)
            if frame is not None:
                out.radio.append((t, frame))
            self._k += 1
        if t_s > self._t:
            self._t = t_s
        return out

    def _tick(self, t: float) -> bytes | None:
        now = round((t - self._t0) * self._tick_hz) % _TICK_MOD  # = self.ticks(t)
        est = self.estimator
        if est is not None:
            est.before_release(self._rx, now)
        released = self._rx.tick_in_place(now)
        if released is not None:
            cycle, t_release, flags = released
            self.log.releases.append((t, cycle, t_release, flags))
            self._last_complete = bool(flags & RX_FLAG_COMPLETE)
            if est is not None:
                if est.released(now, cycle, t_release, flags):
                    self._recon.push(t_release, est.values)
                    self._pushed += 1
            elif flags & RX_FLAG_COMPLETE:
                self._recon.push_released(self._rx)
                self._pushed += 1
        stale = True
        if self._pushed >= self._need:
            stale = self._recon.eval_in_place(self._mode, now)
            psi_r = self._recon.values.astype(float)
        else:
            psi_r = self._psi_bar
        omega = np.asarray(self._omega_fn(t), dtype=float)
        if self._supervisor is not None:
            unwrapped = round((t - self._t0) * self._tick_hz)
            cycle_start = unwrapped % self.down_cfg.cycle_ticks == 0  # tx cycles start at 0
            self._supervisor.observe(t, cycle_start, self._last_complete and not stale)
        u = self._u_bar + self._ctrl.step(psi_r - self._psi_bar, omega)
        if self._record:
            log = self.log
            log.t_tick.append(t)
            log.psi_r.append(psi_r)
            log.stale.append(stale)
            log.u.append(u)
            log.omega.append(omega)
        frame = self._tx.tick(now, u)
        if est is not None:
            est.sent(now, frame)
        return frame

    @property
    def sign_timestamp(self) -> int | None:
        """The signing timestamp of the next command frame (``None``: unsigned commands)."""
        return self._tx.signing_timestamp

    def counters(self) -> dict[str, int]:
        """Receiver counters of the measured-signal link (``wnc_rx``) and decoder rejections."""
        dec = {f"dec_{k}": v for k, v in self._rx.decoder_counters.items()}
        return {**self._rx.counters, **dec}
