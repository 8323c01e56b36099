"""Planar robot scenarios of §4.4: meander (Figs 4.2–4.4) and Archimedean spiral (Figs 4.5–4.7).

Inputs in ``data/scenarios.toml``.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from emulator.cosim.loop import run_loop
from emulator.cosim.output import write_run
from emulator.cosim.plots import Curve, Figure, write_figures
from scenarios.common import (
    delay_block,
    delay_rows,
    half_step_samples,
    linear_reference,
    loop_kwargs,
    result,
    run_stats,
)
from scenarios.controllers import LoopDesign, scenario_data
from scenarios.registry import ScenarioOptions, ScenarioResult

__all__ = ["robot_command", "robot_path"]

Array = NDArray[np.float64]


def robot_command(path: str, d: dict[str, Any]) -> Callable[[float], Array]:
    """Absolute commands ``ω(t)`` of §4.4: ``"meander"`` (steps) or ``"spiral"``.

    Parameters
    ----------
    path : str
        ``"meander"`` (piecewise-constant steps) or ``"spiral"`` (Archimedean spiral).
    d : dict
        :func:`~emulator.cosim.controllers.scenario_data` (the ``robot_*`` keys).

    Returns
    -------
    callable
        ``t -> ndarray([ω_1, ω_2])``, end-effector position commands in m.

    Raises
    ------
    ValueError
        For any other ``path``.
    """
    if path == "meander":
        w1 = np.asarray(d["robot_meander_w1"], dtype=float)
        w2 = np.asarray(d["robot_meander_w2"], dtype=float)

        def omega(t: float) -> Array:
            i1 = max(int(np.searchsorted(w1[:, 0], t, side="right")) - 1, 0)
            i2 = max(int(np.searchsorted(w2[:, 0], t, side="right")) - 1, 0)
            return np.array([w1[i1, 1], w2[i2, 1]])

        return omega
    if path == "spiral":
        c = np.asarray(d["robot_spiral_center"], dtype=float)
        g, t_end = float(d["robot_spiral_gain"]), float(d["robot_spiral_end"])

        def omega(t: float) -> Array:
            r = g * (t_end - t) if t < t_end else 0.0
            ph = t_end - max(t, 0.0)
            return c + r * np.array([np.cos(ph), np.sin(ph)])

        return omega
    raise ValueError(f"unknown path {path!r}: meander or spiral")


def _reference_model(loop: LoopDesign, omega_dev: Callable[[float], Array], t: Array) -> Array:
    """Designed response ``h_i ω_i`` with ``h_i = z_u/Π(T_ij s + 1)`` (eq. 4.12), by the exact
    ZOH discretization of the lags on the grid ``t`` (the commands are held between samples)."""
    import control

    from ground.controller.controller_file import load_design_data

    T_all = load_design_data("robot")["T"]  # §4.4: T_{i,1..3} of eq. 4.12, per output
    w = np.array([omega_dev(float(tk)) for tk in t])
    out = np.zeros_like(w)
    for i in range(w.shape[1]):
        den: NDArray[Any] = np.ones(1)
        for ti in T_all[i]:
            den = np.polymul(den, [float(ti), 1.0])
        out[:, i] = control.forced_response(control.tf([1.0], den), T=t, U=w[:, i]).outputs
    shift = round(loop.tau_u_s / (t[1] - t[0]))
    delayed = np.zeros_like(out)
    delayed[shift:] = out[: out.shape[0] - shift]
    return delayed


def robot_path(out_dir: Path, opts: ScenarioOptions, /, *, path: str = "meander") -> ScenarioResult:
    """Robot path following of §4.4 (meander Figs 4.2–4.4, Archimedean spiral Figs 4.5–4.7).

    The end effector follows ``ω`` under random forces ``|ξ_i| < 0.1 N``; the thesis's claim is
    a maximum distance error to the model response ≤ 0.0025 m. "Model response" is read two
    ways, both reported: the designed response ``h_i ω_i`` (eq. 4.12, delayed by τ_1) and the
    linear closed loop with ideal delays (same disturbance); the linear loop without disturbance
    against ``h_i ω_i`` separates the decoupling error from the disturbance response. The
    spiral's ω_1 uses cos where the print has sin (see ``data/scenarios.toml``).

    Parameters
    ----------
    out_dir : pathlib.Path
        Output folder.
    opts : ScenarioOptions
        Common options (``duration_s`` default ``robot_<path>_duration`` of
        ``data/scenarios.toml``).
    path : str
        ``"meander"`` or ``"spiral"`` (:func:`robot_command`).

    Returns
    -------
    ScenarioResult
        ``metrics`` (JSON-able), ``table`` (rows metric/ours/thesis), ``out_dir``.

    Raises
    ------
    ValueError
        For an unknown ``path``.
    """
    from ground.protocol.node_config import load_node_config
    from plants.disturbances import robot_random_forces
    from plants.registry import get_plant
    from scenarios.controllers import robot_loop

    seed, duration_s = opts.seed, opts.duration_s
    d = scenario_data()
    cfg = load_node_config(str(d["robot_node"]))
    omega_abs = robot_command(path, d)
    y0 = omega_abs(0.0)
    loop = robot_loop(cfg, float(y0[0]), float(y0[1]))
    T = float(d[f"robot_{path}_duration"]) if duration_s is None else float(duration_s)
    dt = float(d["robot_dt"])
    plant = get_plant("robot")
    y_bar = loop.op.y

    def omega(t: float) -> Array:
        return omega_abs(max(t, 0.0)) - y_bar

    xi_sig = robot_random_forces(plant.params, seed, T + dt, dt)
    xi_half = loop.op.xi + half_step_samples(xi_sig, T, dt)
    run = run_loop(
        loop, cfg, plant, loop.op.x, omega, T, dt, xi_half_steps=xi_half, **loop_kwargs(opts, d)
    )
    ref = linear_reference(loop, omega, T, dt, lambda t: xi_sig(t)[0])
    res = run.result
    y = run.y
    y_lin = ref.y + y_bar
    y_model = _reference_model(loop, omega, res.t) + y_bar
    dist_model = np.hypot(*(y - y_model).T)
    dist_lin = np.hypot(*(y - y_lin).T)
    # decoupling accuracy alone: the linear loop without disturbance against the model
    ref0 = linear_reference(loop, omega, T, dt)
    dist_dec = np.hypot(*(ref0.y + y_bar - y_model).T)
    u = res.u_applied
    lo, hi = [c.min for c in cfg.commands], [c.max for c in cfg.commands]
    saturated = float(
        np.mean(np.any((u <= np.array(lo) + 1e-6) | (u >= np.array(hi) - 1e-6), axis=1))
    )
    delays, delay_arrays = delay_block(run)
    metrics = {
        "scenario": f"robot-{path}",
        "thesis": "§4.4, Figs 4.2-4.7",
        "seed": seed,
        "duration_s": T,
        "dt_s": dt,
        "controller": loop.info,
        "max_distance_to_model_m": float(dist_model.max()),
        "max_distance_to_linear_loop_m": float(dist_lin.max()),
        "max_distance_linear_loop_without_disturbance_to_model_m": float(dist_dec.max()),
        "force_range_N": [float(u.min()), float(u.max())],
        "fraction_of_time_saturated": saturated,
        "delays": delays,
        "run": run_stats(run),
    }
    table = [
        (
            "max end-effector distance to h*omega model [m]",
            metrics["max_distance_to_model_m"],
            "<= 0.0025",
        ),
        (
            "max end-effector distance to linear loop [m]",
            metrics["max_distance_to_linear_loop_m"],
            "<= 0.0025",
        ),
        (
            "same, linear loop without disturbance vs model [m]",
            metrics["max_distance_linear_loop_without_disturbance_to_model_m"],
            "-",
        ),
        ("actuator forces [N]", metrics["force_range_N"], "'within acceptable limits'"),
        *delay_rows(delays, (loop.tau_psi_s, loop.tau_u_s)),
    ]
    if opts.write:
        out_dir.mkdir(parents=True, exist_ok=True)
        t = res.t
        nl = "co-simulated"
        fig_path = "4_2" if path == "meander" else "4_5"
        figs = [
            Figure(
                f"fig{fig_path}_path",
                f"Fig. {fig_path.replace('_', '.')} End-effector path ({path})",
                "z0 [m] (x axis: x0 [m])",
                [],
            ),
            Figure(
                f"fig_{path}_x0",
                "End-effector x0 vs model",
                "x0 [m]",
                [Curve(t, y[:, 0], nl), Curve(t, y_model[:, 0], "model h*omega", ":")],
            ),
            Figure(
                f"fig_{path}_z0",
                "End-effector z0 vs model",
                "z0 [m]",
                [Curve(t, y[:, 1], nl), Curve(t, y_model[:, 1], "model h*omega", ":")],
            ),
            Figure(
                f"fig_{path}_forces",
                "Actuator forces r1, r2, r3",
                "r [N]",
                [Curve(t, u[:, i], f"r{i + 1}") for i in range(3)],
            ),
            Figure(
                f"fig_{path}_joints",
                "Joint variables q1, q2, q3",
                "q [m]",
                [Curve(t, res.x[:, i], f"q{i + 1}") for i in range(3)],
            ),
        ]
        # the path figure plots z0 against x0: reuse Curve with x0 as the abscissa
        figs[0].curves = [
            Curve(y[:, 0], y[:, 1], nl),
            Curve(y_model[:, 0], y_model[:, 1], "model h*omega", ":"),
        ]
        write_figures(figs, out_dir)
        arrays = {
            "t": t,
            "x": res.x,
            "u_applied": u,
            "y": y,
            "y_model": y_model,
            "y_linear": y_lin,
            "xi": res.xi,
            **delay_arrays,
        }
        cols = {
            "t_s": t,
            "x0_m": y[:, 0],
            "z0_m": y[:, 1],
            "x0_model_m": y_model[:, 0],
            "z0_model_m": y_model[:, 1],
            "r1_N": u[:, 0],
            "r2_N": u[:, 1],
            "r3_N": u[:, 2],
        }
        write_run(out_dir, metrics, arrays, cols)
    return result(metrics, table, out_dir)
