"""The thesis's experiments, registered (the only list of them: ``wnc sim``, ``wnc hil sim``,
``wnc hil run`` and ``make demo`` read :data:`scenarios.registry.SCENARIOS`).

The implementations are imported when a scenario runs, not here, so that listing the scenarios
(``wnc --help``) does not load numpy, the C binding or the radio model.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from scenarios.registry import (
    ExtraOption,
    Scenario,
    ScenarioOptions,
    ScenarioResult,
    register_scenario,
)

__all__: list[str] = []


def _quadrotor_climb(out_dir: Path, opts: ScenarioOptions, /, **kw: Any) -> ScenarioResult:
    from scenarios.quadrotor import quadrotor_climb

    return quadrotor_climb(out_dir, opts, **kw)


def _crane_steps(out_dir: Path, opts: ScenarioOptions, /, **kw: Any) -> ScenarioResult:
    from scenarios.crane import crane_steps

    return crane_steps(out_dir, opts, **kw)


def _quadrotor_contours(out_dir: Path, opts: ScenarioOptions, /) -> ScenarioResult:
    from scenarios.quadrotor import quadrotor_contours

    return quadrotor_contours(out_dir, opts)


def _robot_meander(out_dir: Path, opts: ScenarioOptions, /) -> ScenarioResult:
    from scenarios.robot import robot_path

    return robot_path(out_dir, opts, path="meander")


def _robot_spiral(out_dir: Path, opts: ScenarioOptions, /) -> ScenarioResult:
    from scenarios.robot import robot_path

    return robot_path(out_dir, opts, path="spiral")


def _pmsm_speed(out_dir: Path, opts: ScenarioOptions, /, **kw: Any) -> ScenarioResult:
    from scenarios.pmsm import pmsm_speed

    return pmsm_speed(out_dir, opts, **kw)


def _positive(value: float) -> str | None:
    return None if value > 0 else "--psi-r must be > 0"


register_scenario(
    Scenario(
        "quadrotor-climb",
        "quadrotor",
        "Climbing manoeuvre with random air disturbances (thesis §5.4, Figs 5.1-5.8).",
        _quadrotor_climb,
        board=True,
        realtime=True,
    )
)
register_scenario(
    Scenario(
        "crane-steps",
        "crane",
        "Step commands of the tower crane, nonlinear vs linear loop (thesis §3.2.11).",
        _crane_steps,
        extras=(
            ExtraOption("compare_delayless", bool, "Also run G(s,1,1) (§3.2.11 comparison)."),
            ExtraOption("compare_zoh", bool, "Also run ZOH reconstruction (§3.2.11 comparison)."),
        ),
        board=True,
        realtime=True,
    )
)
register_scenario(
    Scenario(
        "quadrotor-contours",
        "quadrotor",
        "eps1, eps2 contour maps over small beta and alpha grids (thesis §5.4, Figs 5.9-5.12).",
        _quadrotor_contours,
        radio_options=False,
    )
)
register_scenario(
    Scenario(
        "robot-meander",
        "robot",
        "Planar robot drawing a meander under random forces (thesis §4.4, Figs 4.2-4.4).",
        _robot_meander,
        radio_options=False,
    )
)
register_scenario(
    Scenario(
        "robot-spiral",
        "robot",
        "Planar robot drawing an Archimedean spiral (thesis §4.4, Figs 4.5-4.7).",
        _robot_spiral,
        radio_options=False,
    )
)
register_scenario(
    Scenario(
        "pmsm-speed",
        "pmsm",
        "PMSM speed tracking, zero and random load torque (thesis §2.4, Figs 2.4-2.6).",
        _pmsm_speed,
        extras=(
            ExtraOption(
                "psi_r",
                float,
                "Magnet flux, in N m/A (default 0.031 suspected; 0.9 printed).",
                _positive,
            ),
        ),
        board=True,
    )
)


def _quadrotor_switching(out_dir: Path, opts: ScenarioOptions, /, **kw: Any) -> ScenarioResult:
    from scenarios.switching import quadrotor_switching

    return quadrotor_switching(out_dir, opts, **kw)


register_scenario(
    Scenario(
        "quadrotor-switching",
        "quadrotor",
        "Stepwise safe switching rho_0 -> rho_1 -> rho_2 vs one step with C(chi_1) only "
        "(thesis §6.5.3.2, Figs 6.6-6.13).",
        _quadrotor_switching,
        extras=(
            ExtraOption(
                "delayless",
                bool,
                "Also run the plan with the delayless precompensators G(s,1,1) (the 'ten times').",
            ),
        ),
    )
)
