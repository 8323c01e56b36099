"""Sensor noise and quantization on the plant side: a wrapper around any plant-side node.

The timeline hands the plant's measured signals to the node at every plant step
(``sensors_in``); :class:`NoisySensors` adds Gaussian noise (σ per signal) and rounds to the
quantization grid ``offset + k·q`` of the ADC (``firmware/config/*.toml``) before passing them
on, as a real ADC would deliver them. The noise is drawn from its own seeded generator, in blocks
(one draw per plant step would cost more than the node's tick).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ground.node.interface import NodeOutput
from ground.protocol.node_config import NodeConfig

__all__ = ["NoisySensors", "sensor_model"]

_BLOCK = 4096


class NoisySensors:
    """A plant-side node whose sensors are noisy and quantized (everything else delegated).

    Parameters
    ----------
    node : PlantSideNode
        The node (emulated firmware, board, ...).
    sigma : array_like
        Noise standard deviation per measured signal (its unit), >= 0.
    quant_step : array_like
        Quantization step per signal (0: none), >= 0.
    offset : array_like
        Value at 0 counts per signal (origin of the quantization grid).
    seed : int
        Seed of the noise generator.
    """

    def __init__(
        self,
        node: Any,
        sigma: ArrayLike,
        quant_step: ArrayLike,
        offset: ArrayLike,
        seed: int,
    ) -> None:
        self._node = node
        self._sigma = np.asarray(sigma, dtype=float)
        self._q = np.asarray(quant_step, dtype=float)
        self._off = np.asarray(offset, dtype=float)
        if not (np.all(self._sigma >= 0.0) and np.all(self._q >= 0.0)):
            raise ValueError("sensor sigma and quantization step must be >= 0")
        self._qmask = self._q > 0.0
        self._qsafe = np.where(self._qmask, self._q, 1.0)
        self._rng = np.random.default_rng(seed)
        self._block = np.empty((0, self._sigma.size))
        self._i = 0

    def __getattr__(self, name: str) -> Any:
        return getattr(self._node, name)

    @property
    def time_s(self) -> float:
        """The wrapped node's current instant."""
        return float(self._node.time_s)

    def radio_in(self, frame: bytes) -> None:
        """Bytes delivered by the radio (passed on).

        Parameters
        ----------
        frame : bytes
            Received bytes.
        """
        self._node.radio_in(frame)

    def sensors_in(self, values: Sequence[float]) -> None:
        """Noisy, quantized sensor values to the node.

        Parameters
        ----------
        values : sequence of float
            True measured signals (the node config's order, SI).
        """
        if self._i >= self._block.shape[0]:
            self._block = self._rng.standard_normal((_BLOCK, self._sigma.size)) * self._sigma
            self._i = 0
        v = np.asarray(values, dtype=float) + self._block[self._i]
        self._i += 1
        if self._qmask.any():
            k = np.round((v - self._off) / self._qsafe)
            v = np.where(self._qmask, self._off + k * self._qsafe, v)
        self._node.sensors_in(v.tolist())

    def advance(self, t_s: float) -> NodeOutput:
        """Advance the node (passed on).

        Parameters
        ----------
        t_s : float
            Timeline instant.

        Returns
        -------
        NodeOutput
        """
        out: NodeOutput = self._node.advance(t_s)
        return out


def sensor_model(
    cfg: NodeConfig, noise_pct: float | None, quantize: bool
) -> tuple[list[float], list[float]]:
    """σ and quantization step per signal: the node description's, or from the command line.

    Parameters
    ----------
    cfg : NodeConfig
        Node description (``sigma``, ``quant_step``, ADC ``scale``).
    noise_pct : float or None
        Noise σ as a percentage of each signal's ADC full scale (``scale`` × 1024); None: the
        description's ``sigma``.
    quantize : bool
        Quantize with the ADC step ``scale`` (else the description's ``quant_step``).

    Returns
    -------
    (list of float, list of float)
        σ and step per measured signal.
    """
    sigma = [
        m.sigma if noise_pct is None else noise_pct / 100.0 * abs(m.scale) * 1024
        for m in cfg.measured
    ]
    step = [abs(m.scale) if quantize else m.quant_step for m in cfg.measured]
    return sigma, step
