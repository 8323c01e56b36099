"""Quadrotor (ch. 5–6): the I/O-decoupling precompensator of eqs. 6.10–6.12 for a given K.

The feedback K comes from :mod:`ground.controller.design.quadrotor` (pole placement and the
§6.3.2 search, analysis engineer) or as printed (§6.4.2). The decoupling matrix ``D*`` of the
quadrotor is singular (both velocities see the total thrust first), so the structured
state-space construction of :func:`ground.controller.decoupling.design_decoupling` does not
apply; ``G = [I − z1z2 K L_B] [z1 C L_B]^{-1} diag(h_i)`` is formed with the delay-rational
algebra (:func:`ground.controller.decoupling.precompensator_delay_rational`), checked on a grid
against the pointwise formula and the closed loop, and realized with one companion block per
column (:func:`ground.controller.runtime.realize_delay_rational`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

__all__ = ["design"]


def _printed_gain(data: Mapping[str, Any], vx: float, vz: float) -> tuple[np.ndarray, str]:
    """The printed K of the thesis for this trim (§6.4.2 or §6.5.3.1), else ``ValueError``."""
    for key, where in (("K_printed", "§6.4.2"), ("K_printed_2", "§6.5.3.1")):
        if np.allclose(data[f"{key}_trim"], [vx, vz], atol=1e-9):
            return np.asarray(data[key], dtype=float), f"{where} (printed)"
    raise ValueError(
        f"no printed K for the trim ({vx}, {vz}) m/s (printed: (1, 0) and (4, 3)); use --search"
    )


def design(
    tau1_s: float | None = None,
    tau2_s: float | None = None,
    trim: Mapping[str, float] | None = None,
    seed: int | None = None,
    rate_hz: float | None = None,
    search: bool = False,
    n_total: int | None = None,
    progress: Callable[[int, int, float], None] | None = None,
) -> tuple[Any, dict[str, Any]]:
    """Quadrotor controller file (K and the eq. 6.10 G) and a summary.

    Parameters
    ----------
    tau1_s, tau2_s : float, optional
        Command and measurement delays (default §6.4.2, plant data file).
    trim : mapping, optional
        ``vx_m_s``, ``vz_m_s`` (default the plant's nominal trim, §6.4.2).
    seed : int, optional
        Seed of the §6.3.2 search (``search=True``).
    rate_hz : float, optional
        Tick rate (default ``design_data/quadrotor.toml``).
    search : bool
        Design K with the §6.3.2 search (analysis module) instead of the printed K.
    n_total : int, optional
        Search budget (accepted samples).
    progress : callable, optional
        ``progress(accepted, n_total, best_cost)`` during the search (the CLI's progress lines).

    Returns
    -------
    (ControllerFile, dict)
    """
    from ground.controller.controller_file import ControllerFile, load_design_data
    from ground.controller.decoupling import (
        DelayedPlant,
        closed_loop_response,
        lag_shape,
        precompensator_delay_rational,
        precompensator_formula_response,
    )
    from ground.controller.design.quadrotor import QuadrotorDesign, SearchSettings
    from ground.controller.runtime import realize_delay_rational
    from ground.controller.stability import stability_verdict
    from plants.registry import get_plant

    data = load_design_data("quadrotor")
    qp = get_plant("quadrotor")
    prm = qp.params
    tau1 = prm["tau_1"] if tau1_s is None else float(tau1_s)
    tau2 = prm["tau_2"] if tau2_s is None else float(tau2_s)
    op = qp.trim(**dict(trim or {}))
    lm = qp.linearize(op)
    vx, vz = (float(v) for v in op.y[:2])
    qd = QuadrotorDesign(vx, vz)
    search_json = None
    if search:
        settings = SearchSettings(tau_s=tau1 + tau2, tau_max_s=tau1 + tau2)
        if n_total is not None:
            settings = SearchSettings(tau_s=tau1 + tau2, tau_max_s=tau1 + tau2, n_total=n_total)
        report = qd.search(settings, rng=0 if seed is None else seed, progress=progress or False)
        K = qd.gains(report.x[None])[0]
        search_json = report.to_json()
        k_source = "§6.3.2 search (ground.controller.design.quadrotor)"
    else:
        K, k_source = _printed_gain(data, vx, vz)
    L = np.eye(lm.A.shape[0])  # all states measured (§6.2)
    plant = DelayedPlant(lm.A, lm.B, lm.C, L, tau1, tau2, Q=lm.Q, actuation="tau1")
    shapes = [lag_shape(T, "6.12") for T in data["T"]]
    G = precompensator_delay_rational(plant, K, shapes)
    A_w, B_w, outs = realize_delay_rational(G)

    w = np.logspace(-3, 2, 200)
    Gw = G.evaluate(w)
    Gf = precompensator_formula_response(plant, K, shapes, w)
    H = closed_loop_response(plant, K, Gw, w)
    hd = np.stack([np.exp(-1j * w * tau1) / np.polyval(sh.den, 1j * w) for sh in shapes], axis=1)
    off = H.copy()
    off[:, [0, 1], [0, 1]] = 0.0
    an = qd.analyze(K, tau1 + tau2)
    verdict = stability_verdict(lm.A, lm.B @ K @ L, tau1 + tau2, lm.C)
    achieved = {
        "J": an["J_d"],
        "delay_margin_s": an["delay_margin_s"],
        "delay_margin_spectral_s": an["delay_margin_spectral_s"],
        "stable_at_design_delay": verdict.stable,
        "stability": verdict.to_json(),
        "decoupling_offdiag_rel": float(np.abs(off).max() / np.abs(hd).max()),
        "decoupling_diag_abs_err": float(np.abs(H[:, [0, 1], [0, 1]] - hd).max()),
        "coefficient_rel_error": float(np.abs(Gw - Gf).max() / np.abs(Gf).max()),
        "G_order": int(A_w.shape[0]),
    }
    lmj = {"A": lm.A, "B": lm.B, "C": lm.C, "L": L, "Q": lm.Q}
    cf = ControllerFile(
        plant="quadrotor",
        tau1_s=tau1,
        tau2_s=tau2,
        actuation="tau1",
        rate_hz=float(data["rate_hz"]) if rate_hz is None else float(rate_hz),
        K=K,
        G=G.to_json(),
        realization={
            "A": A_w.tolist(),
            "B": B_w.tolist(),
            "outputs": [
                {"exponents": list(k), "C": c.tolist(), "D": d.tolist()}
                for k, (c, d) in sorted(outs.items())
            ],
            "discretization": "zoh",
        },
        linear_model={k: np.asarray(v).tolist() for k, v in lmj.items()},
        trim=op.to_json(),
        design={
            "shapes": [h.to_json() for h in shapes],
            "K_source": k_source,
            "seed": seed,
            "search": search_json,
            "realizability": {
                "G_max_prediction_s": G.max_prediction_s(),
                "G_relative_degrees": G.relative_degrees().tolist(),
            },
        },
        achieved=achieved,
    )
    summary = {"plant": "quadrotor", "tau1_s": tau1, "tau2_s": tau2, "K_source": k_source}
    return cf, {**summary, **achieved}
