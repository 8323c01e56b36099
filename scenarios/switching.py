"""Stepwise safe switching of the quadrotor, thesis §6.5.3.2 (Figs 6.6–6.13), co-simulated.

The climb ``ρ_0 → ρ_1 → ρ_2`` runs with the switching supervisor in the ground node
(:class:`~ground.controller.switching.supervisor.SwitchingSupervisor`: ``C(χ̄_1)`` for the first
leg, ``C(χ̄_2)`` for the second, switch after ``t_s`` of the settling-time equation) and, for
comparison, as one step ``ρ_0 → ρ_2`` with ``C(χ̄_1)`` only; both through the emulated firmware
and the two radio networks. ``J̃`` (eq. 6.17c) compares each run with its linear reference: the
linear closed loop of the active controller for each leg, started at the trim the leg starts
from (command 6.23), chained at the leg starts. The ``ε_s = 0.05`` variant repeats the switching
run with the shorter waiting time. Inputs in ``data/switching.toml`` and the bank file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from scenarios.registry import ScenarioOptions, ScenarioResult

__all__ = ["DATA_PATH", "areas_png", "quadrotor_switching", "switching_data"]

Array = NDArray[np.float64]

#: Scenario inputs (value/unit/source tables).
DATA_PATH = Path(__file__).resolve().parent / "data" / "switching.toml"


def switching_data() -> dict[str, Any]:
    """The inputs of ``data/switching.toml`` as ``{key: value}``."""
    from ground.controller.controller_file import load_design_data

    return load_design_data("switching-scenario", DATA_PATH)


class _SupervisedLoop:
    """The :class:`~emulator.cosim.loop.GroundLoop` of a supervised run: the supervisor is the
    controller; the node works around ``χ̄_1``."""

    def __init__(self, sup: Any, psi_bar: Array, u_bar: Array) -> None:
        self._sup, self._psi, self._u = sup, psi_bar, u_bar

    @property
    def psi_bar(self) -> Array:
        return self._psi

    @property
    def u_bar(self) -> Array:
        return self._u

    def controller(self, dt_s: float, delayless: bool = False) -> Any:
        if delayless or abs(dt_s - self._sup.dt_s) > 1e-12:
            raise ValueError("the supervisor ticks at the node tick and has no delayless variant")
        return self._sup


def _settling(t: Array, y: Array, eps: float) -> list[float]:
    """Per output: time after ``t[0]`` from which ``|y − y(end)| ≤ eps·|y(end) − y(t0)|``."""
    out = []
    for i in range(y.shape[1]):
        band = eps * abs(y[-1, i] - y[0, i])
        idx = np.nonzero(np.abs(y[:, i] - y[-1, i]) > band)[0]
        out.append(float(t[min(idx[-1] + 1, t.size - 1)] - t[0]) if idx.size else 0.0)
    return out


def _reference(bank: Any, events: list[Any], t: Array, t_rel: float, y0: Array) -> Array:
    """Chained linear reference on the plant grid ``t`` (s since the release)."""
    from ground.controller.switching.transition import simulate_transitions

    ctrl = {p.name: p.controller for p in bank.points}
    dt = float(t[1] - t[0])
    ref = np.broadcast_to(y0, (t.size, y0.size)).copy()
    for ev in (e for e in events if e.kind == "step"):
        c = ctrl[ev.detail["controller"]]
        k0 = int(np.searchsorted(t, ev.t_s - t_rel - 1e-9))
        n = t.size - 1 - k0
        if n <= 0:
            continue
        tr = simulate_transitions(
            c, ev.detail["from"], [ev.detail["to"]], n * dt, dt_s=dt, nonlinear=False
        )
        ref[k0:] = tr.dy[0] + c.y_bar
    return ref


def _run(
    bank: Any,
    plan: Any,
    t_wait_s: float,
    opts: ScenarioOptions,
    main: bool,
    delayless: bool = False,
    gains: Array | None = None,
) -> dict[str, Any]:
    """One supervised co-simulation; its trajectories, events and costs (``gains``: the Dryden
    multipliers ``g̃`` of the disturbance on the plant from the release on, §6.5.3.3)."""
    from emulator.cosim.loop import run_loop
    from ground.controller.switching.bank import switching_settings
    from ground.controller.switching.costs import StepPair, costs
    from ground.controller.switching.supervisor import SwitchingSupervisor
    from ground.controller.switching.transition import nonlinear_equilibrium, unit_step_responses
    from ground.protocol.node_config import load_node_config
    from plants.registry import get_plant
    from scenarios.common import loop_kwargs
    from scenarios.controllers import scenario_data

    d, sd = scenario_data(), switching_data()
    cfg = load_node_config("quadrotor")
    plant = get_plant("quadrotor")
    dt = float(bank.settings["dt"])
    if abs(dt - cfg.sub_s) > 1e-12:
        raise ValueError("the bank's dt must be the node tick T_s / r_p")
    start = {p.name: p.controller for p in bank.points}[plan.points[0]]
    c1 = bank.points[0].controller
    y0 = np.asarray(plan.trims[0].y, dtype=float)
    _, G0 = unit_step_responses(start, 0, dt)
    x0 = nonlinear_equilibrium(plant, start, G0 @ (y0 - start.y_bar))
    sup = SwitchingSupervisor(
        bank,
        dt,
        t_wait_s,
        y0,
        psi_bar_node=c1.op.psi,
        u_bar_node=c1.op.u,
        start=plan.points[0],
        bumpless_tau_s=float(switching_settings()["bumpless_tau"]),
        delayless=delayless,
    )
    kw = loop_kwargs(opts, d, node=main)
    t_rel = float(kw["warmup_s"])
    sup.execute(plan, t_rel)
    T = float(sd["duration"]) if opts.duration_s is None else float(opts.duration_s)
    loop = _SupervisedLoop(sup, c1.op.psi, c1.op.u)
    zero = np.zeros(2)
    if gains is not None and np.any(gains != 0.0):
        from plants.disturbances import quadrotor_dryden
        from scenarios.common import half_step_samples

        sig = quadrotor_dryden(plant.params, opts.seed, T + dt, dt, gains=gains.tolist())
        kw["xi_half_steps"] = c1.op.xi + half_step_samples(sig, T, dt)
    run = run_loop(loop, cfg, plant, x0, lambda t: zero, T, dt, supervisor=sup, **kw)
    res = run.result
    y = np.asarray(run.y, dtype=float)
    ref = _reference(bank, sup.events, res.t, t_rel, y0)
    steps = [e for e in sup.events if e.kind == "step"]
    k0 = int(np.searchsorted(res.t, steps[0].t_s - t_rel - 1e-9)) if steps else 0
    pair = StepPair(res.t[k0:], y[k0:], ref[k0:], np.zeros(2))
    c = costs(pair, float(bank.settings["mu"]))
    cycle_s = cfg.downlink_cycle_s()  # groups counted
    sw = [s - 0.0 for s in sup.switch_times]  # timeline s (power-up at 0)
    on_boundary = all(abs(s / cycle_s - round(s / cycle_s)) < 1e-6 for s in sw)
    settled = [e.detail["rho_star"] for e in sup.events if e.kind in ("settled", "arrived")]
    return {
        "run": run,
        "y_ref": ref,
        "costs": c,
        "events": [e.to_json() for e in sup.events],
        "switch_times_s": [s - t_rel for s in sw],
        "switches_at_cycle_starts": on_boundary,
        "rho_star": settled,
        "settling_s": _settling(res.t[k0:], y[k0:], float(bank.settings["eps_s"])),
        "t_wait_s": t_wait_s,
    }


def quadrotor_switching(
    out_dir: Path,
    opts: ScenarioOptions,
    /,
    *,
    delayless: bool = False,
    dryden_g1: float | None = None,
    dryden_g2: float | None = None,
    skip_eps05: bool = False,
) -> ScenarioResult:
    """Stepwise safe switching vs the single step (§6.5.3.2, Figs 6.6–6.13) end to end.

    Parameters
    ----------
    out_dir : pathlib.Path
        Output folder.
    opts : ScenarioOptions
        Common options (``duration_s`` default 20 s after the release).
    delayless : bool
        Also run the switching plan with the delayless precompensators ``G(s, 1, 1)`` (same K)
        on the delayed network: the "ten times" comparison of §6.5.3.2.
    dryden_g1, dryden_g2 : float, optional
        Multipliers ``g̃_1``, ``g̃_2`` of the Dryden turbulence ``ξ_i = g̃_i ξ̃_i`` on the plant in
        every run, from the release on (§6.5.3.3, Fig. 6.15; ``ξ̃`` the realization of the seed,
        :func:`plants.disturbances.quadrotor_dryden`); default 0: undisturbed. The linear
        references stay undisturbed (eq. 6.17).
    skip_eps05 : bool
        Leave out the ``ε_s = 0.05`` variant run (its metrics are then ``None``): a map over
        the multipliers needs the switching and the single-step run only.

    Returns
    -------
    ScenarioResult
        ``metrics`` (JSON-able; ``J_tilde_switching_pct``, ``J_tilde_single_step_pct`` …),
        ``table`` (rows metric/ours/thesis), ``out_dir``.
    """
    from dataclasses import replace

    from ground.controller.switching.bank import load_bank
    from ground.controller.switching.planner import Plan, plan, trim_of
    from ground.controller.switching.settling_time import settling_times
    from scenarios.common import delay_block, result, run_stats

    sd = switching_data()
    bank = load_bank(DATA_PATH.parent / str(sd["bank"]))
    lags = bank.points[0].controller.cf.design["shapes"]
    T_lags = [_lags(s) for s in lags]
    cf = bank.points[0].controller.cf
    tau = float(cf.tau1_s) + float(cf.tau2_s)
    t_wait = settling_times(T_lags, tau, float(bank.settings["eps_s"])).t_s
    t_wait_05 = settling_times(T_lags, tau, float(sd["eps_s_variant"])).t_s

    r0, r1, r2 = (trim_of(sd[k]) for k in ("rho_0", "rho_1", "rho_2"))
    names = [p.name for p in bank.points]
    switching_plan = Plan(names[:2], [r0, r1, r2])
    single_plan = Plan(names[:1], [r0, r2])
    quiet = replace(opts, progress=None)
    g = np.array([dryden_g1 or 0.0, dryden_g2 or 0.0])
    sw = _run(bank, switching_plan, t_wait, opts, main=True, gains=g)
    single = _run(bank, single_plan, t_wait, quiet, main=False, gains=g)
    sw05 = None if skip_eps05 else _run(bank, switching_plan, t_wait_05, quiet, False, gains=g)
    planned = plan(bank, sd["rho_0"], sd["rho_2"])
    nodelay = (
        _run(bank, switching_plan, t_wait, quiet, False, delayless=True, gains=g)
        if delayless
        else None
    )

    def incr(a: dict[str, Any] | None) -> list[float] | None:
        if a is None:
            return None
        pairs = zip(a["settling_s"], single["settling_s"], strict=True)
        return [100.0 * (x / y - 1.0) for x, y in pairs]

    j_sw, j_single = sw["costs"].j_tilde_pct, single["costs"].j_tilde_pct
    delays, _ = delay_block(sw["run"])
    metrics = {
        "scenario": "quadrotor-switching",
        "thesis": "§6.5.3.2, Figs 6.6-6.13",
        "seed": opts.seed,
        "duration_s": float(sw["run"].result.t[-1]),
        "t_s_s": t_wait,
        "t_s_eps05_s": t_wait_05,
        "J_tilde_switching_pct": j_sw,
        "J_tilde_single_step_pct": j_single,
        "J_tilde_ratio": j_single / j_sw,
        "J_tilde_switching_eps05_pct": None if sw05 is None else sw05["costs"].j_tilde_pct,
        "dryden_gains": g.tolist(),
        "costs_switching_pct": vars(sw["costs"]),
        "costs_single_step_pct": vars(single["costs"]),
        "rho_star_1_m_s": sw["rho_star"][0] if sw["rho_star"] else None,
        "rho_star_2_m_s": sw["rho_star"][1] if len(sw["rho_star"]) > 1 else None,
        "rho_star_single_m_s": single["rho_star"][0] if single["rho_star"] else None,
        "switch_times_s": sw["switch_times_s"],
        "switches_at_cycle_starts": sw["switches_at_cycle_starts"],
        "settling_switching_s": sw["settling_s"],
        "settling_single_step_s": single["settling_s"],
        "settling_increase_pct": incr(sw),
        "settling_increase_eps05_pct": incr(sw05),
        "voltage_range_switching_V": _range(sw["run"].result.u_applied),
        "voltage_range_single_step_V": _range(single["run"].result.u_applied),
        "J_tilde_delayless_pct": None if nodelay is None else nodelay["costs"].j_tilde_pct,
        "events": sw["events"],
        "planner": planned.to_json(),
        "delays": delays,
        "run": run_stats(sw["run"]),
    }
    table = [
        ("t_s [s]", t_wait, "6.0075 (see reproduction.md)"),
        ("J~ switching [%]", j_sw, 1.8208),
        ("J~ single step, C(chi_1) only [%]", j_single, 9.0204),
        ("ratio single / switching", j_single / j_sw, 4.95),
        ("rho*_1 (vx, vz) [m/s]", metrics["rho_star_1_m_s"], [2.25052, 1.49970]),
        ("rho*_2 (vx, vz) [m/s]", metrics["rho_star_2_m_s"], [5.2044, 4.7981]),
        ("settling-time increase vx, vz [%]", metrics["settling_increase_pct"], [40.53, 96.55]),
        ("same, eps_s = 0.05 [%]", metrics["settling_increase_eps05_pct"], [22.02, 76.22]),
        (
            "J~ switching, eps_s = 0.05 [%]",
            metrics["J_tilde_switching_eps05_pct"],
            "not significantly changed",
        ),
        ("switches at cycle starts", sw["switches_at_cycle_starts"], "(safe switching)"),
    ]
    if nodelay is not None:
        table.append(("J~ delayless G, switching [%]", metrics["J_tilde_delayless_pct"], ">= 10x"))
    if opts.write:
        out_dir.mkdir(parents=True, exist_ok=True)
        _figures(out_dir, sw, single)
        areas_png(bank, [r0.y, r1.y, r2.y], sw["rho_star"], out_dir / "fig6_5_areas.png")
        import json

        (out_dir / "metrics.json").write_text(json.dumps(metrics, indent=2, allow_nan=False) + "\n")
    return result(metrics, table, out_dir)


def _range(u: Array) -> list[float]:
    return [float(np.min(u)), float(np.max(u))]


def _lags(shape: Any) -> list[float]:
    """The ``T_{i,1..5}`` of a stored lag shape (``h = z1/Π(T s + 1)``): roots of its
    denominator."""
    den = np.asarray(shape["den"], dtype=float)
    return sorted(float(-1.0 / r.real) for r in np.roots(den))


def _figures(out_dir: Path, sw: dict[str, Any], single: dict[str, Any]) -> None:
    from emulator.cosim.plots import Curve, Figure, write_figures

    a, b = sw["run"].result, single["run"].result
    spec = [
        ("fig6_6_theta", "Fig. 6.6 Pitch angle", "theta [rad]", 0),
        ("fig6_7_vx", "Fig. 6.7 Horizontal velocity", "v_x [m/s]", 1),
        ("fig6_8_vz", "Fig. 6.8 Vertical velocity", "v_z [m/s]", 2),
        ("fig6_9_q", "Fig. 6.9 Pitch rate", "q [rad/s]", 3),
        ("fig6_10_omega_f", "Fig. 6.10 Front motor velocity", "omega_f [rad/s]", 4),
        ("fig6_11_omega_r", "Fig. 6.11 Rear motor velocity", "omega_r [rad/s]", 5),
    ]
    figs = []
    for name, title, label, i in spec:
        curves = [Curve(a.t, a.x[:, i], "switching"), Curve(b.t, b.x[:, i], "single step", "--")]
        if i in (1, 2):
            curves.append(Curve(a.t, sw["y_ref"][:, i - 1], "linear reference (switching)", ":"))
        figs.append(Figure(name, title, label, curves))
    for name, title, j in (
        ("fig6_12_V_f", "Fig. 6.12 Front motor voltage", 0),
        ("fig6_13_V_r", "Fig. 6.13 Rear motor voltage", 1),
    ):
        curves = [
            Curve(a.t, a.u_applied[:, j], "switching"),
            Curve(b.t, b.u_applied[:, j], "single step", "--"),
        ]
        figs.append(Figure(name, title, "V [V]", curves))
    write_figures(figs, out_dir)


def areas_png(bank: Any, trims: Any, rho_star: Any, path: Path) -> Path:
    """Fig. 6.5: the target areas in the plane of the performance outputs, the trims of the
    manoeuvre and the reached ``ρ*_λ``.

    Parameters
    ----------
    bank : Bank
        With areas.
    trims : sequence of (float, float)
        ``ρ_0, ρ_1, …`` (m/s).
    rho_star : sequence of (float, float)
        Reached trims (m/s).
    path : pathlib.Path
        PNG file to write.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ground.controller.switching.areas import area_grid

    mu = float(bank.settings["mu"])
    fig, ax = plt.subplots(figsize=(5.2, 4.6), dpi=100)
    for p in bank.points:
        b = area_grid(p.controller.y_bar, p.gamma_star, mu, 360, [1.0])
        b = np.vstack([b, b[:1]])
        ax.plot(b[:, 0], b[:, 1], label=f"T({p.name}), gamma* = {p.gamma_star:.3f}")
        ax.plot(*p.controller.y_bar, "k+")
    t = np.asarray(trims, dtype=float)
    ax.plot(t[:, 0], t[:, 1], "o--", color="grey", label="rho_0, rho_1, rho_2")
    if len(rho_star):
        r = np.asarray(rho_star, dtype=float)
        ax.plot(r[:, 0], r[:, 1], "x", color="red", label="rho*_1, rho*_2")
    ax.set_xlabel("v_x [m/s]")
    ax.set_ylabel("v_z [m/s]")
    ax.set_title("Fig. 6.5 Target operating areas and the stepwise transition", fontsize=10)
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
