"""Planar redundant robot (thesis ch. 4): non-square decoupling, D/O diagonal K, allotment.

Procedure (§4.3):

* **Non-square I/O decoupling** (eq. 4.11): ``Ĥ = [z_1 C (sI−A)^{-1} B; λ]`` with the constant
  completion row ``λ = [λ_1 λ_2 λ_3]``, ``N = 0``, and ``h_i = z_1/Π_j (T_{i,j}s+1)`` (eq. 4.12).
* **D/O diagonalization** (§4.3.2): ``k12 = k15 = k21 = k23 = k24 = k26 = k32 = k35 = 0`` makes
  ``H_Ξ`` diagonal; the ten other entries are free.
* **Balanced allotment** (§4.3.4, eq. 4.10): ``λ_1 = −c_3 λ_3/(c_1 μ)``.
* **Disturbance attenuation** (§4.3.3): the contracting random search of
  :mod:`ground.controller.metaheuristic` over the free entries, cost
  ``J = max(‖(h_Ξ)_1‖∞, ‖(h_Ξ)_2‖∞)`` at the design delay ``τ_1 + τ_2`` (eq. 4.9); a candidate is
  feasible if the loop is stable for all delays in ``[0, τ_1 + τ_2]``. The search is optional:
  by default the printed K (§4.4) is used and evaluated.

Note (READING.md): the printed ``J = 0.5642`` is ``‖(h_Ξ)_1‖∞`` alone; both are reported.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["assemble_K", "design", "lambda_1_for_allotment"]

Array = NDArray[np.float64]


def assemble_K(
    values: NDArray[np.float64], free_entries: list[list[int]], shape: tuple[int, int]
) -> Array:
    """Place the free entries (1-based ``[i, j]``) into a D/O-diagonal K; batched over rows.

    Parameters
    ----------
    values : ndarray, shape (d,) or (b, d)
    free_entries : list of [i, j]
    shape : (m, n)

    Returns
    -------
    ndarray, shape (m, n) or (b, m, n)
    """
    v = np.atleast_2d(np.asarray(values, dtype=float))
    K = np.zeros((v.shape[0], *shape))
    for col, (i, j) in enumerate(free_entries):
        K[:, i - 1, j - 1] = v[:, col]
    return K[0] if np.ndim(values) == 1 else K


def lambda_1_for_allotment(c1: float, c3: float, lambda_3: float, mu: float) -> float:
    """``λ_1 = −c_3 λ_3/(c_1 μ)`` (§4.3.4): makes ``(h_x)_{1,2}(0) = μ (h_x)_{3,2}(0)``.

    Parameters
    ----------
    c1, c3 : float
        Viscous dampings of joints 1 and 3 (N s/m).
    lambda_3 : float
        Completion entry λ_3.
    mu : float
        Allotment ratio of eq. 4.10.
    """
    return -c3 * lambda_3 / (c1 * mu)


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
    """Design the robot controller and return ``(ControllerFile, summary)``.

    Parameters
    ----------
    tau1_s, tau2_s : float, optional
        Command and measurement delays (default §4.4, plant data file).
    trim : mapping, optional
        Robot trim options (the model is linear; the trim only sets the operating point).
    seed : int, optional
        Seed of the metaheuristic (``search=True``); default 0.
    rate_hz : float, optional
        Controller tick rate (default ``design_data/robot.toml``).
    search : bool
        Run the §4.3.3 metaheuristic instead of using the printed K.
    n_total : int, optional
        Budget of accepted samples for the search (default §4.4's ``10^9``: convergence decides).
    progress : callable, optional
        ``progress(accepted, n_total, best_cost)`` during the search (the CLI's progress lines).

    Returns
    -------
    (ControllerFile, dict)
    """
    from ground.controller.controller_file import from_design, load_design_data
    from ground.controller.decoupling import (
        DelayedPlant,
        closed_loop_response,
        design_decoupling,
        lag_shape,
        state_response,
    )
    from ground.controller.delay_loop import DelayedStateFeedback
    from ground.controller.metaheuristic import contracting_random_search
    from ground.controller.stability import stability_verdict
    from plants.registry import get_plant

    data = load_design_data("robot")
    robot = get_plant("robot")
    prm = robot.params
    tau1 = prm["tau_1"] if tau1_s is None else float(tau1_s)
    tau2 = prm["tau_2"] if tau2_s is None else float(tau2_s)
    op = robot.trim(**dict(trim or {}))
    lm = robot.linearize(op)
    free = [list(map(int, e)) for e in data["free_entries"]]
    m, n = lm.B.shape[1], lm.A.shape[0]
    loop = DelayedStateFeedback(lm.A, lm.B, lm.Q, lm.C)
    tau = tau1 + tau2

    search_report = None
    if search:

        def cost(x: Array) -> Array:
            Ks = assemble_K(x, free, (m, n))
            out = np.full(x.shape[0], np.inf)
            ok = loop.margin_sweep(Ks) > tau
            if np.any(ok):
                out[ok] = loop.disturbance_norm(Ks[ok], tau)[0]
            return out

        d = len(free)
        search_report = contracting_random_search(
            cost,
            np.full(d, float(data["search_center"])),
            np.full(d, float(data["search_half_width"])),
            n_loop=int(data["n_loop"]),
            n_rep=int(data["n_rep"]),
            n_total=int(data["n_total"]) if n_total is None else int(n_total),
            threshold=float(data["search_threshold"]),
            e_max=float(data["e_max"]),
            width_factor=0.5,
            convergence="absolute",
            rng=0 if seed is None else int(seed),
            progress=progress or False,
            names=[f"k{i}{j}" for i, j in free],
        )
        k_free = search_report.x
        k_source = "metaheuristic §4.3.3"
    else:
        k_free = np.asarray(data["K_printed"], dtype=float)
        k_source = "§4.4 (printed)"
    K = assemble_K(k_free, free, (m, n))

    lam3, lam2 = float(data["lambda_3"]), float(data["lambda_2"])
    lam1 = lambda_1_for_allotment(prm["c1"], prm["c3"], lam3, float(data["mu"]))
    completion = np.array([[lam1, lam2, lam3]])
    shapes = [lag_shape(T, "4.12") for T in data["T"]]
    plant = DelayedPlant(lm.A, lm.B, lm.C, lm.L, tau1, tau2, Q=lm.Q, actuation="tau1")
    dz = design_decoupling(plant, K, shapes, completion)

    # Analysis.
    w = np.logspace(-3, 2, 200)
    H = closed_loop_response(plant, K, dz.evaluate(w), w)
    hd = dz.h_response(w)
    p = lm.C.shape[0]
    off = H.copy()
    off[:, range(p), range(p)] = 0.0
    Hxi = loop.disturbance_response(K, tau)[0]  # (k, p, q), ω = 0 first
    xi_offdiag = float(max(np.abs(Hxi[:, 0, 1]).max(), np.abs(Hxi[:, 1, 0]).max()))
    norms = [loop.disturbance_norm_single(K, tau, "elementwise")]  # max over all elements
    h1 = _diag_norm(loop, K, tau, 0)
    h2 = _diag_norm(loop, K, tau, 1)
    margin = loop.margin(K)
    verdict = stability_verdict(lm.A, lm.B @ K @ lm.L, tau, lm.C)
    hx0 = state_response(plant, K, dz.evaluate([0.0]), [0.0])[0].real
    achieved = {
        "J": float(max(h1, h2)),
        "h_xi_inf_norms": [h1, h2],
        "J_elementwise_check": norms[0],
        "J_printed": float(data["J_printed"]),
        "xi_offdiag_max": xi_offdiag,
        "delay_margin_s": float(margin.kronecker_s),
        "delay_margin_spectral_s": float(margin.spectral_s),
        "stable_at_design_delay": verdict.stable,
        "stability": verdict.to_json(),
        "decoupling_offdiag_rel": float(np.abs(off).max() / np.abs(hd).max()),
        "decoupling_diag_abs_err": float(np.abs(H[:, range(p), range(p)] - hd).max()),
        "allotment_q1_q3_dc": [float(hx0[0, 1]), float(hx0[2, 1])],
        "G_poles_max_real": float(dz.poles().real.max()),
    }
    inputs = {
        "K_source": k_source,
        "K_free_entries": free,
        "lambda": [lam1, lam2, lam3],
        "mu": float(data["mu"]),
        "seed": seed,
        "search": None if search_report is None else search_report.to_json(),
    }
    rate = float(data["rate_hz"]) if rate_hz is None else float(rate_hz)
    cf = from_design(dz, "robot", rate, op.to_json(), inputs, achieved)
    summary = {"plant": "robot", "tau1_s": tau1, "tau2_s": tau2, "K_source": k_source, **achieved}
    return cf, summary


def _diag_norm(loop: Any, K: Array, tau_s: float, i: int) -> float:
    """``‖(h_Ξ)_i‖∞`` of diagonal element ``i`` by :func:`ground.controller.hinf.hinf_norm`."""
    from ground.controller.hinf import hinf_norm

    def H(w: Array) -> NDArray[np.complex128]:
        vals = loop.disturbance_at(np.broadcast_to(K, (w.size, *K.shape)), tau_s, w)
        return vals[:, i, i]

    return float(hinf_norm(H, loop.omega_grid).norm)
