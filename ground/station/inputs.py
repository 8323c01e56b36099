"""The station's inputs: node description and controller file, checked against each other.

The station runs the controller file's runtime on the node's link: the file must be for the
same plant, with one feedback row per command and one column per measured signal, tick at the
node tick ``T_s / r_p``, and be designed for the delays the link produces
(``τ = 3(n_g+1)T_s`` per direction with the node's slot groups). That check is the one every
command shares (:mod:`ground.controller.crosscheck`); each mismatch is one sentence naming both
values. ``link_delays_s`` is crosscheck's, re-exported for the station's modules.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ground.controller.crosscheck import (
    MismatchError,
    check_controller_node,
    link_delays_s,
    timing_of_controller_file,
)
from ground.protocol.node_config import NodeConfig
from ground.station.port import StationError

__all__ = ["StationInputs", "check_match", "link_delays_s", "load_inputs", "load_node", "summary"]


@dataclass(frozen=True)
class StationInputs:
    """A node description with a controller that fits it.

    Attributes
    ----------
    cfg : NodeConfig
        Node description.
    controller_file : ControllerFile
        The loaded controller file.
    psi_bar, u_bar : ndarray
        Operating point of the measured signals and commands (the file's trim; zeros for a
        printed model without trim).
    n_omega : int
        Number of external command channels ``ω`` (rows of the design model's ``C``).
    name : str
        What the telemetry calls the controller (file stem).
    """

    cfg: NodeConfig
    controller_file: Any
    psi_bar: NDArray[np.float64]
    u_bar: NDArray[np.float64]
    n_omega: int
    name: str


def check_match(
    cfg: NodeConfig,
    cf: Any,
    where: str,
    check_rate: bool = True,
    node_source: str | None = None,
) -> tuple[NDArray[np.float64], ...]:
    """Check that controller file ``cf`` fits node description ``cfg`` and return its trim.

    Plant, signal counts, tick rate and the delays of the node's slot groups are the check every
    command shares (:func:`ground.controller.crosscheck.check_controller_node`); the trim's
    lengths are the station's own (it runs the controller around that operating point).

    Parameters
    ----------
    cfg : NodeConfig
        Node description.
    cf : ControllerFile
        Loaded controller file.
    where : str
        The controller file's path, for messages.
    check_rate : bool
        Check the file's tick rate (False for a bank's controllers: the switching supervisor
        realizes them at the node tick itself).
    node_source : str, optional
        The node description's path or name, for messages (default its node name).

    Returns
    -------
    tuple of ndarray
        ``(psi_bar, u_bar)`` of the file's trim.

    Raises
    ------
    StationError
        On the first mismatch (plant, signal counts, tick rate, delays, trim lengths).
    """
    n_psi, n_u = len(cfg.measured), len(cfg.commands)
    source = cfg.node_name if node_source is None else node_source
    try:
        timing = timing_of_controller_file(cf, where)
        check_controller_node(timing, cfg, source, check_rate=check_rate)
    except MismatchError as exc:
        raise StationError(str(exc)) from None
    trim = cf.trim or {}
    psi_bar = np.asarray(trim.get("psi", np.zeros(n_psi)), dtype=float).reshape(-1)
    u_bar = np.asarray(trim.get("u", np.zeros(n_u)), dtype=float).reshape(-1)
    if psi_bar.size != n_psi or u_bar.size != n_u or not np.all(np.isfinite(psi_bar)):
        raise StationError(
            f"{where}: the trim has {psi_bar.size} measured and {u_bar.size} command values, "
            f"the node {n_psi} and {n_u}"
        )
    if not np.all(np.isfinite(u_bar)):
        raise StationError(f"{where}: the trim's commands are not finite")
    return psi_bar, u_bar


def load_inputs(node_path: str, controller_path: str) -> StationInputs:
    """Load the node description and the controller file and check them against each other.

    Parameters
    ----------
    node_path : str
        ``--node``: a node description TOML (or a plant name of ``firmware/config``).
    controller_path : str
        ``--controller``: a controller file (``wnc-controller`` JSON).

    Returns
    -------
    StationInputs

    Raises
    ------
    StationError
        On an unreadable or invalid file, or a mismatch (:func:`check_match`).
    """
    from ground.controller.controller_file import ControllerFileError, load

    cfg = load_node(node_path)
    try:
        cf = load(controller_path)
    except ControllerFileError as exc:
        raise StationError(f"controller file {exc}") from None
    except OSError as exc:
        raise StationError(f"cannot read controller file {controller_path}: {exc}") from None
    psi_bar, u_bar = check_match(cfg, cf, controller_path, node_source=node_path)
    n_omega = int(np.asarray(cf.linear_model["C"]).shape[0])
    return StationInputs(cfg, cf, psi_bar, u_bar, n_omega, Path(controller_path).stem)


def load_node(node_path: str) -> NodeConfig:
    """Load ``--node``: a node description TOML (or a plant name of ``firmware/config``).

    Parameters
    ----------
    node_path : str
        Path or plant name.

    Returns
    -------
    NodeConfig

    Raises
    ------
    StationError
        If it does not exist or is invalid (one sentence).
    """
    import tomllib

    from ground.protocol.node_config import load_node_config

    try:
        return load_node_config(node_path)
    except FileNotFoundError:
        raise StationError(f"node description {node_path} does not exist") from None
    except (ValueError, KeyError, TypeError, tomllib.TOMLDecodeError, OSError) as exc:
        raise StationError(f"node description {node_path} is invalid ({exc})") from None


def summary(inputs: StationInputs, node_name: str) -> dict[str, Any]:
    """The node description and controller summary (what ``wnc/<node>/config`` answers).

    Parameters
    ----------
    inputs : StationInputs
        The checked inputs.
    node_name : str
        The station's node name.

    Returns
    -------
    dict
        JSON-able: names and units of the signals, link timing, controller delays and trim.
    """
    cfg, cf = inputs.cfg, inputs.controller_file
    return {
        "node": node_name,
        "plant": cfg.plant,
        "measured": [{"name": s.name, "unit": s.unit} for s in cfg.measured],
        "commands": [
            {"name": c.name, "unit": c.unit, "min": c.min, "max": c.max, "safe": c.safe}
            for c in cfg.commands
        ],
        "slot_s": cfg.slot_s,
        "repeats": cfg.repeats,
        "tick_s": cfg.sub_s,
        "controller": {
            "name": inputs.name,
            "rate_hz": cf.rate_hz,
            "tau1_s": cf.tau1_s,
            "tau2_s": cf.tau2_s,
            "actuation": cf.actuation,
            "n_omega": inputs.n_omega,
            "psi_bar": inputs.psi_bar.tolist(),
            "u_bar": inputs.u_bar.tolist(),
        },
    }
