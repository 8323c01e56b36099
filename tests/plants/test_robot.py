"""Planar redundant robot (thesis ch. 4): Euler–Lagrange model vs printed matrices of eq. 4.1."""

from __future__ import annotations

import numpy as np
import pytest

from plants.base import Plant, finite_difference_jacobians
from plants.registry import get_plant
from plants.robot import PlanarRobot

PLANT = PlanarRobot()
# Unequal dampings/masses, so that c_1, c_2, c_3 (and m_2, m_3) cannot be confused.
DISTINCT = PlanarRobot(PLANT.params.replace(c1=1.0, c2=2.5, c3=4.0, m2=9.0))


def _random_point(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return rng.uniform(-1, 1, 6), rng.uniform(-5, 5, 3), rng.uniform(-0.1, 0.1, 2)


@pytest.mark.parametrize("plant", [PLANT, DISTINCT], ids=["§4.4 data", "distinct c, m"])
@pytest.mark.parametrize("seed", range(3))
def test_analytic_jacobians_match_finite_differences(plant: PlanarRobot, seed: int) -> None:
    # The closed forms (printed below eq. 4.1, a_{4,4} sign restored) vs central differences of
    # the Euler–Lagrange model M q̈ = r − c q̇ + J_eᵀ ξ: two independent derivations.
    x, u, xi = _random_point(np.random.default_rng(seed))
    for an, fd in zip(
        plant.jacobians(x, u, xi), finite_difference_jacobians(plant, x, u, xi), strict=True
    ):
        np.testing.assert_allclose(an, fd, rtol=1e-6, atol=1e-6 * np.abs(an).max())


def test_printed_a44_sign_is_wrong_and_minus_makes_the_plant_damped() -> None:
    # READING.md: a_{4,4} must be −c_1/(m_1+m_2). With the printed "+" the velocity block would
    # have an eigenvalue with positive real part.
    lm = PLANT.linearize(PLANT.trim())
    p = PLANT.params
    assert lm.A[3, 3] == pytest.approx(-p["c1"] / (p["m1"] + p["m2"]), rel=1e-14)
    assert np.all(np.linalg.eigvals(lm.A[3:, 3:]).real < 0)
    printed = lm.A.copy()
    printed[3, 3] = -printed[3, 3]
    assert np.linalg.eigvals(printed[3:, 3:]).real.max() > 0


@pytest.mark.parametrize("plant", [PLANT, DISTINCT], ids=["§4.4 data", "distinct c, m"])
def test_characteristic_polynomial_matches_printed_alphas(plant: PlanarRobot) -> None:
    # det(sI − A) = s³ (s³ + α_4 s² + α_3 s + α_2), α's printed in §4.3.1 (denominator of |Ĥ|),
    # with (c_1 + c_2) in α_4 read as (c_1 + c_3) (READING.md); "distinct" tells them apart.
    p = plant.params
    m1, m2, m3, c1, c2, c3 = (p[k] for k in ("m1", "m2", "m3", "c1", "c2", "c3"))
    m12, m23 = m1 + m2, m2 + m3
    a4 = (c1 + c3) / m12 + c3 / m3 + c2 / m23
    a3 = (c2 * c3 * m12 + c2 * (c1 + c3) * m3 + c1 * c3 * m23) / (m12 * m3 * m23)
    a2 = c1 * c2 * c3 / (m12 * m3 * m23)
    A = plant.linearize(plant.trim()).A
    np.testing.assert_allclose(np.poly(A), [1, a4, a3, a2, 0, 0, 0], rtol=1e-9, atol=1e-12)
    if c2 != c3:
        assert not np.isclose(np.poly(A)[1], (c1 + c2) / m12 + c3 / m3 + c2 / m23)


def test_output_and_measurement_matrices() -> None:
    lm = PLANT.linearize(PLANT.trim())
    # READING.md: C is 2×6 with y_1 = q_2 and y_2 = q_1 + q_3 (the OCR printed 2×5).
    np.testing.assert_array_equal(lm.C, [[0, 1, 0, 0, 0, 0], [1, 0, 1, 0, 0, 0]])
    np.testing.assert_array_equal(lm.L, np.eye(6))
    # J: f_x drives q_2 like r_2 (j_{5,1} = b_{5,2}); f_z drives q̈_3 only (j_{6,2} = 1/m_3).
    assert lm.Q[4, 0] == lm.B[4, 1]
    assert lm.Q[5, 1] == pytest.approx(1.0 / PLANT.params["m3"])
    assert np.count_nonzero(lm.Q) == 2


@pytest.mark.parametrize(("xe", "ze", "share"), [(0.2, 0.25, 0.5), (0.45, 0.125, 0.3)])
def test_trim_is_a_rest_point_at_the_requested_position(xe: float, ze: float, share: float) -> None:
    op = PLANT.trim(x_m=xe, z_m=ze, q1_share=share)
    np.testing.assert_array_equal(PLANT.f(op.x, op.u, op.xi), 0.0)
    np.testing.assert_allclose(op.y, [xe, ze], rtol=1e-15)
    assert op.x[0] == pytest.approx(share * ze)


def test_batch_evaluation_equals_loop() -> None:
    rng = np.random.default_rng(3)
    pts = [_random_point(rng) for _ in range(40)]
    x, u, xi = (np.array(col) for col in zip(*pts, strict=True))
    np.testing.assert_allclose(
        PLANT.f(x, u, xi), np.array([PLANT.f(*pt) for pt in pts]), rtol=1e-15, atol=1e-15
    )
    np.testing.assert_allclose(PLANT.outputs(x), np.array([PLANT.outputs(p[0]) for p in pts]))


def test_registry_and_protocol() -> None:
    plant = get_plant("robot")
    assert isinstance(plant, Plant)
    assert (len(plant.state_names), len(plant.input_names), len(plant.output_names)) == (6, 3, 2)
