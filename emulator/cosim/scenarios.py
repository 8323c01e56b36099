"""The thesis's closed-loop experiments, co-simulated (issue 5, item 3).

Each scenario runs the nonlinear plant in the loop with the emulated firmware, the two radio
networks and the ground node, compares it with the *linear closed loop* of the thesis (linear
approximant, ideal constant delays τ_1, τ_2, the same controller runtime and inputs; computed by
the delay simulator :func:`plants.simulator.simulate`), and writes a folder with PNG
figures, ``trace.npz`` / ``trace.csv`` and ``metrics.json`` (:mod:`emulator.cosim.output`).

* ``quadrotor-climb`` (§5.4, Figs 5.1–5.8): climbing command ``δω_i = α_i(1 − 2e^{−5t} +
  9e^{−10t/3} − 8e^{−5t/2})``, random air velocities of §5.4; ε_1, ε_2 of §5.4;
* ``crane-steps`` (§3.2.11, Figs 3.5–3.10): steps ω = (0.1 ȳ_1, 0.1 ȳ_2, −0.15 ȳ_3); p of
  eq. 3.6 between nonlinear and linear closed loops; optionally the delayless controller
  G(s, 1, 1) for the §3.2.11 comparison.

Inputs are in ``data/scenarios.toml``; plant parameters in ``plants/data``.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from emulator.cosim.controllers import LoopDesign, runtime, scenario_data
from emulator.cosim.loop import LoopRun, run_loop
from emulator.cosim.output import split_samples, write_run
from emulator.cosim.plots import Curve, Figure, delay_histogram_png, write_figures

__all__ = [
    "SCENARIOS",
    "crane_forces",
    "crane_steps",
    "half_step_samples",
    "linear_reference",
    "percent_error_l2",
    "percent_error_printed",
    "quadrotor_climb",
    "quadrotor_command",
    "quadrotor_contours",
    "robot_command",
    "robot_path",
]

Array = NDArray[np.float64]
Progress = Callable[[float], None] | None


def percent_error_printed(t: Array, actual: Array, reference: Array, ref_dev: Array) -> float:
    """ε of §5.4 as printed: ``100·∫(a − r)² dt / ∫ δr² dt`` (the printed "norm" has no root).

    Parameters
    ----------
    t : ndarray
        Time grid.
    actual, reference : ndarray
        Nonlinear response and linear response (absolute, ``δx + x̄``).
    ref_dev : ndarray
        Linear response as a deviation ``δx``.
    """
    num = np.trapezoid((actual - reference) ** 2, t)
    den = np.trapezoid(ref_dev**2, t)
    return float(100.0 * num / den) if den > 0 else float("nan")


def percent_error_l2(t: Array, actual: Array, reference: Array, ref_dev: Array) -> float:
    """Same ratio with L2 norms (square roots), as eq. 3.6: ``100·‖a − r‖₂ / ‖δr‖₂``.

    Parameters
    ----------
    t : ndarray
        Time grid, in s (trapezoidal integration).
    actual, reference : ndarray
        Nonlinear response and linear response (absolute, ``δx + x̄``), same unit.
    ref_dev : ndarray
        Linear response as a deviation ``δx``.

    Returns
    -------
    float
        The error in percent; NaN when ``ref_dev`` is identically zero.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 1.0, 11)
    >>> round(percent_error_l2(t, 1.1 * t, t, t), 6)
    10.0
    """
    num = np.sqrt(np.trapezoid((actual - reference) ** 2, t))
    den = np.sqrt(np.trapezoid(ref_dev**2, t))
    return float(100.0 * num / den) if den > 0 else float("nan")


def linear_reference(
    loop: LoopDesign,
    omega_fn: Callable[[float], Array],
    duration_s: float,
    dt_s: float,
    xi_dev_fn: Callable[[float], Array] | None = None,
    delayless: bool = False,
) -> Any:
    """Linear closed loop with ideal delays (e.g. eqs. 5.4 + 5.6): the thesis's reference.

    The controller runtime ticks every ``dt_s`` on ``ψ(t − τ_ψ)`` (sampled, held over the step)
    and its output reaches the plant ``τ_u`` later (delay simulator conventions).

    Parameters
    ----------
    loop : LoopDesign
        The designed loop (linear model, controller parts, delays ``tau_u_s``, ``tau_psi_s``).
    omega_fn : callable
        External command as a deviation, ``t -> δω(t)`` (``t`` in s from the start).
    duration_s : float
        Horizon, in s.
    dt_s : float
        Integration step and controller tick, in s.
    xi_dev_fn : callable, optional
        Disturbance as a deviation ``δξ`` (a signal of :mod:`plants.simulator`
        conventions); ``None``: no disturbance.
    delayless : bool
        Use the delayless controller ``G(s, 1, 1)`` (:func:`~emulator.cosim.controllers.runtime`);
        the plant's delays stay.

    Returns
    -------
    plants.simulator.SimResult
        In deviations ``δx`` from the operating point.
    """
    from plants.sim_linear import LinearPlant
    from plants.simulator import simulate

    ctrl = runtime(loop, dt_s, delayless=delayless)

    def step(t: float, psi_d: Array) -> Array:
        psi = np.asarray(psi_d, dtype=float).reshape(-1)
        return ctrl.step(psi, np.asarray(omega_fn(t), dtype=float)).copy()

    lin = LinearPlant.from_model(loop.lm)
    return simulate(
        lin,
        np.zeros(loop.lm.A.shape[0]),
        duration_s,
        dt_s,
        tau1_s=loop.tau_u_s,
        tau2_s=loop.tau_psi_s,
        controller=step,
        xi_fn=xi_dev_fn,
    )


def quadrotor_command(alpha: Array, d: dict[str, Any]) -> Callable[[float], Array]:
    """``δω(t)`` of §5.4 for amplitudes ``alpha`` (zero for ``t < 0``).

    Parameters
    ----------
    alpha : ndarray, shape (2,)
        Command amplitudes ``α_1, α_2``, in m/s.
    d : dict
        :func:`~emulator.cosim.controllers.scenario_data` (``quad_cmd_coeffs``,
        ``quad_cmd_rates``).

    Returns
    -------
    callable
        ``t -> ndarray([δv_x, δv_z])`` in m/s, ``α (c_0 + Σ_j c_j e^{−r_j t})`` for ``t >= 0``.
    """
    c = [float(v) for v in d["quad_cmd_coeffs"]]
    r = [float(v) for v in d["quad_cmd_rates"]]
    a = np.asarray(alpha, dtype=float)
    zero = np.zeros_like(a)

    def omega(t: float) -> Array:
        if t < 0.0:
            return zero
        return a * (
            c[0] + c[1] * np.exp(-r[0] * t) + c[2] * np.exp(-r[1] * t) + c[3] * np.exp(-r[2] * t)
        )

    return omega


def half_step_samples(sig: Any, duration_s: float, dt_s: float) -> Array:
    """``sig(k·dt/2)`` for ``k = 0 … 2n`` (first batch member), vectorized.

    Parameters
    ----------
    sig : plants.disturbances.SampledSignal
        Linearly interpolated (or held) sampled signal.
    duration_s, dt_s : float
        Horizon and plant step.
    """
    n = round(duration_s / dt_s)
    t = 0.5 * dt_s * np.arange(2 * n + 1)
    ts, v = sig.t_s, sig.values[0]
    if sig.interpolation == "linear":
        return np.stack([np.interp(t, ts, v[:, j]) for j in range(v.shape[1])], axis=1)
    return np.stack([sig(ti)[0] for ti in t])


def _radio(radio: dict[str, float] | None) -> Any:
    """Radio parameters with overrides (e.g. Gilbert-Elliott burst loss), or None (default)."""
    if not radio:
        return None
    from emulator.radio import load_radio_params

    return load_radio_params(**radio)


def _delay_rows(delays: dict[str, Any], tau: tuple[float, float]) -> list[tuple[str, Any, Any]]:
    """Table rows of the measured delays (scheme on: constant e2e; off: age of held values)."""
    rows: list[tuple[str, Any, Any]] = []
    for link, nominal in zip(("uplink", "downlink"), tau, strict=True):
        rep = delays[link]
        if "end_to_end" in rep:
            e2e = rep["end_to_end"]
            rows.append(
                (
                    f"{link} end-to-end delay mean / spread [s]",
                    [e2e.get("mean_s"), e2e.get("spread_s")],
                    f"{nominal:.2f} + constant, constant",
                )
            )
            rows.append((f"{link} incomplete cycles [fraction]", rep["incomplete_fraction"], "-"))
        else:
            age = rep["age_at_use"]
            rows.append(
                (
                    f"{link} delay (age of held value) min / max [s]",
                    [age.get("min_s"), age.get("max_s")],
                    "varies (scheme off)",
                )
            )
    return rows


def _delay_block(run: LoopRun) -> tuple[dict[str, Any], dict[str, Array]]:
    return split_samples(run.delays)


def _run_stats(run: LoopRun) -> dict[str, Any]:
    res = run.result
    return {
        "wall_s": res.wall_s,
        "real_time_factor": run.rtf,
        "timing_s": res.timing_s,
        "counters": run.counters,
        "scheme": "synchronized + DQI (firmware)" if run.scheme else "off (periodic, ZOH)",
    }


def quadrotor_climb(
    out_dir: Path,
    seed: int = 1,
    duration_s: float | None = None,
    scheme: bool = True,
    alpha: tuple[float, float] | None = None,
    beta: tuple[float, float] | None = None,
    write: bool = True,
    progress: Progress = None,
    node_factory: Callable[..., Any] | None = None,
    distance_m: float | None = None,
    radio: dict[str, float] | None = None,
) -> dict[str, Any]:
    """Climbing manoeuvre of §5.4 (Figs 5.1–5.8) end to end.

    Parameters
    ----------
    out_dir : pathlib.Path
        Output folder.
    seed : int
        Seed of the disturbance and of the radio networks.
    duration_s : float, optional
        Horizon (default T_max = 7 s of §5.4).
    scheme : bool
        Transmission scheme on (firmware) or the baseline.
    alpha : (float, float), optional
        Command amplitudes α_1, α_2 (default §5.4: 0.5 m/s).
    beta : (float, float), optional
        Disturbance bounds β_1, β_2 (default the plant file's ``xi_bound`` = 0.1 m/s).
    write : bool
        Write the folder (figures, trace, metrics).
    progress : callable, optional
        Progress callback.
    node_factory : callable, optional
        Plant-side node ``node_factory(cfg, t0_s)`` (default: the emulated firmware; a
        ``BoardNode`` puts a board in the loop), see :func:`~emulator.cosim.loop.run_loop`.
    distance_m : float, optional
        Plant-ground distance (default ``data/scenarios.toml``).
    radio : dict, optional
        Radio parameter overrides (:func:`emulator.radio.load_radio_params` keywords).

    Returns
    -------
    dict
        ``metrics`` (JSON-able), ``table`` (rows metric/ours/thesis), ``out_dir``.
    """
    from emulator.cosim.controllers import quadrotor_loop
    from ground.protocol.node_config import load_node_config
    from plants.disturbances import quadrotor_random_air
    from plants.registry import get_plant

    d = scenario_data()
    cfg = load_node_config("quadrotor")
    loop = quadrotor_loop(cfg)
    T = float(d["quad_duration"]) if duration_s is None else float(duration_s)
    dt = float(d["quad_dt"])
    plant = get_plant("quadrotor")
    a = np.asarray(d["quad_alpha"] if alpha is None else alpha, dtype=float)
    omega = quadrotor_command(a, d)
    xi_sig = quadrotor_random_air(plant.params, seed, T + dt, dt)
    bound = float(plant.params["xi_bound"])
    b = np.full(2, bound) if beta is None else np.asarray(beta, dtype=float)
    xi_sig = xi_sig.scaled(b / bound)
    xi_half = loop.op.xi + half_step_samples(xi_sig, T, dt)
    run = run_loop(
        loop,
        cfg,
        plant,
        loop.op.x,
        omega,
        T,
        dt,
        xi_half_steps=xi_half,
        seed=seed,
        warmup_s=float(d["warmup"]),
        distance_m=float(d["distance"]) if distance_m is None else float(distance_m),
        radio_params=_radio(radio),
        scheme=scheme,
        node_factory=node_factory,
        progress=progress,
    )
    ref = linear_reference(loop, omega, T, dt, lambda t: xi_sig(t)[0])
    res = run.result
    x_lin = ref.x + loop.op.x
    eps = {}
    for name, i in (("eps1_vx", 1), ("eps2_vz", 2)):
        eps[f"{name}_printed_pct"] = percent_error_printed(
            res.t, res.x[:, i], x_lin[:, i], ref.x[:, i]
        )
        eps[f"{name}_l2_pct"] = percent_error_l2(res.t, res.x[:, i], x_lin[:, i], ref.x[:, i])
    delays, delay_arrays = _delay_block(run)
    metrics = {
        "scenario": "quadrotor-climb",
        "thesis": "§5.4, Figs 5.1-5.8",
        "seed": seed,
        "duration_s": T,
        "dt_s": dt,
        "alpha_m_s": a.tolist(),
        "beta_m_s": b.tolist(),
        "controller": loop.info,
        **eps,
        "vx_final_m_s": float(res.x[-1, 1]),
        "vz_final_m_s": float(res.x[-1, 2]),
        "voltage_range_V": [float(res.u_applied.min()), float(res.u_applied.max())],
        "max_abs_vx_error_vs_linear_m_s": float(np.abs(res.x[:, 1] - x_lin[:, 1]).max()),
        "max_abs_vz_error_vs_linear_m_s": float(np.abs(res.x[:, 2] - x_lin[:, 2]).max()),
        "delays": delays,
        "run": _run_stats(run),
    }
    table = [
        ("eps1 (vx, printed def.) [%]", eps["eps1_vx_printed_pct"], "small (Figs 5.9, no number)"),
        ("eps2 (vz, printed def.) [%]", eps["eps2_vz_printed_pct"], "small (Figs 5.10, no number)"),
        (
            "voltages V_f, V_r [V]",
            metrics["voltage_range_V"],
            "'appropriately bounded' (Figs 5.1-5.2)",
        ),
        *_delay_rows(delays, (loop.tau_psi_s, loop.tau_u_s)),
    ]
    if write:
        out_dir.mkdir(parents=True, exist_ok=True)
        _quadrotor_figures(out_dir, res, x_lin, run)
        delay_histogram_png(
            {k: v for k, v in delay_arrays.items() if k.endswith("end_to_end_s")},
            out_dir / "delays.png",
            "Measured end-to-end delays (uplink psi, downlink commands)",
        )
        arrays = {
            "t": res.t,
            "x": res.x,
            "u_applied": res.u_applied,
            "xi": res.xi,
            "x_linear": x_lin,
            "t_ground": run.t_ground,
            "psi_r": run.psi_r,
            "u_cmd": run.u_cmd,
            "omega": run.omega,
            **delay_arrays,
        }
        cols = {"t_s": res.t}
        for i, n in enumerate(plant.state_names):
            cols[n] = res.x[:, i]
            cols[f"{n}_linear"] = x_lin[:, i]
        for i, n in enumerate(plant.input_names):
            cols[n] = res.u_applied[:, i]
        for i, n in enumerate(plant.disturbance_names):
            cols[n] = res.xi[:, i]
        write_run(out_dir, metrics, arrays, cols)
    return {"metrics": metrics, "table": table, "out_dir": str(out_dir)}


def _quadrotor_figures(out_dir: Path, res: Any, x_lin: Array, run: LoopRun) -> None:
    t = res.t
    lin = "linear closed loop"
    nl = "nonlinear, co-simulated"
    figs = [
        Figure(
            "fig5_1_V_f",
            "Fig. 5.1 Voltage supply of the front motors",
            "V_f [V]",
            [Curve(t, res.u_applied[:, 0], nl)],
        ),
        Figure(
            "fig5_2_V_r",
            "Fig. 5.2 Voltage supply of the rear motors",
            "V_r [V]",
            [Curve(t, res.u_applied[:, 1], nl)],
        ),
        Figure(
            "fig5_3_theta",
            "Fig. 5.3 Pitch angle",
            "theta [rad]",
            [Curve(t, res.x[:, 0], nl), Curve(t, x_lin[:, 0], lin, ":")],
        ),
        Figure(
            "fig5_4_vx",
            "Fig. 5.4 Horizontal velocity vs model response",
            "v_x [m/s]",
            [Curve(t, res.x[:, 1], nl), Curve(t, x_lin[:, 1], lin, ":")],
        ),
        Figure(
            "fig5_5_vz",
            "Fig. 5.5 Vertical velocity vs model response",
            "v_z [m/s]",
            [Curve(t, res.x[:, 2], nl), Curve(t, x_lin[:, 2], lin, ":")],
        ),
        Figure(
            "fig5_6_q",
            "Fig. 5.6 Pitch rate",
            "q [rad/s]",
            [Curve(t, res.x[:, 3], nl), Curve(t, x_lin[:, 3], lin, ":")],
        ),
        Figure(
            "fig5_7_omega_f",
            "Fig. 5.7 Angular velocity of the front motors",
            "omega_f [rad/s]",
            [Curve(t, res.x[:, 4], nl), Curve(t, x_lin[:, 4], lin, ":")],
        ),
        Figure(
            "fig5_8_omega_r",
            "Fig. 5.8 Angular velocity of the rear motors",
            "omega_r [rad/s]",
            [Curve(t, res.x[:, 5], nl), Curve(t, x_lin[:, 5], lin, ":")],
        ),
    ]
    write_figures(figs, out_dir)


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
    seed: int = 1,
    duration_s: float | None = None,
    scheme: bool = True,
    compare_delayless: bool = False,
    compare_zoh: bool = False,
    write: bool = True,
    progress: Progress = None,
    node_factory: Callable[..., Any] | None = None,
    distance_m: float | None = None,
    radio: dict[str, float] | None = None,
) -> dict[str, Any]:
    """Step commands of §3.2.11 (Figs 3.5–3.10), nonlinear vs linear closed loop.

    Parameters
    ----------
    out_dir : pathlib.Path
        Output folder.
    seed : int
        Seed of the radio networks.
    duration_s : float, optional
        Horizon (default τ_max = 30 s of §3.2.11).
    scheme : bool
        Transmission scheme on (firmware) or the baseline.
    compare_delayless : bool
        Also run the delayless controller ``G(s, 1, 1)`` and compare (§3.2.11).
    compare_zoh : bool
        Also run ZOH reconstruction at both ends (controller designed for its delays) and
        compare the variation ranges of the accelerations and actuator forces (§3.2.11).
    write : bool
        Write the folder.
    progress : callable, optional
        Progress callback.
    node_factory : callable, optional
        Plant-side node of the main run (see :func:`quadrotor_climb`).
    distance_m, radio : optional
        As in :func:`quadrotor_climb`.

    Returns
    -------
    dict
        ``metrics``, ``table``, ``out_dir``.
    """
    from emulator.cosim.controllers import crane_loop
    from ground.protocol.node_config import load_node_config
    from plants.crane.accuracy import norm_ratio_percent
    from plants.registry import get_plant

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

    common = {
        "seed": seed,
        "warmup_s": float(d["warmup"]),
        "distance_m": float(d["distance"]) if distance_m is None else float(distance_m),
        "radio_params": _radio(radio),
        "scheme": scheme,
    }
    run = run_loop(
        loop,
        cfg,
        plant,
        loop.op.x,
        omega,
        T,
        dt,
        progress=progress,
        node_factory=node_factory,
        **common,
    )
    ref = linear_reference(loop, omega, T, dt)
    res = run.result
    y_nl = run.y
    y_lin = ref.y + loop.op.y
    p36 = norm_ratio_percent(y_nl, ref.y, loop.op.y, res.t)
    # Tracking error against the designed response: the linear loop with ideal delays.
    delays, delay_arrays = _delay_block(run)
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
        "run": _run_stats(run),
    }
    table = [
        ("p(3.6) y1 nonlinear vs linear [%]", float(p36[0]), "'almost visually identical'"),
        ("p(3.6) y2 nonlinear vs linear [%]", float(p36[1]), "'almost visually identical'"),
        ("p(3.6) y3 nonlinear vs linear [%]", float(p36[2]), "'almost visually identical'"),
        *_delay_rows(delays, (loop.tau_psi_s, loop.tau_u_s)),
    ]
    if compare_delayless:
        metrics["delayless"] = _crane_delayless(
            loop, cfg, plant, omega, T, dt, common, ref, y_nl, res.t, table
        )
    if compare_zoh:
        metrics["zoh"] = _crane_zoh(cfg, plant, omega, T, dt, common, res, forces, table)
    if write:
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
        delay_histogram_png(
            {k: v for k, v in delay_arrays.items() if k.endswith("end_to_end_s")},
            out_dir / "delays.png",
            "Measured end-to-end delays (uplink psi, downlink commands)",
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
    return {"metrics": metrics, "table": table, "out_dir": str(out_dir)}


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


def quadrotor_contours(
    out_dir: Path,
    seed: int = 1,
    duration_s: float | None = None,
    scheme: bool = True,
    write: bool = True,
    progress: Progress = None,
) -> dict[str, Any]:
    """ε_1, ε_2 contour maps of §5.4 (Figs 5.9–5.12) on small grids (``data/scenarios.toml``).

    Figs 5.9–5.10: α = (0.5, 0.5) m/s, β_1, β_2 over ``quad_beta_grid``; Figs 5.11–5.12: β = 0,
    α_1, α_2 over ``quad_alpha_grid``. Each grid point is a full co-simulation of
    :func:`quadrotor_climb` (same seed), so the grids are kept small.

    Parameters
    ----------
    out_dir : pathlib.Path
        Output folder (``metrics.json`` and one contour PNG per map and output).
    seed : int
        Seed of the disturbance and of the radio networks, the same at every grid point.
    duration_s : float, optional
        Horizon of each run (default that of :func:`quadrotor_climb`).
    scheme : bool
        Transmission scheme on (firmware) or the baseline.
    write : bool
        Write the folder; the runs themselves never write.
    progress : callable, optional
        Called with the number of grid points done (float) after each run.

    Returns
    -------
    dict
        ``metrics`` (JSON-able: the ε maps in percent, rows the second coordinate), ``table``
        (rows metric/ours/thesis), ``out_dir``.
    """
    from emulator.cosim.plots import contour_png

    d = scenario_data()
    a0 = tuple(float(v) for v in d["quad_alpha"])
    grids = {
        "beta": [float(v) for v in d["quad_beta_grid"]],
        "alpha": [float(v) for v in d["quad_alpha_grid"]],
    }
    maps: dict[str, Any] = {}
    n_done = 0
    for kind, g in grids.items():
        e1 = np.zeros((len(g), len(g)))
        e2 = np.zeros_like(e1)
        for i, v2 in enumerate(g):
            for j, v1 in enumerate(g):
                kw = {"beta": (v1, v2)} if kind == "beta" else {"alpha": (v1, v2), "beta": (0, 0)}
                if kind == "beta":
                    kw["alpha"] = a0
                m = quadrotor_climb(
                    out_dir, seed=seed, duration_s=duration_s, scheme=scheme, write=False, **kw
                )["metrics"]
                e1[i, j] = m["eps1_vx_printed_pct"]
                e2[i, j] = m["eps2_vz_printed_pct"]
                n_done += 1
                if progress is not None:
                    progress(float(n_done))
        maps[kind] = {
            "grid_m_s": g,
            "eps1_printed_pct": e1.tolist(),
            "eps2_printed_pct": e2.tolist(),
        }
    metrics = {
        "scenario": "quadrotor-contours",
        "thesis": "§5.4, Figs 5.9-5.12",
        "seed": seed,
        "maps": maps,
        "note": "rows: second coordinate (beta_2 or alpha_2), columns: first (beta_1 or alpha_1)",
        "run": {"real_time_factor": float("nan")},
    }
    table = [
        (
            "max eps1, beta grid (alpha = 0.5) [%]",
            float(np.max(maps["beta"]["eps1_printed_pct"])),
            "Fig. 5.9 (no number)",
        ),
        (
            "max eps2, beta grid (alpha = 0.5) [%]",
            float(np.max(maps["beta"]["eps2_printed_pct"])),
            "Fig. 5.10 (no number)",
        ),
        (
            "max eps1, alpha grid (beta = 0) [%]",
            float(np.max(maps["alpha"]["eps1_printed_pct"])),
            "Fig. 5.11 (no number)",
        ),
        (
            "max eps2, alpha grid (beta = 0) [%]",
            float(np.max(maps["alpha"]["eps2_printed_pct"])),
            "Fig. 5.12 (no number)",
        ),
    ]
    if write:
        import json

        out_dir.mkdir(parents=True, exist_ok=True)
        figs = (
            (
                "fig5_9_eps1_beta",
                "beta",
                "eps1_printed_pct",
                "Fig. 5.9 eps1 (v_x) [%], alpha = 0.5",
            ),
            (
                "fig5_10_eps2_beta",
                "beta",
                "eps2_printed_pct",
                "Fig. 5.10 eps2 (v_z) [%], alpha = 0.5",
            ),
            (
                "fig5_11_eps1_alpha",
                "alpha",
                "eps1_printed_pct",
                "Fig. 5.11 eps1 (v_x) [%], beta = 0",
            ),
            (
                "fig5_12_eps2_alpha",
                "alpha",
                "eps2_printed_pct",
                "Fig. 5.12 eps2 (v_z) [%], beta = 0",
            ),
        )
        for name, kind, key, title in figs:
            g = np.asarray(maps[kind]["grid_m_s"])
            z = np.asarray(maps[kind][key])
            contour_png(
                g, g, z, f"{kind}_1 [m/s]", f"{kind}_2 [m/s]", title, out_dir / f"{name}.png"
            )
        (out_dir / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    return {"metrics": metrics, "table": table, "out_dir": str(out_dir)}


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
    from emulator.cosim.controllers import crane_loop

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
        den = np.ones(1)
        for ti in T_all[i]:
            den = np.polymul(den, [float(ti), 1.0])
        out[:, i] = control.forced_response(control.tf([1.0], den), T=t, U=w[:, i]).outputs
    shift = round(loop.tau_u_s / (t[1] - t[0]))
    delayed = np.zeros_like(out)
    delayed[shift:] = out[: out.shape[0] - shift]
    return delayed


def robot_path(
    out_dir: Path,
    path: str = "meander",
    seed: int = 1,
    duration_s: float | None = None,
    scheme: bool = True,
    write: bool = True,
    progress: Progress = None,
    node_factory: Callable[..., Any] | None = None,
    distance_m: float | None = None,
    radio: dict[str, float] | None = None,
) -> dict[str, Any]:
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
    path : str
        ``"meander"`` or ``"spiral"`` (:func:`robot_command`).
    seed : int
        Seed of the random forces and of the radio networks.
    duration_s : float, optional
        Horizon (default ``robot_<path>_duration`` of ``data/scenarios.toml``).
    scheme : bool
        Transmission scheme on (firmware) or the baseline.
    write : bool
        Write the folder (figures, trace, metrics).
    progress : callable, optional
        Progress callback.
    node_factory : callable, optional
        Plant-side node ``node_factory(cfg, t0_s)`` (see :func:`quadrotor_climb`).
    distance_m : float, optional
        Plant-ground distance in m (default ``data/scenarios.toml``).
    radio : dict, optional
        Radio parameter overrides (:func:`emulator.radio.load_radio_params` keywords).

    Returns
    -------
    dict
        ``metrics`` (JSON-able), ``table`` (rows metric/ours/thesis), ``out_dir``.

    Raises
    ------
    ValueError
        For an unknown ``path``.
    """
    from emulator.cosim.controllers import robot_loop
    from ground.protocol.node_config import load_node_config
    from plants.disturbances import robot_random_forces
    from plants.registry import get_plant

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
        loop,
        cfg,
        plant,
        loop.op.x,
        omega,
        T,
        dt,
        xi_half_steps=xi_half,
        seed=seed,
        warmup_s=float(d["warmup"]),
        distance_m=float(d["distance"]) if distance_m is None else float(distance_m),
        radio_params=_radio(radio),
        scheme=scheme,
        node_factory=node_factory,
        progress=progress,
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
    delays, delay_arrays = _delay_block(run)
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
        "run": _run_stats(run),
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
        *_delay_rows(delays, (loop.tau_psi_s, loop.tau_u_s)),
    ]
    if write:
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
    return {"metrics": metrics, "table": table, "out_dir": str(out_dir)}


#: CLI name → scenario function.
SCENARIOS: dict[str, Callable[..., dict[str, Any]]] = {
    "quadrotor-climb": quadrotor_climb,
    "crane-steps": crane_steps,
    "quadrotor-contours": quadrotor_contours,
    "robot-meander": lambda out_dir, **kw: robot_path(out_dir, "meander", **kw),
    "robot-spiral": lambda out_dir, **kw: robot_path(out_dir, "spiral", **kw),
    "pmsm-speed": lambda out_dir, **kw: _pmsm_speed(out_dir, **kw),
}


def _pmsm_speed(out_dir: Path, **kw: Any) -> dict[str, Any]:
    # emulator.cosim.pmsm uses this module's helpers: imported at call time
    from emulator.cosim.pmsm import pmsm_speed

    return pmsm_speed(out_dir, **kw)
