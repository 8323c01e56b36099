"""The actuator values the plant applied, rebuilt on the ground from the ground's own commands.

The plant-side application releases each command cycle at its deterministic instant and rebuilds
the actuator signal by the C reconstruction, evaluated at every tick and saturated to the
command range (``firmware/app/wnc_app.c``). The ground node sent those frames itself, so it can
run the same C receiver and reconstruction (:mod:`ground.protocol.core`) on them: the frames are
offered to a local receiver stamped ``floor_ticks`` after their send tick (the known constant part
of the one-way delay, what the plant's receiver locks on), and the reconstruction is evaluated
at each ground tick. The result equals the applied values exactly when every command cycle
arrives complete at the plant and the plant ticks on the ground's tick grid (the co-simulation);
a command cycle lost on the downlink is not known on the ground (the plant then holds), which is
the one approximation.
"""

from __future__ import annotations

from collections import deque

import numpy as np
from numpy.typing import NDArray

from ground.protocol.core import (
    RX_FLAG_COMPLETE,
    Decoder,
    LinkConfig,
    Mode,
    Receiver,
    Reconstructor,
)
from ground.protocol.node_config import NodeConfig

__all__ = ["AppliedInputs"]

Array = NDArray[np.float64]

_TICK_MOD = 1 << 32
_NEED = {Mode.ZOH: 1, Mode.FOH: 2, Mode.LIN_DELAYED: 2, Mode.DQI: 3}


class AppliedInputs:
    """Mirror of the plant's command receiver and reconstruction, with a history per tick.

    Parameters
    ----------
    cfg : NodeConfig
        Node description (command ranges, safe values, guard).
    down : LinkConfig
        Command-link configuration (as the ground's transmitter).
    floor_ticks : int
        Constant network delay assumed for every command frame, in ticks (``>= 0``).
    history : int
        Ticks of history kept (at least two measurement cycles).
    mode : Mode
        The plant's reconstruction of the commands (DQI in the firmware).
    """

    def __init__(
        self,
        cfg: NodeConfig,
        down: LinkConfig,
        floor_ticks: int,
        history: int,
        mode: Mode = Mode.DQI,
    ) -> None:
        n_u = len(cfg.commands)
        self._rx = Receiver(down, round(cfg.guard_s * cfg.tick_hz))
        self._recon = Reconstructor(n_u, down.cycle_ticks)
        self._mode = mode
        self._need = _NEED[mode]
        self._pushed = 0
        self._floor = int(floor_ticks)
        self._lo = np.array([c.min for c in cfg.commands])
        self._hi = np.array([c.max for c in cfg.commands])
        self._safe = np.array([c.safe for c in cfg.commands])
        self._pending: deque[tuple[int, bytes]] = deque()
        self._hist = np.zeros((int(history), n_u))
        self._n = 0  # ticks recorded
        self._dec: Decoder | None = None  # signed commands: decoded with the link key first

    def set_key(self, key: bytes | None) -> None:
        """Decode the ground's command frames with the link key (signed commands, issue 12).

        The receiver's own decoder takes unsigned frames only; with signing the plant's
        decoder checks the signature first, so this copy does the same.

        Parameters
        ----------
        key : bytes or None
            The 32-byte link key the ground node signs with; ``None``: unsigned commands.
        """
        self._dec = None if key is None else Decoder(key)

    @property
    def ticks_recorded(self) -> int:
        """Number of ticks recorded so far (the index of the next one)."""
        return self._n

    def tick(self, now: int) -> None:
        """The plant's command path at tick ``now``: deliver, release, rebuild, saturate, record.

        Parameters
        ----------
        now : int
            The tick instant (node ticks, mod 2^32).
        """
        pend = self._pending
        while pend and ((now - pend[0][0]) % _TICK_MOD) < _TICK_MOD // 2:
            t_arr, frame = pend.popleft()
            if self._dec is None:
                self._rx.push_bytes(t_arr, frame)
            else:
                for f in self._dec.push(frame):
                    self._rx.push_frame(t_arr, f)
        rel = self._rx.tick_in_place(now)
        if rel is not None and rel[2] & RX_FLAG_COMPLETE:
            self._recon.push_released(self._rx)
            self._pushed += 1
        if self._pushed >= self._need:
            self._recon.eval_in_place(self._mode, now)
            u = np.clip(self._recon.values.astype(float), self._lo, self._hi)
        else:
            u = self._safe
        self._hist[self._n % self._hist.shape[0]] = u
        self._n += 1

    def sent(self, now: int, frame: bytes) -> None:
        """A command frame the ground sent at tick ``now`` (arrives ``floor_ticks`` later).

        Parameters
        ----------
        now : int
            Send tick.
        frame : bytes
            The frame.
        """
        self._pending.append(((now + self._floor) % _TICK_MOD, frame))

    def window(self, first: int, n: int) -> Array | None:
        """Applied values of ticks ``first … first + n − 1`` (indices of :meth:`tick` calls).

        Parameters
        ----------
        first : int
            Index of the first tick (0 = the first recorded tick).
        n : int
            Number of ticks.

        Returns
        -------
        ndarray, shape (n, n_u) or None
            None if part of the window is not (or no longer) recorded.
        """
        size = self._hist.shape[0]
        if first < 0 or first + n > self._n or first + size < self._n or n > size:
            return None
        idx = np.arange(first, first + n) % size
        return self._hist[idx].copy()
