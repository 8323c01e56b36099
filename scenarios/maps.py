"""What the robustness maps of issue 19 need from one run of the climb (docs/robustness.md).

* :func:`with_link_timing`: the node description with another T_s and r_p, so that a sweep
  varies them like any option (they live in ``firmware/config/<node>.toml``);
* :func:`climb_j_tilde`: the thesis's cost J̃ (eq. 6.17c, μ of ``design_data/switching.toml``)
  of the climb against its linear loop without disturbance;
* :func:`tracking_windows`: the largest tracking error in the last two seconds, one second at a
  time, whose growth tells a loop that diverges from one that settles.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ground.protocol.node_config import NodeConfig, load_node_config

__all__ = [
    "REPEATS_MAX",
    "SLOT_MAX_S",
    "check_link_grid",
    "check_link_timing",
    "climb_j_tilde",
    "plant_step_s",
    "tracking_windows",
    "with_link_timing",
]

Array = NDArray[np.float64]

#: Largest r_p of a node description (``ground.protocol.node_config.SCHEMA``).
REPEATS_MAX = 255
#: Longest T_s of a node description, in s (same schema).
SLOT_MAX_S = 10.0


def check_link_timing(slot_s: float, repeats: float, tick_hz: int) -> str | None:
    """Why ``(T_s, r_p)`` cannot run on a firmware ticking at ``tick_hz``, or ``None``.

    The firmware counts T_s in ticks and sends every T_s / r_p, so T_s must be a whole number of
    ticks divisible by r_p (the check of :func:`ground.protocol.node_config.load_node_config`).

    Parameters
    ----------
    slot_s : float
        T_s, in s.
    repeats : int
        r_p.
    tick_hz : int
        Firmware time base.

    Returns
    -------
    str or None
        One sentence naming the problem.
    """
    if not (math.isfinite(slot_s) and 0.0 < slot_s <= SLOT_MAX_S):
        return f"slot_s (T_s) must be in (0, {SLOT_MAX_S:g}] s, got {slot_s!r}"
    if repeats != int(repeats) or not 2 <= repeats <= REPEATS_MAX:
        return f"repeats (r_p) must be an integer in [2, {REPEATS_MAX}], got {repeats!r}"
    ticks = slot_s * tick_hz
    if abs(ticks - round(ticks)) > 1e-9 * ticks or round(ticks) % int(repeats):
        return (
            f"slot_s = {slot_s!r} s with repeats = {int(repeats)}: T_s must be a whole number of "
            f"firmware ticks (1/{tick_hz} s) divisible by r_p"
        )
    return None


def check_link_grid(
    node: str, slot_s: Sequence[float] | None, repeats: Sequence[float] | None
) -> str | None:
    """:func:`check_link_timing` for every pair of the values (a sweep's, before it runs).

    Parameters
    ----------
    node : str
        Node description (``firmware/config/<node>.toml``): the tick rate, and T_s or r_p where
        ``None``.
    slot_s, repeats : sequence of float, optional
        The values of T_s (s) and r_p.

    Returns
    -------
    str or None
        The sentence of the first pair that cannot run.
    """
    cfg = load_node_config(node)
    for s, r in itertools.product(slot_s or (cfg.slot_s,), repeats or (cfg.repeats,)):
        msg = check_link_timing(float(s), int(r) if r == int(r) else r, cfg.tick_hz)
        if msg:
            return msg
    return None


def with_link_timing(
    cfg: NodeConfig, slot_s: float | None = None, repeats: float | None = None
) -> NodeConfig:
    """``cfg`` with T_s and/or r_p replaced (``None`` keeps the description's value).

    Parameters
    ----------
    cfg : NodeConfig
        Node description.
    slot_s : float, optional
        T_s, in s.
    repeats : float, optional
        r_p (integral).

    Returns
    -------
    NodeConfig

    Raises
    ------
    ValueError
        With the sentence of :func:`check_link_timing`.
    """
    new_slot = cfg.slot_s if slot_s is None else float(slot_s)
    new_rep = cfg.repeats if repeats is None else repeats
    msg = check_link_timing(new_slot, new_rep, cfg.tick_hz)
    if msg:
        raise ValueError(msg)
    return dataclasses.replace(cfg, slot_s=new_slot, repeats=int(new_rep))


def plant_step_s(sub_s: float, hold_s: float, tick_hz: int) -> float:
    """The plant step of a retimed node: the longest step that divides the node tick and the
    hold of the random air (:func:`plants.disturbances.quadrotor_random_air` needs whole steps
    per level), counted in firmware ticks (both are whole numbers of them).

    Parameters
    ----------
    sub_s : float
        Node tick T_s / r_p, in s.
    hold_s : float
        Hold of each random air level, in s.
    tick_hz : int
        Firmware time base.

    Returns
    -------
    float
        ``gcd(sub, hold) / tick_hz`` in s (the node tick itself for the thesis's 5 ms and 0.1 s).

    Examples
    --------
    >>> plant_step_s(0.005, 0.1, 250_000), plant_step_s(0.0024, 0.1, 250_000)
    (0.005, 0.0008)
    """
    sub, hold = round(sub_s * tick_hz), round(hold_s * tick_hz)
    if abs(hold_s * tick_hz - hold) > 1e-9 * hold:
        return sub_s  # a hold finer than the ticks: the disturbance module decides
    return math.gcd(sub, hold) / tick_hz


def climb_j_tilde(t_s: Array, y: Array, dy0: Array, y_bar: Array) -> float | None:
    """J̃ of eq. 6.17c, in percent, of the climb's velocities ``(v_x, v_z)``.

    Parameters
    ----------
    t_s : ndarray, shape (n,)
        Sample instants from the release on.
    y : ndarray, shape (n, 2)
        Nonlinear loop's ``v_x, v_z``, absolute, in m/s.
    dy0 : ndarray, shape (n, 2)
        Linear loop's deviations ``δv_x, δv_z`` without disturbance (``δy|_{ξ=0}`` of §6.4.1).
    y_bar : ndarray, shape (2,)
        Trim velocities, in m/s.

    Returns
    -------
    float or None
        ``(1 − μ) J_∞ + μ J_2``; ``None`` if it is 0/0 (a zero command) or a response is not
        finite (a run that diverged numerically).
    """
    from ground.controller.switching.bank import switching_settings
    from ground.controller.switching.costs import StepPair, costs

    try:
        pair = StepPair(t_s, y, dy0, y_bar)
        return float(costs(pair, float(switching_settings()["mu"])).j_tilde_pct)
    except ValueError:
        return None


def tracking_windows(t_s: Array, track: Array, duration_s: float) -> dict[str, Any]:
    """Largest ``|v − v̄ − δω|`` per velocity in the last second and in the second before it.

    A loop that settles has ``last_1s < previous_1s`` once its command has (the §5.4 command is
    constant after about 3 s); a diverging one grows from window to window.

    Parameters
    ----------
    t_s : ndarray, shape (n,)
        Sample instants from the release on, in s.
    track : ndarray, shape (n, 2)
        Tracking errors of ``v_x, v_z``, in m/s.
    duration_s : float
        Horizon (the last sample's instant), in s.

    Returns
    -------
    dict
        ``{"last_1s": [vx, vz], "previous_1s": [vx, vz]}`` in m/s (``None`` for an empty
        window: a horizon under 2 s).
    """
    out: dict[str, Any] = {}
    for name, lo, hi in (
        ("last_1s", duration_s - 1.0, math.inf),
        ("previous_1s", duration_s - 2.0, duration_s - 1.0),
    ):
        sel = (t_s > lo) & (t_s <= hi) & (t_s >= 0.0)
        out[name] = np.abs(track[sel]).max(axis=0).tolist() if sel.any() else [None, None]
    return out
