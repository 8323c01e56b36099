"""The estimator in the co-simulated quadrotor climb: no added delay, the rebuilt inputs, the
command line (issue 20 acceptance: with noise off and a perfect link, kf and ukf equal none)."""

from __future__ import annotations

import numpy as np
import pytest
from jsonstrict import loads_strict
from typer.testing import CliRunner

import scenarios.quadrotor as quad
from ground.cli.main import app
from scenarios import ScenarioOptions
from scenarios.quadrotor import quadrotor_climb

DURATION_S = 1.5
PERFECT = ScenarioOptions(seed=3, duration_s=DURATION_S, write=False, distance_m=5.0)


@pytest.fixture(scope="module")
def runs():
    """One climb per estimator on a lossless link without sensor noise; the runs kept."""
    kept: dict[str, object] = {}
    orig = quad.run_loop

    def keep(*a, **k):
        run = orig(*a, **k)
        kept["run"], kept["stage"] = run, k.get("estimator")
        return run

    out = {}
    quad.run_loop = keep
    try:
        for kind in ("none", "kf", "ukf"):
            m = quadrotor_climb("unused", PERFECT, estimator=kind).metrics
            out[kind] = (m, kept["run"], kept["stage"])
    finally:
        quad.run_loop = orig
    return out


def test_the_link_is_lossless(runs) -> None:
    for m, _, _ in runs.values():
        assert m["incomplete_cycle_share"] == {"uplink": 0.0, "downlink": 0.0}


@pytest.mark.parametrize("kind", ["kf", "ukf"])
def test_filter_equals_none_within_1e_6_of_the_output_range(runs, kind: str) -> None:
    x_none = runs["none"][1].result.x
    x_est = runs[kind][1].result.x
    span = x_none.max(axis=0) - x_none.min(axis=0)
    assert np.all(span > 0)
    err = np.abs(x_est - x_none).max(axis=0)
    assert np.all(err <= 1e-6 * span), err / span
    assert runs[kind][0]["estimation"]["pushed"] == runs[kind][0]["estimation"]["cycles"] - 1


@pytest.mark.parametrize("kind", ["kf", "ukf"])
def test_measured_delays_are_unchanged(runs, kind: str) -> None:
    d_none, d_est = runs["none"][0]["delays"], runs[kind][0]["delays"]
    for link in ("uplink", "downlink"):
        assert d_est[link]["end_to_end"] == d_none[link]["end_to_end"]
        for name, fit in d_none[link]["fitted_delay_s"].items():
            assert d_est[link]["fitted_delay_s"][name] == pytest.approx(fit, abs=1e-6), name


def test_rebuilt_inputs_equal_the_applied_actuator_values(runs) -> None:
    _, run, stage = runs["kf"]
    inputs = stage.inputs
    n = inputs.ticks_recorded
    sub_s = 0.005
    ticks = {round(t / sub_s): np.asarray(v) for t, v, *_ in run.result.node_ticks}
    window = inputs.window(n - 40, 40)
    assert window is not None
    # The ground offers its frames a modelled constant delay after sending (the radio's floor);
    # the plant's receiver locks on the smallest delay its lock window saw, which may be a slot
    # frame's (160 µs longer than the completion frame's) or one with a backoff period (320 µs).
    # A time shift δ moves the rebuilt values by at most |du/dt|·δ: the bound, plus float32.
    applied_all = np.array([ticks[k] for k in sorted(ticks)])
    slope = np.abs(np.diff(applied_all, axis=0)).max(axis=0) / sub_s
    bound = slope * 480e-6 + 1e-6
    for j, u in enumerate(window):
        k = n - 40 + j
        applied = ticks[k + 1]  # ground tick index k is timeline instant (k + 1) T_sub
        assert np.all(np.abs(u - applied) <= bound), (u - applied, bound)


runner = CliRunner()


def test_cli_gilbert_elliott_link_and_noise_give_strict_json(tmp_path) -> None:
    res = runner.invoke(
        app,
        [
            "sim",
            "quadrotor-climb",
            "--duration",
            "1",
            "--estimator",
            "kf",
            "--link",
            "ge:0.2:5",
            "--sensor-noise",
            "1",
            "--json",
            "--out",
            str(tmp_path / "o"),
        ],
    )
    assert res.exit_code == 0, res.output
    m = loads_strict(res.stdout)
    assert m["estimator"] == "kf" and m["link"] == "ge:0.2:5" and m["sensor_noise_pct"] == 1.0
    assert m["vx_rms_err"] > 0 and m["vz_rms_err"] > 0
    assert 0 < m["incomplete_cycle_share"]["uplink"] < 1
    est = m["estimation"]
    assert est["partial"] + est["empty"] > 0


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--estimator", "ekf"], "--estimator must be one of none, kf, ukf"),
        (["--link", "ge:1.5:5"], "--link must be ge:LOSS:BURST"),
        (["--link", "gilbert"], "--link must be ge:LOSS:BURST"),
        (["--sensor-noise", "-1"], "--sensor-noise must be in [0, 100]"),
    ],
)
def test_cli_rejects_bad_values_before_work(args: list[str], needle: str) -> None:
    res = runner.invoke(app, ["sim", "quadrotor-climb", *args])
    assert res.exit_code == 2
    assert needle in " ".join(res.output.split())


@pytest.mark.parametrize("args", [["--estimator", "kf"], ["--sensor-noise", "1"]])
def test_cli_estimation_options_need_the_scheme(args: list[str], tmp_path) -> None:
    res = runner.invoke(
        app,
        [
            "sim",
            "quadrotor-climb",
            "--no-scheme",
            "--duration",
            "0.1",
            *args,
            "--out",
            str(tmp_path),
        ],
    )
    assert res.exit_code == 2
    assert "need" in res.output and "transmission scheme" in " ".join(res.output.split())


def test_noisy_sensor_runs_keep_the_commands_signed() -> None:
    """The sensor-noise wrapper around the emulated firmware still gets the link key: its
    commands are signed and the firmware verifies them (before, a ``node_factory`` dropped the
    key and noisy runs went unsigned)."""
    kept: dict[str, object] = {}
    orig = quad.run_loop

    def keep(*a, **k):
        kept["run"] = orig(*a, **k)
        return kept["run"]

    quad.run_loop = keep
    try:
        quadrotor_climb("unused", PERFECT, estimator="none", sensor_noise=1.0)
    finally:
        quad.run_loop = orig
    counters = kept["run"].counters
    assert counters["signed_commands"] is True
    ground, plant = counters["ground"], counters["plant_node"]
    assert ground["released"] > 0 and plant["released"] > 0
    assert plant["signing"] == 1 and plant["bad_signature"] == 0 and plant["frames_ok"] > 0
