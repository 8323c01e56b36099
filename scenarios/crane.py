"""Tower crane scenario of §3.2.11 (Figs 3.5–3.10): step commands, nonlinear vs linear loop.

Steps ω = (0.1 ȳ_1, 0.1 ȳ_2, −0.15 ȳ_3); p of eq. 3.6 between the nonlinear and the linear
closed loops; optionally the delayless controller G(s, 1, 1) and ZOH reconstruction for the
§3.2.11 comparisons. Inputs in ``data/scenarios.toml``.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from emulator.cosim.loop import run_loop
from emulator.cosim.output import split_samples, write_run
from emulator.cosim.plots import Curve, Figure, write_figures
from scenarios.common import (
    attack_spec,
    delay_block,
    delay_histogram,
    delay_rows,
    linear_reference,
    loop_kwargs,
    result,
    run_stats,
)
from scenarios.controllers import LoopDesign, scenario_data
from scenarios.registry import ScenarioOptions, ScenarioResult

__all__ = ["crane_forces", "crane_steps"]

Array = NDArray[np.float64]


def crane_forces(plant: Any, x: Array, w: Array) -> Array:
    """Actuator efforts of the three local PIDs (arm torque, trolley and cable forces).

    ``u_i = (f_P + γ f_D) e_i + f_I γ χ_i1 + (f_I − γ² f_D) χ_i2`` with ``e = (w_1 − x_6,
    w_2 − x_2, w_3 − x_5)`` (READING.md, chapter 3; the same expression as
    ``plants/crane/derive.py``, which does not export it).

    Parameters
    ----------
    plant : Crane
        The crane; its parameters give the PID gains
        (:func:`~plants.crane.gains.pid_gains`).
    x : ndarray, shape (n, 16)
        Crane states (indices from 0: ``x_6`` is column 5, the PID integrator states
        ``χ_i1, χ_i2`` columns 10 … 15).
    w : ndarray, shape (n, 3)
        PID commands ``[w_1 (rad/s), w_2 (m), w_3 (m)]``.

    Returns
    -------
    ndarray, shape (n, 3)
        Arm torque (N m), trolley force (N) and cable force (N).
    """
    from plants.crane.gains import pid_gains

    g = pid_gains(plant.params)
    e = np.stack([w[:, 0] - x[:, 5], w[:, 1] - x[:, 1], w[:, 2] - x[:, 4]], axis=1)
    out = np.empty_like(e)
    for i in range(3):
        fp, fi, fd, gam = (g[f"{k}{i + 1}"] for k in ("fP", "fI", "fD", "gamma"))
        c1, c2 = x[:, 10 + 2 * i], x[:, 11 + 2 * i]
        out[:, i] = (fp + gam * fd) * e[:, i] + fi * gam * c1 + (fi - gam**2 * fd) * c2
    return out


def crane_steps(
    out_dir: Path,
    opts: ScenarioOptions,
    /,
    *,
    compare_delayless: bool = False,
    compare_zoh: bool = False,
) -> ScenarioResult:
    """Step commands of §3.2.11 (Figs 3.5–3.10), nonlinear vs linear closed loop.

    Parameters
    ----------
    out_dir : pathlib.Path
        Output folder.
    opts : ScenarioOptions
        Common options (``duration_s`` default τ_max = 30 s of §3.2.11; the plant-side node
        and the progress are those of the main run).
    compare_delayless : bool
        Also run the delayless controller ``G(s, 1, 1)`` and compare (§3.2.11).
    compare_zoh : bool
        Also run ZOH reconstruction at both ends (controller designed for its delays) and
        compare the variation ranges of the accelerations and actuator forces (§3.2.11).

    Returns
    -------
    ScenarioResult
        ``metrics``, ``table``, ``out_dir``.
    """
    from ground.protocol.node_config import load_node_config
    from plants.crane.accuracy import norm_ratio_percent
    from plants.registry import get_plant
    from scenarios.controllers import crane_loop

    seed, duration_s = opts.seed, opts.duration_s
    d = scenario_data()
    cfg = load_node_config("crane")
    loop = crane_loop(cfg)
    T = float(d["crane_duration"]) if duration_s is None else float(duration_s)
    dt = float(d["crane_dt"])
    plant = get_plant("crane")
    step = np.asarray(d["crane_step_fraction"], dtype=float) * loop.op.y
    zero = np.zeros(3)

    def omega(t: float) -> Array:
        return step if t >= 0.0 else zero

    common = loop_kwargs(opts, d, node=False)
    node, progress = opts.node_factory, opts.progress
    run = run_loop(
        loop, cfg, plant, loop.op.x, omega, T, dt, progress=progress, node_factory=node,
        attack=attack_spec(opts), **common,
    )  # fmt: skip
    ref = linear_reference(loop, omega, T, dt)
    res = run.result
    y_nl = run.y
    y_lin = ref.y + loop.op.y
    p36 = norm_ratio_percent(y_nl, ref.y, loop.op.y, res.t)
    # Tracking error against the designed response: the linear loop with ideal delays.
    delays, delay_arrays = delay_block(run)
    forces = crane_forces(plant, res.x, res.u_applied)
    metrics: dict[str, Any] = {
        "scenario": "crane-steps",
        "thesis": "§3.2.11, Figs 3.5-3.10",
        "seed": seed,
        "duration_s": T,
        "dt_s": dt,
        "omega_step": step.tolist(),
        "controller": loop.info,
        "p36_nonlinear_vs_linear_pct": {
            n: float(v) for n, v in zip(plant.output_names, p36, strict=True)
        },
        "force_range": {
            n: [float(forces[:, i].min()), float(forces[:, i].max())]
            for i, n in enumerate(("arm_torque_Nm", "trolley_force_N", "cable_force_N"))
        },
        "y_final": y_nl[-1].tolist(),
        "y_target": (loop.op.y + step).tolist(),
        "delays": delays,
        "run": run_stats(run),
    }
    table = [
        ("p(3.6) y1 nonlinear vs linear [%]", float(p36[0]), "'almost visually identical'"),
        ("p(3.6) y2 nonlinear vs linear [%]", float(p36[1]), "'almost visually identical'"),
        ("p(3.6) y3 nonlinear vs linear [%]", float(p36[2]), "'almost visually identical'"),
        *delay_rows(delays, (loop.tau_psi_s, loop.tau_u_s)),
    ]
    if compare_delayless:
        metrics["delayless"] = _crane_delayless(
            loop, cfg, plant, omega, T, dt, common, ref, y_nl, res.t, table
        )
    if compare_zoh:
        metrics["zoh"] = _crane_zoh(cfg, plant, omega, T, dt, common, res, forces, table)
    if opts.write:
        out_dir.mkdir(parents=True, exist_ok=True)
        t = res.t
        nl, lin = "nonlinear, co-simulated", "linear closed loop"
        figs = []
        labels = (
            ("fig3_5_y1", "Fig. 3.5 y1(t): payload yaw rate", "y1 [rad/s]"),
            ("fig3_6_y2", "Fig. 3.6 y2(t): payload radius", "y2 [m]"),
            ("fig3_7_y3", "Fig. 3.7 y3(t): payload height", "y3 [m]"),
        )
        for i, (name, title, yl) in enumerate(labels):
            figs.append(
                Figure(name, title, yl, [Curve(t, y_nl[:, i], nl), Curve(t, y_lin[:, i], lin, ":")])
            )
        flabels = (
            ("fig3_8_cable_force", "Fig. 3.8 Cable actuator force", "u_3 [N]", 2),
            ("fig3_9_trolley_force", "Fig. 3.9 Trolley actuator force", "u_2 [N]", 1),
            ("fig3_10_arm_torque", "Fig. 3.10 Arm actuator torque", "u_1 [N m]", 0),
        )
        for name, title, yl, i in flabels:
            figs.append(Figure(name, title, yl, [Curve(t, forces[:, i], nl)]))
        write_figures(figs, out_dir)
        delay_histogram(
            out_dir, delay_arrays, "uplink psi, downlink commands", (loop.tau_psi_s, loop.tau_u_s)
        )
        arrays = {
            "t": res.t,
            "x": res.x,
            "u_applied": res.u_applied,
            "y": y_nl,
            "y_linear": y_lin,
            "forces": forces,
            "t_ground": run.t_ground,
            "psi_r": run.psi_r,
            "u_cmd": run.u_cmd,
            "omega": run.omega,
            **delay_arrays,
        }
        cols = {"t_s": res.t}
        for i, n in enumerate(plant.output_names):
            cols[n] = y_nl[:, i]
            cols[f"{n}_linear"] = y_lin[:, i]
        for i, n in enumerate(plant.input_names):
            cols[n] = res.u_applied[:, i]
        for i, n in enumerate(("arm_torque_Nm", "trolley_force_N", "cable_force_N")):
            cols[n] = forces[:, i]
        write_run(out_dir, metrics, arrays, cols)
    return result(metrics, table, out_dir)


def _crane_delayless(
    loop: LoopDesign,
    cfg: Any,
    plant: Any,
    omega: Callable[[float], Array],
    T: float,
    dt: float,
    common: dict[str, Any],
    ref: Any,
    y_nl: Array,
    t: Array,
    table: list[Any],
) -> dict[str, Any]:
    """§3.2.11: delay-dependent vs delayless controller ``G(s, 1, 1)``, both co-simulated.

    The percentile error (3.6) of each nonlinear closed loop is taken against the designed
    response (the linear loop with the delay-dependent controller and ideal delays), and the
    thesis's "x % smaller" is ``100·(1 − p_dd / p_dl)``.
    """
    from plants.crane.accuracy import norm_ratio_percent

    run_dl = run_loop(loop, cfg, plant, loop.op.x, omega, T, dt, delayless=True, **common)
    p_dd = norm_ratio_percent(y_nl, ref.y, loop.op.y, t)
    p_dl = norm_ratio_percent(run_dl.y, ref.y, loop.op.y, t)
    smaller = 100.0 * (1.0 - p_dd / p_dl)
    thesis = (96.23, 91.45, 78.62)
    for i in range(3):
        table.append(
            (
                f"delay-dependent vs delayless, y{i + 1}: error smaller by [%]",
                float(smaller[i]),
                thesis[i],
            )
        )
    return {
        "p36_delay_dependent_pct": p_dd.tolist(),
        "p36_delayless_pct": p_dl.tolist(),
        "error_smaller_by_pct": smaller.tolist(),
        "thesis_smaller_by_pct": list(thesis),
        "delayless_y_final": run_dl.y[-1].tolist(),
        "delayless_max_abs_y": np.abs(run_dl.y).max(axis=0).tolist(),
    }


def _crane_zoh(
    cfg: Any,
    plant: Any,
    omega: Callable[[float], Array],
    T: float,
    dt: float,
    common: dict[str, Any],
    res_dqi: Any,
    forces_dqi: Array,
    table: list[Any],
) -> dict[str, Any]:
    """§3.2.11: delayed interpolation vs ZOH, variation ranges (max − min over the run) of the
    accelerations ẋ_6 … ẋ_10 (``f(x, u, 0)``) and of the actuator efforts, ratio ZOH / DQI."""
    from scenarios.controllers import crane_loop

    loop_z = crane_loop(cfg, zoh=True)
    run_z = run_loop(loop_z, cfg, plant, loop_z.op.x, omega, T, dt, zoh=True, **common)
    rz = run_z.result
    xi0 = np.zeros((rz.x.shape[0], 3))
    acc_d = plant.f(res_dqi.x, res_dqi.u_applied, xi0)[:, 5:10]
    acc_z = plant.f(rz.x, rz.u_applied, xi0)[:, 5:10]
    forces_z = crane_forces(plant, rz.x, rz.u_applied)
    r_acc = np.ptp(acc_z, axis=0) / np.ptp(acc_d, axis=0)
    r_f = np.ptp(forces_z, axis=0) / np.ptp(forces_dqi, axis=0)
    th_acc = (12.91, 250.85, 282.7, 9713.9, 426.88)
    th_f = (10.85, 47.76, 426.37)
    for i in range(5):
        table.append((f"ZOH / DQI variation range of x{i + 6}'", float(r_acc[i]), th_acc[i]))
    for i, n in enumerate(("arm torque", "trolley force", "cable force")):
        table.append((f"ZOH / DQI variation range of the {n}", float(r_f[i]), th_f[i]))
    y_ref = run_z.y
    return {
        "tau_s_zoh": [loop_z.tau_psi_s, loop_z.tau_u_s],
        "accel_range_ratio_zoh_over_dqi": r_acc.tolist(),
        "force_range_ratio_zoh_over_dqi": r_f.tolist(),
        "thesis_accel_ratios": list(th_acc),
        "thesis_force_ratios": list(th_f),
        "zoh_y_final": y_ref[-1].tolist(),
        "delays_zoh": split_samples(run_z.delays)[0],
    }
