"""What `wnc station run` builds from its options before the real-time loop: the state
estimator of the ground node (``--estimator``) and the switching supervisor (``--bank``).

Kept apart from :mod:`ground.cli.station` because it needs the plant models and the radio
model's timing, which the station package itself may not import (docs/architecture.md).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ground.protocol.node_config import NodeConfig
from ground.station.port import StationError

__all__ = ["build_estimator", "build_switching", "parse_trim_option"]


def parse_trim_option(text: str | None) -> tuple[float, float] | None:
    """``--trim VX,VZ`` of the station (m/s), or None.

    Parameters
    ----------
    text : str or None
        The option as given.

    Returns
    -------
    tuple of float or None

    Raises
    ------
    StationError
        ``error: --trim must be VX,VZ ...`` sentence.

    Examples
    --------
    >>> parse_trim_option("1,0")
    (1.0, 0.0)
    """
    from ground.cli.node import parse_trim

    try:
        return parse_trim(text)
    except ValueError as exc:
        raise StationError(str(exc)) from None


def build_estimator(kind: str, cfg: NodeConfig, controller_file: Any, lm: Any = None) -> Any:
    """The estimator stage of the station's ground node (None for ``"none"``).

    The filters work around the controller's trim (its linear approximant for the KF, the
    nonlinear plant for the UKF), with the node description's sensor σ and quantization step,
    the plant file's disturbance bound as process noise, and the constant part of the command
    frames' delay of the default radio model (what `wnc radio bridge` applies; an XBee module's
    differs by its own turnaround, which shifts the rebuilt inputs by that many ticks).

    Parameters
    ----------
    kind : str
        ``none``, ``kf`` or ``ukf`` (checked by the caller).
    cfg : NodeConfig
        The node description.
    controller_file : ControllerFile
        The controller in use at the start (its ``trim.options`` give the operating point).
    lm : LinearModel, optional
        Linear approximant to use instead of the plant's at the file's trim (a bank point's).

    Returns
    -------
    EstimatorStage or None

    Raises
    ------
    StationError
        If the plant file has no disturbance bound ``xi_bound`` (the process-noise model).
    """
    if kind == "none":
        return None
    from ground.node.estimation import estimator_stage
    from plants.registry import get_plant
    from scenarios.estimation import command_floor_ticks

    plant = get_plant(cfg.plant)
    if lm is None:
        trim = controller_file.trim or {}
        opts = trim.get("options") if isinstance(trim, dict) else None
        op = plant.trim(**{k: float(v) for k, v in opts.items()}) if opts else plant.trim()
        lm = plant.linearize(op)
    bound = plant.params.get("xi_bound")
    if bound is None:
        raise StationError(
            f"--estimator {kind} needs the disturbance bound xi_bound in the {cfg.plant} plant file"
        )
    n_xi = int(np.asarray(lm.op.xi).size)
    stage = estimator_stage(
        kind,
        cfg,
        lm,
        xi_bound=np.broadcast_to(np.asarray(bound, dtype=float), (n_xi,)).copy(),
        plant=plant,
        floor_ticks=command_floor_ticks(cfg, None, False),  # the station sends unsigned
    )
    return stage


def build_switching(
    cfg: NodeConfig, bank_path: str, trim: tuple[float, float] | None, eps_s: float | None
) -> tuple[Any, Any]:
    """The station's inputs and switching supervisor for ``--bank`` (start at ``--trim``).

    Parameters
    ----------
    cfg : NodeConfig
        The node description.
    bank_path : str
        Bank file.
    trim : (float, float) or None
        Start trim (m/s); default the bank's first point.
    eps_s : float or None
        ``ε_s`` of the waiting time (default the bank's).

    Returns
    -------
    (StationInputs, StationSwitching)

    Raises
    ------
    StationError
        One sentence (:func:`ground.station.switching.load_bank_inputs`).
    """
    from ground.station.switching import StationSwitching, load_bank_inputs

    inputs, bank, y0 = load_bank_inputs(cfg, bank_path, trim)
    return inputs, StationSwitching(bank, inputs, y0, eps_s=eps_s)
