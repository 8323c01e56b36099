"""Target areas (eqs. 6.24–6.28), adjacency, dense web, and a search with a known answer."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ground.controller.switching.areas import (
    adjacency,
    area_grid,
    check_area,
    dense_web,
    j_t,
    overlap_point,
    search_gamma,
)
from ground.controller.switching.bank import BankError, load_bank
from ground.controller.switching.search import transition_evaluator
from ground.controller.switching.transition import simulate_transitions

BANK = (
    Path(__file__).resolve().parents[2] / "scenarios" / "data" / "switching" / "quadrotor_bank.json"
)


@pytest.fixture(scope="module")
def bank():
    return load_bank(BANK)


def test_j_t_is_the_composite_norm() -> None:
    # (1 − μ)·max + μ·euclid, from the centre (1, 0): ω = (4, 4) → d = (3, 4): 0.7·4 + 0.3·5.
    assert float(j_t([4.0, 4.0], [1.0, 0.0], 0.3)) == pytest.approx(4.3)
    assert float(j_t([1.0, 0.0], [1.0, 0.0], 0.3)) == 0.0


@pytest.mark.parametrize("mu", [0.0, 0.3, 1.0])
def test_grid_lies_on_the_level_sets(mu: float) -> None:
    pts = area_grid([1.0, 0.0], 2.0, mu, 16, [0.5, 1.0])
    levels = j_t(pts, [1.0, 0.0], mu)
    assert np.allclose(levels[:16], 1.0) and np.allclose(levels[16:], 2.0)


def test_adjacency_and_dense_web() -> None:
    c = [[0.0, 0.0], [3.0, 0.0], [6.0, 0.0]]
    adj = adjacency(c, [1.6, 1.5, 1.5], 0.3)  # d = 3 along an axis: overlap iff γ_j + γ_k ≥ 3
    assert adj == [[1], [0, 2], [1]] and dense_web(adj)
    adj = adjacency(c, [1.0, 1.0, 1.0], 0.3)
    assert adj == [[], [], []] and not dense_web(adj)
    assert not dense_web([[1], [0], [3], [2]])  # two islands


def test_overlap_point_is_in_both_areas() -> None:
    a, b = np.array([1.0, 0.0]), np.array([4.0, 3.0])
    p = overlap_point(a, b, 2.4375, 2.5625, 0.3)
    assert float(j_t(p, a, 0.3)) <= 2.4375 + 1e-12 and float(j_t(p, b, 0.3)) <= 2.5625 + 1e-12
    with pytest.raises(ValueError):
        overlap_point(a, b, 1.0, 1.0, 0.3)


def test_bank_file_areas(bank) -> None:
    # The stored search: thresholds of §6.5.3.1, both areas bounded, overlapping, dense.
    assert bank.settings["eps_tilde"] == 0.04 and bank.settings["mu"] == 0.3
    g = [p.gamma_star for p in bank.points]
    assert all(0.5 < v < bank.settings["area_gamma_max"] for v in g)
    for p in bank.points:
        assert p.area["gamma_fail"] - p.gamma_star <= bank.settings["area_gamma_tol"]
    assert dense_web(adjacency(bank.centres, g, 0.3))
    # The printed gains are the ones in the bank (§6.4.2, §6.5.3.1).
    assert np.asarray(bank.points[1].controller.cf.K)[0, 1] == pytest.approx(-0.2805)


def test_linear_plant_gives_zero_costs(bank) -> None:
    """Known answer: when the "nonlinear" plant is the linear approximant, both loops coincide."""
    from emulator.cosim.affine import AffinePlant
    from plants.registry import get_plant

    c = bank.points[0].controller
    plant = AffinePlant(get_plant("quadrotor"), c.lm)
    ev = transition_evaluator(c, 4.0, 0.3, 0.005, plant=plant)
    cs = ev(c.y_bar, np.array([[3.0, 1.0], [-1.0, -2.0]]))
    assert max(x.j_tilde_pct for x in cs) < 1e-7 and max(x.j_o_pct for x in cs) < 1e-7


def test_search_stops_at_saturation(bank) -> None:
    """Known answer: linear loops that differ only by a saturation of the commands at
    ū ± 0.3 V. The area ends where the first grid command saturates: with thresholds near zero
    γ* = min over the grid directions of 0.3 V / (peak |δu| of the unit-amplitude step), the
    linear loop being homogeneous in the amplitude (computed here from the linear loop alone)."""
    from emulator.cosim.affine import AffinePlant
    from plants.registry import get_plant

    c = bank.points[0].controller
    plant = AffinePlant(get_plant("quadrotor"), c.lm)
    margin, mu, n_dir, horizon = 0.3, 0.3, 4, 4.0
    u_range = (float(c.op.u[0]) - margin, float(c.op.u[0]) + margin)
    ev = transition_evaluator(c, horizon, mu, 0.005, plant=plant, u_range=u_range)
    unit = area_grid(c.y_bar, 1.0, mu, n_dir, [1.0])
    lin = simulate_transitions(c, c.y_bar, unit, horizon, nonlinear=False)
    peak = np.abs(lin.du).max(axis=(1, 2))
    expected = float(np.min(margin / peak))

    def check(gamma: float):
        # J_o (6.18b) is not zero when the loops coincide: along an axis the other output's
        # final step is 0, so its tiny cross-coupling counts as overshoot; it is left out here.
        return check_area(ev, c.y_bar, gamma, mu=mu, eps_tilde=1e-9, eps_1=1e-9, eps_o=1.0,
                          n_dir=n_dir, radii=[1.0])  # fmt: skip

    r = search_gamma(check, 4.0 * expected, 0.02 * expected)
    assert not r.capped
    assert r.gamma_star <= expected * (1 + 1e-6) and r.gamma_fail >= expected * (1 - 1e-6)
    assert r.gamma_fail - r.gamma_star <= 0.02 * expected


@pytest.mark.parametrize(
    ("text", "needle"),
    [("{", "not a JSON file"), ('{"format": "x"}', "not a switching bank"), ("[]", "not a")],
)
def test_bad_bank_files(tmp_path, text: str, needle: str) -> None:
    p = tmp_path / "bank.json"
    p.write_text(text)
    with pytest.raises(BankError, match=needle):
        load_bank(p)
    with pytest.raises(BankError, match="cannot read"):
        load_bank(tmp_path / "missing.json")
