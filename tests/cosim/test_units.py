"""Unit tests of the co-simulation pieces: precompensator, delays, engine contract, CLI."""

from __future__ import annotations

import numpy as np
import pytest
from jsonstrict import loads_strict

from emulator.cosim.bounds import dqi_bound, max_abs_derivative
from emulator.cosim.delays import cycle_sample_times, link_report
from ground.node.ground_node import GroundNode
from ground.protocol.core import LinkConfig, Transmitter
from ground.protocol.node_config import load_node_config
from scenarios.controllers import quadrotor_loop, scenario_data


@pytest.fixture(scope="module")
def quad():
    cfg = load_node_config("quadrotor")
    return cfg, quadrotor_loop(cfg)


def _G(loop, w):
    """G(jω) = Σ_k e^{-jω k·τ} (C_k (jωI − A_w)^{-1} B_w + D_k) of the realization."""
    n = loop.A_w.shape[0]
    out = []
    for wi in w:
        X = np.linalg.solve(1j * wi * np.eye(n) - loop.A_w, loop.B_w)
        g = sum(
            np.exp(-1j * wi * np.dot(k, loop.basis_s)) * (C @ X + D)
            for k, (C, D) in loop.outputs.items()
        )
        out.append(g)
    return np.array(out)


def test_quadrotor_precompensator_decouples(quad):
    """H_Ω = z1 C (sI − A − z1 z2 B K)^{-1} B G = diag(z1 h̃) (eq. 5.8), independent solves."""
    from ground.controller.decoupling import DelayedPlant, closed_loop_response

    _, loop = quad
    lm = loop.lm
    plant = DelayedPlant(lm.A, lm.B, lm.C, lm.L, loop.tau_u_s, loop.tau_psi_s, Q=lm.Q)
    w = np.logspace(-2, 1.5, 25)
    H = closed_loop_response(plant, loop.K, _G(loop, w), w)
    T = scenario_data()["quad_T_lags"]
    ht = np.prod([1.0 / (1j * w * t + 1.0) for t in T], axis=0)
    target = np.exp(-1j * w * loop.tau_u_s) * ht
    scale = np.abs(target).max()
    assert np.abs(H[:, 0, 0] - target).max() < 1e-8 * scale
    assert np.abs(H[:, 1, 1] - target).max() < 1e-8 * scale
    assert np.abs(H[:, 0, 1]).max() < 1e-8 * scale and np.abs(H[:, 1, 0]).max() < 1e-8 * scale


def test_quadrotor_gains_row1_printed(quad):
    """Row k1 from the printed (k2, ρ, δρ) vs printed k1 (§5.4), 3 decimals (READING.md)."""
    _, loop = quad
    printed_k1 = [-1.9777, -0.3511, -0.4755, -0.7356, -0.2202, 0.2351]  # §5.4
    assert np.allclose(loop.K[0], printed_k1, atol=6e-4)


def test_cycle_sample_times_and_link_report():
    """Synthetic link: sample instants from real C frames, releases at a constant delay."""
    cfg = LinkConfig(slot_ticks=2, n_signals=2, repeats=2)
    tx = Transmitter(cfg)
    sent = []
    for k in range(60):  # tick = 5 ms
        f = tx.tick(k, [0.0, 1.0])
        if f:
            sent.append((k * 0.005, f))
    samples = cycle_sample_times(sent)
    assert samples[1] == pytest.approx(0.03) and samples[2] == pytest.approx(0.06)
    d = 0.0015
    releases = [(samples[c] + 0.03 + 0.005, c, samples[c] + 0.03 + d, c != 4) for c in range(1, 9)]
    rep = link_report(samples, releases, 0.03, 0.005, 2)
    assert rep["sample_to_release_scheduled"]["mean_s"] == pytest.approx(0.03 + d)
    assert rep["incomplete"] == 1 and rep["incomplete_fraction"] == pytest.approx(1 / 8)
    # end-to-end only where c, c+1, c+2 are complete: c = 1 and c = 5, 6
    assert rep["end_to_end"]["n"] == 3
    assert rep["constant_s"] == pytest.approx(d)


def test_ground_node_tick_unwrap():
    cfg = load_node_config("quadrotor")
    g = GroundNode(cfg, object(), np.zeros(6), np.zeros(2), lambda t: np.zeros(2), t0_s=0.0)
    t = 20000.0  # beyond 2^32 ticks of 4 µs (17180 s): the clock has wrapped
    assert g.ticks_to_time(g.ticks(t), t - 0.1) == pytest.approx(t, abs=1e-9)


def test_engine_rejects_step_not_dividing_tick(quad):
    from emulator.cosim.engine import Cosim
    from plants.registry import get_plant

    cfg, loop = quad
    with pytest.raises(ValueError, match="divide"):
        Cosim(
            get_plant("quadrotor"), loop.op.x, None, None, None, None, 0.003, cfg.sub_s, np.zeros(2)
        )


def test_bounds_closed_forms():
    # (B1) for phi = t^3/6 (phi''' = 1): max |s(s-1)(s-2)| T^3/6 on [0, 1] = T^3/(9 sqrt 3)
    s = np.linspace(0, 1, 100001)
    T = 0.07
    assert dqi_bound(T, 1.0) == pytest.approx(
        np.abs(s * (s - 1) * (s - 2)).max() * T**3 / 6, rel=1e-8
    )
    t = np.linspace(0, 1, 1001)
    assert max_abs_derivative(t, t**3, 3, 0.01)[0] == pytest.approx(6.0, rel=1e-6)


def test_cli_sim_json(tmp_path):
    from typer.testing import CliRunner

    from ground.cli.main import app

    r = CliRunner().invoke(
        app, ["sim", "quadrotor-climb", "--duration", "1", "--json", "--out", str(tmp_path / "q")]
    )
    assert r.exit_code == 0, r.output
    m = loads_strict(r.stdout)
    assert m["scenario"] == "quadrotor-climb" and m["duration_s"] == 1.0
    assert (tmp_path / "q" / "metrics.json").is_file()
    assert (tmp_path / "q" / "fig5_4_vx.png").is_file()
    up = m["delays"]["uplink"]
    assert up["constant_within_one_tick"] and up["incomplete"] == 0


def test_cli_sim_error_exit(tmp_path):
    from typer.testing import CliRunner

    from ground.cli.main import app

    blocker = tmp_path / "file"
    blocker.write_text("x")
    r = CliRunner().invoke(
        app, ["sim", "quadrotor-climb", "--duration", "0.1", "--out", str(blocker / "sub")]
    )
    assert r.exit_code != 0


def test_scheme_off_baseline_delay_varies(tmp_path):
    """With the scheme off the effective delay (age of the held value) spreads over >= one tick;
    with it on, the end-to-end delay is constant (spread below one tick)."""
    from scenarios import ScenarioOptions
    from scenarios.quadrotor import quadrotor_climb

    off = quadrotor_climb(tmp_path, ScenarioOptions(duration_s=1.0, scheme=False, write=False))
    on = quadrotor_climb(tmp_path, ScenarioOptions(duration_s=1.0, scheme=True, write=False))
    off, on = off.metrics, on.metrics
    cfg = load_node_config("quadrotor")
    age = off["delays"]["uplink"]["age_at_use"]
    assert age["max_s"] - age["min_s"] >= cfg.sub_s * (len(cfg.measured) - 1) - 1e-9
    assert not off["delays"]["uplink"]["constant_within_one_tick"]
    assert on["delays"]["uplink"]["end_to_end"]["spread_s"] < cfg.sub_s


def test_crane_steps_short_run_delays_and_direction(tmp_path):
    """Crane loop end to end (2 s): constant delays 3(n_s+1)T_s + d_floor, outputs move to ω."""
    from scenarios import ScenarioOptions
    from scenarios.crane import crane_steps

    m = crane_steps(tmp_path, ScenarioOptions(duration_s=2.0, write=False)).metrics
    cfg = load_node_config("crane")
    up, down = m["delays"]["uplink"], m["delays"]["downlink"]
    # 5 measured signals: 3·6·10 ms = 0.18 s; 3 commands: 0.12 s (thesis §3.2.11, READING.md)
    assert up["nominal_end_to_end_s"] == pytest.approx(0.18)
    assert down["nominal_end_to_end_s"] == pytest.approx(0.12)
    assert 0.0 < up["constant_s"] < cfg.sub_s and up["constant_within_one_tick"]
    assert down["constant_within_one_tick"] and up["incomplete"] == 0 == down["incomplete"]
    # y2 (radius) heads for its +10 % step: positive change, not beyond the target yet
    y, target = m["y_final"][1], m["y_target"][1]
    y0 = target - m["omega_step"][1]
    assert 0.0 < y - y0 < 1.05 * (target - y0)


def test_robot_commands_and_short_run(tmp_path):
    """§4.4 commands (meander steps, spiral radius 0.005·(6.5π − t)) and a 2 s loop run."""
    from scenarios import ScenarioOptions
    from scenarios.robot import robot_command, robot_path

    d = scenario_data()
    mea = robot_command("meander", d)
    assert mea(0.0).tolist() == [0.2, 0.25] and mea(12.0).tolist() == [0.45, 0.125]
    assert mea(30.0).tolist() == [0.3875, 0.1875]
    spi = robot_command("spiral", d)
    c = np.asarray(d["robot_spiral_center"])
    for t in (0.0, 5.0, 15.0):
        assert np.hypot(*(spi(t) - c)) == pytest.approx(0.005 * (6.5 * np.pi - t), rel=1e-12)
    assert np.allclose(spi(21.0), c)
    m = robot_path(tmp_path, ScenarioOptions(duration_s=2.0, write=False), path="meander").metrics
    assert m["delays"]["uplink"]["nominal_end_to_end_s"] == pytest.approx(0.21)
    assert m["delays"]["downlink"]["nominal_end_to_end_s"] == pytest.approx(0.12)
    assert m["delays"]["uplink"]["constant_within_one_tick"]
    assert m["max_distance_to_linear_loop_m"] < 1e-3  # protocol + radio vs ideal delays


def test_run_is_deterministic(tmp_path):
    """Same seed, same inputs: bit-identical trajectories (lockstep timeline, seeded radio)."""
    from scenarios import ScenarioOptions
    from scenarios.quadrotor import quadrotor_climb

    a = quadrotor_climb(tmp_path / "a", ScenarioOptions(duration_s=1.0))
    b = quadrotor_climb(tmp_path / "b", ScenarioOptions(duration_s=1.0))
    ta = np.load(tmp_path / "a" / "trace.npz")
    tb = np.load(tmp_path / "b" / "trace.npz")
    assert np.array_equal(ta["x"], tb["x"]) and np.array_equal(ta["u_applied"], tb["u_applied"])
    assert a.metrics["eps1_vx_printed_pct"] == b.metrics["eps1_vx_printed_pct"]
    c = quadrotor_climb(tmp_path / "c", ScenarioOptions(duration_s=1.0, seed=2, write=False))
    assert c.metrics["eps1_vx_printed_pct"] != a.metrics["eps1_vx_printed_pct"]
