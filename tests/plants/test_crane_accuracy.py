"""§3.2.3 accuracy experiment: pulse (3.5), norm (3.6), and the experiment's behaviour.

The full 64-scenario run (``wnc plant accuracy crane``) takes ~15 s; the tests use one or two
scenarios on a shorter horizon, and check properties that would fail on a wrong experiment.
"""

from __future__ import annotations

import numpy as np
import pytest
from jsonstrict import loads_strict
from scipy import signal
from typer.testing import CliRunner

from plants.crane.accuracy import accuracy_experiment, norm_ratio_percent, scenario_grid
from plants.crane.pulse import PulseSpec, smooth_pulse, smooth_step

SPEC = PulseSpec(tau1_s=1.0, tau2_s=4.0, T1_s=0.2, T2_s=0.3, T3_s=0.4)


def test_smooth_step_is_the_third_order_lag_step_response() -> None:
    # Independent: scipy's step response of 1/((T1 s + 1)(T2 s + 1)(T3 s + 1)).
    t = np.linspace(0.0, 5.0, 501)
    den = np.polymul(np.polymul([0.2, 1.0], [0.3, 1.0]), [0.4, 1.0])
    _, y = signal.step(signal.lti([1.0], den), T=t)
    np.testing.assert_allclose(smooth_step(t, 0.2, 0.3, 0.4), y, atol=1e-10)


def test_pulse_shape_and_smoothness() -> None:
    t = np.linspace(0.0, 12.0, 120001)
    rho = smooth_pulse(t, SPEC)
    assert np.all(rho[t < SPEC.tau1_s] == 0.0)
    long = PulseSpec(tau1_s=1.0, tau2_s=11.0, T1_s=0.2, T2_s=0.3, T3_s=0.4)
    assert smooth_pulse(10.99, long) == pytest.approx(1.0, abs=1e-9)  # plateau
    assert abs(rho[-1]) < 1e-7  # 8 s = 20 T3 after tau2: e^-20 times the lag coefficients
    # C²: first and second differences stay bounded across the edges (a jump in ρ or ρ' would
    # make them grow like 1/h or 1/h²), and ρ'' → 0 at τ1 from the right.
    h = t[1] - t[0]
    d2 = np.diff(rho, 2) / h**2
    assert np.max(np.abs(np.diff(rho) / h)) < 5.0
    assert np.max(np.abs(d2)) < 50.0
    assert abs(d2[int(SPEC.tau1_s / h) + 1]) < 1e-2


def test_pulse_rejects_invalid_timings() -> None:
    with pytest.raises(ValueError):
        PulseSpec(2.0, 1.0, 0.1, 0.2, 0.3)
    with pytest.raises(ValueError):
        PulseSpec(1.0, 2.0, 0.1, 0.1, 0.3)


def test_norm_ratio_closed_form() -> None:
    # φ − φ̄ = sin t on [0, 2π], linear δφ = 0.9 sin t → p = 10 % exactly.
    t = np.linspace(0.0, 2 * np.pi, 2001)
    phi = (1.0 + np.sin(t))[:, None]
    p = norm_ratio_percent(phi, 0.9 * np.sin(t)[:, None], np.array([1.0]), t)
    assert p[0] == pytest.approx(10.0, rel=1e-9)


def test_scenario_grid_is_every_combination_but_zero() -> None:
    grid = scenario_grid((-0.15, 0.0, 0.15))
    assert grid.shape == (26, 3)
    assert not np.any(np.all(grid == 0.0, axis=1))
    assert len({tuple(r) for r in grid}) == 26
    assert scenario_grid((-0.15, -0.075, 0.075, 0.15)).shape == (64, 3)


@pytest.fixture(scope="module")
def two_amplitudes():
    # Same direction at two amplitudes; pulse and horizon shortened for test time.
    return accuracy_experiment(
        scenarios=np.array([[0.15, -0.15, 0.15], [0.015, -0.015, 0.015]]),
        pulse=SPEC,
        tau_max_s=8.0,
        rtol=1e-7,
        atol=1e-10,
    )


def test_error_is_second_order_in_the_amplitude(two_amplitudes) -> None:
    # Linearization error ~ ŵ², response ~ ŵ: p (3.6) must shrink ~10× for a 10× smaller pulse
    # (measured 10.0–12.1, and 17 for y1 where cubic terms still matter at 15 %).  A wrong A or
    # B (or a wrong trim) would leave an O(1) ratio instead.
    big, small = two_amplitudes.percent
    assert np.all(small < big)
    ratio = big / small
    assert np.all((ratio > 7.0) & (ratio < 25.0)), ratio


def test_accuracy_level_is_bounded_and_reported(two_amplitudes) -> None:
    r = two_amplitudes
    assert r.percent.shape == (2, 8)
    assert 0.5 < r.max_percent < 40.0  # 15 % pulses: a few % to tens of %, not 0, not > 100
    assert r.worst_signal in r.signals
    np.testing.assert_allclose(r.w_hat[0], [0.15 * np.pi / 20, -0.075, 0.075])  # relative ŵ
    doc = r.to_json()
    assert doc["accuracy_percent"] == r.max_percent
    assert doc["pulse"] == SPEC.to_json()


def test_cli_accuracy_json() -> None:
    from ground.cli.main import app

    runner = CliRunner()
    out = runner.invoke(app, ["plant", "accuracy", "crane", "--levels=0.15", "--tau-max", "2"])
    assert out.exit_code == 0, out.output
    out = runner.invoke(
        app, ["plant", "accuracy", "crane", "--levels=0.15", "--tau-max", "2", "--json"]
    )
    assert out.exit_code == 0, out.output
    doc = loads_strict(out.stdout)
    assert doc["n_scenarios"] == 1 and doc["relative"] is True
    assert doc["worst_signal"] in {"y1", "y2", "y3", "psi1", "psi2", "psi3", "psi4", "psi5"}
    bad = runner.invoke(app, ["plant", "accuracy", "pmsm"])
    assert bad.exit_code != 0
    bad = runner.invoke(app, ["plant", "accuracy", "crane", "--levels", "x"])
    assert bad.exit_code != 0
