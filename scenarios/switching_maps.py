"""One step command at a bank point, with or without Dryden turbulence: a point of the maps of
Fig. 6.2 (``J̃`` over the command ``ω̃``) and Fig. 6.4 (``J̃`` over the disturbance multipliers
``g̃``), thesis §6.4.2.

A point is the transition ``χ̄_1 → χ̄_1 + ω̃`` under ``C(χ̄_1)`` of the bank, nonlinear against
linear closed loop with the constant delays the protocol guarantees
(:func:`~ground.controller.switching.transition.simulate_transitions`, the same transition the
target-area search and ``wnc switching map`` use), over the bank's horizon ``T_max``. The
nonlinear loop feels ``ξ_i(t) = g̃_i ξ̃_i(t − t_0)`` with ``ξ̃`` one Dryden realization of the
seed (:func:`plants.disturbances.quadrotor_dryden`); the linear reference is undisturbed, as in
eq. 6.17. Registered as ``switching-step`` so that ``wnc sweep`` can draw the maps; the thesis-
style picture of a stored sweep is :func:`map_png`.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from scenarios.registry import ScenarioOptions, ScenarioResult

__all__ = ["map_png", "switching_step"]

Array = NDArray[np.float64]

#: The cost keys of a point (percent), in the order of eqs. 6.17a-c, 6.18a-b.
COST_KEYS = ("J_inf_pct", "J_2_pct", "J_tilde_pct", "J_1_pct", "J_o_pct")


@functools.lru_cache(maxsize=1)
def _bank() -> Any:
    """The scenario's bank, loaded once per process (a sweep worker reuses it for every point)."""
    from ground.controller.switching.bank import load_bank
    from scenarios.switching import DATA_PATH, switching_data

    return load_bank(DATA_PATH.parent / str(switching_data()["bank"]))


def _dryden(seed: int, gains: Array, duration_s: float, dt_s: float) -> Any:
    from plants.disturbances import quadrotor_dryden
    from plants.registry import get_plant

    params = get_plant("quadrotor").params
    return quadrotor_dryden(params, seed, duration_s + dt_s, dt_s, gains=[float(v) for v in gains])


def switching_step(
    out_dir: Path,
    opts: ScenarioOptions,
    /,
    *,
    omega_1: float | None = None,
    omega_2: float | None = None,
    dryden_g1: float | None = None,
    dryden_g2: float | None = None,
) -> ScenarioResult:
    """The step ``χ̄_1 → χ̄_1 + ω̃`` under ``C(χ̄_1)`` with disturbances ``g̃_i ξ̃_i`` (§6.4.2).

    Parameters
    ----------
    out_dir : pathlib.Path
        Output folder (``metrics.json`` and the responses' picture with ``opts.write``).
    opts : ScenarioOptions
        ``seed`` (the Dryden realization ``ξ̃``), ``duration_s`` (default the bank's ``T_max``
        at ``χ̄_1``); the radio options do not apply (constant delays).
    omega_1, omega_2 : float, optional
        The step ``ω̃`` in m/s (default ``(1, 0.5)``, the command of Fig. 6.4).
    dryden_g1, dryden_g2 : float, optional
        The multipliers ``g̃_1`` (horizontal), ``g̃_2`` (vertical), >= 0 (default 0: no
        disturbance, the points of Fig. 6.2).

    Returns
    -------
    ScenarioResult
        ``metrics``: the costs in percent (``None`` for the zero step, whose costs are 0/0, and
        for a loop that diverged), ``constraints_6_19_hold``, ``good_6_20`` (with the §6.4.2
        thresholds ``ε̃ = ε_1 = ε_o = 0.05``), the disturbance's RMS and peak.

    Raises
    ------
    ValueError
        For the baseline, an attack or a board node (there is no radio here), or a horizon
        shorter than one step.
    """
    from ground.controller.switching.costs import costs
    from ground.controller.switching.transition import simulate_transitions
    from scenarios.common import result
    from scenarios.switching import switching_data

    if not opts.scheme or opts.attack is not None or opts.node_factory is not None:
        raise ValueError(
            "switching-step simulates the constant delays the protocol guarantees: "
            "--no-scheme, --attack and a board do not apply"
        )
    sd = switching_data()
    bank = _bank()
    point = bank.points[0]
    c = point.controller
    s = bank.settings
    dt = float(s["dt"])
    default_w = [float(v) for v in sd["map_omega"]]
    w = np.array(
        [default_w[0] if omega_1 is None else omega_1, default_w[1] if omega_2 is None else omega_2]
    )
    g = np.array([0.0 if dryden_g1 is None else dryden_g1, 0.0 if dryden_g2 is None else dryden_g2])
    T = float(point.area["horizon_s"]) if opts.duration_s is None else float(opts.duration_s)
    T = dt * round(T / dt)
    if not T > 0.0:
        raise ValueError(f"duration_s must be at least one step of {dt:g} s")
    sig = _dryden(opts.seed, g, T, dt) if np.any(g != 0.0) else None
    with np.errstate(all="ignore"):  # a diverging loop is reported, not raised
        tr = simulate_transitions(c, c.y_bar, c.y_bar + w, T, dt_s=dt, xi=sig)
    eps = {k: float(sd[f"map_{k}"]) for k in ("eps_tilde", "eps_1", "eps_o")}
    cost: dict[str, float | None] = dict.fromkeys(COST_KEYS)
    hold: bool | None = None
    good: bool | None = None
    diverged = False
    if np.any(w != 0.0):
        try:
            ci = costs(tr.pair(0), float(s["mu"]))
        except ValueError:  # non-finite response: the loop diverged
            diverged, hold, good = True, False, False
        else:
            values = (ci.j_inf_pct, ci.j_2_pct, ci.j_tilde_pct, ci.j_1_pct, ci.j_o_pct)
            cost = dict(zip(COST_KEYS, values, strict=True))
            hold = ci.j_1_pct <= 100 * eps["eps_1"] and ci.j_o_pct <= 100 * eps["eps_o"]
            good = hold and ci.j_tilde_pct <= 100 * eps["eps_tilde"]
    xi_v = np.zeros((1, 2)) if sig is None else sig.values[0]
    metrics: dict[str, Any] = {
        "scenario": "switching-step",
        "thesis": "§6.4.2, Figs 6.2 and 6.4",
        "seed": opts.seed,
        "point": point.name,
        "duration_s": T,
        "dt_s": dt,
        "omega_tilde_m_s": w.tolist(),
        "dryden_gains": g.tolist(),
        **cost,
        "constraints_6_19_hold": hold,
        "good_6_20": good,
        "diverged": diverged,
        "eps_tilde_pct": 100 * eps["eps_tilde"],
        "xi_rms_m_s": [float(v) for v in np.sqrt(np.mean(xi_v**2, axis=0))],
        "xi_peak_m_s": [float(v) for v in np.max(np.abs(xi_v), axis=0)],
        "y_final_m_s": [float(v) for v in tr.y[0, -1]] if not diverged else None,
    }
    table = [
        ("omega~ (vx, vz) [m/s]", w.tolist(), "(1, 0.5) in Fig. 6.4"),
        ("g~ (horizontal, vertical)", g.tolist(), "[0, 10]^2 in Fig. 6.4"),
        ("J~ [%]", cost["J_tilde_pct"], "< 5 practically everywhere (Fig. 6.4)"),
        ("(6.19) holds", hold, "grey where not"),
    ]
    if opts.write:
        _write(out_dir, metrics, tr, diverged)
    return result(metrics, table, out_dir)


def _write(out_dir: Path, metrics: dict[str, Any], tr: Any, diverged: bool) -> None:
    import json

    from emulator.cosim.plots import Curve, Figure, write_figures

    out_dir.mkdir(parents=True, exist_ok=True)
    if not diverged:
        figs = [
            Figure(
                f"step_{name}",
                f"Step at chi_1: {name}",
                f"{name} [m/s]",
                [
                    Curve(tr.t_s, tr.y[0, :, i], "nonlinear, disturbed"),
                    Curve(tr.t_s, tr.dy[0, :, i] + tr.y_bar[i], "linear, xi = 0", "--"),
                ],
            )
            for i, name in enumerate(("v_x", "v_z"))
        ]
        write_figures(figs, out_dir)
    text = json.dumps(metrics, indent=2, allow_nan=False)
    (out_dir / "metrics.json").write_text(text + "\n")


def map_png(ds: Any, x: str, y: str, path: Path, title: str, z: str = "J_tilde_pct") -> Path:
    """A stored sweep of ``switching-step`` drawn as the thesis draws Figs 6.2 and 6.4: filled
    contours of ``J̃``, grey where (6.19) fails (or the loop diverged), the ``ε̃`` contour in red.

    Parameters
    ----------
    ds : xarray.Dataset
        :func:`scenarios.sweep.store.open_dataset` of the sweep (other swept dimensions, such as
        seeds, are averaged; a point counts as failing if it fails for any of them).
    x, y : str
        The swept parameters of the axes.
    path : pathlib.Path
        PNG to write.
    title : str
        Figure title.
    z : str
        Metric drawn (default ``J_tilde_pct``).

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    ValueError
        If ``x`` or ``y`` is not swept, or the store is not a ``switching-step`` sweep.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for name in (x, y):
        if name not in ds.dims:
            raise ValueError(f"{name}: not a swept parameter; swept: {', '.join(ds.dims)}")
    need = (z, "constraints_6_19_hold", "eps_tilde_pct")
    if any(v not in ds.data_vars for v in need):
        raise ValueError("the store is not a sweep of switching-step (no J~ / (6.19) metrics)")
    rest = [d for d in ds[need[0]].dims if d not in (x, y)]
    zz = ds[need[0]].transpose(y, x, *rest).values.reshape(ds.sizes[y], ds.sizes[x], -1)
    ok = ds[need[1]].transpose(y, x, *rest).values.reshape(zz.shape)
    with np.errstate(all="ignore"):
        zm = np.nanmean(zz, axis=2)
    fail = np.any(ok == 0.0, axis=2)
    level = float(np.nanmax(ds[need[2]].values))
    xv, yv = ds[x].values, ds[y].values
    fig, ax = plt.subplots(figsize=(5.6, 4.8), dpi=110)
    finite = np.isfinite(zm)
    top = float(np.nanmax(zm)) if finite.any() else 1.0
    filled = np.where(finite, zm, top)  # a diverged point drawn at the top level, and grey
    cf = ax.contourf(xv, yv, filled, levels=14, cmap="viridis")
    fig.colorbar(cf, ax=ax, label=f"{z.removesuffix('_pct')} [%]")
    lines = ax.contour(
        xv, yv, filled, levels=np.asarray(cf.levels)[1::2], colors="k", linewidths=0.4
    )
    ax.clabel(lines, fontsize=6, fmt="%.3g")
    bad = (fail | ~finite).astype(float)
    if bad.any():  # grey where (6.19) fails, as the thesis draws it
        ax.contourf(xv, yv, bad, levels=[0.5, 1.5], colors=["0.55"], alpha=0.75)
    if np.nanmin(filled) < level < np.nanmax(filled):
        ax.contour(xv, yv, filled, levels=[level], colors="r", linewidths=1.6)
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.set_title(
        f"{title} ({len(xv)}x{len(yv)})\nred: e~ = {level:g} %, grey: (6.19) fails", fontsize=9
    )
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
