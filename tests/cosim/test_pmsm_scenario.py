"""PMSM speed tracking of §2.4 (``wnc sim pmsm-speed``): controller, design check, short run.

The co-simulated run (firmware node, two 802.15.4 networks, ground node) is kept short (2 s
after release, both load cases); the reference it is checked against is independent of the
protocol: the same controller on the nonlinear motor with exact constant delays (delay
simulator, :func:`scenarios.pmsm.run_ideal`).
"""

from __future__ import annotations

import numpy as np
import pytest
from jsonstrict import loads_strict
from typer.testing import CliRunner

from scenarios import ScenarioOptions
from scenarios.pmsm import (
    PMSMSpeedController,
    pmsm_margins,
    pmsm_plant,
    pmsm_reference,
    pmsm_speed,
    run_ideal,
    scenario_inputs,
    tracking_metrics,
)

T_RUN_S = 2.0  # s: the sigmoid (centre 1.1 s) has risen to 99.97 %; the overshoot peak is in


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("pmsm")
    return pmsm_speed(out, ScenarioOptions(seed=3, duration_s=T_RUN_S))


def test_inner_controller_decouples_without_delay():
    """With τ = 0, (2.2) in (2.1) gives di_d/dt = λ1(w_d − i_d), di_q/dt = λ2(w_q − i_q)
    (eq. 2.3 with x(t − 2τ) = x(t)): closed form at random states."""
    rng = np.random.default_rng(7)
    d = scenario_inputs()
    for psi in (0.031, 0.9):
        plant = pmsm_plant(psi)
        ctrl = PMSMSpeedController(plant, d["lambda1"], d["lambda2"], d["f_p"], d["f_i"], 0.005)
        for _ in range(20):
            x = rng.uniform(-30.0, 30.0, 3)
            r, w_d = rng.uniform(-50.0, 50.0), rng.uniform(-2.0, 2.0)
            w_q = d["f_p"] * (r - x[2]) + d["f_i"] * ctrl.chi  # before the step's update
            u = ctrl.step(x, [r, w_d])
            dx = plant.f(x, u, [0.0])
            np.testing.assert_allclose(
                dx[:2], [d["lambda1"] * (w_d - x[0]), d["lambda2"] * (w_q - x[1])], atol=1e-9
            )


def test_design_check_for_the_scheme_delay():
    """READING.md ch. 2: ψ_r = 0.9 fails at the nominal point (margin ≪ 30 ms), ψ_r = 0.031
    has a regional (λ = −1) margin above the scheme's one-way equivalent 0.105 s."""
    d = scenario_inputs()
    m31 = pmsm_margins(0.031, 0.21, d)
    assert m31["nominal"]["regional_margin_s"] > m31["scheme_one_way_equivalent_s"]
    assert m31["nominal"]["regionally_stable_at_scheme_delay"]
    assert m31["end_point"]["stable_at_scheme_delay"]
    m9 = pmsm_margins(0.9, 0.21, d)
    assert m9["nominal"]["delay_margin_s"] < 0.03
    assert not m9["nominal"]["stable_at_scheme_delay"]
    # ... and at the point the run reaches (40 rad/s, i_q = 0.72 A) the continuous-time loop is
    # not stable either: a high-frequency root chain near 1000 rad/s (the fast inner current
    # loop, ‖A0‖ ≈ 2e4) lies right of the axis at the 0.21 s round trip. Before issue 14 the
    # N = 24 discretization missed that chain and this test asserted stability; the certified
    # roots (argument principle) find it, and an independent brute-force winding count of
    # det M on [0, 2] × [900, 1200] rad/s gives 5 roots there.
    assert not m9["end_point"]["stable_at_scheme_delay"]
    assert max(abs(im) for _, im in m9["end_point"]["rightmost_roots_at_scheme_delay"]) > 900.0


def test_ideal_loop_settles_on_the_reference():
    """Asymptotic command following (§2.4) of the nonlinear loop with the scheme's delays
    (τ_u = 0.09 s, τ_ψ = 0.12 s exactly), zero load, 6 s: |ω − r| < 0.1 rad/s over the last
    0.5 s (measured 0.06); overshoot bound 8 rad/s (measured 7.4, i.e. 18 % of 40 rad/s)."""
    d = scenario_inputs()
    plant = pmsm_plant(0.031)
    res = run_ideal(plant, d, 6.0, 0.001, 0.005, 0.09, 0.12)
    r = np.array([pmsm_reference(d)(float(t))[0] for t in res.t])
    m = tracking_metrics(res.t, res.x[:, 2], r)
    assert m["steady_max_abs_error_rad_s"] < 0.1
    assert m["max_abs_error_rad_s"] < 8.0
    assert abs(res.x[-1, 0] - d["wd_final"]) < 0.05  # i_d → w_d (asymptotically, Fig. 2.5)


def test_delays_constant_and_complete(run):
    """Scheme on, 20 m, no loss: every cycle complete; end-to-end delay constant (spread below
    one node tick) and equal to 3(n_s+1)T_s plus a constant in [0, T_s/r_p]."""
    m = run.metrics
    for case in ("no_load", "random_load"):
        for link, nominal in (("uplink", m["tau_psi_s"]), ("downlink", m["tau_u_s"])):
            rep = m["cases"][case]["delays"][link]
            assert rep["incomplete_fraction"] == 0.0
            assert rep["end_to_end"]["n"] > 10
            assert rep["constant_within_one_tick"]
            assert rep["nominal_end_to_end_s"] == pytest.approx(nominal, abs=1e-12)
            assert 0.0 <= rep["constant_s"] <= rep["tick_s"]
            # Independent: the shift fitted between reconstructed and true signals, on the
            # smooth run only (under the 10 ms random torque levels ω jumps within one 40 ms
            # uplink cycle and the fit of the DQI-smoothed signal is off by up to ~13 ms).
            if case == "no_load":
                fits = [f for f in rep["fitted_delay_s"].values() if f is not None]
                assert fits
                # uplink: scheduled releases (exact), measured |Δ| ≤ 0.3 ms; downlink: the
                # firmware's release is known to one tick only, measured |Δ| ≈ 1.2 ms.
                tol = 0.001 if link == "uplink" else rep["tick_s"]
                for fit in fits:
                    assert fit == pytest.approx(rep["end_to_end"]["mean_s"], abs=tol)


def test_speed_tracks_like_the_ideal_delay_loop(run):
    """Co-simulated speed vs the ideal-delay loop (same controller, same load), zero load:
    |Δω| ≤ 1 rad/s. Why 1: the co-simulated round trip is longer by the measured constants
    (≈ 1.5 ms radio floor up, one 5 ms tick down) and |dω/dt| ≤ ~100 rad/s² on the ramp, so
    ≲ 0.65 rad/s, plus the DQI error on the 40 ms uplink cycle (measured 0.23 rad/s). Tracking
    of the reference: max |ω − r| < 8 rad/s (the delayed loop overshoots, measured 7.5)."""
    m = run.metrics["cases"]
    assert m["no_load"]["max_abs_speed_diff_vs_ideal_delays_rad_s"] < 1.0
    assert m["no_load"]["tracking"]["max_abs_error_rad_s"] < 8.0
    # Random load (|T_L| ≤ 0.05 N m): larger, still bounded deviations (§2.4 "small deviations").
    assert m["random_load"]["tracking"]["max_abs_error_rad_s"] < 12.0
    assert m["random_load"]["load_torque_range_Nm"][1] > 0.0
    assert m["no_load"]["load_torque_range_Nm"] == [0.0, 0.0]
    assert m["no_load"]["fraction_of_time_saturated"] == 0.0


def test_run_writes_its_folder(run):
    from pathlib import Path

    out = Path(run.out_dir)
    for name in (
        "fig2_3_load_torque",
        "fig2_4_speed",
        "fig2_5_currents",
        "fig2_6_voltages",
        "delays",
    ):
        assert (out / f"{name}.png").stat().st_size > 1000
    metrics = loads_strict((out / "metrics.json").read_text())
    assert metrics["scenario"] == "pmsm-speed"
    trace = np.load(out / "trace.npz")
    assert trace["no_load_x"].shape == (round(T_RUN_S / metrics["dt_s"]) + 1, 3)
    header = (out / "trace.csv").read_text().splitlines()[0].split(",")
    assert "random_load_omega_rad_s" in header


def test_cli_rejects_bad_psi():
    from ground.cli.main import app

    res = CliRunner().invoke(app, ["sim", "pmsm-speed", "--psi-r", "-1"])
    assert res.exit_code != 0
