"""What the scenarios need for state estimation: the Gilbert–Elliott link option, noisy sensors
on the plant side, the estimator stage of the ground node, and the metrics of a run.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from emulator.cosim.loop import factory_verifies_signatures
from emulator.node.sensors import NoisySensors, sensor_model
from emulator.radio.params import RadioParams, load_radio_params
from ground.node.estimation import ESTIMATORS, EstimatorStage, estimator_stage
from ground.node.ground_node import link_configs
from ground.protocol.core import Transmitter
from ground.protocol.node_config import NodeConfig

__all__ = [
    "check_estimator",
    "check_link",
    "check_sensor_noise",
    "command_floor_ticks",
    "estimation_metrics",
    "estimator_stage",
    "ge_link",
    "noisy_factory",
    "rms_error",
    "sensor_model",
]

Array = NDArray[np.float64]


def command_floor_ticks(cfg: NodeConfig, params: RadioParams | None, signed: bool) -> int:
    """Constant part of the command frames' one-way delay, in node ticks.

    The plant's receiver locks on the smallest delay of its frames: CCA + turnaround + the PPDU
    of the shortest command frame (the completion frame; 13 B longer when signed), sent without
    backoff. The ground's rebuild of the applied inputs offers its own frames that much after
    their send tick; an error of δ ticks shifts the rebuilt inputs by δ ticks in time.

    Parameters
    ----------
    cfg : NodeConfig
        Node description (command link, tick rate).
    params : RadioParams or None
        The radio model of the run (``None``: the default parameters).
    signed : bool
        Whether the ground signs its commands.

    Returns
    -------
    int
        Ticks (``cfg.tick_hz``).
    """
    if params is None:
        params = load_radio_params()
    down = link_configs(cfg)[1]
    tx = Transmitter(down)
    if signed:
        tx.set_signing(bytes(32))  # the key does not change the frame length
    zeros = [0.0] * down.n_signals
    lengths = set()
    for _ in range((down.n_signals + 1) * down.repeats):
        frame = tx.tick(tx.next_due, zeros)
        if frame is not None:
            lengths.add(len(frame))
    floor_s = params.min_frame_delay_s(params.psdu_bytes(min(lengths)))
    return round(floor_s * cfg.tick_hz)


def ge_link(spec: str) -> dict[str, float]:
    """Radio overrides of ``"ge:LOSS:BURST"``: a Gilbert–Elliott chain per directed link.

    Lossless good state, lossy bad state, stationary loss ``LOSS`` and mean burst ``BURST``
    transmissions: ``p_bg = 1/BURST``, ``p_gb = LOSS·p_bg/(1 − LOSS)``
    (:class:`emulator.radio.impairments.GilbertElliott`).

    Parameters
    ----------
    spec : str
        ``ge:LOSS:BURST`` with ``0 <= LOSS < 1`` and ``BURST >= 1``.

    Returns
    -------
    dict
        ``ge_*`` keywords of :func:`emulator.radio.load_radio_params`.

    Raises
    ------
    ValueError
        With one sentence naming the accepted form.

    Examples
    --------
    >>> g = ge_link("ge:0.2:5")
    >>> round(g["ge_p_bad_to_good"], 3), round(g["ge_p_good_to_bad"], 3)
    (0.2, 0.05)
    """
    msg = check_link(spec)
    if msg:
        raise ValueError(msg)
    _, loss_s, burst_s = spec.split(":")
    loss, burst = float(loss_s), float(burst_s)
    p_bg = 1.0 / burst
    return {
        "ge_p_good_to_bad": loss * p_bg / (1.0 - loss),
        "ge_p_bad_to_good": p_bg,
        "ge_loss_good": 0.0,
        "ge_loss_bad": 1.0,
    }


def check_link(spec: str) -> str | None:
    """Error sentence for a bad ``--link`` value, or None.

    Parameters
    ----------
    spec : str
        The value.
    """
    bad = "--link must be ge:LOSS:BURST with LOSS in [0, 1) and BURST >= 1 (e.g. ge:0.2:5)"
    parts = spec.split(":")
    if len(parts) != 3 or parts[0] != "ge":
        return bad
    try:
        loss, burst = float(parts[1]), float(parts[2])
    except ValueError:
        return bad
    if not (0.0 <= loss < 1.0 and 1.0 <= burst < math.inf):
        return bad
    return None


def check_sensor_noise(pct: float) -> str | None:
    """Error sentence for a bad ``--sensor-noise`` value, or None.

    Parameters
    ----------
    pct : float
        The value, in percent of full scale.
    """
    return None if 0.0 <= pct <= 100.0 else "--sensor-noise must be in [0, 100] (% of full scale)"


def check_estimator(kind: str) -> str | None:
    """Error sentence for a bad ``--estimator`` value, or None.

    Parameters
    ----------
    kind : str
        The value.
    """
    return None if kind in ESTIMATORS else "--estimator must be one of none, kf, ukf"


def noisy_factory(
    factory: Callable[..., Any] | None,
    cfg: NodeConfig,
    sigma: list[float],
    quant_step: list[float],
    seed: int,
) -> Callable[[NodeConfig, float], Any]:
    """A plant-side node factory whose nodes get noisy, quantized sensors.

    Parameters
    ----------
    factory : callable or None
        The node factory (None: the emulated firmware).
    cfg : NodeConfig
        Node description (quantization origin: the ADC offsets).
    sigma, quant_step : list of float
        Per measured signal (:func:`sensor_model`).
    seed : int
        Scenario seed (the noise stream is ``SeedSequence([seed, 3])``, apart from the radio's
        ``2·seed``, ``2·seed + 1``).

    Returns
    -------
    callable
        ``factory(cfg, t0_s[, key=...])``; it verifies signed commands when the wrapped
        factory does (:func:`emulator.cosim.loop.factory_verifies_signatures`).
    """
    verifies = factory_verifies_signatures(factory)
    if factory is None:
        from emulator.node.emulated import EmulatedNode

        factory = EmulatedNode
    base = factory
    offset = [m.offset for m in cfg.measured]
    noise_seed = int(np.random.SeedSequence([seed, 3]).generate_state(1)[0])

    def make(c: NodeConfig, t0_s: float, key: bytes | None = None) -> Any:
        node = base(c, t0_s) if key is None else base(c, t0_s, key=key)
        return NoisySensors(node, sigma, quant_step, offset, noise_seed)

    make.verifies_signatures = verifies  # type: ignore[attr-defined]
    return make


def rms_error(actual: Array, reference: Array) -> float:
    """Root mean square of ``actual − reference`` over the samples of the plant grid.

    Parameters
    ----------
    actual, reference : ndarray
        Same shape.

    Examples
    --------
    >>> rms_error(np.array([1.0, 3.0]), np.array([0.0, 0.0]))
    2.23606797749979
    """
    return float(np.sqrt(np.mean((np.asarray(actual) - np.asarray(reference)) ** 2)))


def estimation_metrics(
    res: Any,
    x_lin: Array,
    delays: dict[str, Any],
    kind: str,
    stage: EstimatorStage | None,
    sensor_noise: float | None,
    quantize: bool,
    link: str | None,
) -> dict[str, Any]:
    """The estimation block of the quadrotor metrics (JSON-able, no NaN).

    Parameters
    ----------
    res : CosimResult
        Trajectories (state ``x``: θ, v_x, v_z, ...).
    x_lin : ndarray
        Noiseless delayed linear reference, absolute, on the same grid.
    delays : dict
        Delay reports of the run (``incomplete_fraction`` per link with the scheme).
    kind : str
        Estimator kind.
    stage : EstimatorStage or None
        The stage that ran (its counters).
    sensor_noise : float or None
        ``--sensor-noise`` (percent of full scale).
    quantize : bool
        ``--quantize``.
    link : str or None
        ``--link``.

    Returns
    -------
    dict
        ``estimator``, ``sensor_noise_pct``, ``quantize``, ``link``, ``vx_rms_err``,
        ``vz_rms_err`` (m/s), ``incomplete_cycle_share`` (uplink, downlink) and ``estimation``
        (the stage's counters, or None).
    """
    share = {k: delays[k].get("incomplete_fraction") for k in ("uplink", "downlink") if k in delays}
    return {
        "estimator": kind,
        "sensor_noise_pct": sensor_noise,
        "quantize": bool(quantize),
        "link": link,
        "vx_rms_err": rms_error(res.x[:, 1], x_lin[:, 1]),
        "vz_rms_err": rms_error(res.x[:, 2], x_lin[:, 2]),
        "incomplete_cycle_share": share,
        "estimation": None if stage is None else stage.stats.to_json(),
    }
