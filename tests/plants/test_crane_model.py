"""Tower crane model: Plant protocol, batching, analytic vs finite-difference Jacobians, physics."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from plants.base import Plant, finite_difference_jacobians
from plants.crane import Crane
from plants.crane import _generated as gen
from plants.registry import get_plant


@pytest.fixture(scope="module")
def crane() -> Crane:
    return Crane()


def _random_points(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """States away from singular geometry (cable not horizontal, payload off the mast)."""
    rng = np.random.default_rng(seed)
    x = np.zeros((n, 16))
    x[:, 0] = rng.uniform(-np.pi, np.pi, n)
    x[:, 1] = rng.uniform(0.2, 1.0, n)
    x[:, 2:4] = rng.uniform(-0.4, 0.4, (n, 2))
    x[:, 4] = rng.uniform(0.3, 1.0, n)
    x[:, 5:10] = rng.uniform(-0.5, 0.5, (n, 5))
    x[:, 10:] = rng.uniform(-0.01, 0.01, (n, 6))
    return x, rng.uniform(-0.5, 1.0, (n, 3)), rng.uniform(-1.0, 1.0, (n, 3))


def test_registered_and_implements_protocol() -> None:
    plant = get_plant("crane")
    assert isinstance(plant, Plant)
    assert len(plant.state_names) == 16
    assert len(plant.input_names) == 3 and len(plant.output_names) == 3
    assert len(plant.measured_names) == 5


def test_batch_equals_loop(crane: Crane) -> None:
    x, w, xi = _random_points(7, seed=3)
    batched = crane.f(x, w, xi)
    looped = np.array([crane.f(x[i], w[i], xi[i]) for i in range(7)])
    np.testing.assert_array_equal(batched.shape, (7, 16))
    np.testing.assert_allclose(batched, looped, rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(
        crane.outputs(x), np.array([crane.outputs(xx) for xx in x]), rtol=1e-14
    )
    A, B, Q = crane.jacobians(x, w, xi)
    for i in range(7):
        Ai, Bi, Qi = crane.jacobians(x[i], w[i], xi[i])
        np.testing.assert_allclose(A[i], Ai, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(B[i], Bi, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(Q[i], Qi, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("k", range(4))
def test_analytic_jacobians_match_finite_differences(crane: Crane, k: int) -> None:
    # Reference: central differences (plants.base) Richardson-extrapolated from steps
    # 1e-2 and 5e-3 (relative), error O(h⁴).  Plain central differences at h = 1e-6 reach only
    # ~1e-3 relative on the smallest entries (|a| ~ 1e-5, next to |ẋ| ~ 1e2: round-off), so the
    # extrapolation is what makes the 1e-6 relative check meaningful.  atol 1e-9 is the
    # reference's own round-off floor (measured ≲ 5e-11).
    x, w, xi = (a[k] for a in _random_points(4, seed=11))
    analytic = crane.jacobians(x, w, xi)
    coarse = finite_difference_jacobians(crane, x, w, xi, rel_step=1e-2)
    fine = finite_difference_jacobians(crane, x, w, xi, rel_step=5e-3)
    for name, got, c, f in zip("ABQ", analytic, coarse, fine, strict=True):
        reference = (4.0 * f - c) / 3.0
        np.testing.assert_allclose(got, reference, rtol=1e-6, atol=1e-9, err_msg=name)


def test_jacobians_at_trim_match_finite_differences(crane: Crane) -> None:
    op = crane.trim()
    lin = crane.linearize(op)
    coarse = finite_difference_jacobians(crane, op.x, op.u, op.xi, rel_step=1e-2)
    fine = finite_difference_jacobians(crane, op.x, op.u, op.xi, rel_step=5e-3)
    for got, c, f in zip((lin.A, lin.B, lin.Q), coarse, fine, strict=True):
        np.testing.assert_allclose(got, (4.0 * f - c) / 3.0, rtol=1e-6, atol=1e-9)


def test_trim_is_a_constant_velocity_motion(crane: Crane) -> None:
    op = crane.trim(omega_rad_s=0.3, x2_m=0.8, x5_m=0.7, q10_rad=0.2)
    xdot = crane.f(op.x, op.u, op.xi)
    expected = np.zeros(16)
    expected[0] = 0.3
    np.testing.assert_allclose(xdot, expected, atol=1e-12)
    assert op.x[0] == 0.2 and op.options["omega_rad_s"] == 0.3
    # q1 is cyclic: shifting it changes nothing else.
    shifted = op.x.copy()
    shifted[0] += 1.234
    np.testing.assert_allclose(crane.f(shifted, op.u, op.xi), xdot, atol=1e-12)
    with pytest.raises(TypeError):
        crane.trim(vx_m_s=1.0)
    with pytest.raises(ValueError, match="cable length"):
        crane.trim(x5_m=0.0)


def test_disturbance_enters_as_generalized_force(crane: Crane) -> None:
    # Q = E⁻¹ [0; e_q1, e_q2, 0, 0, e_q5; 0]: the xi's act where the PID efforts act.
    op = crane.trim()
    Q = crane.linearize(op).Q
    E = gen.mass_matrix(op.x[None], crane._p)[0]
    want = np.zeros((16, 3))
    want[[5, 6, 9], [0, 1, 2]] = 1.0
    np.testing.assert_allclose(E @ Q, want, atol=1e-14)


def test_energy_is_conserved_without_pids(crane: Crane) -> None:
    # Independent check of the Euler–Lagrange equations: with zero PID gains and xi = 0 the crane
    # is conservative, so T + V = ½ q̇ᵀ M(q) q̇ + m5 g (h0 − q5 c3 c4) is constant along the
    # nonlinear motion (M from the generated mass matrix, V written out here).
    p = crane.params
    zero = {k: 0.0 for k in p if k.startswith("lambda_") and not k.startswith("lambda_3")}
    zero["lambda_2_1"] = 1.0  # γ1 = λ21 must be nonzero; with λ01 = λ11 = 0 the gains vanish
    free = Crane(p.replace(**zero))
    gains = free.gains
    assert all(abs(v) < 1e-12 for k, v in gains.items() if not k.startswith("gamma"))

    def energy(x: np.ndarray) -> np.ndarray:
        M = gen.mass_matrix(x, free._p)[:, 5:10, 5:10]
        qd = x[:, 5:10]
        kinetic = 0.5 * np.einsum("bi,bij,bj->b", qd, M, qd)
        potential = p["m5"] * p["g"] * (p["h0"] - x[:, 4] * np.cos(x[:, 2]) * np.cos(x[:, 3]))
        return kinetic + potential

    x0 = np.zeros(16)
    x0[1:10] = [0.6, 0.3, -0.2, 0.8, 0.5, 0.1, -0.4, 0.3, 0.05]
    sol = solve_ivp(
        lambda t, x: free.f(x, np.zeros(3), np.zeros(3)),
        (0.0, 2.0),
        x0,
        method="DOP853",
        rtol=1e-11,
        atol=1e-12,
        t_eval=np.linspace(0.0, 2.0, 21),
    )
    e = energy(sol.y.T[:, :16])
    assert np.ptp(sol.y[2]) > 0.1  # it really swings
    assert np.max(np.abs(e - e[0])) < 1e-8 * abs(e[0])


def test_outputs_match_geometry(crane: Crane) -> None:
    # y1 = x6 + sin x3 x9, y2 = horizontal radius, y3 = payload height (§3.2.1).
    x, _, _ = _random_points(5, seed=5)
    h0 = crane.params["h0"]
    radial = x[:, 1] - x[:, 4] * np.sin(x[:, 3])
    tangential = x[:, 4] * np.sin(x[:, 2]) * np.cos(x[:, 3])
    want = np.column_stack(
        [
            x[:, 5] + np.sin(x[:, 2]) * x[:, 8],
            np.hypot(radial, tangential),
            h0 - x[:, 4] * np.cos(x[:, 2]) * np.cos(x[:, 3]),
        ]
    )
    np.testing.assert_allclose(crane.outputs(x), want, rtol=1e-14)
    np.testing.assert_array_equal(crane.measured(x), x[:, [1, 4, 5, 6, 9]])


@pytest.mark.parametrize("module", ["model", "gains", "pulse"])
def test_docstring_examples_run(module: str) -> None:
    import doctest
    import importlib

    mod = importlib.import_module(f"plants.crane.{module}")
    result = doctest.testmod(mod)
    assert result.attempted > 0 and result.failed == 0
