"""Convergence order of the delay simulator on a linear DDE with an exact solution.

Reference: x'(t) = −x(t − 1), x = 1 on [−1, 0]. The exact solution is piecewise polynomial,
built here by the method of steps with exact polynomial integration (numpy.polynomial), which
is independent of the simulator: on [n, n + 1], x(t) = x(n) − ∫_n^t x(s − 1) ds.

The loop is realised as the integrator plant x' = u, ψ = x with the static controller u = −ψ and
the unit delay split between command (τ1) and measurement (τ2) in three ways. On [0, 3] the
solution is a cubic and RK4 (Simpson in t) is exact, so the horizon is [0, 8] (degree 8).
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.polynomial import Polynomial

from plants.sim_linear import LinearPlant
from plants.simulator import simulate

HORIZON_S = 8.0
# Steps 1/8 … 1/64 (all divide the delays 0.5 and 1). Below 1/64 the error (1e-10) reaches the
# round-off of evaluating the degree-8 exact pieces, which would bend the fitted slope.
DTS_S = np.array([1 / 8, 1 / 16, 1 / 32, 1 / 64])
STATIC_NEGATIVE_FEEDBACK = (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), -np.eye(1))


def _method_of_steps(horizon: int) -> list[Polynomial]:
    """Pieces p_n valid on [n − 1, n] for n = 1 … horizon (p_0 = history on [−1, 0])."""
    pieces = [Polynomial([1.0])]
    for n in range(horizon):
        delayed = pieces[-1](Polynomial([-1.0, 1.0]))  # p(t − 1)
        anti = delayed.integ()
        pieces.append(pieces[-1](float(n)) - (anti - anti(float(n))))
    return pieces


def _exact(t: np.ndarray) -> np.ndarray:
    pieces = _method_of_steps(int(HORIZON_S))
    idx = np.clip(np.ceil(t).astype(int), 1, int(HORIZON_S))
    return np.array([pieces[i](ti) for i, ti in zip(idx, t, strict=True)])


def _max_error(dt_s: float, tau1_s: float, controller: object) -> float:
    res = simulate(
        LinearPlant(A=[[0.0]], B=[[1.0]]),
        np.ones(1),
        HORIZON_S,
        dt_s,
        tau1_s=tau1_s,
        tau2_s=1.0 - tau1_s,
        controller=controller,
        u_history=-1.0,  # u = −x = −1 before t = 0
    )
    return float(np.max(np.abs(res.x[:, 0] - _exact(res.t))))


def test_method_of_steps_reference_is_right() -> None:
    # Hand values: on [0,1] x = 1 − t; on [1,2] x = t²/2 − 2t + 3/2 (so x(2) = −1/2).
    t = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
    np.testing.assert_allclose(_exact(t), [1.0, 0.5, 0.0, -0.375, -0.5], atol=1e-15)
    # Pieces are continuous at the integers and satisfy the DDE at interior points (to the
    # round-off of composing degree-8 polynomials, ~1e-12).
    pieces = _method_of_steps(int(HORIZON_S))
    for n in range(1, int(HORIZON_S)):
        assert pieces[n](n) == pytest.approx(pieces[n + 1](n), abs=1e-12)
        s = n + 0.3
        assert pieces[n + 1].deriv()(s) == pytest.approx(-pieces[n](s - 1.0), abs=1e-10)


@pytest.mark.parametrize("tau1_s", [0.0, 0.5, 1.0], ids=["tau2=1", "split", "tau1=1"])
def test_rk4_order_four_on_linear_dde(tau1_s: float) -> None:
    errors = np.array([_max_error(dt, tau1_s, STATIC_NEGATIVE_FEEDBACK) for dt in DTS_S])
    slope = np.polyfit(np.log(DTS_S), np.log(errors), 1)[0]
    # Classical RK4 has order 4; the fitted slope of max error vs dt must be 4 ± 0.25
    # (measured 3.99-4.00: error ratios 16.0 per halving).
    assert slope == pytest.approx(4.0, abs=0.25)
    assert errors[-1] < 1e-9


def test_sampled_controller_is_first_order_approximation_of_continuous_law() -> None:
    # A callback is a sampled (zero-order-hold) controller: as an approximation of the
    # continuous law u = −x(t − 1) its error is O(dt) (documented in simulator.py).
    errors = np.array([_max_error(dt, 0.5, lambda t, psi: -psi) for dt in DTS_S])
    slope = np.polyfit(np.log(DTS_S), np.log(errors), 1)[0]
    assert slope == pytest.approx(1.0, abs=0.15)


def test_open_loop_input_keeps_order_four() -> None:
    # x' = u(t − τ1), u = cos t for t >= 0 and u = 0 before (default history): the input jumps
    # at t = τ1 (a grid node) and x(t) = sin(t − τ1) for t >= τ1, 0 before.
    tau1_s = 0.5

    def err(dt_s: float) -> float:
        res = simulate(
            LinearPlant(A=[[0.0]], B=[[1.0]]),
            np.zeros(1),
            4.0,
            dt_s,
            tau1_s=tau1_s,
            u_fn=lambda t: np.array([np.cos(t)]),
        )
        t = res.t
        exact = np.where(t >= tau1_s, np.sin(t - tau1_s), 0.0)
        return float(np.max(np.abs(res.x[:, 0] - exact)))

    errors = np.array([err(dt) for dt in DTS_S])
    slope = np.polyfit(np.log(DTS_S), np.log(errors), 1)[0]
    assert slope == pytest.approx(4.0, abs=0.25)


def test_jump_from_history_at_delay_keeps_order_four() -> None:
    # Default histories: ψ = x0 = 1, but u = 0 (no op) while the controller's first output is
    # u = −ψ_d = −1: the applied input jumps 0 → −1 at t = τ1 = 0.5 (a grid node). Exact:
    # x = 1 on [0, 0.5], then x(t) = X(t − 0.5) with X the reference DDE solution above. Taking
    # the end-of-step stage at t = τ1 as the left limit keeps order 4; without it the jump would
    # act one step early with weight 1/6 (error O(dt)).
    def err(dt_s: float) -> float:
        res = simulate(
            LinearPlant(A=[[0.0]], B=[[1.0]]),
            np.ones(1),
            6.5,
            dt_s,
            tau1_s=0.5,
            tau2_s=0.5,
            controller=STATIC_NEGATIVE_FEEDBACK,
        )
        exact = np.where(res.t <= 0.5, 1.0, _exact(np.maximum(res.t - 0.5, 0.0)))
        return float(np.max(np.abs(res.x[:, 0] - exact)))

    errors = np.array([err(dt) for dt in DTS_S])
    slope = np.polyfit(np.log(DTS_S), np.log(errors), 1)[0]
    assert slope == pytest.approx(4.0, abs=0.25)
