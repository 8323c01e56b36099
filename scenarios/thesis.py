"""The thesis's experiments, registered (the only list of them: ``wnc sim``, ``wnc hil sim``,
``wnc hil run`` and ``make demo`` read :data:`scenarios.registry.SCENARIOS`).

The implementations are imported when a scenario runs, not here, so that listing the scenarios
(``wnc --help``) does not load numpy, the C binding or the radio model.
"""

from __future__ import annotations

import math
from collections.abc import Callable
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

    own = {f"{pair}_{i}" for pair in ("alpha", "beta") for i in (1, 2)}
    rest = {k: v for k, v in kw.items() if k not in own}  # estimator, noise, link (issue 20)
    return quadrotor_climb(out_dir, opts, **rest, **_climb_amplitudes(kw))


def _climb_amplitudes(kw: dict[str, Any]) -> dict[str, Any]:
    """``alpha_1`` … ``beta_2`` (one flag each) as the ``alpha`` / ``beta`` pairs of the climb.

    A component left out keeps its §5.4 value (α from ``data/scenarios.toml``, β the plant file's
    ``xi_bound``), so ``--alpha-1 0.5`` runs the same numbers as no flag at all.
    """
    out: dict[str, Any] = {}
    for pair, default in (("alpha", _default_alpha), ("beta", _default_beta)):
        given = [kw.get(f"{pair}_{i}") for i in (1, 2)]
        if any(v is not None for v in given):
            base = default()
            out[pair] = tuple(base[i] if v is None else float(v) for i, v in enumerate(given))
    return out


def _default_alpha() -> tuple[float, float]:
    from scenarios.controllers import scenario_data

    a = scenario_data()["quad_alpha"]
    return float(a[0]), float(a[1])


def _default_beta() -> tuple[float, float]:
    from plants.registry import get_plant

    bound = float(get_plant("quadrotor").params["xi_bound"])
    return bound, bound


def _non_negative(flag: str) -> Callable[[float], str | None]:
    return lambda v: None if v >= 0 else f"{flag} must be >= 0"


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


def _check_sensor_noise(value: float) -> str | None:
    from scenarios.estimation import check_sensor_noise

    return check_sensor_noise(value)


def _check_link(value: str) -> str | None:
    from scenarios.estimation import check_link

    return check_link(value)


def _check_est(value: str) -> str | None:
    from scenarios.estimation import check_estimator

    return check_estimator(value)


def _check_groups(value: str) -> str | None:
    from scenarios.quadrotor import CLIMB_NODES

    return None if value in CLIMB_NODES else f"--groups must be one of {', '.join(CLIMB_NODES)}"


def _check_slot(value: float) -> str | None:
    from scenarios.maps import SLOT_MAX_S

    ok = math.isfinite(value) and 0.0 < value <= SLOT_MAX_S
    return None if ok else f"--slot-s must be in (0, {SLOT_MAX_S:g}] s"


def _check_repeats(value: int) -> str | None:
    from scenarios.maps import REPEATS_MAX

    return None if 2 <= value <= REPEATS_MAX else f"--repeats must be in [2, {REPEATS_MAX}]"


def _positive(value: float) -> str | None:
    return None if value > 0 else "--psi-r must be > 0"


register_scenario(
    Scenario(
        "quadrotor-climb",
        "quadrotor",
        "Climbing manoeuvre with random air disturbances (thesis §5.4, Figs 5.1-5.8).",
        _quadrotor_climb,
        extras=(
            ExtraOption(
                "sensor_noise",
                float,
                "Sensor noise sigma in % of each signal's ADC full scale (plant side).",
                _check_sensor_noise,
            ),
            ExtraOption("quantize", bool, "Quantize the sensor values with the ADC step."),
            ExtraOption(
                "link", str, "Gilbert-Elliott loss on both links: ge:LOSS:BURST.", _check_link
            ),
            ExtraOption(
                "estimator", str, "State estimator of the ground node: none, kf, ukf.", _check_est
            ),
            ExtraOption(
                "groups",
                str,
                "Slot groups of the plant-side node: signal (thesis layout, default) or one "
                "(all signals of a direction in one slot group, quadrotor-grouped.toml, with "
                "gains designed for its delays).",
                _check_groups,
            ),
            ExtraOption("alpha_1", float, "Command amplitude alpha_1, in m/s (default 0.5)."),
            ExtraOption("alpha_2", float, "Command amplitude alpha_2, in m/s (default 0.5)."),
            ExtraOption(
                "beta_1",
                float,
                "Air-velocity bound beta_1, in m/s (default 0.1).",
                _non_negative("--beta-1"),
            ),
            ExtraOption(
                "beta_2",
                float,
                "Air-velocity bound beta_2, in m/s (default 0.1).",
                _non_negative("--beta-2"),
            ),
            ExtraOption(
                "slot_s",
                float,
                "T_s of the link, in s (default the node description's, 0.01; another value "
                "with --no-scheme only: the emulated firmware has it compiled in); the "
                "controller's delays follow.",
                _check_slot,
            ),
            ExtraOption(
                "repeats",
                int,
                "r_p, copies of each slot (default the node description's, 2; another value "
                "with --no-scheme only).",
                _check_repeats,
            ),
        ),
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


def _within(flag: str, lo: float, hi: float, unit: str = "") -> Callable[[float], str | None]:
    return lambda v: None if lo <= v <= hi else f"{flag} must be in [{lo:g}, {hi:g}]{unit}"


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
            ExtraOption(
                "dryden_g1",
                float,
                "Multiplier g~_1 of the horizontal Dryden gust in "
                "every run (0 to 100, default 0; §6.5.3.3).",
                _within("--dryden-g1", 0, 100),
            ),
            ExtraOption(
                "dryden_g2",
                float,
                "Multiplier g~_2 of the vertical Dryden gust in "
                "every run (0 to 100, default 0; §6.5.3.3).",
                _within("--dryden-g2", 0, 100),
            ),
            ExtraOption("skip_eps05", bool, "Leave out the eps_s = 0.05 variant run (maps)."),
        ),
    )
)


def _switching_step(out_dir: Path, opts: ScenarioOptions, /, **kw: Any) -> ScenarioResult:
    from scenarios.switching_maps import switching_step

    return switching_step(out_dir, opts, **kw)


register_scenario(
    Scenario(
        "switching-step",
        "quadrotor",
        "One step chi_1 -> chi_1 + omega~ under C(chi_1) with Dryden turbulence g~_i xi~_i: "
        "a point of Figs 6.2 and 6.4 (thesis §6.4.2; sweep it with wnc sweep).",
        _switching_step,
        extras=(
            ExtraOption(
                "omega_1",
                float,
                "Step omega~_1 of v_x, in m/s (default 1).",
                _within("--omega-1", -20, 20, " m/s"),
            ),
            ExtraOption(
                "omega_2",
                float,
                "Step omega~_2 of v_z, in m/s (default 0.5).",
                _within("--omega-2", -20, 20, " m/s"),
            ),
            ExtraOption(
                "dryden_g1",
                float,
                "Multiplier g~_1 of the horizontal Dryden gust (0 to 100, default 0).",
                _within("--dryden-g1", 0, 100),
            ),
            ExtraOption(
                "dryden_g2",
                float,
                "Multiplier g~_2 of the vertical Dryden gust (0 to 100, default 0).",
                _within("--dryden-g2", 0, 100),
            ),
        ),
        radio_options=False,
    )
)
