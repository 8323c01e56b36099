"""Step 4 of §6.5.2 for a whole bank: the horizon ``T_max`` of the costs and ``γ*_j`` of every
nominal point (:mod:`ground.controller.switching.areas` on the transitions of
:mod:`ground.controller.switching.transition`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ground.controller.switching.areas import AreaCheck, check_area, search_gamma
from ground.controller.switching.bank import Bank
from ground.controller.switching.costs import Costs, costs
from ground.controller.switching.transition import TrimController, simulate_transitions

__all__ = ["compute_areas", "horizon_s", "transition_evaluator"]

Array = NDArray[np.float64]

#: Horizon of the settling computation of :func:`horizon_s` (s): the closed-loop poles of the
#: printed designs are near −0.8 s⁻¹ (ρ of §6.4.2), six of them, so 1 % takes about 15 s.
_SETTLE_WINDOW_S = 60.0


def horizon_s(ctrl: TrimController, eps_T: float, dt_s: float) -> float:
    """``T_max`` of eq. 6.17: when every state and input of ``S_L,CL(χ̄_j)`` has settled.

    For unit steps of each command channel, a signal ``z`` has settled at ``t`` when
    ``|z(t') − z(∞)| ≤ ε_T · max |z − z(0)|`` for every ``t' ≥ t`` (its own largest move as the
    scale, so that variables returning to their start, like the pitch rate, count too).

    Parameters
    ----------
    ctrl : TrimController
    eps_T : float
        Band ``ε_T`` (§6.4.2: 0.01).
    dt_s : float
        Step, in s.

    Returns
    -------
    float
        ``T_max − t_0`` in s, a whole number of steps.
    """
    yb = ctrl.y_bar
    steps = yb + np.eye(yb.size)
    tr = simulate_transitions(ctrl, yb, steps, _SETTLE_WINDOW_S, dt_s=dt_s)
    t = tr.t_s
    last = 0.0
    for sig in (tr.dx, tr.du):
        for b in range(sig.shape[0]):
            z = sig[b]
            scale = np.max(np.abs(z - z[0]), axis=0)
            out = np.abs(z - z[-1]) > eps_T * scale
            idx = np.nonzero(out.any(axis=1))[0]
            if idx.size:
                last = max(last, float(t[min(idx[-1] + 1, t.size - 1)]))
    return float(np.ceil(last / dt_s - 1e-9) * dt_s)


def transition_evaluator(
    ctrl: TrimController,
    duration_s: float,
    mu: float,
    dt_s: float,
    plant: Any | None = None,
    u_range: tuple[float, float] | None = None,
) -> Callable[[Array, Array], list[Costs]]:
    """``evaluate(y_s, points)``: the costs of the transitions ``y_s → point`` under ``ctrl``.

    Parameters
    ----------
    ctrl : TrimController
    duration_s : float
        ``T_max − t_0``.
    mu : float
        Weight of ``J̃``.
    dt_s : float
        Step.
    plant : Plant, optional
        Nonlinear plant (default the quadrotor).
    u_range : (float, float), optional
        Command saturation of the nonlinear loop.

    Returns
    -------
    callable
    """

    def evaluate(y_s: Array, points: Array) -> list[Costs]:
        tr = simulate_transitions(
            ctrl, y_s, points, duration_s, dt_s=dt_s, plant=plant, u_range=u_range
        )
        return [costs(tr.pair(b), mu) for b in range(points.shape[0])]

    return evaluate


def compute_areas(
    bank: Bank,
    progress: Callable[[str], None] | None = None,
    n_dir: int | None = None,
) -> Bank:
    """Step 4: ``γ*_j`` of every point (eq. 6.27), stored in ``point.area``.

    Parameters
    ----------
    bank : Bank
        Its ``settings`` give ``μ``, the thresholds and the grid.
    progress : callable, optional
        Called with one line per trial level.
    n_dir : int, optional
        Override of the grid directions (density check).

    Returns
    -------
    Bank
        The same object, areas filled in.
    """
    s = bank.settings
    dirs = int(s["area_directions"]) if n_dir is None else int(n_dir)
    radii = [float(r) for r in s["area_radii"]]
    dt = float(s["dt"])
    for pt in bank.points:
        ctrl = pt.controller
        T = horizon_s(ctrl, float(s["eps_T"]), dt)
        evaluate = transition_evaluator(ctrl, T, float(s["mu"]), dt)

        def check(gamma: float, ctrl: TrimController = ctrl, ev: Any = evaluate) -> AreaCheck:
            c = check_area(
                ev,
                ctrl.y_bar,
                gamma,
                mu=float(s["mu"]),
                eps_tilde=float(s["eps_tilde"]),
                eps_1=float(s["eps_1"]),
                eps_o=float(s["eps_o"]),
                n_dir=dirs,
                radii=radii,
            )
            if progress is not None:
                progress(
                    f"{ctrl.name}: gamma {gamma:.4f} {'ok' if c.ok else 'fails'} "
                    f"(worst J~ {c.worst_j_tilde_pct:.3f} %)"
                )
            return c

        r = search_gamma(check, float(s["area_gamma_max"]), float(s["area_gamma_tol"]))
        pt.area = {
            "gamma_star": r.gamma_star,
            "capped": r.capped,
            "gamma_fail": r.gamma_fail,
            "horizon_s": T,
            "n_dir": dirs,
            "radii": radii,
            "checks": [asdict(c) for c in r.checks],
        }
    return bank
