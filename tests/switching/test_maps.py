"""The switching maps through the sweep engine (Figs 6.2, 6.4, 6.15): a 2x2 corner of each sweep
equals the scenario run alone at those points, bit for bit in the metrics; the Dryden
disturbance reaches the nonlinear loop only; the thesis-style picture of a stored map.

Short horizons keep the points cheap; the full maps and their wall times are in
docs/reproduction.md.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from jsonstrict import loads_strict
from typer.testing import CliRunner

from ground.cli.main import app
from scenarios import ScenarioOptions, get_scenario
from scenarios.sweep.store import open_dataset
from scenarios.sweep.task import flatten_metrics


def _same(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


def _corner(out: Path, scenario: str, axes: tuple[str, str], span: str, **fixed: float) -> Any:
    """Sweep ``axes`` over ``span`` (2 points each, ``--set`` the ``fixed`` values), then check
    every stored point against the scenario run alone; the store."""
    grid = [a for name in axes for a in ("--grid", f"{name}={span}")]
    sets = [a for k, v in fixed.items() for a in ("--set", f"{k}={float(v)!r}")]
    r = CliRunner().invoke(
        app,
        ["sweep", scenario, *grid, *sets, "--workers", "1", "--out", str(out), "--json"],
    )
    assert r.exit_code == 0, r.output
    ds = open_dataset(out)
    assert int(ds["done"].sum()) == 4
    names = [v for v in ds.data_vars if v != "done"]
    run = get_scenario(scenario)
    opts = {k: v for k, v in fixed.items() if k in ("duration_s", "seed")}
    extra = {k: (bool(v) if k == "skip_eps05" else v) for k, v in fixed.items() if k not in opts}
    for a in ds[axes[0]].values:
        for b in ds[axes[1]].values:
            kw = {axes[0]: float(a), axes[1]: float(b), **extra}
            res = run(out / "alone", ScenarioOptions(write=False, **opts), **kw)
            serial = flatten_metrics(loads_strict(json.dumps(res.metrics, allow_nan=False)))
            point = ds.sel({axes[0]: a, axes[1]: b})
            stored = {v.removeprefix("metric."): float(point[v]) for v in names}
            assert set(stored) == set(serial)
            diff = [k for k in serial if not _same(serial[k], stored[k])]
            assert not diff, diff
    return ds


GAINS = ("dryden_g1", "dryden_g2")


@pytest.mark.slow
def test_fig6_4_corner_equals_the_scenario(tmp_path: Path) -> None:
    ds = _corner(tmp_path / "s", "switching-step", GAINS, "0:10:2", duration_s=3.0)
    j = ds["J_tilde_pct"]
    # The disturbance acts: the undisturbed corner has the smallest cost, and it grows with g~.
    j00 = float(j.sel(dryden_g1=0.0, dryden_g2=0.0))
    assert j00 < float(j.sel(dryden_g1=10.0, dryden_g2=0.0))
    assert j00 < float(j.sel(dryden_g1=0.0, dryden_g2=10.0))
    from scenarios.switching_maps import map_png

    png = map_png(ds, "dryden_g1", "dryden_g2", tmp_path / "fig6_4.png", "Fig. 6.4")
    assert png.stat().st_size > 1000


@pytest.mark.slow
def test_fig6_2_corner_equals_the_scenario(tmp_path: Path) -> None:
    _corner(tmp_path / "s", "switching-step", ("omega_1", "omega_2"), "-10:10:2", duration_s=2.0)


@pytest.mark.slow
def test_fig6_15_corner_equals_the_scenario(tmp_path: Path) -> None:
    ds = _corner(
        tmp_path / "s", "quadrotor-switching", GAINS, "0:10:2", duration_s=1.0, skip_eps05=1
    )
    j = ds["J_tilde_switching_pct"]
    assert float(j.sel(dryden_g1=0.0, dryden_g2=0.0)) < float(j.sel(dryden_g1=10.0, dryden_g2=10.0))
    assert np.isnan(ds["J_tilde_switching_eps05_pct"].values).all()  # skipped: null


def test_disturbance_reaches_the_nonlinear_loop_only() -> None:
    from ground.controller.switching.transition import simulate_transitions
    from scenarios.switching_maps import _bank

    c = _bank().points[0].controller
    w = c.y_bar + np.array([1.0, 0.5])
    quiet = simulate_transitions(c, c.y_bar, w, 1.0)
    gust = np.array([0.3, -0.2])
    windy = simulate_transitions(c, c.y_bar, w, 1.0, xi=lambda t: gust)
    np.testing.assert_array_equal(windy.dy, quiet.dy)  # the reference is δy|ξ=0
    assert not np.allclose(windy.y, quiet.y)
    # An independent check of the sign: a head-on air velocity ξ_1 > 0 pushes v_x up, as the
    # drag term −(v_x − ξ_1) k_dt,x of eq. 6.1 says, within the loop's delays.
    assert windy.y[0, -1, 0] > quiet.y[0, -1, 0]
    assert windy.y[0, -1, 1] < quiet.y[0, -1, 1]


def test_switching_step_bad_values_are_one_sentence(tmp_path: Path) -> None:
    r = CliRunner().invoke(
        app, ["sim", "switching-step", "--dryden-g1", "-1", "--out", str(tmp_path), "--json"]
    )
    assert r.exit_code == 2
    assert "--dryden-g1 must be in [0, 100]" in r.output
    assert "Traceback" not in r.output
