"""The cycle model against independent computations (scipy.signal, quadrature)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad_vec
from scipy.linalg import expm
from scipy.signal import cont2discrete

from ground.node.estimation import cycle_model, measurement_variance
from plants.registry import get_plant


@pytest.fixture(scope="module")
def lm():
    plant = get_plant("quadrotor")
    return plant.linearize(plant.trim(vx_m_s=1.0, vz_m_s=0.0))


def test_cycle_discretization_equals_tick_by_tick_zoh(lm) -> None:
    # Independent: scipy's ZOH discretization at one tick, stepped over the 14 ticks of a cycle.
    sub_s, n_sub = 0.005, 14
    beta = [0.1, 0.1]
    m = cycle_model(lm.A, lm.B, lm.Q, lm.L, sub_s, n_sub, beta, np.ones(6))
    Ad, Bd, *_ = cont2discrete((lm.A, lm.B, lm.L, np.zeros((6, 2))), sub_s, method="zoh")
    rng = np.random.default_rng(4)
    x0 = rng.normal(size=6)
    u = rng.normal(size=(n_sub, 2))
    x = x0.copy()
    for j in range(n_sub):
        x = Ad @ x + Bd @ u[j]
    pred = m.Phi @ x0 + m.Gamma @ u.reshape(-1)
    np.testing.assert_allclose(pred, x, rtol=1e-10, atol=1e-12)


def test_process_noise_equals_quadrature(lm) -> None:
    # Q_c = Γ_ξ diag(β²/3) Γ_ξᵀ with Γ_ξ = ∫_0^C e^{As} ds E, by adaptive quadrature.
    sub_s, n_sub, beta = 0.005, 14, np.array([0.1, 0.2])
    m = cycle_model(lm.A, lm.B, lm.Q, lm.L, sub_s, n_sub, beta, np.ones(6))
    gam, _ = quad_vec(lambda s: expm(lm.A * s) @ lm.Q, 0.0, n_sub * sub_s, epsabs=1e-14)
    expected = gam @ np.diag(beta**2 / 3.0) @ gam.T
    np.testing.assert_allclose(m.Qc, expected, rtol=1e-8, atol=1e-16)


def test_model_error_maps_through_the_measured_outputs(lm) -> None:
    base = cycle_model(lm.A, lm.B, lm.Q, lm.L, 0.005, 14, [0.1, 0.1], np.ones(6))
    var = np.arange(1.0, 7.0) * 1e-6
    m = cycle_model(lm.A, lm.B, lm.Q, lm.L, 0.005, 14, [0.1, 0.1], np.ones(6), var)
    np.testing.assert_allclose(m.Qc - base.Qc, np.diag(var), atol=1e-18)  # L = I here


def test_measurement_variance_adds_quantization_and_floors() -> None:
    v = measurement_variance([0.2, 0.0, 0.0], [0.0, 0.02, 0.0], [20.48, 20.48, 20.48])
    assert v[0] == pytest.approx(0.04)
    assert v[1] == pytest.approx(0.02**2 / 12.0)
    assert 0.0 < v[2] <= (1e-9 * 20.48) ** 2 * (1 + 1e-12)


def test_bad_arguments_are_rejected(lm) -> None:
    with pytest.raises(ValueError, match="tick"):
        cycle_model(lm.A, lm.B, lm.Q, lm.L, 0.0, 14, [0.1, 0.1], np.ones(6))
    with pytest.raises(ValueError, match="per channel"):
        cycle_model(lm.A, lm.B, lm.Q, lm.L, 0.005, 14, [0.1], np.ones(6))
