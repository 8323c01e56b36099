"""Cross-checks of a controller file, a node description and the plant registry (issue 15).

Wherever two of them meet, a command checks them against each other before any work:

* a controller file and the plant registry (``wnc analyze margin|hinf --controller``):
  :func:`check_controller_plant` — the file's ``plant`` is registered;
* a node description and the plant registry (``wnc station run``, ``wnc hil run``):
  :func:`check_node_plant` — the node's ``plant`` is registered and its signal names are the
  plant's measured signals and inputs;
* a controller and a node description (``wnc station run --node --controller``, ``wnc hil run``
  with a scenario's controller): :func:`check_controller_node` — same plant, one feedback row per
  command and one column per measured signal, the controller ticks at the node tick
  ``T_s / r_p``, and it was designed for the delays the node's link produces
  (``τ = 3(n_g+1)T_s`` per direction, :func:`ground.protocol.core.delay`).

Each mismatch raises :class:`MismatchError` with one sentence naming both values. This module
lives in ``ground.controller`` because that is the one layer of ``docs/architecture.md`` that may
see controller files, node descriptions (``ground.protocol``) and the plants together.

Tolerances: a rate or a delay is "the same" within a relative :data:`RATE_RTOL` (rates) and an
absolute :data:`DELAY_TOL_S` (delays). Both only absorb the rounding of a decimal T_s written to
JSON/TOML and back: every delay is a whole number of slots, so a real mismatch is at least one
tick (>= 100 µs for every node description here).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ground.protocol.node_config import NodeConfig

__all__ = [
    "DELAY_TOL_S",
    "RATE_RTOL",
    "LoopTiming",
    "MismatchError",
    "check_controller_node",
    "check_controller_plant",
    "check_node_plant",
    "check_plant_known",
    "link_delays_s",
    "timing_of_controller_file",
]

#: Largest difference of two delays that still counts as equal (s).
DELAY_TOL_S = 1e-6
#: Largest relative difference of two tick rates that still counts as equal.
RATE_RTOL = 1e-6


class MismatchError(ValueError):
    """Two inputs that must describe the same loop do not (one sentence, both values)."""


@dataclass(frozen=True)
class LoopTiming:
    """What a controller expects of the node it runs against.

    Parameters
    ----------
    plant : str
        Plant registry name.
    n_commands, n_measured : int
        Rows and columns of the feedback ``K`` (``u = K ψ``).
    rate_hz : float
        Controller tick rate (Hz).
    tau_u_s, tau_psi_s : float
        Command (ground → plant) and measurement (plant → ground) delays it was designed for (s).
    source : str
        Where it comes from, for messages (a path, ``"scenario quadrotor-climb"``).
    """

    plant: str
    n_commands: int
    n_measured: int
    rate_hz: float
    tau_u_s: float
    tau_psi_s: float
    source: str


def timing_of_controller_file(cf: Any, source: str) -> LoopTiming:
    """The :class:`LoopTiming` of a loaded controller file.

    Parameters
    ----------
    cf : ground.controller.controller_file.ControllerFile
    source : str
        Its path, for messages.

    Returns
    -------
    LoopTiming
    """
    m, q = (int(n) for n in cf.K.shape)
    if cf.actuation == "tau1":
        tau_u, tau_psi = cf.tau1_s, cf.tau2_s
    else:
        tau_u, tau_psi = cf.tau2_s, cf.tau1_s
    return LoopTiming(str(cf.plant), m, q, float(cf.rate_hz), tau_u, tau_psi, source)


def check_plant_known(plant: str, what: str) -> None:
    """``plant`` is a registered plant (:data:`plants.registry.PLANTS`).

    Parameters
    ----------
    plant : str
    what : str
        What names it, for the message (``"controller file x.json"``).

    Raises
    ------
    MismatchError
    """
    from plants.registry import PLANTS

    if plant not in PLANTS:
        raise MismatchError(
            f"{what} is for plant {plant!r}, which is not registered (known: "
            f"{', '.join(sorted(PLANTS))})"
        )


def check_controller_plant(cf: Any, source: str) -> None:
    """A controller file names a registered plant.

    Parameters
    ----------
    cf : ControllerFile
    source : str
        Its path, for messages.

    Raises
    ------
    MismatchError
    """
    check_plant_known(str(cf.plant), f"controller file {source}")


def check_node_plant(cfg: NodeConfig, source: str) -> None:
    """A node description names a registered plant, and its signals are that plant's.

    The firmware samples ``measured`` and drives ``commands`` by the plant's own names (the
    emulator and the estimator look them up there), so a name the plant does not have is a typo
    that would otherwise show only as a link that never closes.

    Parameters
    ----------
    cfg : NodeConfig
    source : str
        The node description's path or name, for messages.

    Raises
    ------
    MismatchError
    """
    from plants.registry import get_plant

    check_plant_known(cfg.plant, f"node description {source}")
    plant = get_plant(cfg.plant)
    for kind, names, known in (
        ("measured signal", [m.name for m in cfg.measured], list(plant.measured_names)),
        ("command", [c.name for c in cfg.commands], list(plant.input_names)),
    ):
        unknown = [n for n in names if n not in known]
        if unknown:
            raise MismatchError(
                f"node description {source}: {kind} {unknown[0]!r} is not one of the "
                f"{cfg.plant} plant's ({', '.join(known)})"
            )


def link_delays_s(cfg: NodeConfig) -> tuple[float, float]:
    """``(τ_u, τ_ψ)`` of the node's links, from the C core (DQI, ``3(n_g+1)T_s``).

    Parameters
    ----------
    cfg : NodeConfig

    Returns
    -------
    tuple of float
        Command and measurement delays (s).
    """
    from ground.protocol.core import Mode, delay

    n_g_u, n_g_psi = len(cfg.downlink_group_lens), len(cfg.uplink_group_lens)
    tau_u = delay(len(cfg.commands), cfg.slot_s, cfg.repeats, Mode.DQI, n_g_u).tau_s
    tau_psi = delay(len(cfg.measured), cfg.slot_s, cfg.repeats, Mode.DQI, n_g_psi).tau_s
    return tau_u, tau_psi


def check_controller_node(
    timing: LoopTiming, cfg: NodeConfig, node_source: str, *, check_rate: bool = True
) -> None:
    """A controller fits a node description: plant, signal counts, tick rate, delays.

    The delays are those of the node's slot groups (:func:`link_delays_s`), so a grouped node
    description needs a controller designed for its shorter cycles.

    Parameters
    ----------
    timing : LoopTiming
        The controller (:func:`timing_of_controller_file`).
    cfg : NodeConfig
        The node description.
    node_source : str
        Its path or name, for messages.
    check_rate : bool
        Check the controller's tick rate (False for the controllers of a bank: the station's
        switching supervisor realizes them at the node tick itself).

    Raises
    ------
    MismatchError
        On the first mismatch.
    """
    src, node = timing.source, f"node description {node_source}"
    if timing.plant != cfg.plant:
        raise MismatchError(f"{src} is for plant {timing.plant!r}, the {node} for {cfg.plant!r}")
    n_u, n_psi = len(cfg.commands), len(cfg.measured)
    if (timing.n_commands, timing.n_measured) != (n_u, n_psi):
        raise MismatchError(
            f"{src} has a {timing.n_commands}x{timing.n_measured} feedback K but the {node} has "
            f"{n_u} commands and {n_psi} measured signals (K must be {n_u}x{n_psi})"
        )
    node_hz = 1.0 / cfg.sub_s
    if check_rate and not math.isclose(timing.rate_hz, node_hz, rel_tol=RATE_RTOL):
        raise MismatchError(
            f"{src} ticks at {timing.rate_hz:g} Hz but the {node} ticks at r_p/T_s = "
            f"{node_hz:g} Hz (T_s = {cfg.slot_s:g} s, r_p = {cfg.repeats})"
        )
    tau_u, tau_psi = link_delays_s(cfg)
    if abs(timing.tau_u_s - tau_u) > DELAY_TOL_S or abs(timing.tau_psi_s - tau_psi) > DELAY_TOL_S:
        raise MismatchError(
            f"{src} was designed for tau_u = {timing.tau_u_s * 1e3:g} ms, tau_psi = "
            f"{timing.tau_psi_s * 1e3:g} ms but the {node} gives tau_u = {tau_u * 1e3:g} ms, "
            f"tau_psi = {tau_psi * 1e3:g} ms (T_s = {cfg.slot_s:g} s, tolerance "
            f"{DELAY_TOL_S * 1e6:g} us)"
        )
