"""What a sweep may vary in a scenario, and how one point becomes the ``wnc sim`` call.

The parameters are those ``wnc sim <scenario>`` offers, by the names of
:class:`scenarios.ScenarioOptions` and of the scenario's own options:

* ``seed`` (integer >= 0), ``duration_s`` (> 0), ``scheme`` (0 = baseline, 1 = scheme on);
* with radio options: ``distance_m`` (> 0) and every field of
  :class:`emulator.radio.params.RadioParams` by its name (``ge_p_good_to_bad``, …), checked by
  :func:`emulator.radio.load_radio_params`;
* the scenario's own float options (``alpha_1``, ``psi_r``, …) and flags (0 or 1).

A point's call (:func:`point_call`) passes exactly the options it sets and leaves the others at
the defaults ``wnc sim`` uses, so a point equals ``wnc sim`` with the matching flags.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from scenarios.registry import Scenario

__all__ = ["Parameter", "check_values", "parameters", "point_call"]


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
        ``"radio"`` (a radio parameter override) or ``"extra"`` (the scenario's own option).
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
    for extra in scenario.extras:
        out[extra.name] = Parameter(extra.name, extra.kind, "extra", extra.check)
    return out


def _typed(p: Parameter, value: float) -> Any:
    if p.kind is bool:
        return bool(value)
    if p.kind is int:
        return int(value)
    return float(value)


def check_values(
    scenario: Scenario, name: str, values: tuple[float, ...], fixed: Mapping[str, float]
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

    Raises
    ------
    ValueError
        One sentence: unknown name (with the known ones), a non-integral value of an integer
        parameter, a flag other than 0/1, or a value the scenario or the radio model refuses.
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
    for name, value in assignment.items():
        p = known[name]
        typed = _typed(p, value)
        if p.target == "option":
            options[name] = typed
        elif p.target == "radio":
            radio[name] = typed
        else:
            extra[name] = typed
    if radio:
        options["radio"] = radio
    return options, extra
