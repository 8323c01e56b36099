"""Delay simulator against python-control, exact discretizations, and itself (batch, determinism).

Reference values are produced by independent computations named in each test:
``control.forced_response`` of the delay-free system shifted in time, ``control.c2d`` (exact
zero-order-hold discretization) for the sampled-data loop, and closed-loop ``control.feedback``.
"""

from __future__ import annotations

import inspect

import control
import numpy as np
import pytest

from plants.sim_buffers import RingBuffer
from plants.sim_linear import LinearPlant
from plants.sim_step import rk4_stability_limit, step_for_eigenvalues, suggest_step
from plants.simulator import DiscreteStateSpaceController, simulate

# Lightly damped 2nd-order plant (ω_n = 3 rad/s, ζ = 0.1) with a disturbance input and one
# measured output; plus an integrator state so that the state matrix is singular.
A = np.array([[0.0, 1.0, 0.0], [-9.0, -0.6, 0.0], [1.0, 0.0, 0.0]])
B = np.array([[0.0], [2.0], [0.0]])
Q = np.array([[0.0], [1.0], [0.0]])
C = np.array([[1.0, 0.0, 0.0]])
L = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
PLANT = LinearPlant(A, B, Q, C, L)
DT_S = 0.01
TAU1_S, TAU2_S = 0.12, 0.21  # the ch. 4 delays (3 commands, 6 measurements, T_s = 10 ms)


def _pwl(knots_s: np.ndarray, values: np.ndarray):
    """Piecewise-linear signal with kinks on grid nodes: exact for both RK4 and forced_response."""
    return lambda t: np.array([np.interp(t, knots_s, values)])


@pytest.mark.parametrize("x0", [np.zeros(3), np.array([0.3, -0.2, 0.1])], ids=["rest", "x0"])
def test_linear_plant_with_delays_matches_shifted_forced_response(x0: np.ndarray) -> None:
    rng = np.random.default_rng(1)
    knots = np.arange(0.0, 3.01, 0.1)
    u_vals = np.concatenate([[0.0], rng.uniform(-1, 1, knots.size - 1)])  # no jump at 0
    u_fn = _pwl(knots, u_vals)
    xi_fn = _pwl(knots, rng.uniform(-0.5, 0.5, knots.size))
    res = simulate(PLANT, x0, 3.0, DT_S, tau1_s=TAU1_S, tau2_s=TAU2_S, u_fn=u_fn, xi_fn=xi_fn)

    # Reference: the delay-free system driven by the shifted input u(t − τ1) (0 before) and the
    # undelayed disturbance; its measured output is then shifted by τ2 (ψ = L x0 before).
    sys = control.ss(A, np.hstack([B, Q]), L, np.zeros((2, 2)))
    t = res.t
    u_shift = np.where(t >= TAU1_S, np.interp(t - TAU1_S, knots, u_vals), 0.0)
    xi_vals = np.array([xi_fn(ti)[0] for ti in t])
    ref = control.forced_response(sys, t, np.vstack([u_shift, xi_vals]), X0=x0)
    psi_ref = ref.outputs.T  # (n_t, 2)
    m2 = round(TAU2_S / DT_S)
    expected = np.vstack([np.repeat((L @ x0)[None, :], m2, axis=0), psi_ref[:-m2]])

    # RK4 on a piecewise-linear input is accurate to O(dt⁴·|x'''''|) ≈ 1e-9 here; forced_response
    # is exact for piecewise-linear inputs. 1e-7 leaves room for both, far below any delay
    # error (a one-step shift changes ψ by ~1e-2).
    np.testing.assert_allclose(res.psi_delayed, expected, atol=1e-7)
    np.testing.assert_allclose(res.x, ref.states.T, atol=1e-7)
    np.testing.assert_allclose(res.u_applied[:, 0], u_shift, atol=1e-15)
    np.testing.assert_allclose(res.y, res.x @ C.T, atol=1e-15)


def _closed_loop_error(dt_s: float) -> float:
    # Continuous PI-like block on ψ1; reference: control.feedback of plant and controller
    # (the block already carries the minus sign, so it is closed with sign=+1).
    ctrl = control.ss([[0.0]], [[1.0, 0.0]], [[-1.5]], [[-0.8, 0.0]])
    x0 = np.array([1.0, 0.0, 0.0])
    res = simulate(PLANT, x0, 4.0, dt_s, controller=ctrl)
    cl = control.feedback(control.ss(A, B, L, np.zeros((2, 1))), ctrl, sign=+1)
    ref = control.initial_response(cl, res.t, X0=np.concatenate([x0, [0.0]]))
    return max(
        float(np.max(np.abs(res.x - ref.states[:3].T))),
        float(np.max(np.abs(res.xc[:, 0] - ref.states[3]))),
    )


def test_zero_delay_dynamic_controller_matches_closed_loop_feedback() -> None:
    # The remaining difference is RK4 truncation (|λ|·dt ≈ 0.033, ~1e-7 after 400 steps):
    # it must shrink 16× when dt is halved (order 4), which rules out a wiring error.
    err, err_half = _closed_loop_error(DT_S), _closed_loop_error(DT_S / 2)
    assert err < 5e-7
    assert 12.0 < err / err_half < 20.0


def _sampled_loop_error(dt_s: float) -> float:
    # Sampled-data loop: u_k = K ψ_{k−m2}, held over a step, applied m1 steps later.
    # Exact reference from control.c2d (ZOH): x_{k+1} = Ad x_k + Bd u_{k−m1}.
    K = np.array([[-2.0, -0.5]])
    m1, m2 = round(TAU1_S / dt_s), round(TAU2_S / dt_s)
    x0 = np.array([0.5, 0.0, 0.0])
    res = simulate(
        PLANT, x0, 2.0, dt_s, tau1_s=TAU1_S, tau2_s=TAU2_S, controller=lambda t, psi: psi @ K.T
    )
    d = control.c2d(control.ss(A, B, L, 0), dt_s, method="zoh")
    n = res.t.size
    xs = np.zeros((n, 3))
    us = np.zeros(n)
    xs[0] = x0
    for k in range(n - 1):
        psi_d = L @ xs[max(k - m2, 0)]  # history ψ = L x0 before 0
        us[k] = (K @ psi_d)[0]
        u_a = us[k - m1] if k >= m1 else 0.0
        xs[k + 1] = d.A @ xs[k] + d.B[:, 0] * u_a
    return float(np.max(np.abs(res.x - xs)))


def test_sampled_controller_with_delays_matches_exact_zoh_discretization() -> None:
    # RK4 with the input constant over each step vs the exact ZOH map: truncation only
    # (~(|λ|dt)⁵/120 per step), so ~1e-7 at dt = 10 ms and 16× less at dt/2. A one-step delay
    # error would show as ~1e-2.
    err, err_half = _sampled_loop_error(DT_S), _sampled_loop_error(DT_S / 2)
    assert err < 5e-7
    assert 12.0 < err / err_half < 20.0


def test_discrete_statespace_controller_equals_equivalent_callback() -> None:
    # A discrete control.StateSpace with period 2·dt, and the same controller as a hand-written
    # callback: must give identical trajectories (same arithmetic).
    Ad, Bd, Cd, Dd = [[0.9]], [[0.1, 0.0]], [[-1.0]], [[-0.5, 0.0]]
    ctrl = control.ss(Ad, Bd, Cd, Dd, 2 * DT_S)
    x0 = np.array([0.5, 0.0, 0.0])
    res = simulate(PLANT, x0, 1.0, DT_S, tau1_s=TAU1_S, tau2_s=TAU2_S, controller=ctrl)
    cb = DiscreteStateSpaceController(Ad, Bd, Cd, Dd, 2, np.zeros(1), np.zeros(2), batch=1)
    ref = simulate(PLANT, x0, 1.0, DT_S, tau1_s=TAU1_S, tau2_s=TAU2_S, controller=cb)
    np.testing.assert_array_equal(res.x, ref.x)
    # the command is held for two steps
    assert np.all(res.u_command[0:-1:2, 0] == res.u_command[1::2, 0])


def _scenarios(batch: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(7)
    return rng.uniform(-1, 1, (batch, 3)), rng.uniform(0.5, 2.0, (batch, 1))


def _controllers():
    K = np.array([[-2.0, -0.5]])
    return {
        "open": {"u_fn": None},
        "sampled": {"controller": lambda t, psi: psi @ K.T},
        "block": {"controller": (np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), K)},
    }


@pytest.mark.parametrize("mode", ["open", "sampled", "block"])
def test_batch_equals_loop_over_scenarios(mode: str) -> None:
    x0s, freqs = _scenarios(5)
    kw = dict(_controllers()[mode])
    if mode == "open":
        kw["u_fn"] = lambda t: np.sin(freqs * t)  # (batch, 1)
    batch = simulate(PLANT, x0s, 1.0, DT_S, tau1_s=TAU1_S, tau2_s=TAU2_S, record_every=5, **kw)
    for i in range(x0s.shape[0]):
        kw_i = dict(kw)
        if mode == "open":
            kw_i["u_fn"] = lambda t, f=freqs[i]: np.sin(f * t)
        one = simulate(
            PLANT, x0s[i], 1.0, DT_S, tau1_s=TAU1_S, tau2_s=TAU2_S, record_every=5, **kw_i
        )
        for name in ("x", "u_applied", "u_command", "y", "psi_delayed"):
            np.testing.assert_allclose(
                getattr(batch, name)[i], getattr(one, name), rtol=0, atol=1e-13
            )
    assert batch.x.shape == (5, 21, 3)
    np.testing.assert_allclose(batch.t, np.arange(21) * 5 * DT_S, atol=1e-15)


@pytest.mark.parametrize("mode", ["open", "sampled", "block"])
def test_deterministic(mode: str) -> None:
    x0s, freqs = _scenarios(4)

    def run():
        kw = dict(_controllers()[mode])
        if mode == "open":
            kw["u_fn"] = lambda t: np.sin(freqs * t)
        return simulate(PLANT, x0s, 1.0, DT_S, tau1_s=TAU1_S, tau2_s=TAU2_S, **kw)

    a, b = run(), run()
    for name in ("t", "x", "u_applied", "u_command", "y", "psi_delayed"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_delay_must_be_whole_number_of_steps_and_inputs_exclusive() -> None:
    with pytest.raises(ValueError, match="tau1"):
        simulate(PLANT, np.zeros(3), 1.0, DT_S, tau1_s=0.125)
    with pytest.raises(ValueError, match="t_final"):
        simulate(PLANT, np.zeros(3), 1.005, 0.01)
    with pytest.raises(ValueError, match="not both"):
        simulate(PLANT, np.zeros(3), 1.0, DT_S, u_fn=lambda t: 0.0, controller=lambda t, p: 0.0)


def test_ring_buffer_wraps_and_keeps_history() -> None:
    buf = RingBuffer(4, (2,), history=lambda i: np.array([i, -i], dtype=float), oldest_index=-3)
    np.testing.assert_array_equal(buf.read(-3), [-3.0, 3.0])
    for i in range(10):
        buf.write(i, np.array([10.0 * i, 0.0]))
        np.testing.assert_array_equal(buf.read(i), [10.0 * i, 0.0])
        if i >= 3:
            np.testing.assert_array_equal(buf.read(i - 3), [10.0 * (i - 3), 0.0])


def test_rk4_stability_limits_closed_form_and_boundary() -> None:
    # Imaginary axis: |R(iy)|² = 1 − y⁶/72 + y⁸/576 = 1 at y = 2√2 (closed form).
    assert rk4_stability_limit(1j) == pytest.approx(2.0 * np.sqrt(2.0), rel=1e-9)
    # Real axis: root of 1 + z + z²/2 + z³/6 + z⁴/24 = 1, found independently with numpy.roots.
    roots = np.roots([1 / 24, 1 / 6, 1 / 2, 1, 0])
    real_limit = -min(r.real for r in roots if abs(r.imag) < 1e-12 and r.real < -1e-9)
    assert rk4_stability_limit(-1.0) == pytest.approx(real_limit, rel=1e-9)
    assert real_limit == pytest.approx(2.7853, abs=1e-4)  # textbook value (Hairer–Wanner II)
    with pytest.raises(ValueError):
        rk4_stability_limit(0.1 + 1j)


def test_suggest_step_is_stable_and_divides_delays_and_limit_is_sharp() -> None:
    stiff = LinearPlant(np.diag([-400.0, -1.0]), np.ones((2, 1)))
    s = suggest_step(stiff, stiff.trim(), divides_s=(TAU1_S, TAU2_S), safety=1.0, rtol=1.0)
    assert s.limited_by == "stability"
    for tau in (TAU1_S, TAU2_S):
        assert tau / s.dt_s == pytest.approx(round(tau / s.dt_s), abs=1e-9)
    # Simulated check of the limit: just below decays, just above blows up.
    limit = 2.7853 / 400.0
    for factor, stable in ((0.98, True), (1.02, False)):
        dt = limit * factor
        res = simulate(stiff, np.ones(2), 300 * dt, dt)
        assert bool(abs(res.x[-1, 0]) < 1.0) == stable
    # accuracy-limited default: |λ|·dt <= (120·rtol)^(1/4)
    s2 = step_for_eigenvalues(np.array([-400.0, -1.0]))
    assert s2.limited_by == "accuracy"
    assert 400.0 * s2.dt_s <= (120 * 1e-5) ** 0.25 + 1e-12


@pytest.mark.parametrize("fn", [simulate, suggest_step, step_for_eigenvalues])
def test_every_public_parameter_is_documented(fn) -> None:
    doc = inspect.getdoc(fn) or ""
    for name in inspect.signature(fn).parameters:
        assert name in doc, f"{fn.__name__}: parameter {name} not documented"


@pytest.mark.parametrize(
    "module_name",
    [
        "plants.simulator",
        "plants.sim_step",
        "plants.sim_buffers",
        "plants.sim_linear",
    ],
)
def test_docstring_examples_run(module_name: str) -> None:
    import doctest
    import importlib

    result = doctest.testmod(importlib.import_module(module_name))
    assert result.attempted > 0
    assert result.failed == 0


@pytest.mark.parametrize("mode", ["open", "sampled", "block"])
def test_record_every_subsamples_and_keeps_final_time(mode: str) -> None:
    x0s, freqs = _scenarios(2)
    kw = dict(_controllers()[mode])
    if mode == "open":
        kw["u_fn"] = lambda t: np.sin(freqs * t)
    full = simulate(PLANT, x0s, 1.0, DT_S, tau1_s=TAU1_S, tau2_s=TAU2_S, **kw)
    sub = simulate(PLANT, x0s, 1.0, DT_S, tau1_s=TAU1_S, tau2_s=TAU2_S, record_every=7, **kw)
    idx = [*range(0, 101, 7), 100]  # 100 steps: 0, 7, …, 98 and the final step
    np.testing.assert_allclose(sub.t, full.t[idx], atol=1e-15)
    for name in ("x", "u_applied", "u_command", "y", "psi_delayed"):
        np.testing.assert_array_equal(getattr(sub, name), getattr(full, name)[:, idx])


def test_linear_plant_implements_protocol_and_its_jacobians() -> None:
    from plants.base import Plant, finite_difference_jacobians

    assert isinstance(PLANT, Plant)
    op = PLANT.trim()
    rng = np.random.default_rng(0)
    x, u, xi = rng.standard_normal(3), rng.standard_normal(1), rng.standard_normal(1)
    for analytic, numeric in zip(
        PLANT.jacobians(x, u, xi), finite_difference_jacobians(PLANT, x, u, xi), strict=True
    ):
        np.testing.assert_allclose(analytic, numeric, atol=1e-8)
    lm = PLANT.linearize(op)
    np.testing.assert_array_equal(LinearPlant.from_model(lm).A, A)
