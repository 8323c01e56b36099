"""Planner (Steps 7–11) and the `wnc switching areas` / `plan` commands."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from jsonstrict import loads_strict
from typer.testing import CliRunner

from ground.cli.main import app
from ground.controller.switching.areas import j_t
from ground.controller.switching.bank import load_bank
from ground.controller.switching.planner import PlanRefusedError, containing, plan

BANK = (
    Path(__file__).resolve().parents[2] / "scenarios" / "data" / "switching" / "quadrotor_bank.json"
)
runner = CliRunner()


@pytest.fixture(scope="module")
def bank():
    return load_bank(BANK)


def test_thesis_manoeuvre_needs_both_points(bank) -> None:
    p = plan(bank, [-1.0, -1.0], [5.2, 4.8])
    assert p.points == ["chi_1", "chi_2"] and len(p.trims) == 3
    mid = np.asarray(p.trims[1].y)
    for pt in bank.points:  # ρ_1 in T(χ̄_1) ∩ T(χ̄_2) (Step 11)
        assert float(j_t(mid, pt.controller.y_bar, 0.3)) <= pt.gamma_star
    # Trim inputs from the §6.2 formulas: ρ_0 and ρ_2 as printed in §6.5.3.1 (4 decimals).
    assert p.trims[0].u[0] == pytest.approx(5.9889, abs=5e-5)
    assert p.trims[2].u[0] == pytest.approx(6.2307, abs=5e-5)
    assert [leg[0] for leg in p.legs()] == ["chi_1", "chi_2"]


def test_same_area_is_one_leg(bank) -> None:
    p = plan(bank, [1.0, 0.0], [2.0, 1.0])
    assert p.points == ["chi_1"] and len(p.legs()) == 1


def test_outside_every_area_is_refused(bank) -> None:
    assert containing(bank, [9.0, 9.0]) == []
    with pytest.raises(PlanRefusedError, match="final trim"):
        plan(bank, [1.0, 0.0], [9.0, 9.0])
    with pytest.raises(PlanRefusedError, match="start trim"):
        plan(bank, [-5.0, -3.0], [1.0, 0.0])


def test_cli_areas_json() -> None:
    r = runner.invoke(app, ["switching", "areas", str(BANK), "--json"])
    assert r.exit_code == 0, r.output
    out = loads_strict(r.stdout)
    assert out["dense"] is True
    assert [p["adjacent"] for p in out["points"]] == [["chi_2"], ["chi_1"]]


def test_cli_plan_json_and_refusal() -> None:
    r = runner.invoke(app, ["switching", "plan", str(BANK), "--from=-1,-1", "--to", "5.2,4.8",
                            "--json"])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert loads_strict(r.stdout)["points"] == ["chi_1", "chi_2"]
    r = runner.invoke(app, ["switching", "plan", str(BANK), "--from", "1,0", "--to", "9,9"])
    assert r.exit_code == 1 and "outside every target area" in r.stderr


@pytest.mark.parametrize(
    "args",
    [["--from", "1", "--to", "2,2"], ["--from", "1,x", "--to", "2,2"], ["--to", "2,2"]],
)
def test_cli_plan_rejects_bad_options(args: list[str]) -> None:
    r = runner.invoke(app, ["switching", "plan", str(BANK), *args])
    assert r.exit_code == 2 and r.stderr.startswith("error: ")
    assert len(r.stderr.strip().splitlines()) == 1


def test_cli_bad_bank(tmp_path) -> None:
    p = tmp_path / "b.json"
    p.write_text("{}")
    r = runner.invoke(app, ["switching", "areas", str(p), "--json"])
    assert r.exit_code == 2 and "not a switching bank" in r.stderr


@pytest.mark.parametrize(
    ("args", "needle"),
    [(["--n", "2"], "--n"), (["--span", "0"], "--span"), (["--point", "chi_9"], "--point")],
)
def test_cli_map_rejects_bad_options(args: list[str], needle: str) -> None:
    r = runner.invoke(app, ["switching", "map", str(BANK), *args, "--json"])
    assert r.exit_code == 2 and r.stderr.startswith("error: ") and needle in r.stderr
