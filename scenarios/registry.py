"""One registry of the closed-loop scenarios: what ``wnc sim``, ``wnc hil sim``, ``wnc hil run``
and the docs list and run.

A scenario is a function ``run(out_dir, options, **extra) -> ScenarioResult``: the options every
scenario takes are :class:`ScenarioOptions`; the few of its own (a comparison switch, a parameter
override) are declared as :class:`ExtraOption` so that the command line can offer them.
:func:`register_scenario` adds one; :func:`get_scenario` finds it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

__all__ = [
    "SCENARIOS",
    "ExtraOption",
    "Row",
    "Scenario",
    "ScenarioOptions",
    "ScenarioResult",
    "get_scenario",
    "register_scenario",
]

#: Progress callback: simulated time (s) of the run in progress.
Progress = Callable[[float], None]


@dataclass(frozen=True)
class ScenarioOptions:
    """The options every scenario takes (the command line's common flags).

    Parameters
    ----------
    seed : int
        Seed of the radio networks and of the disturbances.
    duration_s : float, optional
        Simulated time after the release, in s (``None``: the scenario's thesis value).
    scheme : bool
        Transmission scheme on (the firmware) or the baseline (periodic sends, ZOH).
    write : bool
        Write the output folder (figures, trace, ``metrics.json``).
    progress : callable, optional
        Called with the simulated time during the run.
    node_factory : callable, optional
        Plant-side node ``node_factory(cfg, t0_s)`` (default the emulated firmware; a board
        bridge puts a board in the loop).
    distance_m : float, optional
        Plant-ground distance, in m (``None``: ``data/scenarios.toml``).
    radio : mapping, optional
        Radio parameter overrides (:func:`emulator.radio.load_radio_params` keywords).
    signing : bool
        Authenticated commands (default): the ground signs them with the link key
        (:func:`ground.protocol.link_key.load_key`) and the emulated firmware accepts only signed
        ones. Off: unsigned commands, as with the Uno.
    attack : str, optional
        An attacker on the command channel, ``KIND[:START[:STOP]]``
        (:func:`emulator.radio.attacker.parse_attack`), in the scenario's main run.
    """

    seed: int = 1
    duration_s: float | None = None
    scheme: bool = True
    write: bool = True
    progress: Progress | None = None
    node_factory: Callable[..., Any] | None = None
    distance_m: float | None = None
    radio: Mapping[str, float] | None = None
    signing: bool = True
    attack: str | None = None


class Row(NamedTuple):
    """One line of a scenario's table: the metric, our value, the thesis's."""

    metric: str
    ours: Any
    thesis: Any


@dataclass
class ScenarioResult:
    """What a scenario returns.

    Parameters
    ----------
    metrics : dict
        JSON-able metrics (what ``metrics.json`` holds).
    table : list of Row
        Rows metric / ours / thesis for the console.
    out_dir : str
        Output folder (written only with ``ScenarioOptions.write``).
    """

    metrics: dict[str, Any]
    table: list[Row]
    out_dir: str


@dataclass(frozen=True)
class ExtraOption:
    """An option only one scenario takes (offered by ``wnc sim <scenario>``).

    Parameters
    ----------
    name : str
        Keyword passed to the scenario function (``psi_r``); the flag is ``--psi-r``.
    kind : type
        ``bool`` (a flag, default off) or ``float`` (default ``None``: the scenario's value).
    help : str
        Help line of the flag.
    check : callable, optional
        ``check(value)`` returns an error sentence for a bad value, or ``None``.
    """

    name: str
    kind: type
    help: str
    check: Callable[[Any], str | None] | None = None


@dataclass(frozen=True)
class Scenario:
    """A registered scenario.

    Parameters
    ----------
    name : str
        Command name (``quadrotor-climb``).
    plant : str
        Registry name of its plant (``plants.registry``); a board image must be for it.
    summary : str
        One line with the thesis section and figures (help text and docs).
    run : callable
        The scenario function, ``run(out_dir, options, /, **extra) -> ScenarioResult``.
    extras : tuple of ExtraOption
        Its own options.
    radio_options : bool
        It takes ``distance_m`` and ``radio`` from the command line.
    board : bool
        Its plant-side node can be a simulated board (``wnc hil sim``).
    realtime : bool
        It can run in real time against a real board (``wnc hil run``).
    """

    name: str
    plant: str
    summary: str
    run: Callable[..., ScenarioResult]
    extras: tuple[ExtraOption, ...] = ()
    radio_options: bool = True
    board: bool = False
    realtime: bool = False

    def __call__(
        self, out_dir: Path, options: ScenarioOptions | None = None, **extra: Any
    ) -> ScenarioResult:
        """Run the scenario (``options`` default: :class:`ScenarioOptions` ()).

        Parameters
        ----------
        out_dir : pathlib.Path
            Output folder.
        options : ScenarioOptions, optional
            Common options.
        **extra
            The scenario's own options (:attr:`extras`).

        Returns
        -------
        ScenarioResult

        Raises
        ------
        ValueError
            For an option this scenario does not take, or a bad value of one.
        """
        known = {e.name: e for e in self.extras}
        for key, value in extra.items():
            if key not in known:
                raise ValueError(f"scenario {self.name} has no option {key!r}")
            check = known[key].check
            msg = check(value) if check is not None and value is not None else None
            if msg:
                raise ValueError(msg)
        return self.run(
            Path(out_dir), options if options is not None else ScenarioOptions(), **extra
        )


#: Every registered scenario, in registration order.
SCENARIOS: dict[str, Scenario] = {}


def register_scenario(scenario: Scenario) -> Scenario:
    """Add ``scenario`` to :data:`SCENARIOS` (the one registration a scenario needs).

    Parameters
    ----------
    scenario : Scenario
        Its name must not be taken.

    Returns
    -------
    Scenario
        The same object.

    Raises
    ------
    ValueError
        If the name is registered already.
    """
    if scenario.name in SCENARIOS:
        raise ValueError(f"scenario {scenario.name!r} is registered already")
    SCENARIOS[scenario.name] = scenario
    return scenario


def get_scenario(name: str) -> Scenario:
    """The scenario registered as ``name``.

    Parameters
    ----------
    name : str
        Command name.

    Returns
    -------
    Scenario

    Raises
    ------
    KeyError
        With the known names, if there is none of that name.
    """
    try:
        return SCENARIOS[name]
    except KeyError:
        raise KeyError(f"unknown scenario {name!r}; known: {', '.join(SCENARIOS)}") from None
