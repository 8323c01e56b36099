"""A trim is checked against the actuator range before anything is computed from it (issue 15).

The actuator range of a plant lives once, in its node description
``firmware/config/<plant>.toml`` (``[[command]] min``/``max``: the range the PWM duty spans and
the firmware saturates to). A trim whose input ``u`` leaves that range cannot be held by the
loop, so ``wnc plant trim|linearize``, ``wnc analyze quadrotor --trim`` and ``wnc design --trim``
refuse it with one sentence naming the option, the input, the range and the file::

    error: --vx 1e+09 m/s needs V_f_V = 1.17e+07 V, outside the actuator range 0 to 12 V
    (firmware/config/quadrotor.toml)

``--ignore-limits`` (``wnc plant trim|linearize``) prints such a trim anyway (the thesis's
printed PMSM trim needs u_q = 513 V against the ±100 V bus of ``pmsm.toml``). A plant without a
node description of its own (the robot runs on the ``bench6x3`` node) has no range to check.
A trim with a non-finite state or input is refused as well.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ground.cli.errors import fail

__all__ = ["actuator_ranges", "check_trim", "check_trim_options", "trim_text"]


def actuator_ranges(plant: Any) -> tuple[Path, dict[str, Any]] | None:
    """The node description of ``plant`` and its commands by name, if it has one of its own.

    Parameters
    ----------
    plant : plants.base.Plant

    Returns
    -------
    (pathlib.Path, dict of str to Command) or None
        ``None`` if ``firmware/config/<plant>.toml`` is missing or describes another plant.
    """
    from ground.protocol.node_config import CONFIG_DIR, load_node_config

    path = CONFIG_DIR / f"{plant.name}.toml"
    if not path.is_file():
        return None
    cfg = load_node_config(path)
    if cfg.plant != plant.name:
        return None
    return path, {c.name: c for c in cfg.commands}


def trim_text(given: Mapping[str, float], options: Mapping[str, Mapping[str, Any]]) -> str:
    """The options as the user gave them (``--vx 2.5 m/s --vz 1.5 m/s``), for messages.

    Parameters
    ----------
    given : mapping
        ``trim`` keyword arguments (parameter name → value).
    options : mapping
        The plant's trim options (flag → ``{"param", "unit", ...}``).

    Returns
    -------
    str
    """
    parts = []
    for flag, spec in options.items():
        if spec["param"] in given:
            unit = f" {spec['unit']}" if spec.get("unit") and spec["unit"] != "1" else ""
            parts.append(f"--{flag} {given[spec['param']]:g}{unit}")
    return " ".join(parts) or "the default trim"


def check_trim(
    plant: Any, op: Any, what: str, ignore_limits: bool = False, hint: str = ""
) -> None:
    """Refuse a trim with a non-finite value or an input outside the actuator range.

    Parameters
    ----------
    plant : plants.base.Plant
    op : plants.base.OperatingPoint
        The computed trim.
    what : str
        The options that produced it (:func:`trim_text`).
    ignore_limits : bool
        Skip the actuator range (the finite check stays).
    hint : str
        Appended to the range message (how to override it, where the command can).

    Raises
    ------
    ground.cli.errors.CliError
        Exit 1 for a non-finite trim (the trim computation failed), 2 for an input outside
        the range (the option asks for more than the actuators can give).
    """
    for key, names in (("x", plant.state_names), ("u", plant.input_names)):
        values = [float(v) for v in getattr(op, key)]
        bad = [n for n, v in zip(names, values, strict=True) if not math.isfinite(v)]
        if bad:
            raise fail(f"{plant.name}: {what} gives no finite trim ({bad[0]} is not finite)", 1)
    ranges = None if ignore_limits else actuator_ranges(plant)
    if ranges is None:
        return
    path, commands = ranges
    for name, value in zip(plant.input_names, (float(v) for v in op.u), strict=True):
        c = commands.get(name)
        if c is not None and not c.min <= value <= c.max:
            raise fail(
                f"{what} needs {name} = {value:.3g} {c.unit}, outside the actuator range "
                f"{c.min:g} to {c.max:g} {c.unit} ({path.relative_to(path.parents[2])}){hint}"
            )


def check_trim_options(plant_name: str, kwargs: Mapping[str, float], what: str) -> None:
    """Compute the trim of ``plant_name`` for ``kwargs`` and :func:`check_trim` it.

    For the commands that pass trim options on to a design (``wnc design --trim``, ``wnc
    analyze quadrotor --trim``): the check runs before the design's own work.

    Parameters
    ----------
    plant_name : str
        Registered plant.
    kwargs : mapping
        Keyword arguments of the plant's ``trim``.
    what : str
        The option as given (``"--trim 1,0 m/s"``), for messages.

    Raises
    ------
    ground.cli.errors.CliError
    """
    from plants.registry import get_plant

    plant = get_plant(plant_name)
    try:
        op = plant.trim(**kwargs)
    except ValueError as exc:
        raise fail(f"{plant.name}: {what}: {exc}", 1) from None
    check_trim(plant, op, what)
