"""T_s and r_p as sweep parameters of the climb (issue 19's robustness maps): their checks, the
controller's delays following them, J̃ of the climb, and the Figs 5.9–5.12 grids of
docs/reproduction.md containing the small grids of `wnc sim quadrotor-contours` bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from ground.cli.main import app
from ground.protocol.node_config import load_node_config
from scenarios import get_scenario
from scenarios.controllers import link_delays_s, scenario_data
from scenarios.maps import check_link_timing, climb_j_tilde, tracking_windows, with_link_timing
from scenarios.sweep.contours import compare
from scenarios.sweep.grid import parse_axis
from scenarios.sweep.params import check_pairs
from scenarios.sweep.task import run_point


def test_link_timing_checks():
    cfg = load_node_config("quadrotor")
    assert check_link_timing(0.01, 2, cfg.tick_hz) is None
    assert "divisible by r_p" in check_link_timing(0.01, 3, cfg.tick_hz)  # 2500 ticks
    assert "whole number" in check_link_timing(0.0100001, 2, cfg.tick_hz)
    assert "integer" in check_link_timing(0.01, 2.5, cfg.tick_hz)
    assert "(0, 10]" in check_link_timing(0.0, 2, cfg.tick_hz)
    assert "(0, 10]" in check_link_timing(math.nan, 2, cfg.tick_hz)
    new = with_link_timing(cfg, 0.02, 4.0)
    assert (new.slot_s, new.repeats, new.sub_s) == (0.02, 4, 0.005)
    assert with_link_timing(cfg) == cfg
    # tau = 3 (n_g + 1) T_s per direction: 6 measured, 2 commands in the thesis layout
    tau_u, tau_psi = link_delays_s(new)
    assert tau_u == pytest.approx(9 * 0.02, abs=1e-12)
    assert tau_psi == pytest.approx(21 * 0.02, abs=1e-12)
    with pytest.raises(ValueError, match="divisible by r_p"):
        with_link_timing(cfg, repeats=3)


def test_sweep_refuses_link_timing_pairs_before_work():
    scenario = get_scenario("quadrotor-climb")
    ok = {"slot_s": parse_axis("slot_s=0.0048:0.0192:7").values, "repeats": (2.0, 3.0, 4.0)}
    check_pairs(ok, scenario, {})
    with pytest.raises(ValueError, match="divisible by r_p"):
        check_pairs({"repeats": (2.0, 3.0)}, scenario, {})  # T_s = 0.01 s of the node
    with pytest.raises(ValueError, match="divisible by r_p"):
        check_pairs({"slot_s": (0.01, 0.012)}, scenario, {"repeats": 3.0})


def test_cli_bad_link_timing_one_sentence(tmp_path):
    out = tmp_path / "s"
    r = CliRunner().invoke(
        app, ["sweep", "quadrotor-climb", "--grid", "repeats=2:3:2", "--out", str(out)]
    )
    assert r.exit_code == 2
    assert r.stderr.startswith("error: ") and "divisible by r_p" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()
    r = CliRunner().invoke(
        app, ["sweep", "quadrotor-climb", "--grid", "repeats=1:2:2", "--out", str(out)]
    )
    assert r.exit_code == 2 and "--repeats must be in [2, 255]" in r.stderr


def test_climb_follows_link_timing():
    """The node's own (T_s, r_p) given explicitly is the default run bit for bit; another pair
    changes the controller's delays and the plant step (the node tick) of the baseline, and is
    refused with the scheme on (the emulated firmware has T_s, r_p compiled in)."""
    short = {"duration_s": 0.3}
    base = run_point("quadrotor-climb", short)
    same = run_point("quadrotor-climb", {**short, "slot_s": 0.01, "repeats": 2})
    diff = [k for k in base if k in same and not _same(base[k], same[k])]
    assert not diff and set(base) == set(same)
    assert base["delays.uplink.nominal_end_to_end_s"] == pytest.approx(0.21, abs=1e-12)
    slow = run_point("quadrotor-climb", {**short, "slot_s": 0.02, "repeats": 4, "scheme": 0})
    assert slow["link_timing.slot_s"] == 0.02 and slow["link_timing.repeats"] == 4
    assert slow["controller.tau1_s"] == pytest.approx(0.18, abs=1e-12)
    assert slow["controller.tau2_s"] == pytest.approx(0.42, abs=1e-12)
    assert slow["dt_s"] == 0.005  # 0.02 / 4
    odd = run_point("quadrotor-climb", {**short, "slot_s": 0.0048, "scheme": 0})
    assert odd["dt_s"] == 0.0008  # divides the tick 2.4 ms and the air's 0.1 s hold
    with pytest.raises(ValueError, match=r"built for T_s = 0\.01 s, r_p = 2"):
        run_point("quadrotor-climb", {**short, "slot_s": 0.02, "repeats": 4})


def _same(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


def test_j_tilde_against_an_independent_sum():
    """J̃ = (1 − μ) J_∞ + μ J_2 with μ = 0.3 (§6.4.2), computed here by hand (trapezoids)."""
    t = np.linspace(0.0, 2.0, 401)
    dy = np.column_stack([1.0 - np.exp(-3.0 * t), 0.5 * (1.0 - np.exp(-2.0 * t))])
    err = np.column_stack([0.01 * np.sin(5.0 * t), 0.02 * t * np.exp(-t)])
    y_bar = np.array([1.0, 0.0])
    got = climb_j_tilde(t, dy + y_bar + err, dy, y_bar)
    j_inf = 100.0 * np.abs(err).max() / np.abs(dy - dy[0]).max()
    h = t[1] - t[0]
    l2 = lambda f: np.sum((f[1:] ** 2 + f[:-1] ** 2) * h / 2.0, axis=0)  # noqa: E731
    j_2 = 100.0 * np.sqrt(l2(err).sum() / l2(dy - dy[0]).sum())  # eq. 6.17b: sums over i
    assert got == pytest.approx(0.7 * j_inf + 0.3 * j_2, rel=1e-9)
    assert climb_j_tilde(t, np.zeros_like(dy) + y_bar, np.zeros_like(dy), y_bar) is None


def test_tracking_windows():
    t = np.linspace(0.0, 3.0, 301)
    track = np.column_stack([np.exp(-t), -2.0 * t])
    w = tracking_windows(t, track, 3.0)
    assert w["last_1s"] == pytest.approx([np.exp(-2.01), 6.0], rel=1e-12)
    assert w["previous_1s"] == pytest.approx([np.exp(-1.01), 4.0], rel=1e-12)
    assert tracking_windows(t[:50], track[:50], 0.49)["previous_1s"] == [None, None]


@pytest.mark.parametrize(
    ("key", "big"), [("quad_beta_grid", "beta_1=0:1:21"), ("quad_alpha_grid", "alpha_1=-2:2:21")]
)
def test_big_contour_grids_contain_the_small_ones(key, big):
    """The ≥ 21 × 21 grids of docs/reproduction.md hold every value of the small grids exactly
    (the same float: the same runs, so the same ε bit for bit)."""
    small = [float(v) for v in scenario_data()[key]]
    values = parse_axis(big).values
    assert all(v in values for v in small), (small, values)


def _big(kind: str, values: tuple[float, ...], eps1) -> xr.Dataset:
    dims = (f"{kind}_1", f"{kind}_2")
    shape = (len(values), len(values))
    return xr.Dataset(
        {
            "eps1_vx_printed_pct": (dims, eps1),
            "eps2_vz_printed_pct": (dims, np.zeros(shape)),
            "done": (dims, np.ones(shape, dtype=np.int8)),
        },
        coords={d: np.asarray(values) for d in dims},
    )


def test_contours_compare_finds_equal_missing_and_different():
    big_v = parse_axis("beta_1=0:1:21").values
    e1 = np.add.outer(np.arange(21.0), 100.0 * np.arange(21.0))  # [beta_1, beta_2]
    small_grid = [0.0, 0.5, 1.0]
    rows = [[float(e1[big_v.index(v1), big_v.index(v2)]) for v1 in small_grid] for v2 in small_grid]
    small = {"grid_m_s": small_grid, "eps1_printed_pct": rows, "eps2_printed_pct": [[0.0] * 3] * 3}
    res = compare({"beta": small}, {"beta": _big("beta", big_v, e1)})
    assert res["compared"] == res["equal"] == 18 and not res["mismatches"]
    rows[2][0] = np.nextafter(rows[2][0], np.inf)  # one ulp off at beta_1 = 0, beta_2 = 1
    res = compare({"beta": small}, {"beta": _big("beta", big_v, e1)})
    assert res["equal"] == 17
    assert res["mismatches"][0]["beta_1"] == 0.0 and res["mismatches"][0]["beta_2"] == 1.0
    off = {**small, "grid_m_s": [0.0, 0.5, 0.3]}  # 0.3 is no value of the big grid
    assert len(compare({"beta": off}, {"beta": _big("beta", big_v, e1)})["missing"]) == 10
