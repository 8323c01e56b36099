"""Disturbance generators: bounds, H_f of §5.4, Dryden statistics (MIL-F-8785C), seeding."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

from plants import disturbances as dist
from plants.params import load_params

QUAD = load_params("quadrotor")


def test_random_levels_are_bounded_held_seeded_and_uniform() -> None:
    sig = dist.random_bounded_levels(
        1, [0.1, 0.3], hold_s=0.1, duration_s=20.0, dt_s=0.01, batch=50
    )
    v = sig.values
    assert v.shape == (50, 2001, 2)
    assert np.all(np.abs(v[..., 0]) <= 0.1) and np.all(np.abs(v[..., 1]) <= 0.3)
    levels = v[:, :2000, :].reshape(50, 200, 10, 2)
    assert np.all(levels == levels[:, :, :1, :])  # constant over each 0.1 s hold
    # Uniform on [−b, b]: variance b²/3. 10 000 levels per channel: std of the estimate ≈ 0.9 %.
    np.testing.assert_allclose(
        levels[:, :, 0, :].var(axis=(0, 1)), np.array([0.1, 0.3]) ** 2 / 3, rtol=0.05
    )
    again = dist.random_bounded_levels(1, [0.1, 0.3], 0.1, 20.0, 0.01, batch=50)
    other = dist.random_bounded_levels(2, [0.1, 0.3], 0.1, 20.0, 0.01, batch=50)
    np.testing.assert_array_equal(again.values, v)
    assert not np.array_equal(other.values, v)
    # Batch members are independent scenarios.
    corr = np.corrcoef(levels[:, :, 0, 0])
    assert np.abs(corr[np.triu_indices(50, 1)]).max() < 0.4


def test_hold_must_be_a_multiple_of_the_step() -> None:
    with pytest.raises(ValueError, match="multiple"):
        dist.random_bounded_levels(0, 0.1, hold_s=0.015, duration_s=1.0, dt_s=0.01)


def test_sampled_signal_zoh_and_linear_evaluation() -> None:
    values = np.array([[[0.0], [1.0], [3.0]]])
    zoh = dist.SampledSignal(0.1, values, "zoh")
    lin = dist.SampledSignal(0.1, values, "linear")
    assert zoh(0.15)[0, 0] == 1.0 and zoh(0.3 - 1e-12)[0, 0] == 3.0  # grid time within rounding
    assert lin(0.15)[0, 0] == pytest.approx(2.0)
    assert lin(5.0)[0, 0] == 3.0 and lin(-1.0)[0, 0] == 0.0
    np.testing.assert_allclose(zoh.t_s, [0.0, 0.1, 0.2])
    assert lin.scaled([2.0])(0.05)[0, 0] == pytest.approx(1.0)


def test_hf_output_is_the_closed_form_step_response_and_keeps_the_bound() -> None:
    # One level held for the whole run: the output is level × step response of H_f (§5.4),
    # 1 − Σ_i T_i² / Π_{j≠i} (T_i − T_j) · exp(−t/T_i) by partial fractions.
    T = [QUAD["hf_T1"], QUAD["hf_T2"], QUAD["hf_T3"]]
    dt = 1e-4
    sig = dist.filtered_random_bounded(
        3, 0.1, hold_s=1.0, time_constants_s=T, duration_s=0.05, dt_s=dt, batch=3
    )
    level = dist.random_bounded_levels(3, 0.1, 1.0, 0.05, dt, batch=3).values[:, :1, :]
    t = sig.t_s
    step = 1.0 - sum(
        Ti**2 / np.prod([Ti - Tj for Tj in T if Tj != Ti]) * np.exp(-t / Ti) for Ti in T
    )
    np.testing.assert_allclose(sig.values, level * step[None, :, None], rtol=1e-9, atol=1e-12)


def test_quadrotor_random_air_is_bounded_by_beta() -> None:
    sig = dist.quadrotor_random_air(QUAD, seed=4, duration_s=10.0, dt_s=1e-3, batch=20)
    assert sig.values.shape == (20, 10001, 2)
    assert np.abs(sig.values).max() <= QUAD["xi_bound"]
    assert np.abs(sig.values).max() > 0.9 * QUAD["xi_bound"]  # and actually uses the range


# Short scales so that the statistics converge in a short run (T = L/V = 0.5 s and 0.3 s).
DRY = {"sigma_u_m_s": 1.5, "sigma_w_m_s": 0.8, "L_u_m": 5.0, "L_w_m": 3.0, "airspeed_m_s": 10.0}


@pytest.fixture(scope="module")
def dryden_run() -> dist.SampledSignal:
    return dist.dryden_longitudinal(5, **DRY, duration_s=40.0, dt_s=0.01, batch=200)


def test_dryden_filters_have_the_mil_f_8785c_spectra() -> None:
    w = np.logspace(-2, 2, 30)
    h_u, h_w = dist.dryden_filters(**DRY)
    phi_u, phi_w = dist.dryden_psd(w, **DRY)
    np.testing.assert_allclose(np.abs(h_u(1j * w)) ** 2, phi_u, rtol=1e-12)
    np.testing.assert_allclose(np.abs(h_w(1j * w)) ** 2, phi_w, rtol=1e-12)
    # The one-sided spectra integrate to σ² (numerical quadrature, independent of the filters).
    for phi, sigma, L in ((0, "sigma_u_m_s", "L_u_m"), (1, "sigma_w_m_s", "L_w_m")):
        T = DRY[L] / DRY["airspeed_m_s"]
        x = np.linspace(0.0, 4000.0 / T, 2_000_001)
        total = np.trapezoid(dist.dryden_psd(x, **DRY)[phi], x)
        assert total == pytest.approx(DRY[sigma] ** 2, rel=2e-3)


def test_dryden_variance_and_autocorrelation(dryden_run: dist.SampledSignal) -> None:
    v = dryden_run.values
    # Stationary from t = 0: variance at the first sample (200 draws, std of estimate 10 %).
    np.testing.assert_allclose(v[:, 0, :].var(axis=0), [1.5**2, 0.8**2], rtol=0.35)
    # Over the run: ≈ 200·40/(2·0.5) = 8000 independent samples → std of the estimate ≈ 1.6 %.
    np.testing.assert_allclose(v.var(axis=(0, 1)), [1.5**2, 0.8**2], rtol=0.06)
    # Closed forms: R_u(τ) = σ_u² e^{−Vτ/L_u}, R_w(τ) = σ_w² (1 − Vτ/(2L_w)) e^{−Vτ/L_w}.
    for lag in (10, 30):
        tau = lag * dryden_run.dt_s
        r = (v[:, lag:, :] * v[:, :-lag, :]).mean(axis=(0, 1))
        V = DRY["airspeed_m_s"]
        r_u = 1.5**2 * np.exp(-V * tau / DRY["L_u_m"])
        r_w = 0.8**2 * (1 - V * tau / (2 * DRY["L_w_m"])) * np.exp(-V * tau / DRY["L_w_m"])
        np.testing.assert_allclose(r, [r_u, r_w], rtol=0.08, atol=0.01)


def test_dryden_welch_spectrum_matches_the_specification(dryden_run: dist.SampledSignal) -> None:
    fs = 1.0 / dryden_run.dt_s
    f, pxx = scipy.signal.welch(dryden_run.values, fs=fs, nperseg=1024, axis=1)
    pxx = pxx.mean(axis=0)  # (n_f, 2), one-sided per Hz
    band = (f > 0.3) & (f < 8.0)
    phi_u, phi_w = dist.dryden_psd(2 * np.pi * f[band], **DRY)
    # per Hz = 2π × per rad/s. ≈ 200·7 Hann segments per bin: std ≈ 3 %; window bias is small here.
    np.testing.assert_allclose(pxx[band, 0], 2 * np.pi * phi_u, rtol=0.15)
    np.testing.assert_allclose(pxx[band, 1], 2 * np.pi * phi_w, rtol=0.15)


def test_low_altitude_scales() -> None:
    # MIL-F-8785C low altitude: L_w = h, σ_w = 0.1 W_20; at h → 1000 ft, L_u → h and σ_u → σ_w.
    s = dist.dryden_low_altitude(304.79, 10.0)
    assert s["L_w_m"] == 304.79 and s["sigma_w_m_s"] == pytest.approx(1.0)
    assert s["L_u_m"] == pytest.approx(304.79, rel=1e-4)
    assert s["sigma_u_m_s"] == pytest.approx(1.0, rel=1e-4)
    low = dist.dryden_low_altitude(10.0, 10.0)
    assert low["L_u_m"] > 10.0 and low["sigma_u_m_s"] > low["sigma_w_m_s"]
    with pytest.raises(ValueError, match="1000 ft"):
        dist.dryden_low_altitude(400.0, 10.0)


def test_quadrotor_dryden_applies_the_multipliers() -> None:
    a = dist.quadrotor_dryden(QUAD, seed=9, duration_s=1.0, dt_s=0.01, batch=2)
    b = dist.quadrotor_dryden(QUAD, seed=9, duration_s=1.0, dt_s=0.01, batch=2, gains=(2.0, 0.0))
    np.testing.assert_allclose(b.values[..., 0], 2 * a.values[..., 0])
    assert np.all(b.values[..., 1] == 0)


def test_robot_and_pmsm_scenarios_use_their_parameter_files() -> None:
    robot, pmsm = load_params("robot"), load_params("pmsm")
    f = dist.robot_random_forces(robot, seed=1, duration_s=2.0, dt_s=0.01, batch=5)
    assert f.values.shape == (5, 201, 2) and np.abs(f.values).max() <= robot["force_bound"]
    t = dist.pmsm_random_load(pmsm, seed=1, duration_s=0.1, dt_s=1e-3, batch=5)
    assert t.values.shape == (5, 101, 1) and np.abs(t.values).max() <= pmsm["load_torque_bound"]
    assert f.interpolation == t.interpolation == "zoh"
