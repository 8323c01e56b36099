"""`wnc analyze`: JSON interface of the quadrotor, PMSM and controller-file commands."""

from __future__ import annotations

import numpy as np
import pytest
from jsonstrict import loads_strict
from typer.testing import CliRunner

from ground.cli.main import app

runner = CliRunner()

K_CH6 = (
    "0.795026,0.00664283,-0.666126,0.418422,-1.48802,1.50202;"
    "0.613156,0.000427085,-0.665786,0.266778,-1.48116,1.49513"
)


def test_quadrotor_json() -> None:
    res = runner.invoke(
        app, ["analyze", "quadrotor", "--trim", "1,0", "--K", K_CH6, "--tau", "0.3", "--json"]
    )
    assert res.exit_code == 0, res.output
    data = loads_strict(res.stdout)
    for key in ("delay_margin_s", "J_d", "rightmost_roots"):
        assert key in data
    # Thesis §6.4.2: J_d = 0.192425 (tolerance 1e-4).
    assert data["J_d"] == pytest.approx(0.192425, abs=1e-4)
    assert abs(data["delay_margin_s"] - data["delay_margin_spectral_s"]) < 1e-6
    roots = np.array(data["rightmost_roots"])
    assert roots.shape[1] == 2 and roots[0, 0] < 0.0  # stable at 0.3 s < margin
    assert data["stable_at_tau"] is True
    assert data["warnings"] == []  # a well-conditioned loop: margins and roots certified


def test_quadrotor_bad_gain_shape_is_an_error() -> None:
    res = runner.invoke(app, ["analyze", "quadrotor", "--K", "1,2;3,4", "--json"])
    assert res.exit_code != 0
    assert "2×6" in res.output


def test_quadrotor_unparsable_trim_is_an_error() -> None:
    res = runner.invoke(app, ["analyze", "quadrotor", "--K", K_CH6, "--trim", "fast"])
    assert res.exit_code != 0
    assert "VX,VZ" in res.output


def test_pmsm_json() -> None:
    res = runner.invoke(app, ["analyze", "pmsm", "--psi-r", "0.031", "--json"])
    assert res.exit_code == 0, res.output
    data = loads_strict(res.stdout)
    assert data["delay_independent_inner"]["stable_independent_of_delay"] is True
    assert data["regional_margin_s"] > 0.15


def test_margin_and_hinf_of_controller_file(write_controller) -> None:
    from ground.controller.delay_margin import delay_margin
    from ground.controller.hinf import hinf_norm

    K = [[-1.0, -1.2]]
    path = write_controller(K)  # double integrator with a PD gain, τ1 + τ2 = 0.3 s
    res = runner.invoke(app, ["analyze", "margin", "--controller", path, "--json"])
    assert res.exit_code == 0, res.output
    data = loads_strict(res.stdout)
    A = np.array([[0.0, 1.0], [0.0, -0.1]])
    BK = np.array([[0.0], [1.0]]) @ np.array(K)
    assert data["delay_margin_s"] == pytest.approx(delay_margin(A, BK), abs=1e-9)
    assert data["stable_at_design_delay"] is (0.3 < data["delay_margin_s"])

    res = runner.invoke(app, ["analyze", "hinf", "--controller", path, "--json"])
    assert res.exit_code == 0, res.output
    data = loads_strict(res.stdout)

    def H(w: np.ndarray) -> np.ndarray:  # independent direct evaluation, SISO
        s = 1j * w
        return 1.0 / (s * s + 0.1 * s + 1.2 * s * np.exp(-0.3 * s) + np.exp(-0.3 * s))

    assert data["hinf_norm"] == pytest.approx(hinf_norm(H).norm, rel=1e-8)


def test_controller_file_errors(tmp_path, write_controller) -> None:
    res = runner.invoke(app, ["analyze", "margin", "--controller", str(tmp_path / "no.json")])
    assert res.exit_code != 0 and "no such file" in res.output
    path = write_controller([[1.0, 1.0]])  # positive feedback: unstable
    res = runner.invoke(app, ["analyze", "hinf", "--controller", path])
    assert res.exit_code != 0 and "unstable" in res.output


def test_quadrotor_pole_placement_path() -> None:
    # Thesis §5.4: (k2, ρ, δρ) → k1 = (−1.9777, −0.3511, −0.4755, −0.7356, −0.2202, 0.2351).
    res = runner.invoke(
        app,
        [
            "analyze", "quadrotor", "--trim", "1,0",
            "--k2=-2.1102,-0.3553,-0.4750,-0.8488,-0.2222,0.2370",
            "--rho", "0.8615", "--delta-rho", "0.7612", "--json",
        ],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    data = loads_strict(res.stdout)
    k1 = data["pole_placement"]["k1"]
    np.testing.assert_allclose(k1, [-1.9777, -0.3511, -0.4755, -0.7356, -0.2202, 0.2351], atol=5e-4)
    assert data["K"][0] == k1
    res = runner.invoke(app, ["analyze", "quadrotor", "--k2=1,2,3,4,5,6", "--json"])
    assert res.exit_code != 0 and "--rho" in res.output


def test_generic_plant_command_strict_json() -> None:
    # Robot (ch. 4) with K = 0: open loop has a zero eigenvalue → margin 0, norms null, and the
    # output stays strict JSON (no NaN tokens).
    zero = ";".join(["0,0,0,0,0,0"] * 3)
    res = runner.invoke(app, ["analyze", "robot", "--K", zero, "--json"])
    assert res.exit_code == 0, res.output
    assert "NaN" not in res.stdout
    data = loads_strict(res.stdout)
    assert data["delay_margin_s"] == 0.0 and data["J_d"] is None
    res = runner.invoke(app, ["analyze", "robot", "--K", "1,2", "--json"])
    assert res.exit_code != 0 and "3×6" in res.output


def test_pmsm_region_and_margin_tables() -> None:
    res = runner.invoke(
        app,
        ["analyze", "pmsm-region", "--psi-r", "0.031", "--lambda1", "20:20:1",
         "--lambda2", "5:200:3", "--json"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    data = loads_strict(res.stdout)
    # λ2 = 200 > 2 R_l/L ≈ 126: |R_l/L − λ2| > R_l/L, condition (b) fails there.
    assert data["stable"] == [[True, True, False]]
    res = runner.invoke(
        app, ["analyze", "pmsm-margins", "--psi-r", "0.031", "--fp", "0.5:4:8", "--fi", "1:10:4",
              "--json"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output  # the whole Fig. 2.2(b) grid runs (regression)
    res = runner.invoke(
        app, ["analyze", "pmsm-margins", "--psi-r", "0.031", "--fp", "2:2:1", "--fi", "6:6:1",
              "--json"],
    )  # fmt: skip
    data = loads_strict(res.stdout)
    from ground.controller.design.pmsm import PMSMDesign

    ref = PMSMDesign(psi_r=0.031).outer_margins(20.0, 20.0, 2.0, 6.0)["regional_margin_s"]
    assert data["regional_margin_s"][0][0] == pytest.approx(ref, abs=1e-9)
    res = runner.invoke(app, ["analyze", "pmsm-region", "--lambda1", "oops"])
    assert res.exit_code != 0 and "MIN:MAX:N" in res.output
