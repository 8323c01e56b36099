"""Two-delay analysis (ray margin, (τ1, τ2) stability region) and its CLI, against closed forms
of the single-delay reductions (issue 14)."""

from __future__ import annotations

import numpy as np
import pytest
from jsonstrict import loads_strict
from typer.testing import CliRunner

from ground.cli.main import app
from ground.controller.multi_delay import ray_margin, stability_region

runner = CliRunner()


def scalar_margin(a: float, b: float) -> float:
    """``x' = a x + b x(t − τ)``, ``|b| > −a``: ``τ* = atan2(ω, −a·sign b)/ω``, ``ω² = b² − a²``."""
    omega = np.sqrt((b - a) * (b + a))
    return float(np.arctan2(omega, -a * np.sign(b)) / omega)


@pytest.mark.parametrize("c", [0.5, 2.0, np.sqrt(2.0), 3.7])
def test_ray_margin_reduces_to_single_delay(c: float) -> None:
    # A2 = 0: the ray margin is the margin of x' = −x(t − τ1), π/2 for every slope.
    m = ray_margin([[0.0]], [[-1.0]], [[0.0]], c, 3.0)
    assert m.tau1_s == pytest.approx(np.pi / 2, abs=1e-10)
    assert m.tau2_s == pytest.approx(c * np.pi / 2, abs=1e-9)
    # A1 = 0: only τ2 = c·τ1 acts, the margin is reached at τ1 = (π/2)/c.
    m = ray_margin([[0.0]], [[0.0]], [[-1.0]], c, 4.0)
    assert m.tau1_s == pytest.approx(np.pi / 2 / c, abs=1e-10)
    assert m.residual < 1e-12


def test_ray_on_the_diagonal_is_the_summed_delay_term() -> None:
    # τ1 = τ2: x' = −0.5x + (−1 − 0.7) x(t − τ).
    m = ray_margin([[-0.5]], [[-1.0]], [[-0.7]], 1.0, 3.0)
    assert m.tau1_s == pytest.approx(scalar_margin(-0.5, -1.7), abs=1e-10)
    assert m.omega_rad_s == pytest.approx(np.sqrt(1.7**2 - 0.25), abs=1e-9)


def test_region_edges_match_single_delay_margins(tmp_path) -> None:
    A0, A1, A2 = [[-0.5]], [[-1.0]], [[-0.7]]
    t = np.linspace(0.0, 3.0, 9)
    reg = stability_region(A0, A1, A2, t, t)
    # τ2 = 0 row: x' = (−0.5 − 0.7)x − x(t − τ1) is delay-independently stable (|b| < −a);
    # τ1 = 0 column: x' = −1.5x − 0.7x(t − τ2) also; the diagonal: scalar_margin(−0.5, −1.7).
    assert reg.stable[:, 0].all() and reg.stable[0, :].all()
    diag = np.diag(reg.stable)
    np.testing.assert_array_equal(diag, t < scalar_margin(-0.5, -1.7))
    curves = reg.boundary_curves()
    assert curves
    # Every boundary point lies between a stable and an unstable grid neighbour: the abscissa
    # interpolated there is 0; check the diagonal crossing of the curve instead (exact value).
    pts = np.vstack(curves)
    near_diag = pts[np.argmin(np.abs(pts[:, 0] - pts[:, 1]))]
    assert near_diag[0] == pytest.approx(scalar_margin(-0.5, -1.7), abs=0.05)
    out = reg.plot(tmp_path / "region.png")
    assert out.stat().st_size > 1000


def test_cli_margin_matrices_warnings_and_ray(tmp_path) -> None:
    # Failure D of issue 14 through the CLI: a touching root, reported with a warning.
    res = runner.invoke(
        app, ["analyze", "margin", "--A0", "0,1;-1,-1", "--A1", "0,0;0,-1", "--json"]
    )
    assert res.exit_code == 0, res.output
    data = loads_strict(res.stdout)
    assert data["delay_margin_s"] == pytest.approx(np.pi, rel=1e-7)
    assert [w["code"] for w in data["warnings"]] == ["degenerate_crossing"]
    res = runner.invoke(
        app,
        ["analyze", "margin", "--A0", "0", "--A1", "-1", "--A2", "-0.7", "--ray", "1", "--json"],
    )
    assert res.exit_code == 0, res.output
    data = loads_strict(res.stdout)
    assert data["ray_margin_tau1_s"] == pytest.approx(scalar_margin(0.0, -1.7), abs=1e-10)
    assert data["warnings"] == []
    # Table mode prints warnings on stderr.
    res = runner.invoke(app, ["analyze", "margin", "--A0", "0,1;-1,-1", "--A1", "0,0;0,-1"])
    assert res.exit_code == 0 and "warning (degenerate_crossing)" in res.stderr


def test_cli_region_and_errors(tmp_path) -> None:
    png = tmp_path / "r.png"
    args = ["analyze", "region", "--A0", "-0.5", "--A1", "-1", "--A2", "-0.7"]
    res = runner.invoke(app, [*args, "--tau1", "0:3:7", "--tau2", "0:3:7", "--plot", str(png)])
    assert res.exit_code == 0, res.output
    assert png.stat().st_size > 1000 and "boundary curve" in res.stdout
    res = runner.invoke(app, [*args, "--tau1", "0:3:5", "--tau2", "0:3:5", "--json"])
    data = loads_strict(res.stdout)
    assert len(data["stable"]) == 5 and data["boundary_curves"] and data["warnings"] == []
    bad = [
        (["analyze", "margin", "--A0", "0", "--A1", "-1", "--A2", "1"], "--ray"),
        (["analyze", "margin", "--A0", "0,1", "--A1", "-1"], "square"),
        (["analyze", "margin", "--A0", "0", "--A1", "x"], "cannot parse"),
        (["analyze", "margin", "--A0", "0", "--A1", "-1", "--ray", "-1"], "--ray"),
        ([*args, "--tau1", "1:0:4"], "MIN <= MAX"),
    ]
    for argv, needle in bad:
        res = runner.invoke(app, argv)
        assert res.exit_code != 0 and needle in res.output, (argv, res.output)
        assert "Traceback" not in res.output
