"""PMSM speed tracking of §2.4 (Figs 2.4–2.6) in the co-simulation (``wnc sim pmsm-speed``).

The loop of ch. 2 is not of the ``K``/``G`` form of :mod:`scenarios.controllers`: the inner
controller (2.2) is bilinear in the delayed states. It runs through the same loop as every other
scenario (:func:`emulator.cosim.loop.run_loop`) with its own controller (:class:`PMSMLoop`):
the ground node (:class:`ground.node.ground_node.GroundNode`) runs :class:`PMSMSpeedController`
— the PI of eq. 2.6 producing ``w_q`` from the reconstructed speed, then eq. 2.2 producing
``u_d, u_q`` from the reconstructed ``(i_d, i_q, ω)`` — and the plant-side node is the firmware
application (``firmware/config/pmsm.toml``: three states up, two voltages down).

Delays. With T_s = 10 ms the scheme gives ``τ_ψ = 3(3+1)T_s = 0.12 s`` up and
``τ_u = 3(2+1)T_s = 0.09 s`` down. In (2.3) the states enter only through the round trip
(``x(t − 2τ)``; the input delay of ``w`` does not affect stability), so the loop is the ch. 2 loop
with ``2τ = τ_ψ + τ_u = 0.21 s``, i.e. a one-way equivalent ``τ = 0.105 s`` instead of the 30 ms
of §2.4. :func:`pmsm_margins` re-checks the outer PI for that delay.

References run alongside (same controller, ticking at the node tick ``T_s/r_p``, same load):

* *ideal delays*: the nonlinear plant with exact constant delays ``τ_u``, ``τ_ψ`` and no
  reconstruction (delay simulator :func:`plants.simulator.simulate`);
* *delayless*: the same without delay (the "non-networking case" of §2.4).

Scenario inputs are in ``data/pmsm_scenario.toml``; plant parameters in
``plants/data/pmsm.toml``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from emulator.cosim.loop import LoopRun, run_loop
from scenarios.registry import ScenarioOptions, ScenarioResult

__all__ = [
    "DATA_PATH",
    "PMSMLoop",
    "PMSMSpeedController",
    "pmsm_margins",
    "pmsm_plant",
    "pmsm_reference",
    "pmsm_speed",
    "run_ideal",
    "scenario_inputs",
    "tracking_metrics",
]

Array = NDArray[np.float64]

#: Scenario inputs (value/unit/source tables).
DATA_PATH = Path(__file__).resolve().parent / "data" / "pmsm_scenario.toml"

#: Window at the end of the run over which the steady-state error is averaged [s]. Not a
#: physical parameter: a reporting convention (half a second, several loop time constants).
_STEADY_WINDOW_S = 0.5


def scenario_inputs() -> dict[str, Any]:
    """The inputs of ``data/pmsm_scenario.toml`` as ``{key: value}``."""
    from ground.controller.controller_file import load_design_data

    return load_design_data("pmsm_scenario", DATA_PATH)


def pmsm_plant(psi_r: float | None = None) -> Any:
    """The PMSM of eq. 2.1 with the packaged parameters, ``ψ_r`` replaced if given.

    Parameters
    ----------
    psi_r : float, optional
        Magnet flux ``ψ_r`` in N m/A (= V s/rad); ``None`` keeps the value of
        ``plants/data/pmsm.toml``.

    Returns
    -------
    PMSM
        :class:`plants.pmsm.PMSM` with those parameters.
    """
    from plants.params import load_params
    from plants.pmsm import PMSM

    params = load_params("pmsm")
    return PMSM(params if psi_r is None else params.replace(psi_r=float(psi_r)))


def pmsm_reference(d: dict[str, Any]) -> Callable[[float], Array]:
    """External commands ``[r(t), w_d(t)]`` of §2.4 (sigmoids; zero before the release, t < 0).

    ``r(t) = r_f / (1 + exp(−(t − t_c)/w))``, ``w_d(t) = w_f / (1 + exp(−(t − t_c)/w))``.

    Parameters
    ----------
    d : dict
        :func:`scenario_inputs`.

    Returns
    -------
    callable
        ``t -> ndarray([r_rad_s, w_d_A])``.
    """
    amp = np.array([float(d["speed_final"]), float(d["wd_final"])])
    t_c, width = float(d["ramp_center"]), float(d["ramp_width"])
    zero = np.zeros(2)

    def ref(t: float) -> Array:
        if t < 0.0:
            return zero
        return amp / (1.0 + np.exp(-(t - t_c) / width))

    return ref


class PMSMSpeedController:
    """Outer PI (2.6) + inner bilinear controller (2.2), sampled every ``dt_s``.

    ``step(psi, cmd)`` takes the received (delayed) ``ψ = [i_d, i_q, ω]`` and the commands
    ``[r, w_d]``; ``e = r − ω``, ``w_q = f_p e + f_i χ`` (``χ`` the integral of ``e``, forward
    Euler, starting at 0: the motor at rest with ``w_q = 0``), and returns ``[u_d, u_q]`` of
    eq. 2.2 (:meth:`plants.pmsm.PMSM.inner_controller`). The PI acts on absolute
    values; it is the deviation form of (2.6) with the integrator started at ``−w̄_q/f_i``.

    It has the controller interface of :class:`~ground.node.ground_node.GroundNode`
    (``step(psi_dev, omega) -> du``) when the ground node is given ``ψ̄ = 0`` and ``ū = 0``.

    Parameters
    ----------
    plant : PMSM
        Plant whose parameters the inner controller uses (the same ψ_r as the motor).
    lambda1, lambda2 : float
        λ_1, λ_2 of eq. 2.2 (1/s).
    f_p, f_i : float
        PI gains of eq. 2.6.
    dt_s : float
        Sampling period (the ground node's tick).

    Examples
    --------
    >>> import numpy as np
    >>> c = PMSMSpeedController(pmsm_plant(0.031), 20.0, 20.0, 2.0, 6.0, 0.005)
    >>> c.step(np.zeros(3), np.zeros(2)).tolist()  # at rest, no command: no voltage
    [0.0, 0.0]
    """

    def __init__(
        self, plant: Any, lambda1: float, lambda2: float, f_p: float, f_i: float, dt_s: float
    ) -> None:
        self.plant = plant
        self.lambda1, self.lambda2 = float(lambda1), float(lambda2)
        self.f_p, self.f_i = float(f_p), float(f_i)
        self.dt_s = float(dt_s)
        self.chi = 0.0
        self.w_q = 0.0

    def step(self, psi: ArrayLike, cmd: ArrayLike) -> Array:
        """One sample: voltages ``[u_d, u_q]`` (V) from ``ψ`` and ``[r, w_d]``.

        Advances the PI integrator ``χ`` by one forward-Euler step of ``dt_s``.

        Parameters
        ----------
        psi : array_like, shape (3,)
            Received ``[i_d (A), i_q (A), ω (rad/s)]``.
        cmd : array_like, shape (2,)
            Commands ``[r (rad/s), w_d (A)]``: speed reference and d-current reference.

        Returns
        -------
        ndarray, shape (2,)
            ``[u_d, u_q]`` in V (eq. 2.2).
        """
        x = np.asarray(psi, dtype=float)
        r, w_d = (float(v) for v in np.asarray(cmd, dtype=float))
        e = r - float(x[2])
        self.w_q = self.f_p * e + self.f_i * self.chi
        self.chi += self.dt_s * e
        w = np.array([w_d, self.w_q])
        return self.plant.inner_controller(x, w, self.lambda1, self.lambda2)


def _controller(plant: Any, d: dict[str, Any], dt_s: float) -> PMSMSpeedController:
    return PMSMSpeedController(
        plant, float(d["lambda1"]), float(d["lambda2"]), float(d["f_p"]), float(d["f_i"]), dt_s
    )


def _design_check(des: Any, d: dict[str, Any], round_trip_s: float) -> dict[str, Any]:
    from ground.controller.dde import RetardedDDE

    l1, l2, fp, fi = (float(d[k]) for k in ("lambda1", "lambda2", "f_p", "f_i"))
    lam = float(d["lam"])
    margins = des.outer_margins(l1, l2, fp, fi, lam)
    A0, A1 = des.outer_loop(l1, l2, fp, fi)
    roots = RetardedDDE(A0, [(A1, round_trip_s)]).rightmost_roots(4)
    abscissa = float(max(r.real for r in roots))
    return {
        "point_x": des.op.x.tolist(),
        "inner_delay_independent": bool(des.delay_independent(l1, l2).stable),
        **margins,
        "rightmost_roots_at_scheme_delay": [[float(r.real), float(r.imag)] for r in roots],
        "spectral_abscissa_at_scheme_delay": abscissa,
        "stable_at_scheme_delay": abscissa < 0.0,
        "regionally_stable_at_scheme_delay": abscissa < lam,
    }


def pmsm_margins(psi_r: float, round_trip_s: float, d: dict[str, Any]) -> dict[str, Any]:
    """Ch. 2 checks of the gains for the scheme's delay, at two linearization points.

    The design of §2.4 linearizes at ``ī = (0.5, 10) A``, ``ω̄ = n_p ψ_r ī_q/β`` (555.6 rad/s
    with ψ_r = 0.9, 19.1 rad/s with 0.031); the experiment ends at ``ω = r_f = 40 rad/s`` with
    ``ī_q = β r_f/(n_p ψ_r)`` (eq. 2.1c = 0), which the run actually visits. Both are checked
    with :class:`ground.controller.design.pmsm.PMSMDesign`.

    Parameters
    ----------
    psi_r : float
        Magnet flux (N m/A).
    round_trip_s : float
        ``τ_ψ + τ_u`` of the scheme (= ``2τ`` of eq. 2.3).
    d : dict
        :func:`scenario_inputs` (gains, λ, final speed and w_d).

    Returns
    -------
    dict
        ``scheme_one_way_equivalent_s`` and, for ``nominal`` and ``end_point``: the
        delay-independent test of the inner loop, one-way margins (s; stability by two methods,
        regional left of λ), the rightmost roots at the scheme's delay and whether they lie left
        of 0 and of λ.
    """
    from ground.controller.design.pmsm import PMSMDesign

    des = PMSMDesign(psi_r=psi_r)
    nominal = _design_check(des, d, round_trip_s)
    p = des.plant.params
    iq_end = p["beta"] * float(d["speed_final"]) / (p["n_p"] * psi_r)
    des.op = des.plant.trim(id_a=float(d["wd_final"]), iq_a=iq_end)
    des.model = des.plant.linearize(des.op)
    return {
        "psi_r": psi_r,
        "scheme_one_way_equivalent_s": round_trip_s / 2.0,
        "nominal": nominal,
        "end_point": _design_check(des, d, round_trip_s),
    }


@dataclass(frozen=True)
class PMSMLoop:
    """The §2.4 loop as :func:`emulator.cosim.loop.run_loop` takes it (a
    :class:`~emulator.cosim.loop.GroundLoop`): :class:`PMSMSpeedController` on absolute values.

    Parameters
    ----------
    plant : PMSM
        Motor (its ψ_r is also the controller's).
    d : dict
        :func:`scenario_inputs` (gains).
    """

    plant: Any
    d: dict[str, Any]

    @property
    def psi_bar(self) -> Array:
        """Zero: the controller gets the reconstructed ``[i_d, i_q, ω]`` themselves."""
        return np.zeros(len(self.plant.state_names))

    @property
    def u_bar(self) -> Array:
        """Zero: the controller's voltages are applied as they are."""
        return np.zeros(len(self.plant.input_names))

    def controller(self, dt_s: float, delayless: bool = False) -> PMSMSpeedController:
        """A fresh :class:`PMSMSpeedController` sampled every ``dt_s``.

        Parameters
        ----------
        dt_s : float
            The ground node's tick, in s.
        delayless : bool
            Must be ``False``: the ch. 2 controller has no delay-dependent part to drop.

        Returns
        -------
        PMSMSpeedController

        Raises
        ------
        ValueError
            For ``delayless=True``.
        """
        if delayless:
            raise ValueError("the PMSM controller (eq. 2.2, 2.6) has no delayless variant")
        return _controller(self.plant, self.d, dt_s)


def run_ideal(
    plant: Any,
    d: dict[str, Any],
    duration_s: float,
    dt_s: float,
    tick_s: float,
    tau_u_s: float,
    tau_psi_s: float,
    xi_fn: Callable[[float], Array] | None = None,
) -> Any:
    """The same loop with ideal constant delays (or none): the reference of the co-simulation.

    The controller samples every ``tick_s`` (as the ground node) and holds its output; the
    plant receives it ``τ_u`` later and the controller sees ``ψ(t − τ_ψ)``
    (:func:`plants.simulator.simulate`, RK4 at ``dt_s``).

    Parameters
    ----------
    plant : PMSM
    d : dict
        :func:`scenario_inputs`.
    duration_s, dt_s : float
        Horizon and plant step.
    tick_s : float
        Controller period (a whole number of steps).
    tau_u_s, tau_psi_s : float
        Command and measurement delays (whole numbers of steps; 0 for the delayless loop).
    xi_fn : callable, optional
        Load torque ``T_L(t)`` as ``(1,)``.

    Returns
    -------
    plants.simulator.SimResult
    """
    from plants.simulator import simulate

    ctrl = _controller(plant, d, tick_s)
    ref = pmsm_reference(d)
    every = round(tick_s / dt_s)
    state: dict[str, Any] = {"k": 0, "u": np.zeros(len(plant.input_names))}

    def step(t: float, psi_d: Array) -> Array:
        if state["k"] % every == 0:
            state["u"] = ctrl.step(np.asarray(psi_d, dtype=float).reshape(-1), ref(t))
        state["k"] += 1
        return state["u"]

    return simulate(
        plant,
        np.zeros(len(plant.state_names)),
        duration_s,
        dt_s,
        tau1_s=tau_u_s,
        tau2_s=tau_psi_s,
        controller=step,
        xi_fn=xi_fn,
    )


def tracking_metrics(t: Array, omega: Array, r: Array) -> dict[str, float]:
    """Speed tracking errors ``ω − r`` [rad/s]: max |·|, RMS, mean over the last 0.5 s.

    Parameters
    ----------
    t, omega, r : ndarray
        Time grid, speed and reference on it.
    """
    e = np.asarray(omega) - np.asarray(r)
    tail = t >= t[-1] - _STEADY_WINDOW_S
    finite = bool(np.all(np.isfinite(e)))
    return {
        "max_abs_error_rad_s": float(np.max(np.abs(e))) if finite else float("inf"),
        "rms_error_rad_s": float(np.sqrt(np.trapezoid(e**2, t) / (t[-1] - t[0])))
        if finite
        else float("inf"),
        "steady_mean_error_rad_s": float(np.mean(e[tail])) if finite else float("inf"),
        "steady_max_abs_error_rad_s": float(np.max(np.abs(e[tail]))) if finite else float("inf"),
    }


def _load_signals(plant: Any, seed: int, T: float, dt: float) -> tuple[Any, Array]:
    from plants.disturbances import pmsm_random_load
    from scenarios.common import half_step_samples

    sig = pmsm_random_load(plant.params, seed, T + dt, dt)
    return sig, half_step_samples(sig, T, dt)


def pmsm_speed(
    out_dir: Path, opts: ScenarioOptions, /, *, psi_r: float | None = None
) -> ScenarioResult:
    """Speed tracking of §2.4 with zero and with random load torque (Figs 2.4–2.6) end to end.

    Parameters
    ----------
    out_dir : pathlib.Path
        Output folder.
    opts : ScenarioOptions
        Common options (``duration_s`` default ``data/pmsm_scenario.toml``: 4 s; the seed is
        also the load torque's; the progress reports the run in progress).
    psi_r : float, optional
        Magnet flux (default the scenario's 0.031 N m/A; 0.9 is the printed value).

    Returns
    -------
    ScenarioResult
        ``metrics`` (JSON-able), ``table`` (rows metric/ours/thesis), ``out_dir``.
    """
    from emulator.cosim.output import split_samples
    from ground.protocol.node_config import load_node_config
    from scenarios.common import loop_kwargs, result
    from scenarios.controllers import link_delays_s, scenario_data

    seed, duration_s, scheme = opts.seed, opts.duration_s, opts.scheme
    d = scenario_inputs()
    common = scenario_data()
    cfg = load_node_config("pmsm")
    psi = float(d["psi_r"]) if psi_r is None else float(psi_r)
    plant = pmsm_plant(psi)
    T = float(d["duration"]) if duration_s is None else float(duration_s)
    dt = float(d["dt"])
    tau_u, tau_psi = link_delays_s(cfg)
    load_sig, load_half = _load_signals(plant, seed, T, dt)
    kw = loop_kwargs(opts, common)
    radio_params = kw["radio_params"]
    loop = PMSMLoop(plant, d)
    x0 = np.zeros(len(plant.state_names))  # §2.4: "initially, the motor is assumed to rest"
    ref_fn = pmsm_reference(d)
    runs = {
        "no_load": run_loop(loop, cfg, plant, x0, ref_fn, T, dt, **kw),
        "random_load": run_loop(loop, cfg, plant, x0, ref_fn, T, dt, xi_half_steps=load_half, **kw),
    }
    loads = {"no_load": None, "random_load": lambda t: load_sig(t)[0]}
    ideal = {k: run_ideal(plant, d, T, dt, cfg.sub_s, tau_u, tau_psi, loads[k]) for k in runs}
    delayless = {k: run_ideal(plant, d, T, dt, cfg.sub_s, 0.0, 0.0, loads[k]) for k in runs}
    tau_th = float(plant.params["tau"])  # §2.4: 30 ms each way
    thesis_delay = {
        k: run_ideal(plant, d, T, dt, cfg.sub_s, tau_th, tau_th, loads[k]) for k in runs
    }
    ref = pmsm_reference(d)
    t = runs["no_load"].result.t
    r_w = np.array([ref(float(tk)) for tk in t])
    cases: dict[str, Any] = {}
    delay_arrays: dict[str, Array] = {}
    for k, run in runs.items():
        res = run.result
        delays, arrs = split_samples(run.delays)
        delay_arrays.update({f"{k}_{n}": v for n, v in arrs.items()})
        x_id, x_dl = ideal[k].x, delayless[k].x
        cases[k] = {
            "tracking": tracking_metrics(t, res.x[:, 2], r_w[:, 0]),
            "tracking_ideal_delays": tracking_metrics(t, x_id[:, 2], r_w[:, 0]),
            "tracking_delayless": tracking_metrics(t, x_dl[:, 2], r_w[:, 0]),
            "tracking_thesis_delay": tracking_metrics(t, thesis_delay[k].x[:, 2], r_w[:, 0]),
            "max_abs_speed_diff_vs_ideal_delays_rad_s": float(
                np.max(np.abs(res.x[:, 2] - x_id[:, 2]))
            ),
            "max_abs_current_diff_vs_ideal_delays_A": float(
                np.max(np.abs(res.x[:, :2] - x_id[:, :2]))
            ),
            "i_d_final_A": float(res.x[-1, 0]),
            "i_q_final_A": float(res.x[-1, 1]),
            "omega_final_rad_s": float(res.x[-1, 2]),
            "i_d_range_A": [float(res.x[:, 0].min()), float(res.x[:, 0].max())],
            "i_q_range_A": [float(res.x[:, 1].min()), float(res.x[:, 1].max())],
            "u_d_range_V": [float(res.u_applied[:, 0].min()), float(res.u_applied[:, 0].max())],
            "u_q_range_V": [float(res.u_applied[:, 1].min()), float(res.u_applied[:, 1].max())],
            "fraction_of_time_saturated": _saturated(cfg, res.u_applied),
            "load_torque_range_Nm": [float(res.xi.min()), float(res.xi.max())],
            "delays": delays,
            "run": {
                "wall_s": res.wall_s,
                "real_time_factor": float(T / res.wall_s) if res.wall_s > 0 else float("inf"),
                "timing_s": res.timing_s,
                "counters": run.counters,
            },
        }
    margins = pmsm_margins(psi, tau_u + tau_psi, d)
    rn = runs["no_load"].result
    radio_check = {
        "frame_period_s": cfg.sub_s,
        "uplink": _radio_floor(radio_params, rn.uplink_sent),
        "downlink": _radio_floor(radio_params, rn.downlink_sent),
    }
    metrics = {
        "scenario": "pmsm-speed",
        "thesis": "§2.4, Figs 2.4-2.6",
        "seed": seed,
        "duration_s": T,
        "dt_s": dt,
        "psi_r": psi,
        "scheme": "synchronized + DQI (firmware)" if scheme else "off (periodic, ZOH)",
        "tau_u_s": tau_u,
        "tau_psi_s": tau_psi,
        "round_trip_s": tau_u + tau_psi,
        "thesis_tau_s": float(plant.params["tau"]),
        "gains": {k: float(d[k]) for k in ("lambda1", "lambda2", "f_p", "f_i")},
        "design_check": margins,
        "radio_check": radio_check,
        "cases": cases,
        "run": {
            "real_time_factor": float(2 * T / sum(c["run"]["wall_s"] for c in cases.values())),
        },
    }
    table = _table(metrics)
    if opts.write:
        refs = {"ideal_delays": ideal, "thesis_delay": thesis_delay, "delayless": delayless}
        _write(out_dir, metrics, runs, refs, r_w, delay_arrays, plant)
    return result(metrics, table, out_dir)


def _radio_floor(radio_params: Any | None, sent: list[tuple[float, bytes]]) -> dict[str, Any]:
    """Largest frame of a link and its shortest time on air: CCA + turnaround + airtime (the
    802.15.4 floor of one frame, before backoff and ACK), against the frame period T_s/r_p."""
    from emulator.radio import load_radio_params

    p = radio_params if radio_params is not None else load_radio_params()
    longest = max((len(f) for _, f in sent), default=0)
    floor = p.cca_s + p.turnaround_s + p.frame_airtime_s(p.psdu_bytes(longest))
    first_backoff = (2**p.mac_min_be - 1) * p.backoff_period_s
    return {
        "max_frame_bytes": longest,
        "min_frame_delay_s": floor,
        # + the longest first CSMA backoff, then turnaround and the ACK: one attempt, no retry
        "one_attempt_with_ack_s": floor + first_backoff + p.turnaround_s + p.ack_airtime_s,
    }


def _saturated(cfg: Any, u: Array) -> float:
    lo = np.array([c.min for c in cfg.commands]) + 1e-6
    hi = np.array([c.max for c in cfg.commands]) - 1e-6
    return float(np.mean(np.any((u <= lo) | (u >= hi), axis=1)))


def _table(m: dict[str, Any]) -> list[tuple[str, Any, Any]]:
    rows: list[tuple[str, Any, Any]] = [
        ("psi_r [N m/A]", m["psi_r"], "0.9 printed (0.031 suspected)"),
        ("round trip tau_psi + tau_u [s]", m["round_trip_s"], 2 * m["thesis_tau_s"]),
        (
            "longest frame up / down [B]; its floor / one attempt with ACK [s]",
            [
                m["radio_check"]["uplink"]["max_frame_bytes"],
                m["radio_check"]["downlink"]["max_frame_bytes"],
                m["radio_check"]["uplink"]["min_frame_delay_s"],
                m["radio_check"]["uplink"]["one_attempt_with_ack_s"],
            ],
            f"one frame every {m['radio_check']['frame_period_s']:g} s",
        ),
    ]
    for point in ("nominal", "end_point"):
        dc = m["design_check"][point]
        rows += [
            (
                f"{point}: regional margin (lambda = -1), one-way [s]",
                dc["regional_margin_s"],
                "> 0.15",
            ),
            (f"{point}: stability margin, one-way [s]", dc["delay_margin_s"], "-"),
            (
                f"{point}: spectral abscissa at the scheme's delay [1/s]",
                dc["spectral_abscissa_at_scheme_delay"],
                "-",
            ),
        ]
    for k, label in (("no_load", "zero load"), ("random_load", "random load")):
        c = m["cases"][k]
        rows += [
            (f"{label}: max |omega - r| [rad/s]", c["tracking"]["max_abs_error_rad_s"], "small"),
            (
                f"{label}: max |omega - r|: ideal scheme delays / tau = 30 ms / delayless [rad/s]",
                [
                    c["tracking_ideal_delays"]["max_abs_error_rad_s"],
                    c["tracking_thesis_delay"]["max_abs_error_rad_s"],
                    c["tracking_delayless"]["max_abs_error_rad_s"],
                ],
                "delay 'does not significantly affect' the speed",
            ),
            (
                f"{label}: max |omega - r|, last 0.5 s [rad/s]",
                c["tracking"]["steady_max_abs_error_rad_s"],
                "0 (asymptotic)",
            ),
            (
                f"{label}: max |omega - omega_ideal| [rad/s]",
                c["max_abs_speed_diff_vs_ideal_delays_rad_s"],
                "-",
            ),
            (f"{label}: u_d range [V]", c["u_d_range_V"], "'within acceptable limits'"),
            (f"{label}: u_q range [V]", c["u_q_range_V"], "'within acceptable limits'"),
        ]
        for link in ("uplink", "downlink"):
            rep = c["delays"][link]
            if "end_to_end" in rep:
                e2e = rep["end_to_end"]
                rows.append(
                    (
                        f"{label}: {link} end-to-end mean / spread [s]",
                        [e2e.get("mean_s"), e2e.get("spread_s")],
                        "constant",
                    )
                )
                rows.append(
                    (f"{label}: {link} incomplete [fraction]", rep["incomplete_fraction"], "-")
                )
            else:
                age = rep["age_at_use"]
                rows.append(
                    (
                        f"{label}: {link} age of held value min / max [s]",
                        [age.get("min_s"), age.get("max_s")],
                        "varies (scheme off)",
                    )
                )
    return rows


def _write(
    out_dir: Path,
    metrics: dict[str, Any],
    runs: dict[str, LoopRun],
    refs: dict[str, dict[str, Any]],
    r_w: Array,
    delay_arrays: dict[str, Array],
    plant: Any,
) -> None:
    from emulator.cosim.output import write_run
    from emulator.cosim.plots import Curve, Figure, write_figures
    from scenarios.common import delay_histogram

    out_dir.mkdir(parents=True, exist_ok=True)
    rn, rl = runs["no_load"].result, runs["random_load"].result
    ideal_rl = refs["ideal_delays"]["random_load"]
    t = rn.t
    # Line styles of the thesis's captions: Cont. random torque, DotDashed no torque.
    figs = [
        Figure(
            "fig2_3_load_torque",
            "Fig. 2.3 Random fast-varying load torque",
            "T_L [N m]",
            [Curve(t, rl.xi[:, 0], "random load torque")],
        ),
        Figure(
            "fig2_4_speed",
            "Fig. 2.4 Closed-loop angular velocity",
            "omega [rad/s]",
            [
                Curve(t, rl.x[:, 2], "random torque"),
                Curve(t, rn.x[:, 2], "no torque", "-."),
                Curve(t, r_w[:, 0], "reference", "--"),
                Curve(t, refs["delayless"]["no_load"].x[:, 2], "no torque, delayless", ":"),
            ],
        ),
        Figure(
            "fig2_5_currents",
            "Fig. 2.5 Closed-loop stator currents",
            "i [A]",
            [
                Curve(t, rl.x[:, 0], "i_d random torque"),
                Curve(t, rn.x[:, 0], "i_d no torque", "-."),
                Curve(t, rl.x[:, 1], "i_q random torque", "--"),
                Curve(t, rn.x[:, 1], "i_q no torque", ":"),
                Curve(t, r_w[:, 1], "w_d command", "k:"),
            ],
        ),
        Figure(
            "fig2_6_voltages",
            "Fig. 2.6 Closed-loop stator voltages",
            "u [V]",
            [
                Curve(t, rl.u_applied[:, 0], "u_d random torque"),
                Curve(t, rn.u_applied[:, 0], "u_d no torque", "-."),
                Curve(t, rl.u_applied[:, 1], "u_q random torque", "--"),
                Curve(t, rn.u_applied[:, 1], "u_q no torque", ":"),
            ],
        ),
        Figure(
            "fig_speed_error",
            "Speed error omega - r, random torque: co-simulated and ideal-delay loops",
            "omega - r [rad/s]",
            [
                Curve(t, rl.x[:, 2] - r_w[:, 0], "co-simulated"),
                Curve(t, ideal_rl.x[:, 2] - r_w[:, 0], "ideal scheme delays", "--"),
                Curve(
                    t, refs["thesis_delay"]["random_load"].x[:, 2] - r_w[:, 0], "tau = 30 ms", "-."
                ),
                Curve(t, refs["delayless"]["random_load"].x[:, 2] - r_w[:, 0], "delayless", ":"),
            ],
        ),
    ]
    write_figures(figs, out_dir)
    delay_histogram(out_dir, delay_arrays, "uplink states, downlink voltages")
    arrays: dict[str, Array] = {"t": t, "reference": r_w, **delay_arrays}
    cols: dict[str, Array] = {"t_s": t, "r_rad_s": r_w[:, 0], "w_d_A": r_w[:, 1]}
    for k, run in runs.items():
        res = run.result
        arrays.update(
            {
                f"{k}_x": res.x,
                f"{k}_u_applied": res.u_applied,
                f"{k}_xi": res.xi,
                **{f"{k}_x_{name}": ref[k].x for name, ref in refs.items()},
                f"{k}_t_ground": run.t_ground,
                f"{k}_psi_r": run.psi_r,
                f"{k}_u_cmd": run.u_cmd,
            }
        )
        for i, n in enumerate(plant.state_names):
            cols[f"{k}_{n}"] = res.x[:, i]
        for i, n in enumerate(plant.input_names):
            cols[f"{k}_{n}"] = res.u_applied[:, i]
        cols[f"{k}_T_L_Nm"] = res.xi[:, 0]
    write_run(out_dir, metrics, arrays, cols)
