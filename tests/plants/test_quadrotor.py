"""Quadrotor (thesis ch. 5–6): trims of §6.2, analytic vs finite-difference Jacobians, batching."""

from __future__ import annotations

import numpy as np
import pytest

from plants.base import Plant, finite_difference_jacobians
from plants.quadrotor import Quadrotor
from plants.registry import get_plant

PLANT = Quadrotor()

# (v_x, v_z) in m/s -> ū_1 = ū_2 in V, as printed in the thesis.
THESIS_TRIMS = [
    pytest.param(1.0, 0.0, 6.0304, id="§6.4.2 nominal (1, 0)"),
    pytest.param(4.0, 3.0, 6.1559, id="§6.5.3.1 chi_2 (4, 3)"),
    pytest.param(-1.0, -1.0, 5.9889, id="§6.5.3.1 rho_0 (-1, -1)"),
    pytest.param(2.5, 1.5, 6.0931, id="§6.5.3.1 rho_1 (2.5, 1.5)"),
    pytest.param(5.2, 4.8, 6.2307, id="§6.5.3.1 rho_2 (5.2, 4.8)"),
]


@pytest.mark.parametrize(("vx", "vz", "u_thesis"), THESIS_TRIMS)
def test_trim_voltage_matches_thesis_to_4_decimals(vx: float, vz: float, u_thesis: float) -> None:
    op = PLANT.trim(vx_m_s=vx, vz_m_s=vz)
    # The thesis prints 4 decimals: agreement means |ours - printed| <= half a unit of the 4th.
    assert abs(op.u[0] - u_thesis) <= 0.5e-4
    assert op.u[1] == op.u[0]
    np.testing.assert_array_equal(op.y, [vx, vz])


RNG = np.random.default_rng(20261214)
RANDOM_VELOCITIES = [tuple(v) for v in RNG.uniform([-6.0, -5.0], [6.0, 6.0], size=(8, 2))]


@pytest.mark.parametrize(("vx", "vz"), [(1.0, 0.0), (4.0, 3.0), *RANDOM_VELOCITIES])
def test_trim_is_an_equilibrium_of_the_nonlinear_model(vx: float, vz: float) -> None:
    # Independent check of the §6.2 closed forms: f(x̄, ū, 0) = 0 with the model of eq. 6.1.
    op = PLANT.trim(vx_m_s=vx, vz_m_s=vz)
    dx = PLANT.f(op.x, op.u, op.xi)
    # Scale: the largest single term of f_5 (a_0 ~ 190 rad/s^2); f_2, f_3 terms are ~10 m/s^2.
    np.testing.assert_allclose(dx, 0.0, atol=1e-10 * PLANT.params["a_0"])


def test_trim_rejects_a_descent_faster_than_the_drag_limit() -> None:
    p = PLANT.params
    with pytest.raises(ValueError, match="no trim"):
        PLANT.trim(vx_m_s=0.0, vz_m_s=-1.01 * p["g"] * p["m_q"] / p["k_dtz"])


def _random_point(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    x = np.array(
        [
            rng.uniform(-0.6, 0.6),  # θ (rad)
            rng.uniform(-6, 6),  # v_x
            rng.uniform(-5, 6),  # v_z
            rng.uniform(-2, 2),  # q
            rng.uniform(100, 400),  # ω_f (hover: 181 rad/s)
            rng.uniform(100, 400),  # ω_r
        ]
    )
    return x, rng.uniform(4, 8, 2), rng.uniform(-1, 1, 2)


@pytest.mark.parametrize("seed", range(6))
def test_analytic_jacobians_match_finite_differences(seed: int) -> None:
    x, u, xi = _random_point(np.random.default_rng(seed))
    analytic = PLANT.jacobians(x, u, xi)
    numeric = finite_difference_jacobians(PLANT, x, u, xi)
    for an, fd in zip(analytic, numeric, strict=True):
        # 1e-6 relative to the matrix's largest entry (entries span 1e-3 .. 1e2).
        np.testing.assert_allclose(an, fd, rtol=1e-6, atol=1e-6 * np.abs(an).max())


@pytest.mark.parametrize(("vx", "vz"), [(1.0, 0.0), (4.0, 3.0), (-1.0, -1.0)])
def test_linearization_matches_printed_element_formulas(vx: float, vz: float) -> None:
    # The element formulas printed below eq. 6.3, transcribed here as the reference.
    p = PLANT.params
    m, K, J = p["m_q"], p["K_l"], p["J_qy"]
    lm = PLANT.linearize(PLANT.trim(vx_m_s=vx, vz_m_s=vz))
    x1, x6 = lm.op.x[0], lm.op.x[5]
    s, c = np.sin(x1), np.cos(x1)
    A = np.zeros((6, 6))
    A[0, 3] = 1
    A[1, 0] = 4 * x6**2 * K * c / m
    A[1, 1] = -p["k_dtx"] / m
    A[1, 4] = A[1, 5] = 4 * x6 * K * s / m
    A[2, 0] = -4 * x6**2 * K * s / m
    A[2, 2] = -p["k_dtz"] / m
    A[2, 4] = A[2, 5] = 4 * x6 * K * c / m
    A[3, 4] = -2 * np.sqrt(2) * p["d"] * x6 * K / J
    A[3, 5] = -A[3, 4]
    A[4, 4] = A[5, 5] = -2 * p["a_2"] * x6 - p["a_1"]
    A[3, 3] = -p["k_ay"] / J
    B = np.zeros((6, 2))
    B[4, 0] = B[5, 1] = p["b"]
    Q = np.zeros((6, 2))
    Q[1, 0] = p["k_dtx"] / m
    Q[2, 1] = p["k_dtz"] / m
    np.testing.assert_allclose(lm.A, A, rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(lm.B, B)
    np.testing.assert_allclose(lm.Q, Q, rtol=1e-12)
    np.testing.assert_array_equal(lm.C, [[0, 1, 0, 0, 0, 0], [0, 0, 1, 0, 0, 0]])
    np.testing.assert_array_equal(lm.L, np.eye(6))


def test_horizontal_cruise_gives_a21_equal_g_as_printed_in_ch5() -> None:
    # §5.2 prints a_{2,1} = g for the horizontal-cruise trims (v_z = 0) of ch. 5.
    for vx in (0.0, 1.0, 5.0):
        lm = PLANT.linearize(PLANT.trim(vx_m_s=vx, vz_m_s=0.0))
        assert lm.A[1, 0] == pytest.approx(PLANT.params["g"], rel=1e-12)


def test_batch_evaluation_equals_loop() -> None:
    rng = np.random.default_rng(7)
    pts = [_random_point(rng) for _ in range(50)]
    x, u, xi = (np.array(col) for col in zip(*pts, strict=True))
    batched = PLANT.f(x, u, xi)
    assert batched.shape == (50, 6)
    looped = np.array([PLANT.f(*pt) for pt in pts])
    np.testing.assert_array_equal(batched, looped)
    np.testing.assert_array_equal(PLANT.outputs(x), x[:, 1:3])
    np.testing.assert_array_equal(PLANT.measured(x), x)


def test_registry_and_protocol() -> None:
    plant = get_plant("quadrotor")
    assert isinstance(plant, Plant)
    assert len(plant.state_names) == 6 and len(plant.input_names) == 2
    # ψ_r-style study: replacing a parameter changes the trim accordingly (heavier: more volts).
    heavy = Quadrotor(PLANT.params.replace(m_q=0.5))
    assert heavy.trim().u[0] > PLANT.trim().u[0]


@pytest.mark.parametrize("vx", [-3.0, 0.0, 1.0, 4.5])
def test_ch6_trims_reduce_to_the_ch5_horizontal_cruise_formulas(vx: float) -> None:
    # §6.2: "in the special case x̄_3* = 0 ... reduces to" the nominal points of §5.2, which are
    # transcribed here as an independent closed form.
    p = PLANT.params
    m, g, K, kx = p["m_q"], p["g"], p["K_l"], p["k_dtx"]
    r = g**2 * m**2 + vx**2 * kx**2
    theta = np.arctan(vx * kx / (g * m))
    omega = r**0.25 / (2 * np.sqrt(K))
    u = (4 * p["a_0"] * K + 2 * p["a_1"] * np.sqrt(K) * r**0.25 + p["a_2"] * np.sqrt(r)) / (
        4 * p["b"] * K
    )
    op = PLANT.trim(vx_m_s=vx, vz_m_s=0.0)
    np.testing.assert_allclose(op.x, [theta, vx, 0, 0, omega, omega], rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(op.u, [u, u], rtol=1e-13)
