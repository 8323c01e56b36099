"""Closed-loop scenarios: what to run on the co-simulation and how to judge it.

A scenario puts a plant (:mod:`plants`), its designed controller (:mod:`ground.controller`), the
ground node (:mod:`ground.node`), the radio model and a plant-side node (the emulated firmware,
or a board) on the co-simulation's timeline (:mod:`emulator.cosim`), and reports metrics against
the thesis. Public API:

* :class:`ScenarioOptions` — the options every scenario takes;
* :class:`ScenarioResult`, :class:`Row` — what a scenario returns;
* :class:`Scenario`, :func:`register_scenario`, :func:`get_scenario`, :data:`SCENARIOS` — the
  one registry (the thesis's experiments are registered by :mod:`scenarios.thesis`);
* :mod:`scenarios.common` — the thesis's error measures and the linear reference loop;
* :mod:`scenarios.controllers` — the designed loops (:class:`~scenarios.controllers.LoopDesign`).

Importing this package is cheap (no numpy): the implementations load when a scenario runs.
"""

from scenarios import thesis as _thesis  # noqa: F401  (registers the thesis's scenarios)
from scenarios.registry import (
    SCENARIOS,
    ExtraOption,
    Row,
    Scenario,
    ScenarioOptions,
    ScenarioResult,
    get_scenario,
    register_scenario,
)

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
