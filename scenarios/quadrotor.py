"""Quadrotor scenarios of §5.4: the climbing manoeuvre (Figs 5.1–5.8) and the ε contour maps
(Figs 5.9–5.12).

The climb runs the nonlinear quadrotor in the loop with the emulated firmware, the two radio
networks and the ground node, and compares it with the linear closed loop of the thesis
(:func:`scenarios.common.linear_reference`): command ``δω_i = α_i(1 − 2e^{−5t} + 9e^{−10t/3} −
8e^{−5t/2})``, random air velocities of §5.4, ε_1, ε_2 of §5.4. Inputs in
``data/scenarios.toml``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from emulator.cosim.loop import LoopRun, factory_verifies_signatures, run_loop
from emulator.cosim.output import write_run
from emulator.cosim.plots import Curve, Figure, write_figures
from scenarios.common import (
    delay_block,
    delay_histogram,
    delay_rows,
    half_step_samples,
    linear_reference,
    loop_kwargs,
    percent_error_l2,
    percent_error_printed,
    result,
    run_stats,
)
from scenarios.controllers import scenario_data
from scenarios.estimation import (
    command_floor_ticks,
    estimation_metrics,
    estimator_stage,
    ge_link,
    noisy_factory,
    sensor_model,
)
from scenarios.maps import climb_j_tilde, plant_step_s, tracking_windows, with_link_timing
from scenarios.registry import ScenarioOptions, ScenarioResult

__all__ = ["CLIMB_NODES", "quadrotor_climb", "quadrotor_command", "quadrotor_contours"]

Array = NDArray[np.float64]

#: ``--groups`` of the climb: the plant-side node description and the gain set designed for its
#: delays (:data:`scenarios.controllers.QUAD_GAINS`). ``signal``: the thesis layout, one signal
#: per slot (τ1 = 0.09 s, τ2 = 0.21 s); ``one``: each direction's signals in one slot group
#: (issue 16, τ1 = τ2 = 0.06 s), with the gains of the §5.3.2 procedure run for those delays.
CLIMB_NODES: dict[str, tuple[str, str]] = {
    "signal": ("quadrotor", "thesis"),
    "one": ("quadrotor-grouped", "grouped"),
}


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


def quadrotor_climb(
    out_dir: Path,
    opts: ScenarioOptions,
    /,
    *,
    alpha: Sequence[float] | None = None,
    beta: Sequence[float] | None = None,
    sensor_noise: float | None = None,
    quantize: bool = False,
    link: str | None = None,
    estimator: str | None = None,
    groups: str | None = None,
    slot_s: float | None = None,
    repeats: float | None = None,
) -> ScenarioResult:
    """Climbing manoeuvre of §5.4 (Figs 5.1–5.8) end to end.

    Parameters
    ----------
    out_dir : pathlib.Path
        Output folder.
    opts : ScenarioOptions
        Common options (``duration_s`` default T_max = 7 s of §5.4).
    alpha : (float, float), optional
        Command amplitudes α_1, α_2 (default §5.4: 0.5 m/s).
    beta : (float, float), optional
        Disturbance bounds β_1, β_2 (default the plant file's ``xi_bound`` = 0.1 m/s).
    sensor_noise : float, optional
        Sensor noise σ in percent of each signal's ADC full scale, on the plant side
        (:mod:`emulator.node.sensors`, seeded with the scenario seed); default: the node
        description's ``sigma`` (0).
    quantize : bool
        Quantize the sensor values with the ADC step (``scale``).
    link : str, optional
        ``"ge:LOSS:BURST"``: Gilbert–Elliott loss on both links (stationary loss LOSS in [0, 1),
        mean burst BURST >= 1 transmissions, :func:`ge_link`); default: the radio as set.
    estimator : str, optional
        ``"none"``, ``"kf"`` or ``"ukf"`` (:mod:`ground.node.estimation`); default: the node
        description's ``estimator``.
    groups : str, optional
        Slot groups of the plant-side node (:data:`CLIMB_NODES`): ``"signal"`` (default, the
        thesis layout) or ``"one"`` (``firmware/config/quadrotor-grouped.toml`` and its own
        controller gains). The emulated firmware only: a board bridge (``node_factory``) runs
        the image of its own description.
    slot_s : float, optional
        T_s, in s, instead of the node description's; with the scheme on only the
        description's own value (the emulated firmware has T_s and r_p compiled in), so another
        value needs ``scheme`` off
        (:func:`scenarios.common.with_link_timing`): the delays τ = 3(n_g + 1)T_s change and the
        controller's delay basis with them (the gains stay those of ``groups``); the plant step
        is then the node tick T_s/r_p, or its largest divisor that divides the random air's
        hold (:func:`scenarios.maps.plant_step_s`), also the linear reference's tick.
    repeats : float, optional
        r_p (an integer >= 2) instead of the node description's; as ``slot_s``.

    Returns
    -------
    ScenarioResult
        ``metrics`` (JSON-able), ``table`` (rows metric/ours/thesis), ``out_dir``.

    Raises
    ------
    ValueError
        For an unknown ``groups``, or ``groups="one"`` with a board in the loop.
    """
    from ground.protocol.node_config import load_node_config
    from plants.disturbances import quadrotor_random_air
    from plants.registry import get_plant
    from scenarios.controllers import quadrotor_loop

    seed, duration_s = opts.seed, opts.duration_s
    d = scenario_data()
    layout = "signal" if groups is None else groups
    if layout not in CLIMB_NODES:
        raise ValueError(f"--groups must be one of {', '.join(CLIMB_NODES)}, not {layout!r}")
    if layout != "signal" and opts.node_factory is not None:
        raise ValueError("--groups one runs the emulated firmware only (not a board image)")
    node_name, gains = CLIMB_NODES[layout]
    cfg = load_node_config(node_name)
    retimed = slot_s is not None or repeats is not None
    if retimed:
        if opts.node_factory is not None:
            raise ValueError("--slot-s and --repeats run the emulated firmware only")
        own = cfg
        cfg = with_link_timing(cfg, slot_s, repeats)
        if opts.scheme and (cfg.slot_s, cfg.repeats) != (own.slot_s, own.repeats):
            # The emulated firmware is the host build of firmware/app for the node description:
            # T_s and r_p are compile-time constants of it (WNC_APP_SLOT_TICKS, _REPEATS), so a
            # plant side at another timing would not be the firmware that `make build` made.
            raise ValueError(
                f"--slot-s/--repeats: the emulated firmware is built for T_s = {own.slot_s:g} s, "
                f"r_p = {own.repeats} (firmware/config/{node_name}.toml); another timing runs "
                "with --no-scheme (the baseline) only"
            )
    loop = quadrotor_loop(cfg, gains)
    T = float(d["quad_duration"]) if duration_s is None else float(duration_s)
    plant = get_plant("quadrotor")
    # the plant step is the node tick (actuators change only at ticks; data file: quad_dt), or
    # a divisor of it that also divides the random air's hold
    hold_s = float(plant.params["xi_hold"])
    dt = plant_step_s(cfg.sub_s, hold_s, cfg.tick_hz) if retimed else float(d["quad_dt"])
    a = np.asarray(d["quad_alpha"] if alpha is None else alpha, dtype=float)
    omega = quadrotor_command(a, d)
    xi_sig = quadrotor_random_air(plant.params, seed, T + dt, dt)
    bound = float(plant.params["xi_bound"])
    b = np.full(2, bound) if beta is None else np.asarray(beta, dtype=float)
    xi_sig = xi_sig.scaled(b / bound)
    xi_half = loop.op.xi + half_step_samples(xi_sig, T, dt)
    kind = cfg.estimator if estimator is None else estimator
    sigma, qstep = sensor_model(cfg, sensor_noise, quantize)
    if not opts.scheme and (any(sigma) or any(qstep)):
        raise ValueError(
            "--sensor-noise and --quantize need the transmission scheme (the firmware)"
        )
    if link is not None:
        opts = replace(opts, radio={**(opts.radio or {}), **ge_link(link)})
    kwargs = loop_kwargs(opts, d)
    if any(sigma) or any(qstep):
        kwargs["node_factory"] = noisy_factory(kwargs["node_factory"], cfg, sigma, qstep, seed)
    stage = estimator_stage(
        kind,
        cfg,
        loop.lm,
        xi_bound=b,
        plant=plant,
        sigma=sigma,
        quant_step=qstep,
        floor_ticks=command_floor_ticks(
            cfg,
            kwargs["radio_params"],
            kwargs.get("key") is not None
            and factory_verifies_signatures(kwargs.get("node_factory")),
        ),
    )
    run = run_loop(
        loop, cfg, plant, loop.op.x, omega, T, dt, xi_half_steps=xi_half, estimator=stage, **kwargs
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
    delays, delay_arrays = delay_block(run)
    # Tracking: the velocities against the command itself (trim + δω), which the decoupled
    # loop follows through h_i and τ1; with α = 0 it is the disturbance's effect alone.
    cmd = np.array([omega(float(t)) for t in res.t])
    track = res.x[:, 1:3] - loop.op.x[1:3] - cmd
    dv0 = ref.x[:, 1:3] if not np.any(b) else _velocities_without_air(cfg, gains, tuple(a), T, dt)
    metrics = {
        "scenario": "quadrotor-climb",
        "thesis": "§5.4, Figs 5.1-5.8",
        "node": cfg.node_name,
        "groups": layout,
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
        "tracking_rms_error_m_s": np.sqrt(np.mean(track**2, axis=0)).tolist(),
        "tracking_max_abs_error_m_s": tracking_windows(res.t, track, T),
        "link_timing": {"slot_s": cfg.slot_s, "repeats": cfg.repeats},
        "J_tilde_pct": climb_j_tilde(res.t, res.x[:, 1:3], dv0, loop.op.x[1:3]),
        "delays": delays,
        "run": run_stats(run),
        **estimation_metrics(res, x_lin, delays, kind, stage, sensor_noise, quantize, link),
    }
    table = [
        ("eps1 (vx, printed def.) [%]", eps["eps1_vx_printed_pct"], "small (Figs 5.9, no number)"),
        ("eps2 (vz, printed def.) [%]", eps["eps2_vz_printed_pct"], "small (Figs 5.10, no number)"),
        (
            "voltages V_f, V_r [V]",
            metrics["voltage_range_V"],
            "'appropriately bounded' (Figs 5.1-5.2)",
        ),
        *delay_rows(delays, (loop.tau_psi_s, loop.tau_u_s)),
        (
            f"v_x / v_z rms error vs linear [m/s] ({kind})",
            [metrics["vx_rms_err"], metrics["vz_rms_err"]],
            "-",
        ),
    ]
    if opts.write:
        out_dir.mkdir(parents=True, exist_ok=True)
        _quadrotor_figures(out_dir, res, x_lin, run)
        delay_histogram(
            out_dir, delay_arrays, "uplink psi, downlink commands", (loop.tau_psi_s, loop.tau_u_s)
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
    return result(metrics, table, out_dir)


@lru_cache(maxsize=16)
def _velocities_without_air(
    cfg: Any, gains: str, alpha: tuple[float, ...], duration_s: float, dt_s: float
) -> Array:
    """``δv_x, δv_z`` of the linear loop without disturbance (J̃'s reference, §6.4.1).

    It depends on the loop, the command and the time grid only, not on the seed or β: cached,
    so a sweep over seeds, disturbances or links computes it once per worker.
    """
    from scenarios.controllers import quadrotor_loop

    loop = quadrotor_loop(cfg, gains)
    omega = quadrotor_command(np.asarray(alpha), scenario_data())
    dv = linear_reference(loop, omega, duration_s, dt_s).x[:, 1:3].copy()
    dv.flags.writeable = False
    return dv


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


def quadrotor_contours(out_dir: Path, opts: ScenarioOptions, /) -> ScenarioResult:
    """ε_1, ε_2 contour maps of §5.4 (Figs 5.9–5.12) on small grids (``data/scenarios.toml``).

    Figs 5.9–5.10: α = (0.5, 0.5) m/s, β_1, β_2 over ``quad_beta_grid``; Figs 5.11–5.12: β = 0,
    α_1, α_2 over ``quad_alpha_grid``. Each grid point is a full co-simulation of
    :func:`quadrotor_climb` (same seed), so the grids are kept small.

    Parameters
    ----------
    out_dir : pathlib.Path
        Output folder (``metrics.json`` and one contour PNG per map and output).
    opts : ScenarioOptions
        Common options, the same at every grid point (``duration_s``: the horizon of each run);
        ``write`` writes the folder, the runs themselves never write; ``progress`` is called
        with the number of grid points done (float) after each run.

    Returns
    -------
    ScenarioResult
        ``metrics`` (JSON-able: the ε maps in percent, rows the second coordinate), ``table``
        (rows metric/ours/thesis), ``out_dir``.
    """
    from dataclasses import replace

    from emulator.cosim.plots import contour_png

    seed, progress = opts.seed, opts.progress
    point = replace(opts, write=False, progress=None)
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
                kw: dict[str, tuple[float, ...]] = (
                    {"beta": (v1, v2)} if kind == "beta" else {"alpha": (v1, v2), "beta": (0, 0)}
                )
                if kind == "beta":
                    kw["alpha"] = a0
                m = quadrotor_climb(out_dir, point, alpha=kw["alpha"], beta=kw["beta"]).metrics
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
    if opts.write:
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
            grid = np.asarray(maps[kind]["grid_m_s"], dtype=float)
            z = np.asarray(maps[kind][key])
            contour_png(
                grid, grid, z, f"{kind}_1 [m/s]", f"{kind}_2 [m/s]", title, out_dir / f"{name}.png"
            )
        (out_dir / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    return result(metrics, table, out_dir)
