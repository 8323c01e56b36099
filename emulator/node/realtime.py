"""The plant side in real time, for a station without hardware (``wnc node emulate``).

The plant model and the plant-side firmware (the host build of the board main loop,
:class:`~emulator.node.emulated.EmulatedNode`, two UARTs as on the Mega / PIC32: the radio on a
serial port, the sensors read directly) run on the host's monotonic clock. Every
``T_s / r_p``: the sensor values ``ψ(x(t_k))`` go to the board, its tick runs (sample, uplink
frame, actuators), the frame is written to the radio port; then the plant is integrated (RK4,
step ``dt_s``, actuators held, as the co-simulation does, :mod:`emulator.cosim.engine`) to the
next tick, before that tick is due. Radio bytes are given to the board as soon as they arrive,
stamped with the board's clock at that instant.

The plant stands on its test stand (held at ``x0``) until the board leaves its safe state,
i.e. until the first complete command cycle arrived: the co-simulation's warm-up, which keeps
the plant at ``x0`` while both links lock. From then on it flies; a later loss of the command
link makes the board apply its safe values, and the plant follows them.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from emulator.node.emulated import EmulatedNode
from ground.protocol.node_config import NodeConfig
from ground.protocol.pacing import Pacer, steps_per_tick
from ground.station.port import read_available
from ground.station.realtime import no_gc

__all__ = ["PlantModel", "PlantSideRun", "RealtimePlantSide", "plant_record"]

Array = NDArray[np.float64]

_READ_CHUNK = 4096
_MAX_WAIT_S = 0.05


class PlantModel(Protocol):
    """What the plant side needs of a plant (:class:`plants.base.Plant`)."""

    @property
    def disturbance_names(self) -> tuple[str, ...]:
        """Disturbance names (their number)."""
        ...

    def f(self, x: Array, u: Array, xi: Array) -> Array:
        """State derivative.

        Parameters
        ----------
        x, u, xi : ndarray
            State, inputs (the node's command order), disturbance.
        """
        ...

    def measured(self, x: Array) -> Array:
        """Measured signals ψ(x), the node's measured order."""
        ...


@dataclass
class PlantSideRun:
    """What a plant-side run did (node timeline, s since its start).

    Attributes
    ----------
    t : list of float
        Tick instants.
    x : list of ndarray
        Plant state at each tick.
    u : list of tuple of float
        Actuator values applied from each tick on.
    released, incomplete : list of int
        The board's released and incomplete command-cycle counters after each tick.
    releases : list of (float, int, float)
        Per command release: tick instant, cycle, scheduled release instant ``R_c``
        (:meth:`~emulator.node.emulated.EmulatedNode.last_release`).
    safe : list of bool
        The board held its safe values after the tick.
    up_frames : list of (float, bytes)
        Uplink frames written to the radio port.
    lateness_s : list of float
        Per tick: how late the tick ran.
    t_release_s : float or None
        When the plant left its stand (None: never).
    t0_monotonic_s : float
        ``time.monotonic()`` at time 0.
    stop : str
        Why the run ended.
    bytes_in : int
        Radio bytes received.
    bad_signature : list of int
        The board's count of command frames its signature check rejected (unsigned, signed
        with another key, replayed) after each tick; empty for a board without signing code.
    counters : dict
        All the board's counters at the end (:meth:`EmulatedNode.counters`; empty if the
        board has none to read).
    """

    t: list[float] = field(default_factory=list)
    x: list[Array] = field(default_factory=list)
    u: list[tuple[float, ...]] = field(default_factory=list)
    released: list[int] = field(default_factory=list)
    incomplete: list[int] = field(default_factory=list)
    releases: list[tuple[float, int, float]] = field(default_factory=list)
    safe: list[bool] = field(default_factory=list)
    up_frames: list[tuple[float, bytes]] = field(default_factory=list)
    lateness_s: list[float] = field(default_factory=list)
    t_release_s: float | None = None
    t0_monotonic_s: float = 0.0
    stop: str = ""
    bytes_in: int = 0
    bad_signature: list[int] = field(default_factory=list)
    counters: dict[str, int] = field(default_factory=dict)


class RealtimePlantSide:
    """Plant model + plant-side firmware on a radio port, in real time (module docstring).

    Parameters
    ----------
    cfg : NodeConfig
        Node description (a host build of its app must exist: ``make build``).
    plant : PlantModel
        The plant integrated between ticks.
    x0 : array_like
        Initial state (the stand), e.g. the trim.
    dt_s : float
        Plant step; must divide ``T_s / r_p``.
    fd : int
        Non-blocking file descriptor of the radio port.
    xi : array_like, optional
        Constant disturbance (default zeros).
    clock : callable
        Monotonic clock, s.
    key : bytes, optional
        32-byte link key: the board accepts only command frames MAVLink 2 signed with it
        (per-stream replay check, as the PIC32 image); forged, unsigned and replayed frames are
        counted (:attr:`PlantSideRun.bad_signature`) and never reach the receiver. ``None``
        (default): unsigned commands, as the Uno image.

    Raises
    ------
    ValueError
        If ``dt_s`` does not divide the node tick, or the key is not 32 bytes.
    """

    def __init__(
        self,
        cfg: NodeConfig,
        plant: PlantModel,
        x0: ArrayLike,
        dt_s: float,
        fd: int,
        xi: ArrayLike | None = None,
        clock: Callable[[], float] = time.monotonic,
        key: bytes | None = None,
    ) -> None:
        if key is not None and len(key) != 32:
            raise ValueError(f"a link key has 32 bytes, not {len(key)}")
        self.key = None if key is None else bytes(key)
        steps = steps_per_tick(dt_s, cfg.sub_s, "plant step")
        self.cfg = cfg
        self.plant = plant
        self.x0 = np.asarray(x0, dtype=float).copy()
        self.dt_s = float(dt_s)
        self._steps = steps
        self._fd = fd
        n_xi = len(plant.disturbance_names)
        self._xi = np.zeros(n_xi) if xi is None else np.asarray(xi, dtype=float).reshape(n_xi)
        self._clock = clock

    def _rk4(self, x: Array, u: Array, n_steps: int) -> Array:
        f, xi, dt = self.plant.f, self._xi, self.dt_s
        for _ in range(n_steps):
            k1 = f(x, u, xi)
            k2 = f(x + 0.5 * dt * k1, u, xi)
            k3 = f(x + 0.5 * dt * k2, u, xi)
            k4 = f(x + dt * k3, u, xi)
            x = x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x

    def run(self, duration_s: float | None) -> PlantSideRun:
        """Run until ``duration_s`` (None: until interrupted) or the port closes.

        Parameters
        ----------
        duration_s : float or None
            Run time, s.

        Returns
        -------
        PlantSideRun
            Everything up to the end (also after ^C / SIGTERM mapped to KeyboardInterrupt).
        """
        node = EmulatedNode(self.cfg, t0_s=0.0, shared_uart=False, key=self.key)
        rec = PlantSideRun()
        with no_gc():
            self._loop(rec, node, duration_s)
        rec.counters = node.counters()
        return rec

    def _loop(self, rec: PlantSideRun, node: EmulatedNode, duration_s: float | None) -> None:
        sub_s = self.cfg.sub_s
        measured = self.plant.measured
        x_next = self.x0.copy()
        flying = False
        k_next = 1
        pacer = Pacer(self._fd, duration_s, self._clock, max_wait_s=_MAX_WAIT_S)
        rec.t0_monotonic_s = pacer.start()
        try:
            while True:
                if pacer.expired(pacer.now_s()):
                    rec.stop = "duration"
                    break
                ready, now = pacer.wait_until(k_next * sub_s)
                # The tick first (sensors, board tick, plant), then the bytes: bytes read after
                # the tick instant reach the board after that tick, as on a board whose timer
                # interrupt came first.
                if now >= k_next * sub_s:
                    node.sensors_in(measured(x_next).tolist())
                    out = node.advance(now)
                    self._write_frames(rec, out.radio)
                    if out.actuators:
                        x_next, flying, k_next = self._after_ticks(
                            rec, node, out, x_next, flying, now
                        )
                if ready:
                    data = self._read()
                    if data is None:
                        rec.stop = "radio port closed"
                        break
                    if data:
                        self._write_frames(rec, node.advance(now).radio)  # runs no tick
                        node.radio_in(data)
                        rec.bytes_in += len(data)
        except KeyboardInterrupt:
            rec.stop = "interrupted"

    def _after_ticks(
        self,
        rec: PlantSideRun,
        node: EmulatedNode,
        out: Any,
        x: Array,
        flying: bool,
        now: float,
    ) -> tuple[Array, bool, int]:
        """Record the ticks ``out`` holds (state ``x`` at the first) and integrate the plant to
        the next tick; returns ``(x_next, flying, k_next)``."""
        status = out.status
        safe = bool(status.safe) if status is not None else True
        released = node.released()
        if released != (rec.released[-1] if rec.released else 0):
            cycle, t_sched = node.last_release()
            rec.releases.append((out.actuators[-1][0], cycle, t_sched))
        incomplete = status.incomplete if status is not None else 0
        rejected = node.bad_signatures()
        n_run = len(out.actuators)
        for t_a, vals in out.actuators:
            rec.t.append(t_a)
            rec.x.append(x)
            rec.u.append(vals)
            rec.released.append(released)
            rec.incomplete.append(incomplete)
            rec.safe.append(safe)
            rec.bad_signature.append(rejected)
            rec.lateness_s.append(now - t_a)
        u = np.asarray(out.actuators[-1][1], dtype=float)
        if not flying and not safe:
            flying = True
            rec.t_release_s = out.actuators[-1][0]
        k_next = round(out.actuators[-1][0] / self.cfg.sub_s) + 1
        # the state at the next tick, computed now so that the tick is not delayed (ticks run
        # together after a stall share one actuator value: the plant sees what the board did)
        x_next = self._rk4(x, u, self._steps * n_run) if flying else x
        return x_next, flying, k_next

    def _read(self) -> bytes | None:
        return read_available(self._fd, _READ_CHUNK)

    def _write_frames(self, rec: PlantSideRun, frames: list[tuple[float, bytes]]) -> None:
        for t_f, frame in frames:
            rec.up_frames.append((t_f, frame))
            try:
                os.write(self._fd, frame)
            except OSError:
                pass  # nobody reads the port: the frame is lost, as on a UART


def plant_record(rec: PlantSideRun, cfg: NodeConfig) -> dict[str, Any]:
    """Arrays of a plant-side run for ``trace.npz`` (node time, s).

    Parameters
    ----------
    rec : PlantSideRun
        The run.
    cfg : NodeConfig
        Node description.

    Returns
    -------
    dict
        ``t``, ``x``, ``u_applied``, ``released``, ``incomplete``, ``safe``, ``lateness_s``,
        ``releases`` (rows: tick instant, cycle, scheduled release instant), the uplink
        frames (``up_frame_t``, ``up_frame_len``, ``up_frame_bytes``) and, for a board that
        checks signatures, ``bad_signature`` (rejected command frames after each tick).
    """
    n = len(rec.t)
    nx = rec.x[0].size if n else 0
    frames = rec.up_frames
    arrays = {
        "t": np.asarray(rec.t, dtype=float),
        "x": np.asarray(rec.x, dtype=float).reshape(n, nx),
        "u_applied": np.asarray(rec.u, dtype=float).reshape(n, len(cfg.commands)),
        "released": np.asarray(rec.released, dtype=np.int64),
        "incomplete": np.asarray(rec.incomplete, dtype=np.int64),
        "safe": np.asarray(rec.safe, dtype=bool),
        "lateness_s": np.asarray(rec.lateness_s, dtype=float),
        "releases": np.asarray(rec.releases, dtype=float).reshape(len(rec.releases), 3),
        "up_frame_t": np.asarray([f[0] for f in frames], dtype=float),
        "up_frame_len": np.asarray([len(f[1]) for f in frames], dtype=np.int64),
        "up_frame_bytes": np.frombuffer(b"".join(f[1] for f in frames), dtype=np.uint8),
    }
    if n and len(rec.bad_signature) == n:
        arrays["bad_signature"] = np.asarray(rec.bad_signature, dtype=np.int64)
    return arrays
