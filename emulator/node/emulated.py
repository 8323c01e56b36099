"""The plant-side node in emulation: the firmware's own board main loop (``wnc_main_poll()`` of
``firmware/app/wnc_main.c``, board-in-the-loop variant) on the host board
(``firmware/host/bsp_host.c``), host build by :mod:`emulator.node._build`, driven on the
co-simulation timeline.

The co-simulation plays the board's surroundings, in lockstep: its timer interrupt every
T_s / r_p, the radio module writing received bytes into the radio UART (stamped with the node's
clock when they arrive), the bench computer writing the sensor values as bench SENSORS_k frames,
and it reads back what the board transmits: the uplink frame and the bench report with the
actuator values of each tick. The firmware's main loop decides what happens in between, as on
the board. The node's clock may run fast or slow (``clock_ppm``) to exercise the receiver's drift
tolerance.
"""

from __future__ import annotations

import importlib
from typing import Any

from emulator.node.image_name import module_suffix
from ground.node.interface import NodeOutput, NodeStatus
from ground.protocol.node_config import NodeConfig

__all__ = ["EmulatedNode"]

_TICK_MOD = 1 << 32


def _module(node: str) -> Any:
    try:
        # the literal head keeps the import visible to tests/test_architecture.py
        return importlib.import_module(f"emulator.node._app_{module_suffix(node)}")
    except ImportError as exc:
        raise ImportError(
            f"host build of the firmware app for {node!r} missing; run `make build` ({exc})"
        ) from None


class EmulatedNode:
    """Plant-side node running the firmware's main loop on the host board.

    Parameters
    ----------
    cfg : NodeConfig
        The node description (``firmware/config/<name>.toml``) the firmware was built from; its
        name (:attr:`~ground.protocol.node_config.NodeConfig.node_name`) selects the host image.
    t0_s : float
        Timeline instant at which the board "powers up" (first tick one T_sub later, as the
        board's timer).
    clock_ppm : float
        Frequency error of the node's clock (ticks = round(t · tick_hz · (1 + ppm·1e-6))).
    shared_uart : bool
        One UART for the radio and the bench link, as on the Uno (default): the firmware's
        demultiplexer then routes bench frames that arrive with the radio bytes
        (:meth:`radio_in`), as :class:`hil.pty_board.PtyBoard` needs. ``False``: two UARTs, as
        on the Mega and the PIC32 (radio bytes go straight to the core receiver).
    key : bytes, optional
        32-byte link key: the node then accepts only command frames signed with it (MAVLink 2
        signing, per-stream replay check), as the Mega and PIC32 images do; forged, unsigned and
        replayed frames are counted in ``counters()["bad_signature"]``. ``None`` (default):
        unsigned commands, as the Uno image (which has no signing code).
    """

    def __init__(
        self,
        cfg: NodeConfig,
        t0_s: float = 0.0,
        clock_ppm: float = 0.0,
        shared_uart: bool = True,
        key: bytes | None = None,
    ) -> None:
        mod = _module(cfg.node_name)
        self._ffi, self._lib = mod.ffi, mod.lib
        if (self._lib.WNC_APP_N_MEASURED, self._lib.WNC_APP_N_COMMANDS) != (
            len(cfg.measured),
            len(cfg.commands),
        ):
            raise ValueError("host build of the app does not match the node description; rebuild")
        self.cfg = cfg
        self._scale = cfg.tick_hz * (1.0 + clock_ppm * 1e-6)
        self._t0 = t0_s
        self._t = t0_s
        self._sub_s = cfg.sub_s * cfg.tick_hz / self._scale  # T_sub in timeline seconds
        self._next_tick_s = t0_s + self._sub_s
        self._node = self._ffi.new("wncn_node_t *")
        #: the firmware's application state inside the node (read-only; hil/pty_board.py)
        self._app = self._ffi.addressof(self._node[0], "app")
        rc = self._lib.wncn_init(self._node, int(shared_uart), self._ticks(t0_s))
        if rc != 0:
            raise RuntimeError(f"firmware start-up failed ({rc}): invalid generated configuration")
        if key is not None and len(key) != 32:
            raise ValueError(f"a link key has 32 bytes, not {len(key)}")
        # Start-up installed the header's key; the co-simulation says which one (or none).
        k = self._ffi.NULL if key is None else self._ffi.new("uint8_t[32]", list(key))
        self._lib.wncn_set_key(self._node, k)
        self._frame = self._ffi.new("uint8_t[]", self._lib.WNC_FRAME_MAX_LEN)
        self._len = self._ffi.new("size_t *")
        self._meas = self._ffi.new("float[]", len(cfg.measured))
        self._acts = self._ffi.new("float[]", len(cfg.commands))
        self._cnt = self._ffi.new("wncn_counters_t *")
        self._n_cmd = len(cfg.commands)
        self._n_meas = len(cfg.measured)
        self._status_key: tuple[int, int, int] | None = None
        self._status = NodeStatus(safe=True, have_complete=False, incomplete=0)

    def _ticks(self, t_s: float) -> int:
        return round((t_s - self._t0) * self._scale) % _TICK_MOD

    @property
    def time_s(self) -> float:
        """Current instant of the node on the timeline."""
        return self._t

    def radio_in(self, frame: bytes) -> None:
        """Bytes delivered by the radio at the current instant.

        Parameters
        ----------
        frame : bytes
            Received bytes (any chunking), written into the board's radio UART at the current
            firmware tick; one pass of the main loop takes them in.
        """
        self._lib.wncn_radio_in(self._node, self._ticks(self._t), frame, len(frame))

    def sensors_in(self, values: list[float] | tuple[float, ...]) -> None:
        """Sensor values at the current instant (the transmitter samples them at cycle start).

        Parameters
        ----------
        values : sequence of float
            One value per measured signal of the node config, in SI units (float32 on the
            bench link, which is lossless for float32).
        """
        self._meas[0 : self._n_meas] = values  # one cffi call (float64 -> float, as item by item)
        self._lib.wncn_sensors_in(self._node, self._ticks(self._t), self._meas)

    def advance(self, t_s: float) -> NodeOutput:
        """Run the ticks due up to ``t_s`` and return the frames and actuator values.

        Parameters
        ----------
        t_s : float
            Timeline instant to advance to, in s; every tick at or before it runs.

        Returns
        -------
        NodeOutput
            Uplink frames and the actuator values of each tick, with the status at the end.
        """
        out = NodeOutput()
        if self._next_tick_s <= t_s + 1e-12:
            lib, node, ffi = self._lib, self._node, self._ffi
            frame, flen, acts, n_cmd = self._frame, self._len, self._acts, self._n_cmd
            radio, actuators = out.radio, out.actuators
            t0, sub_s = self._t0, self._sub_s
            while self._next_tick_s <= t_s + 1e-12:
                t = self._next_tick_s
                self._t = t
                now = round((t - t0) * self._scale) % _TICK_MOD  # = self._ticks(t)
                if lib.wncn_tick(node, now, frame, flen, acts) != n_cmd:
                    raise RuntimeError("a node tick sent more than one frame or no full report")
                if flen[0]:
                    radio.append((t, ffi.buffer(frame, flen[0])[:]))
                actuators.append((t, tuple(ffi.unpack(acts, n_cmd))))
                self._next_tick_s = t0 + (round((t - t0) / sub_s) + 1) * sub_s
        if t_s > self._t:
            self._t = t_s
        out.status = self.status()
        return out

    def status(self) -> NodeStatus:
        """Safe state and downlink counters."""
        self._lib.wncn_counters(self._node, self._cnt)
        app = self._app
        key = (app.safe, app.have_complete, self._cnt.incomplete)
        if key != self._status_key:  # NodeStatus is immutable: reuse it while unchanged
            self._status_key = key
            self._status = NodeStatus(
                safe=bool(key[0]), have_complete=bool(key[1]), incomplete=int(key[2])
            )
        return self._status

    def last_release(self) -> tuple[int, float]:
        """Cycle and scheduled release instant of the command receiver's last release.

        From the firmware receiver's state (copied out by ``wncn_counters``, ``_host_node.c``:
        after releasing cycle ``c`` it collects ``c + 1``; ``R_c = (c + 1)·C + est + guard``), so
        a plant-side record gives the command link's delays to better than a tick, by cycle.

        Returns
        -------
        tuple of (int, float)
            Cycle number (mod 2^32) and ``R_c`` as a timeline instant, s (the one nearest to the
            node's present instant). Meaningful once ``released()`` > 0.
        """
        self._lib.wncn_counters(self._node, self._cnt)
        r_ticks = int(self._cnt.last_release_ticks)
        now = self._ticks(self._t)
        d = (r_ticks - now) % _TICK_MOD
        if d >= _TICK_MOD // 2:
            d -= _TICK_MOD
        return int(self._cnt.last_cycle), self._t + d / self._scale

    def released(self) -> int:
        """Command cycles released so far (``counters()["released"]`` without building a dict;
        the co-simulation engine polls it every tick)."""
        self._lib.wncn_counters(self._node, self._cnt)
        return int(self._cnt.released)

    def released_cycle(self) -> int:
        """Cycle number of the command vector released last (``-1`` before the first).

        The receiver numbers cycles as the transmitter's frames do (32 bits) and moves to the
        next one at each release, so after a release it collects ``cur = c + 1``. The
        co-simulation needs the number, not the count of releases: after a resynchronization
        the k-th release is not cycle k.
        """
        cycle, _ = self.last_release()  # reads the counters once; `released` from that read
        return cycle if self._cnt.released else -1

    def bad_signatures(self) -> int:
        """Command frames the signature check rejected so far (``counters()["bad_signature"]``
        without building a dict: the real-time plant side records it every tick)."""
        self._lib.wncn_counters(self._node, self._cnt)
        return int(self._cnt.bad_signature)

    def released_report(self) -> tuple[int, int]:
        """``(released(), released_cycle())`` from one read of the counters (the co-simulation
        engine polls both every tick; one C call instead of two).

        Returns
        -------
        tuple of (int, int)
            Command cycles released so far, and the number of the cycle released last (``-1``
            before the first).
        """
        self._lib.wncn_counters(self._node, self._cnt)
        cnt = self._cnt
        released = int(cnt.released)
        return released, (int(cnt.last_cycle) if released else -1)

    def counters(self) -> dict[str, int]:
        """All counters of the node (receiver, decoder, transmitter, application)."""
        self._lib.wncn_counters(self._node, self._cnt)
        fields = self._ffi.typeof(self._cnt[0]).fields
        return {name: int(getattr(self._cnt, name)) for name, _ in fields}
