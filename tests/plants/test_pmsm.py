"""PMSM (thesis ch. 2): eq. 2.1, the trims of §2.4 and the printed linear approximant (2.4)."""

from __future__ import annotations

import numpy as np
import pytest

from plants.base import Plant, finite_difference_jacobians
from plants.pmsm import PMSM
from plants.registry import get_plant

PRINTED = PMSM()  # ψ_r = 0.9 N m/A as printed in §2.4
SUSPECTED = PMSM(PRINTED.params.replace(psi_r=0.031))  # READING.md: value suspected, unconfirmed
PLANTS = [pytest.param(PRINTED, id="psi_r=0.9"), pytest.param(SUSPECTED, id="psi_r=0.031")]
LAMBDAS = (20.0, 20.0)  # §2.4: λ_1 = λ_2 = 20


def _random_point(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    x = np.array([rng.uniform(-2, 2), rng.uniform(-15, 15), rng.uniform(-600, 600)])
    return x, rng.uniform(-50, 50, 2), rng.uniform(-0.1, 0.1, 1)


@pytest.mark.parametrize("plant", PLANTS)
@pytest.mark.parametrize("seed", range(4))
def test_analytic_jacobians_match_finite_differences(plant: PMSM, seed: int) -> None:
    x, u, xi = _random_point(np.random.default_rng(seed))
    for an, fd in zip(
        plant.jacobians(x, u, xi), finite_difference_jacobians(plant, x, u, xi), strict=True
    ):
        np.testing.assert_allclose(an, fd, rtol=1e-6, atol=1e-6 * np.abs(an).max())


@pytest.mark.parametrize("plant", PLANTS)
@pytest.mark.parametrize("t_l", [0.0, 0.02])
def test_trim_is_an_equilibrium(plant: PMSM, t_l: float) -> None:
    op = plant.trim(load_torque_nm=t_l)
    dx = plant.f(op.x, op.u, op.xi)
    # Scale of the largest term: |ω̄ ī_q| and ψ_r ω̄ / L are ~1e4 A/s for ψ_r = 0.9.
    np.testing.assert_allclose(dx, 0.0, atol=1e-12 * np.abs(op.u).max() / plant.params["L"])
    p = plant.params
    assert op.x[2] == pytest.approx((p["n_p"] * p["psi_r"] * op.x[1] - t_l) / p["beta"])


def _printed_2_4(plant: PMSM, wd: float, wq: float, t_l: float) -> tuple[np.ndarray, ...]:
    """A_1, A_3, B_2, D_1 exactly as printed below eq. 2.4 (§2.3.1), in terms of w̄ and T̄_l."""
    p = plant.params
    R, L, psi, n_p, J, beta = (p[k] for k in ("R_l", "L", "psi_r", "n_p", "J", "beta"))
    lam1, lam2 = LAMBDAS
    a = (n_p * wq * psi - t_l) / beta
    A1 = np.array(
        [[-R / L, a, wq], [-a, -R / L, -(L * wd + psi) / L], [0, n_p * psi / J, -beta / J]]
    )
    A3 = np.array([[R / L - lam1, -a, -wq], [a, R / L - lam2, wd + psi / L], [0, 0, 0]])
    B2 = np.array([[lam1, 0, 0], [0, lam2, 0]]).T
    D1 = np.array([[0, 0, 1 / J]]).T
    return A1, A3, B2, D1


@pytest.mark.parametrize("plant", PLANTS)
@pytest.mark.parametrize("t_l", [0.0, 0.02])
def test_inner_loop_linearization_matches_printed_2_4(plant: PMSM, t_l: float) -> None:
    # READING.md: the printed A_1, A_3, B_2 agree with a fresh linearization when
    # ω̄ = (n_p w̄_q ψ_r − T̄_l)/β; D_1's sign is the convention ξ = −T_L.
    op = plant.trim(load_torque_nm=t_l)
    A1, A3, B2, D1 = plant.inner_loop_linearization(op, *LAMBDAS)
    P1, P3, PB, PD = _printed_2_4(plant, op.x[0], op.x[1], t_l)
    np.testing.assert_allclose(A1, P1, rtol=1e-13)
    np.testing.assert_allclose(A3, P3, rtol=1e-13)
    np.testing.assert_array_equal(B2, PB)
    np.testing.assert_allclose(D1, -PD, rtol=1e-15)
    np.testing.assert_allclose(plant.linearize(op).A, P1, rtol=1e-13)  # A_1 = ∂f/∂x of (2.1)


@pytest.mark.parametrize("plant", PLANTS)
def test_inner_loop_linearization_matches_finite_differences_of_2_3(plant: PMSM) -> None:
    op = plant.trim()
    lam = LAMBDAS
    A1, A3, B2, D1 = plant.inner_loop_linearization(op, *lam)
    x0, w0, xi0 = op.x, op.x[:2], op.xi
    args = [x0, x0, w0, xi0]
    for k, expected in enumerate((A1, A3, B2, D1)):
        h = 1e-6 * np.maximum(1.0, np.abs(args[k]))
        cols = []
        for j in range(args[k].size):
            plus, minus = [a.copy() for a in args], [a.copy() for a in args]
            plus[k][j] += h[j]
            minus[k][j] -= h[j]
            df = plant.inner_loop_f(*plus, *lam) - plant.inner_loop_f(*minus, *lam)
            cols.append(df / (2 * h[j]))
        fd = np.array(cols).T
        np.testing.assert_allclose(expected, fd, rtol=1e-6, atol=1e-6 * np.abs(expected).max())


@pytest.mark.parametrize("plant", PLANTS)
def test_eq_2_3_is_eq_2_1_closed_by_eq_2_2(plant: PMSM) -> None:
    # Consistency of the transcriptions: with zero delay, (2.3) = (2.1) with u from (2.2).
    rng = np.random.default_rng(11)
    x = rng.uniform([-2, -15, -600], [2, 15, 600], size=(20, 3))
    w = rng.uniform(-10, 10, size=(20, 2))
    xi = rng.uniform(-0.1, 0.1, size=(20, 1))
    direct = plant.f(x, plant.inner_controller(x, w, *LAMBDAS), xi)
    np.testing.assert_allclose(
        plant.inner_loop_f(x, x, w, xi, *LAMBDAS),
        direct,
        rtol=1e-9,
        atol=1e-9 * np.abs(direct).max(),
    )


def _printed_2_7(plant: PMSM, z: float, f_p: float, f_i: float) -> list[float]:
    """[1, α_3(z), α_2(z), α_1(z), α_0(z)] of eq. 2.7 as printed (§2.3.2), at T̄_l = 0."""
    p = plant.params
    R, L, psi, n_p, J, beta = (p[k] for k in ("R_l", "L", "psi_r", "n_p", "J", "beta"))
    l1, l2 = LAMBDAS
    op = plant.trim()
    i_d, w, t_l = op.x[0], op.x[2], op.xi[0]
    Z = z * z
    a3 = (L * beta + J * (L * Z * (l1 + l2) - 2 * (Z - 1) * R)) / (J * L)
    a2 = (
        (Z - 1) ** 2 * w**2
        + ((Z - 1) * R - L * Z * l1) * ((Z - 1) * R - L * Z * l2) / L**2
        + (
            (1 - Z) * psi**2 * n_p
            + 2 * (1 - Z) * beta * R
            + L * Z * beta * (l1 + l2)
            + L * psi * n_p * (i_d * (1 - Z) + f_p * Z * l2)
        )
        / (J * L)
    )
    a1 = (
        (Z - 1) ** 2 * beta * R**2 / (J * L**2)
        + (Z - 1)
        * R
        / (J * L**2)
        * (
            (Z - 1) * psi**2 * n_p
            - L * Z * beta * (l1 + l2)
            + L * psi * n_p * (i_d * (Z - 1) - f_p * Z * l2)
        )
        + (
            L * t_l * (Z - 1) ** 2 * w
            + 2 * L * (Z - 1) ** 2 * beta * w**2
            + Z
            * (
                (1 - Z) * psi**2 * n_p * l1
                + L * Z * beta * l1 * l2
                + L * psi * n_p * (f_i * l2 + l1 * (i_d * (1 - Z) + f_p * Z * l2))
            )
        )
        / (J * L)
    )
    a0 = f_i * Z * psi * n_p * ((1 - Z) * R + L * Z * l1) * l2 / (J * L)
    return [1.0, a3, a2, a1, a0]


@pytest.mark.parametrize("plant", PLANTS)
@pytest.mark.parametrize("z", [1.0, 0.5, -0.3])
def test_closed_loop_polynomial_matches_printed_eq_2_7(plant: PMSM, z: float) -> None:
    # p(s, z) of (2.7) with z frozen to a real number: det(sI − A_cl(z)) of the inner loop (2.4)
    # closed by the PI (2.6) (f_p = 2, f_i = 6, §2.4) with the measurement delay z on ω and the
    # command delay z on w: δẋ = (A_1 + z²A_3) δx + z B_2 δw, δw_q = (f_p + f_i/s)(δr − z δω).
    f_p, f_i = 2.0, 6.0
    A1, A3, B2, _ = plant.inner_loop_linearization(plant.trim(), *LAMBDAS)
    C = np.array([[0.0, 0.0, 1.0]])
    b = B2[:, [1]]
    A_cl = np.block([[A1 + z * z * (A3 - f_p * b @ C), z * f_i * b], [-z * C, np.zeros((1, 1))]])
    np.testing.assert_allclose(np.poly(A_cl), _printed_2_7(plant, z, f_p, f_i), rtol=1e-9)


def test_batch_evaluation_equals_loop() -> None:
    rng = np.random.default_rng(5)
    pts = [_random_point(rng) for _ in range(30)]
    x, u, xi = (np.array(col) for col in zip(*pts, strict=True))
    np.testing.assert_array_equal(PRINTED.f(x, u, xi), np.array([PRINTED.f(*pt) for pt in pts]))
    assert PRINTED.outputs(x).shape == (30, 1)


def test_registry_protocol_and_psi_r_study() -> None:
    plant = get_plant("pmsm")
    assert isinstance(plant, Plant)
    assert plant.params.record("psi_r").value == 0.9  # data file keeps the printed value
    assert "0.031" in plant.params.record("psi_r").note
    assert SUSPECTED.trim().x[2] == pytest.approx(0.031 * 10.0 / 0.0162)
