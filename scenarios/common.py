"""What the scenarios share: the thesis's error measures, the linear reference loop, the
disturbance samples, the common options turned into loop arguments, the delay rows of a table.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from emulator.cosim.loop import LoopRun
from emulator.cosim.output import split_samples
from scenarios.controllers import LoopDesign
from scenarios.registry import Row, ScenarioOptions, ScenarioResult

__all__ = [
    "attack_spec",
    "delay_block",
    "delay_histogram",
    "delay_rows",
    "half_step_samples",
    "linear_reference",
    "loop_kwargs",
    "percent_error_l2",
    "percent_error_printed",
    "radio_params",
    "result",
    "run_stats",
]

Array = NDArray[np.float64]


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
        Use the delayless controller ``G(s, 1, 1)`` (:func:`~scenarios.controllers.runtime`);
        the plant's delays stay.

    Returns
    -------
    plants.simulator.SimResult
        In deviations ``δx`` from the operating point.
    """
    from plants.sim_linear import LinearPlant
    from plants.simulator import simulate

    ctrl = loop.controller(dt_s, delayless=delayless)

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


def radio_params(radio: Any | None) -> Any:
    """Radio parameters with overrides (e.g. Gilbert-Elliott burst loss), or None (default).

    Parameters
    ----------
    radio : mapping or None
        :func:`emulator.radio.load_radio_params` keywords; empty or ``None``: the default set.
    """
    if not radio:
        return None
    from emulator.radio import load_radio_params

    return load_radio_params(**radio)


def attack_spec(opts: ScenarioOptions) -> Any:
    """The attack of the options (:class:`emulator.radio.attacker.AttackSpec`), or ``None``.

    Parameters
    ----------
    opts : ScenarioOptions
        Common options (``attack``: ``KIND[:START[:STOP]]``).

    Returns
    -------
    AttackSpec or None

    Raises
    ------
    ValueError
        One sentence, for a malformed ``attack``.
    """
    if opts.attack is None:
        return None
    from emulator.radio.attacker import parse_attack

    return parse_attack(opts.attack)


def loop_kwargs(opts: ScenarioOptions, d: dict[str, Any], node: bool = True) -> dict[str, Any]:
    """The keyword arguments of :func:`emulator.cosim.loop.run_loop` the common options set.

    Parameters
    ----------
    opts : ScenarioOptions
        Common options of the scenario.
    d : dict
        :func:`~scenarios.controllers.scenario_data` (warm-up, default distance).
    node : bool
        Include the plant-side node factory and the progress callback (the scenario's main run;
        the comparison runs use the emulated firmware and report no progress).

    Returns
    -------
    dict
        ``seed``, ``warmup_s``, ``distance_m``, ``radio_params``, ``scheme``, ``key`` (with
        signing; emulated firmware only) (and ``node_factory``, ``progress``, ``attack`` with
        ``node``).
    """
    kw: dict[str, Any] = {
        "seed": opts.seed,
        "warmup_s": float(d["warmup"]),
        "distance_m": float(d["distance"]) if opts.distance_m is None else float(opts.distance_m),
        "radio_params": radio_params(opts.radio),
        "scheme": opts.scheme,
    }
    if node:
        kw["node_factory"] = opts.node_factory
        kw["progress"] = opts.progress
        kw["attack"] = attack_spec(opts)
    # Authenticated commands by default, where the plant side is the emulated firmware (a board
    # in the loop runs its -hil image, which the ground drives unsigned).
    if opts.signing and opts.scheme and opts.node_factory is None:
        from ground.protocol.link_key import load_key

        kw["key"] = load_key()
    return kw


def delay_rows(delays: dict[str, Any], tau: tuple[float, float]) -> list[tuple[str, Any, Any]]:
    """Table rows of the measured delays (scheme on: constant e2e; off: age of held values).

    Parameters
    ----------
    delays : dict
        ``{"uplink": report, "downlink": report}`` of a run (without the samples).
    tau : (float, float)
        Nominal delays of the two links, in s.
    """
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


def delay_block(run: LoopRun) -> tuple[dict[str, Any], dict[str, Array]]:
    """The delay reports of a run (JSON part) and their samples (arrays for ``trace.npz``)."""
    return split_samples(run.delays)


#: Human labels of the delay series in the plots.
_LINK_LABELS = {
    "uplink_end_to_end_s": "uplink (plant → ground), end-to-end",
    "downlink_end_to_end_s": "downlink (ground → plant), end-to-end",
}


def delay_histogram(
    out_dir: Path,
    delay_arrays: dict[str, Array],
    signals: str,
    nominal_s: tuple[float, float] | None = None,
) -> None:
    """``delays.png``: the measured end-to-end delays of both links of a run, over the cycles.

    Parameters
    ----------
    out_dir : pathlib.Path
        Output folder (exists).
    delay_arrays : dict
        Delay samples of :func:`delay_block` (the ``*end_to_end_s`` ones are drawn).
    signals : str
        What the two links carry, for the title (``"uplink psi, downlink commands"``).
    nominal_s : (float, float), optional
        Nominal delays τ of the uplink and the downlink, drawn as lines.
    """
    from emulator.cosim.plots import delay_series_png

    series = {}
    for k, v in delay_arrays.items():
        if k.endswith("end_to_end_s"):  # keys "delay_uplink_end_to_end_s", ...
            link = next((key for key in _LINK_LABELS if k.endswith(key)), k)
            series[_LINK_LABELS.get(link, k)] = v
    nominal = None
    if nominal_s is not None:
        nominal = dict(zip(_LINK_LABELS.values(), nominal_s, strict=True))
    delay_series_png(
        series, out_dir / "delays.png", f"Measured end-to-end delays ({signals})", nominal
    )


def run_stats(run: LoopRun) -> dict[str, Any]:
    """The ``run`` block of the metrics: wall-clock time, real-time factor, counters, scheme."""
    res = run.result
    return {
        "wall_s": res.wall_s,
        "real_time_factor": run.rtf,
        "timing_s": res.timing_s,
        "counters": run.counters,
        "scheme": "synchronized + DQI (firmware)" if run.scheme else "off (periodic, ZOH)",
    }


def result(
    metrics: dict[str, Any], table: list[tuple[str, Any, Any]], out_dir: Path
) -> ScenarioResult:
    """The typed result of a scenario (its table rows as :class:`~scenarios.registry.Row`).

    Parameters
    ----------
    metrics : dict
        JSON-able metrics.
    table : list of (str, object, object)
        Rows metric / ours / thesis.
    out_dir : pathlib.Path
        Output folder.
    """
    return ScenarioResult(metrics, [Row(*r) for r in table], str(out_dir))
