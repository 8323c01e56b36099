"""What a sweep may vary in a scenario, and how one point becomes the ``wnc sim`` call.

The parameters are those ``wnc sim <scenario>`` offers, by the names of
:class:`scenarios.ScenarioOptions` and of the scenario's own options:

* ``seed`` (integer >= 0), ``duration_s`` (> 0), ``scheme`` (0 = baseline, 1 = scheme on);
* with radio options: ``distance_m`` (> 0) and every field of
  :class:`emulator.radio.params.RadioParams` by its name (``ge_p_good_to_bad``, …), checked by
  :func:`emulator.radio.load_radio_params`; and the Gilbert–Elliott chain by what it does,
  ``loss_rate`` (stationary fraction of lost data transmissions, retries included, in [0, 1))
  and ``burst_frames`` (mean number of consecutive lost transmissions, >= 1), see
  :func:`gilbert_elliott`;
* the scenario's own float options (``alpha_1``, ``psi_r``, …) and flags (0 or 1).

A point's call (:func:`point_call`) passes exactly the options it sets and leaves the others at
the defaults ``wnc sim`` uses, so a point equals ``wnc sim`` with the matching flags.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass
from typing import Any

from scenarios.registry import Scenario

__all__ = [
    "GE_DERIVED",
    "Parameter",
    "check_pairs",
    "check_values",
    "gilbert_elliott",
    "parameters",
    "point_call",
]

#: The derived parameters of the Gilbert–Elliott chain and their defaults when one is set alone.
GE_DERIVED = {"loss_rate": 0.0, "burst_frames": 1.0}


@dataclass(frozen=True)
class Parameter:
    """One sweepable parameter.

    Parameters
    ----------
    name : str
        Name on the command line and coordinate name in the store.
    kind : type
        ``int``, ``float`` or ``bool`` (a bool takes the values 0 and 1).
    target : str
        Where the value goes: ``"option"`` (a :class:`~scenarios.ScenarioOptions` field),
        ``"radio"`` (a radio parameter override), ``"ge"`` (:data:`GE_DERIVED`, turned into radio
        overrides by :func:`gilbert_elliott`) or ``"extra"`` (the scenario's own option).
    check : callable, optional
        ``check(value)``: an error sentence for a bad value, or ``None``.
    """

    name: str
    kind: type
    target: str
    check: Callable[[Any], str | None] | None = None


def _positive(name: str) -> Callable[[Any], str | None]:
    return lambda v: None if v > 0 else f"{name} must be > 0"


def _radio_fields() -> dict[str, type]:
    import dataclasses

    from emulator.radio.params import RadioParams

    # The dataclass's own annotations say which fields are counts (postponed: strings).
    return {
        f.name: int if f.type in ("int", int) else float
        for f in dataclasses.fields(RadioParams)
        if f.name not in ("sources", "units")
    }


def parameters(scenario: Scenario) -> dict[str, Parameter]:
    """The parameters a sweep of ``scenario`` may set, by name.

    Parameters
    ----------
    scenario : Scenario
        A registered scenario.

    Returns
    -------
    dict
        ``{name: Parameter}``.
    """
    out = {
        "seed": Parameter("seed", int, "option", lambda v: None if v >= 0 else "seed must be >= 0"),
        "duration_s": Parameter("duration_s", float, "option", _positive("duration_s")),
        "scheme": Parameter("scheme", bool, "option"),
    }
    if scenario.radio_options:
        out["distance_m"] = Parameter("distance_m", float, "option", _positive("distance_m"))
        for name, kind in _radio_fields().items():
            out[name] = Parameter(name, kind, "radio")
        out["loss_rate"] = Parameter(
            "loss_rate",
            float,
            "ge",
            lambda v: None if 0 <= v < 1 else "loss_rate must be in [0, 1)",
        )
        out["burst_frames"] = Parameter(
            "burst_frames", float, "ge", lambda v: None if v >= 1 else "burst_frames must be >= 1"
        )
    for extra in scenario.extras:
        out[extra.name] = Parameter(extra.name, extra.kind, "extra", extra.check)
    return out


def _typed(p: Parameter, value: float) -> Any:
    if p.kind is bool:
        return bool(value)
    if p.kind is int:
        return int(value)
    return float(value)


def gilbert_elliott(loss_rate: float, burst_frames: float) -> dict[str, float]:
    """Radio overrides of a Gilbert–Elliott chain with a given loss rate and mean burst length.

    The bad state loses every data transmission and the good state none
    (``ge_loss_bad = 1``, ``ge_loss_good = 0``); the chain steps once per data transmission.
    Its stationary loss is ``p_gb / (p_gb + p_bg)`` and a burst lasts ``1 / p_bg`` transmissions
    on average, so ``p_bg = 1 / burst_frames`` and ``p_gb = loss · p_bg / (1 − loss)``.

    Parameters
    ----------
    loss_rate : float
        Stationary fraction of lost data transmissions, in [0, 1).
    burst_frames : float
        Mean burst length in transmissions, >= 1.

    Returns
    -------
    dict
        ``ge_p_good_to_bad``, ``ge_p_bad_to_good``, ``ge_loss_good``, ``ge_loss_bad``.

    Raises
    ------
    ValueError
        If the pair needs ``p_gb > 1`` (a high loss with short bursts).

    Examples
    --------
    >>> gilbert_elliott(0.2, 4.0)
    {'ge_p_good_to_bad': 0.0625, 'ge_p_bad_to_good': 0.25, 'ge_loss_good': 0.0, 'ge_loss_bad': 1.0}
    """
    p_bg = 1.0 / burst_frames
    p_gb = loss_rate * p_bg / (1.0 - loss_rate)
    if p_gb > 1.0:
        raise ValueError(
            f"loss_rate {loss_rate!r} with burst_frames {burst_frames!r} needs a good-to-bad "
            "probability > 1: lengthen the bursts or lower the loss"
        )
    return {
        "ge_p_good_to_bad": p_gb,
        "ge_p_bad_to_good": p_bg,
        "ge_loss_good": 0.0,
        "ge_loss_bad": 1.0,
    }


def check_values(
    scenario: Scenario,
    name: str,
    values: tuple[float, ...],
    fixed: Mapping[str, float],
    swept: Collection[str] = (),
) -> None:
    """Check that ``name`` is a parameter of ``scenario`` and every value of it is accepted.

    Parameters
    ----------
    scenario : Scenario
        The swept scenario.
    name : str
        Parameter name.
    values : tuple of float
        Its values (grid values or the one fixed value).
    fixed : mapping
        The fixed settings (``--set``): a radio value is checked together with the fixed radio
        overrides.
    swept : collection of str
        Names of the swept parameters (a Gilbert–Elliott value whose partner is swept too is
        left to :func:`check_pairs`).

    Raises
    ------
    ValueError
        One sentence: unknown name (with the known ones), a non-integral value of an integer
        parameter, a flag other than 0/1, or a value the scenario or the radio model refuses.
        A Gilbert–Elliott value is checked with the other one fixed (or its default); the
        pairs of two swept axes are checked by :func:`scenarios.sweep.params.check_pairs`.
    """
    known = parameters(scenario)
    if name not in known:
        raise ValueError(
            f"scenario {scenario.name} has no parameter {name!r}; known: {', '.join(known)}"
        )
    p = known[name]
    for v in values:
        if not math.isfinite(v):
            raise ValueError(f"{name} must be finite")
        if p.kind is bool and v not in (0.0, 1.0):
            raise ValueError(f"{name} is a flag: its values must be 0 or 1, got {v!r}")
        if p.kind is int and v != int(v):
            raise ValueError(f"{name} takes integers, got {v!r}")
        msg = p.check(_typed(p, v)) if p.check is not None else None
        if msg:
            raise ValueError(msg)
        if p.target == "ge":
            clash = sorted(set(fixed) & set(gilbert_elliott(0.0, 1.0)))
            if clash:
                raise ValueError(f"{name} sets the Gilbert-Elliott chain; drop --set {clash[0]}")
            other = "burst_frames" if name == "loss_rate" else "loss_rate"
            if other not in swept:
                pair = {name: v, other: fixed.get(other, GE_DERIVED[other])}
                gilbert_elliott(pair["loss_rate"], pair["burst_frames"])
        if p.target == "radio":
            from emulator.radio import load_radio_params

            radio = {k: x for k, x in fixed.items() if known[k].target == "radio"}
            try:
                load_radio_params(**{**radio, name: _typed(p, v)})
            except ValueError as exc:
                raise ValueError(f"{name} = {v!r}: {exc}") from None


def point_call(
    scenario: Scenario, assignment: Mapping[str, float]
) -> tuple[dict[str, Any], dict[str, Any]]:
    """The ``ScenarioOptions`` fields and own options of one point (``write`` off).

    Parameters
    ----------
    scenario : Scenario
        The swept scenario.
    assignment : mapping
        ``{name: value}`` of the fixed settings and the point's grid values (checked names).

    Returns
    -------
    options : dict
        Keyword arguments of :class:`~scenarios.ScenarioOptions`.
    extra : dict
        The scenario's own options.
    """
    known = parameters(scenario)
    options: dict[str, Any] = {"write": False}
    radio: dict[str, Any] = {}
    extra: dict[str, Any] = {}
    ge: dict[str, float] = {}
    for name, value in assignment.items():
        p = known[name]
        typed = _typed(p, value)
        if p.target == "option":
            options[name] = typed
        elif p.target == "radio":
            radio[name] = typed
        elif p.target == "ge":
            ge[name] = typed
        else:
            extra[name] = typed
    if ge:
        pair = {**GE_DERIVED, **ge}
        radio.update(gilbert_elliott(pair["loss_rate"], pair["burst_frames"]))
    if radio:
        options["radio"] = radio
    return options, extra


def check_pairs(
    values: Mapping[str, tuple[float, ...]],
    scenario: Scenario | None = None,
    fixed: Mapping[str, float] | None = None,
) -> None:
    """Check the parameters that are only valid together, before any point runs.

    * ``loss_rate`` and ``burst_frames``: the hardest pair (highest loss, shortest bursts:
      ``p_gb`` grows with the loss and falls with the burst length);
    * ``slot_s`` and ``repeats`` (T_s, r_p): every combination of their swept or fixed values,
      the other one at the scenario's node description, must be a whole number of firmware
      ticks divisible by r_p (:func:`scenarios.maps.check_link_timing`).

    Parameters
    ----------
    values : mapping
        ``{name: values}`` of the swept parameters.
    scenario : Scenario, optional
        The swept scenario (its plant's node description gives the defaults of T_s, r_p).
    fixed : mapping, optional
        The fixed settings (``--set``).

    Raises
    ------
    ValueError
        If a Gilbert–Elliott pair is not a valid chain (:func:`gilbert_elliott`) or a (T_s, r_p)
        pair cannot run.
    """
    if "loss_rate" in values and "burst_frames" in values:
        gilbert_elliott(max(values["loss_rate"]), min(values["burst_frames"]))
    given: dict[str, tuple[float, ...]] = {k: (float(v),) for k, v in (fixed or {}).items()}
    given.update(values)
    if scenario is not None and {"slot_s", "repeats"} & set(given):
        from scenarios.maps import check_link_grid

        msg = check_link_grid(scenario.plant, given.get("slot_s"), given.get("repeats"))
        if msg:
            raise ValueError(msg)
