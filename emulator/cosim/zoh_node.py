"""Plant-side node with the synchronized scheme but zero-order hold at the actuators.

Only for the §3.2.11 comparison "delayed interpolation vs ZOH": the firmware application
(``firmware/app/wnc_app.c``) reconstructs its commands by delayed quadratic interpolation only,
so the ZOH variant of the plant side is assembled here from the same C core modules through the
binding (``wnc_tx`` of ψ, ``wnc_rx`` + ``wnc_recon`` in ZOH mode of the commands), with the
application's tick structure: one tick every ``T_sub``, sample at cycle start, release, evaluate,
saturate to the command range; safe values until the first complete command vector.
"""

from __future__ import annotations

import numpy as np

from ground.node.ground_node import link_configs
from ground.node.interface import NodeOutput, NodeStatus
from ground.protocol.core import Mode, Receiver, Reconstructor, Transmitter
from ground.protocol.node_config import NodeConfig

__all__ = ["ZohPlantNode"]

_TICK_MOD = 1 << 32


class ZohPlantNode:
    """See module docstring.

    Parameters
    ----------
    cfg : NodeConfig
        Node description.
    t0_s : float
        Power-up instant (first tick one ``T_sub`` later).
    """

    def __init__(self, cfg: NodeConfig, t0_s: float = 0.0) -> None:
        self.cfg = cfg
        up, down = link_configs(cfg)
        self._tx = Transmitter(up, t0=0)
        self._rx = Receiver(down, guard_ticks=round(cfg.guard_s * cfg.tick_hz))
        self._recon = Reconstructor(len(cfg.commands), down.cycle_ticks)
        self._t0, self._t, self._k = t0_s, t0_s, 1
        self._meas = np.zeros(len(cfg.measured))
        self._lo = np.array([c.min for c in cfg.commands])
        self._hi = np.array([c.max for c in cfg.commands])
        self._safe = np.array([c.safe for c in cfg.commands])
        self._have = False

    def _ticks(self, t_s: float) -> int:
        return round((t_s - self._t0) * self.cfg.tick_hz) % _TICK_MOD

    @property
    def time_s(self) -> float:
        """Current instant."""
        return self._t

    def radio_in(self, frame: bytes) -> None:
        """Command bytes arriving now.

        Parameters
        ----------
        frame : bytes
            Received bytes, pushed into the command-link receiver at the current node tick.
        """
        self._rx.push_bytes(self._ticks(self._t), frame)

    def sensors_in(self, values: list[float] | tuple[float, ...]) -> None:
        """Latest sensor values.

        Parameters
        ----------
        values : sequence of float
            One value per measured signal, in SI units; sampled at the next cycle start.
        """
        self._meas[:] = values

    def advance(self, t_s: float) -> NodeOutput:
        """Run the ticks due up to ``t_s``.

        Parameters
        ----------
        t_s : float
            Timeline instant to advance to, in s.

        Returns
        -------
        NodeOutput
            ψ frames sent, actuator values (ZOH of the commands, clipped to their ranges; safe
            values until the first complete command vector) and the status.
        """
        out = NodeOutput()
        while self._t0 + self._k * self.cfg.sub_s <= t_s + 1e-12:
            t = self._t0 + self._k * self.cfg.sub_s
            self._t = t
            now = self._ticks(t)
            frame = self._tx.tick(now, self._meas)
            if frame is not None:
                out.radio.append((t, frame))
            rel = self._rx.tick(now)
            if rel is not None and rel.complete:
                self._recon.push(rel.t_release, rel.values)
                self._have = True
            if self._have:
                u = np.clip(self._recon.eval(Mode.ZOH, now)[0].astype(float), self._lo, self._hi)
            else:
                u = self._safe
            out.actuators.append((t, tuple(float(v) for v in u)))
            self._k += 1
        self._t = max(self._t, t_s)
        cnt = self._rx.counters
        out.status = NodeStatus(
            safe=not self._have, have_complete=self._have, incomplete=cnt["incomplete"]
        )
        return out

    def counters(self) -> dict[str, int]:
        """Receiver counters of the command link."""
        return self._rx.counters
