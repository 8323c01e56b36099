"""I/O decoupling (eqs. 3.15, 4.11, 6.10): closed loop diagonal to 1e-8 and equal to h_i.

The closed loop is evaluated by direct complex solves of the delayed loop (independent of how
G is built); G is also compared with the pointwise formula and the delay-rational algebra.
"""

from __future__ import annotations

import numpy as np
import pytest

from ground.controller.decoupling import (
    DelayedPlant,
    closed_loop_response,
    design_decoupling,
    lag_shape,
    precompensator_delay_rational,
    precompensator_formula_response,
    transmission_zeros,
    zero_dynamics_eigenvalues,
)
from plants.registry import get_plant

W = np.logspace(-3, 2, 120)
REL = 1e-8  # brief: off-diagonal |H_ij| < 1e-8 · max|H_ii|


def _check_diagonal(plant, K, shapes, d):
    H = closed_loop_response(plant, K, d.evaluate(W), W)
    hd = d.h_response(W)
    p = len(shapes)
    off = H.copy()
    off[:, range(p), range(p)] = 0.0
    assert np.abs(off).max() < REL * np.abs(hd).max()
    assert np.abs(H[:, range(p), range(p)] - hd).max() < REL * np.abs(hd).max()


@pytest.fixture(scope="module")
def robot():
    rb = get_plant("robot")
    lm = rb.linearize(rb.trim())
    # §4.4 printed K (D/O sparsity of §4.3.2)
    K = np.zeros((3, 6))
    for (i, j), v in zip(
        [(1, 1), (1, 3), (1, 4), (1, 6), (2, 2), (2, 5), (3, 1), (3, 3), (3, 4), (3, 6)],
        [-3.1501, 2.6512, 0.664, -4.4848, -5.5564, -3.4635, 2.2635, -4.2886, 7.1497, -4.8208],
        strict=True,
    ):
        K[i - 1, j - 1] = v
    plant = DelayedPlant(lm.A, lm.B, lm.C, lm.L, 0.12, 0.21, Q=lm.Q)  # τ of §4.4
    return plant, K


def test_robot_non_square_decoupling(robot) -> None:
    plant, K = robot
    shapes = [lag_shape([0.5, 0.6, 0.7])] * 2  # eq. 4.12, §4.4
    lam = np.array([[1.0, 0.5, -1.0]])  # λ of §4.4
    d = design_decoupling(plant, K, shapes, lam)
    _check_diagonal(plant, K, shapes, d)
    Gf = precompensator_formula_response(plant, K, shapes, W, lam)
    assert np.abs(d.evaluate(W) - Gf).max() < 1e-10 * np.abs(Gf).max()
    # delay-rational algebra: z1^{-1} of Ĥ^{-1} cancels with z1 of h_i -> realizable
    Gd = precompensator_delay_rational(plant, K, shapes, lam)
    assert Gd.is_realizable()
    assert set(Gd.exponents()) == {(0, 0), (1, 1)}  # eq. 4.13 form: G̃ + z1 z2 Ĝ
    assert np.abs(Gd.evaluate(W) - Gf).max() < 1e-6 * np.abs(Gf).max()
    # thesis §4.3.1: p̃_i contains s + (c1λ1 − c3λ3)/((m1+m2)λ1) = s + 4/12.47
    prm = get_plant("robot").params
    zero = -(prm["c1"] * 1.0 - prm["c3"] * -1.0) / ((prm["m1"] + prm["m2"]) * 1.0)
    assert np.min(np.abs(d.poles() - zero)) < 1e-9
    assert d.realizability()["G_stable"]


def test_quadrotor_needs_the_coefficient_route() -> None:
    """Ch. 6: D* is singular (both outputs see the total thrust first), so the structured
    realization refuses; the delay-rational formula (coefficient algebra) still decouples to
    1e-8 despite the ill-conditioning (b ≈ 280, READING.md); measured off-diagonal ~7e-10."""
    qp = get_plant("quadrotor")
    lm = qp.linearize(qp.trim(vx_m_s=1.0, vz_m_s=0.0))
    # §6.3.3 printed K (rows k1, k2)
    K = np.array(
        [
            [0.795026, 0.00664283, -0.666126, 0.418422, -1.48802, 1.50202],
            [0.613156, 0.000427085, -0.665786, 0.266778, -1.48116, 1.49513],
        ]
    )
    plant = DelayedPlant(lm.A, lm.B, lm.C, np.eye(6), 0.09, 0.21, Q=lm.Q)  # τ of §6.3.3
    shapes = [lag_shape([0.3, 0.4, 0.5, 0.6, 0.7], "6.12")] * 2  # T of §6.3.3
    with pytest.raises(ValueError, match="D\\* is singular"):
        design_decoupling(plant, K, shapes)
    Gd = precompensator_delay_rational(plant, K, shapes)
    assert Gd.is_realizable()
    H = closed_loop_response(plant, K, Gd.evaluate(W), W)
    hd = np.stack([np.exp(-1j * W * 0.09) / np.polyval(sh.den, 1j * W) for sh in shapes], axis=1)
    assert max(np.abs(H[:, 0, 1]).max(), np.abs(H[:, 1, 0]).max()) < REL * np.abs(hd).max()
    assert np.abs(H[:, [0, 1], [0, 1]] - hd).max() < REL * np.abs(hd).max()


def test_crane_square_decoupling_and_zeros() -> None:
    from ground.controller.design.crane import design

    _, s = design()
    assert s["decoupling_offdiag_rel"] < REL
    assert s["decoupling_diag_abs_err"] < REL
    assert s["G_poles_max_real"] < 0  # marginal zero modes cancelled by α and removed
    # zero dynamics vs Rosenbrock pencil (independent), finite part
    cr = get_plant("crane")
    lm = cr.linearize(cr.trim())
    keep = list(range(1, 16))  # q1 cyclic (zero column)
    z1 = zero_dynamics_eigenvalues(lm.A[np.ix_(keep, keep)], lm.B[keep], lm.C[:, keep])
    z2 = transmission_zeros(lm.A[np.ix_(keep, keep)], lm.B[keep], lm.C[:, keep])
    z2 = z2[np.abs(z2) < 1e3]
    assert len(z1) == len(z2)
    for z in z1:
        assert np.min(np.abs(z2 - z)) < 1e-6 * max(1.0, abs(z))


def test_realizability_errors() -> None:
    A = np.array([[0.0, 1.0], [-2.0, -3.0]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[1.0, 0.0]])
    plant = DelayedPlant(A, B, C, np.eye(2), 0.1, 0.2)
    with pytest.raises(ValueError, match="relative degree"):
        design_decoupling(plant, np.zeros((1, 2)), [lag_shape([0.5])])  # r = 2 > 1
    with pytest.raises(ValueError, match="completion"):
        design_decoupling(
            DelayedPlant(A, np.hstack([B, B]), C, np.eye(2), 0.1, 0.2),
            np.zeros((2, 2)),
            [lag_shape([0.5, 0.6])],
        )


def test_index_of_realizability_of_the_inverse(robot) -> None:
    """§3.2.10: the index of realizability of [H_B]^{-1} is −τ_u, so h_i needs ≥ τ_u."""
    from ground.controller.delay_rational import DelayRationalMatrix as M
    from ground.controller.delay_rational import stack_rows

    plant, _ = robot
    HB = M.from_state_space(plant.A, plant.B, plant.C, None, plant.basis_s, plant.exp_u)
    Hhat = stack_rows([HB, M.constant([[1.0, 0.5, -1.0]], plant.basis_s)])  # λ of §4.4
    idx = Hhat.inv().column_delay_index_s()
    assert idx[:2] == pytest.approx([-plant.tau_u_s] * 2)  # columns facing diag(h)
    assert idx[2] == pytest.approx(0.0)  # the completion column
    # h_i = z_u h̃_i (index τ_u) makes the product causal: checked on G itself
    G = precompensator_delay_rational(
        plant, robot[1], [lag_shape([0.5, 0.6, 0.7])] * 2, [[1.0, 0.5, -1.0]]
    )
    assert G.max_prediction_s() == 0.0
    assert np.all(G.column_delay_index_s() >= 0.0)
