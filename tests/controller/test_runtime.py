"""Runtime realization: closed loop with the delayed linear plant reproduces h_i; no allocation.

Own minimal simulator (exact ZOH discretization of the plant, delays as integer-tick buffers),
independent of the controller's construction. Tolerance 1e-3 (brief); at dt = 2 ms the
measured error is ~4e-4 (it is ~dt·0.2: 2.1e-3 at 10 ms, see docs/reproduction.md).
"""

from __future__ import annotations

import tracemalloc

import control
import numpy as np
import pytest
import scipy.linalg

from ground.controller.controller_file import load
from ground.controller.design.robot import design as robot_design
from ground.controller.runtime import RuntimeController, delay_ticks

DT_S = 0.002


def _simulate(cf, omega, n_steps, dt_s=DT_S):
    lm = cf.linear_model
    A, B, C, L = (np.asarray(lm[k], float) for k in ("A", "B", "C", "L"))
    tau_u = cf.tau1_s if cf.actuation == "tau1" else cf.tau2_s
    tau_psi = cf.tau2_s if cf.actuation == "tau1" else cf.tau1_s
    rc = RuntimeController.from_controller_file(cf, dt_s)
    return _simulate_matrices(A, B, C, L, tau_u, tau_psi, rc, omega, n_steps, dt_s)


def _simulate_matrices(A, B, C, L, tau_u, tau_psi, rc, omega, n_steps, dt_s=DT_S):
    """Exact ZOH discretization of the plant; delays as integer-tick look-backs."""
    n, m = B.shape
    M = scipy.linalg.expm(np.block([[A, B], [np.zeros((m, n + m))]]) * dt_s)
    Phi, Gam = M[:n, :n], M[:n, n:]
    nu, npsi = delay_ticks(tau_u, dt_s), delay_ticks(tau_psi, dt_s)
    xs = np.zeros((n_steps, n))
    us = np.zeros((n_steps, m))
    x = np.zeros(n)
    for k in range(n_steps):
        xs[k] = x
        psi = L @ xs[k - npsi] if k >= npsi else np.zeros(L.shape[0])
        us[k] = rc.step(psi, omega)
        x = Phi @ x + Gam @ (us[k - nu] if k >= nu else np.zeros(m))
    return xs @ C.T, nu


def _reference(cf, i, n_steps, nu, dt_s=DT_S):
    sh = cf.design["shapes"][i]
    return _reference_tf(sh["num"], sh["den"], n_steps, nu, dt_s)


def _reference_tf(num, den, n_steps, nu, dt_s=DT_S):
    """Designed h_i step response: h̃_i's exact step response shifted by the actuation delay."""
    t = np.arange(n_steps) * dt_s
    _, y = control.step_response(control.tf(num, den), T=t)
    out = np.zeros(n_steps)
    out[nu:] = y[: n_steps - nu]
    return out


@pytest.fixture(scope="module")
def robot_file(tmp_path_factory):
    from ground.controller.controller_file import save

    cf, _ = robot_design()
    path = save(cf, tmp_path_factory.mktemp("rt") / "robot.json")
    return load(path)


@pytest.mark.parametrize("channel", [0, 1])
def test_robot_step_responses_match_design(robot_file, channel) -> None:
    n = int(12.0 / DT_S)
    omega = np.zeros(2)
    omega[channel] = 1.0
    y, nu = _simulate(robot_file, omega, n)
    ref = _reference(robot_file, channel, n, nu)
    assert np.abs(y[:, channel] - ref).max() < 1e-3
    assert np.abs(y[:, 1 - channel]).max() < 1e-3


def test_crane_step_response_channel_2(tmp_path) -> None:
    from ground.controller.controller_file import save
    from ground.controller.design.crane import design

    cf = load(save(design()[0], tmp_path / "crane.json"))
    n = int(30.0 / DT_S)  # ζ up to 2.2 s (§3.2.11): settled after ~30 s
    y, nu = _simulate(cf, np.array([0.0, 1.0, 0.0]), n)
    ref = _reference(cf, 1, n, nu)
    assert np.abs(y[:, 1] - ref).max() < 1e-3
    assert max(np.abs(y[:, 0]).max(), np.abs(y[:, 2]).max()) < 1e-3


def test_quadrotor_entrywise_realization_closed_loop() -> None:
    from ground.controller.decoupling import (
        DelayedPlant,
        lag_shape,
        precompensator_delay_rational,
    )
    from ground.controller.runtime import realize_delay_rational
    from plants.registry import get_plant

    qp = get_plant("quadrotor")
    lm = qp.linearize(qp.trim(vx_m_s=1.0, vz_m_s=0.0))
    K = np.array(  # §6.3.3 printed gains
        [
            [0.795026, 0.00664283, -0.666126, 0.418422, -1.48802, 1.50202],
            [0.613156, 0.000427085, -0.665786, 0.266778, -1.48116, 1.49513],
        ]
    )
    plant = DelayedPlant(lm.A, lm.B, lm.C, np.eye(6), 0.09, 0.21, Q=lm.Q)  # τ of §6.3.3
    shape = lag_shape([0.3, 0.4, 0.5, 0.6, 0.7], "6.12")
    G = precompensator_delay_rational(plant, K, [shape] * 2)
    A_w, B_w, outs = realize_delay_rational(G)
    # The hold couples the channels through the fast motor poles (b ≈ 280): the off-diagonal
    # response is 1.7e-3 at 2 ms and 8.6e-4 at 1 ms (measured), so this loop runs at 1 kHz.
    dt_s = 0.001
    rc = RuntimeController(K, A_w, B_w, outs, plant.basis_s, dt_s)
    n = int(8.0 / dt_s)
    om = np.array([1.0, 0.0])
    y, nu = _simulate_matrices(lm.A, lm.B, lm.C, np.eye(6), 0.09, 0.21, rc, om, n, dt_s)
    ref = _reference_tf(shape.num, shape.den, n, nu, dt_s)
    assert np.abs(y[:, 0] - ref).max() < 1e-3
    assert np.abs(y[:, 1]).max() < 1e-3


def test_step_is_allocation_free(robot_file) -> None:
    rc = RuntimeController.from_controller_file(robot_file, DT_S)
    psi, om = np.zeros(6), np.ones(2)
    for _ in range(300):  # warm up (numpy caches)
        rc.step(psi, om)
    tracemalloc.start()
    base, _ = tracemalloc.get_traced_memory()
    tracemalloc.reset_peak()
    for _ in range(2000):
        rc.step(psi, om)
    cur, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert cur - base < 64  # nothing retained per step (2000 steps)
    assert peak - base < 200  # no array is created per step (an array header alone is ~112 B)


def test_load_from_path(tmp_path, robot_file) -> None:
    from ground.controller.controller_file import save

    path = save(robot_file, tmp_path / "r.json")
    rc = RuntimeController.load(path)
    assert rc.dt_s == pytest.approx(1.0 / robot_file.rate_hz)
    assert rc.ticks == [0, round((robot_file.tau1_s + robot_file.tau2_s) * robot_file.rate_hz)]


def test_delays_must_be_integer_ticks(robot_file) -> None:
    with pytest.raises(ValueError, match="integer multiple"):
        RuntimeController.from_controller_file(robot_file, 0.007)
    assert delay_ticks(0.21, 0.01) == 21


def test_realize_delay_rational_matches_evaluation() -> None:
    from ground.controller.delay_rational import DelayRationalMatrix as M
    from ground.controller.runtime import realize_delay_rational

    basis = (0.1, 0.2)
    G = M(
        [
            [
                M.scalar({(0, 0): [1.0, 2.0], (1, 1): [0.5]}, [1.0, 3.0, 2.0], basis).entries[0][0],
                M.scalar({(0, 1): [3.0]}, [1.0, 1.0], basis).entries[0][0],
            ]
        ],
        basis,
    )
    A_w, B_w, outs = realize_delay_rational(G)
    w = np.array([0.0, 0.3, 2.0, 9.0])
    val = np.zeros((w.size, 1, 2), complex)
    for k, (C, D) in outs.items():
        R = np.array([np.linalg.solve(1j * x * np.eye(len(A_w)) - A_w, B_w) for x in w])
        val += np.exp(-1j * w * np.dot(k, basis))[:, None, None] * (C @ R + D)
    assert np.abs(val - G.evaluate(w)).max() < 1e-12
    with pytest.raises(ValueError, match="not realizable"):
        realize_delay_rational(M.scalar({(-1, 0): [1.0]}, [1.0, 1.0], basis))


def test_robot_on_the_plant_library_simulator(robot_file) -> None:
    """Second, independent loop: the plant library's RK4 delay simulator (plants,
    sampled controller with zero-order hold) driving the robot plant model itself."""
    from plants.registry import get_plant
    from plants.simulator import simulate

    robot = get_plant("robot")
    op = robot.trim()
    rc = RuntimeController.from_controller_file(robot_file, DT_S)
    omega = np.array([0.0, 1.0])

    def step(t_s, psi_delayed):
        return op.u + rc.step(np.asarray(psi_delayed, float).ravel() - op.psi, omega)

    t_end = 12.0
    res = simulate(
        robot,
        op.x,
        t_end,
        DT_S,
        tau1_s=robot_file.tau1_s,
        tau2_s=robot_file.tau2_s,
        op=op,
        controller=step,
    )
    y = res.y - op.y
    n = res.t.size
    nu = delay_ticks(robot_file.tau1_s, DT_S)
    ref = _reference(robot_file, 1, n, nu)
    assert np.abs(y[:, 1] - ref).max() < 1e-3
    assert np.abs(y[:, 0]).max() < 1e-3


def test_static_precompensator_without_state() -> None:
    """n_w = 0 (a pure gain G = z^k D): delay line only."""
    rc = RuntimeController(
        np.zeros((1, 1)),
        np.zeros((0, 0)),
        np.zeros((0, 1)),
        {(1, 0): (np.zeros((1, 0)), np.array([[2.0]]))},
        (0.03, 0.0),
        0.01,
    )
    out = [float(rc.step(np.zeros(1), np.ones(1))[0]) for _ in range(5)]
    assert out == [0.0, 0.0, 0.0, 2.0, 2.0]  # 3 ticks of delay, then D ω
