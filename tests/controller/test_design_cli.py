"""`wnc design`: writes a loadable controller file, --json is one object, errors exit != 0."""

from __future__ import annotations

import pytest
from jsonstrict import loads_strict
from typer.testing import CliRunner

from ground.cli.main import app
from ground.controller.controller_file import load

runner = CliRunner()


def _design_analyze_agree(summary: dict, out) -> None:
    """design → analyze margin → analyze hinf on the same file: one stability verdict."""
    assert summary["stable_at_design_delay"] is True
    r = runner.invoke(app, ["analyze", "margin", "--controller", str(out), "--json"])
    assert r.exit_code == 0, r.output
    m = loads_strict(r.stdout)
    assert m["stable_at_design_delay"] is summary["stable_at_design_delay"]
    assert m["stability"]["unstable_roots"] == summary["stability"]["unstable_roots"] == 0
    r = runner.invoke(app, ["analyze", "hinf", "--controller", str(out), "--json"])
    assert r.exit_code == 0, r.output
    assert loads_strict(r.stdout)["hinf_norm"] > 0.0


def test_design_crane_json_and_file(tmp_path) -> None:
    out = tmp_path / "crane.json"
    r = runner.invoke(app, ["design", "crane", "--out", str(out), "--json"])
    assert r.exit_code == 0, r.output
    summary = loads_strict(r.stdout)
    assert summary["plant"] == "crane" and summary["decoupling_offdiag_rel"] < 1e-8
    cf = load(out)
    assert cf.tau1_s == 0.18 and cf.tau2_s == 0.12 and cf.actuation == "tau2"
    # Unstable at τ = 0, stable at the design delay 0.3 s (issue 15: the verdicts disagreed).
    assert summary["delay_margin_s"] == 0.0
    _design_analyze_agree(summary, out)


def test_design_crane_unstable_delays_are_refused(tmp_path) -> None:
    for delays in (["--tau1", "0", "--tau2", "0"], ["--tau1", "1e6"]):
        out = tmp_path / "c.json"
        r = runner.invoke(app, ["design", "crane", *delays, "--out", str(out)])
        assert r.exit_code == 1 and "not stable" in r.stderr, r.output
        assert not out.exists()


def test_unknown_plant_and_bad_trim() -> None:
    r = runner.invoke(app, ["design", "nope"])
    assert r.exit_code != 0 and "no design procedure" in r.output
    r = runner.invoke(app, ["design", "robot", "--trim", "x_m"])
    assert r.exit_code != 0


def test_design_quadrotor_printed_gains(tmp_path) -> None:
    """Ch. 6 printed K at trim (1, 0): J_d 0.192418 (thesis 0.192425, §6.4.2) and a G that
    decouples to 1e-8 through the delay-rational route (D* singular)."""
    out = tmp_path / "quad.json"
    r = runner.invoke(app, ["design", "quadrotor", "--out", str(out), "--json"])
    assert r.exit_code == 0, r.output
    s = loads_strict(r.stdout)
    assert abs(s["J"] - 0.192425) < 1e-4  # §6.4.2 J_d (READING.md: reproduces)
    assert s["decoupling_offdiag_rel"] < 1e-8
    cf = load(out)
    assert cf.rate_hz == 1000.0 and cf.K.shape == (2, 6)
    _design_analyze_agree(s, out)


def test_default_output_path_and_no_search_for_crane(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["design", "robot", "--json"])
    assert r.exit_code == 0, r.output
    summary = loads_strict(r.stdout)
    assert summary["out"] == "build/controllers/robot.json"
    assert load(tmp_path / "build" / "controllers" / "robot.json").plant == "robot"
    _design_analyze_agree(summary, tmp_path / "build" / "controllers" / "robot.json")
    r = runner.invoke(app, ["design", "crane", "--search"])
    assert r.exit_code == 2 and "no search" in r.output


def test_check_against_both_simulators_agree(tmp_path) -> None:
    """--check (own exact-ZOH loop) and --check-plant (plant library RK4 on the robot model,
    which is linear) must give the same step errors, and both stay below 1e-3 at 500 Hz."""
    r = runner.invoke(
        app,
        [
            "design",
            "robot",
            "--check",
            "12",
            "--check-plant",
            "0.01,0.01",
            "--json",
            "--out",
            str(tmp_path / "r.json"),
        ],
    )
    assert r.exit_code == 0, r.output
    s = loads_strict(r.stdout)
    assert s["runtime_diag_max_abs_err"] < 1e-3 and s["runtime_offdiag_max_abs"] < 1e-3
    assert max(s["plant_check_diag_max_err"]) == pytest.approx(
        s["runtime_diag_max_abs_err"], rel=1e-6
    )
