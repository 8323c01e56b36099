"""Costs of §6.4.1 (eqs. 6.17a–c, 6.18a–b, 6.19–6.21/6.23) against hand-computed cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ground.controller.switching.costs import (
    Costs,
    StepPair,
    costs,
    good_performance,
    j_1,
    j_2,
    j_inf,
    j_o,
    j_tilde,
    step_command,
)


def _pair(t, dev, lin_step, y_bar, dy0=(0.0, 0.0)) -> StepPair:
    """Build y, dy from the deviation y − δy − ȳ and the linear move δy − δy(t0−)."""
    dy = np.asarray(lin_step, dtype=float) + np.asarray(dy0, dtype=float)
    y = np.asarray(dev, dtype=float) + dy + np.asarray(y_bar, dtype=float)
    return StepPair(np.asarray(t, dtype=float), y, dy, np.asarray(y_bar, dtype=float))


T_END = 10.0
T = np.linspace(0.0, T_END, 20001)


def _smooth_case() -> StepPair:
    # Output 1: deviation 0.1 sin t, linear move 1 − e^{−t}; output 2: deviation 0, move
    # −2(1 − e^{−t}). Nominal ȳ = (1, 0), linear loop starting at δy(t0−) = (0.5, −0.5).
    m = 1.0 - np.exp(-T)
    dev = np.stack([0.1 * np.sin(T), np.zeros_like(T)], axis=1)
    return _pair(T, dev, np.stack([m, -2.0 * m], axis=1), [1.0, 0.0], [0.5, -0.5])


def test_j_inf_hand() -> None:
    # max |0.1 sin t| = 0.1 (t = π/2 on the grid to 1e-7); max move: |−2(1 − e^{−10})|.
    expected = 100.0 * 0.1 / (2.0 * (1.0 - math.exp(-T_END)))
    assert j_inf(_smooth_case()) == pytest.approx(expected, rel=1e-6)


def test_j_2_hand() -> None:
    # ∫0^10 0.01 sin² = 0.01 (5 − sin 20 / 4); ∫ (1 − e^{−t})² = 10 − 2(1 − e^{−10}) +
    # (1 − e^{−20})/2, times 1 + 4 for both outputs. Trapezoid on 20001 points: rel. error < 1e-7.
    num = 0.01 * (T_END / 2 - math.sin(2 * T_END) / 4)
    one = T_END - 2 * (1 - math.exp(-T_END)) + (1 - math.exp(-2 * T_END)) / 2
    expected = 100.0 * math.sqrt(num / (5.0 * one))
    assert j_2(_smooth_case()) == pytest.approx(expected, rel=1e-6)


def test_j_tilde_combines() -> None:
    p = _smooth_case()
    assert j_tilde(p, 0.3) == pytest.approx(0.7 * j_inf(p) + 0.3 * j_2(p), rel=1e-15)
    assert j_tilde(p, 0.0) == pytest.approx(j_inf(p)) and j_tilde(p, 1.0) == pytest.approx(j_2(p))
    with pytest.raises(ValueError):
        j_tilde(p, 1.5)


def test_j_1_hand() -> None:
    # Final deviations (0.03, −0.04) over a final move (3, 4): 100 · 0.05/5 = 1 %.
    t = [0.0, 1.0, 2.0]
    dev = [[0.0, 0.0], [0.2, 0.1], [0.03, -0.04]]
    move = [[0.0, 0.0], [2.0, 2.0], [3.0, 4.0]]
    assert j_1(_pair(t, dev, move, [1.0, 0.0])) == pytest.approx(1.0, rel=1e-12)


def test_j_o_hand_both_signs() -> None:
    # Output 1 steps up by 2 and peaks at +2.3 (overshoot 0.3); output 2 steps down by 1 and
    # reaches −1.1 (0.1 beyond); J_o = 100 sqrt(0.09 + 0.01) / sqrt(4 + 1).
    t = np.array([0.0, 1.0, 2.0, 3.0])
    lin = np.array([[0.0, 0.0], [1.5, -0.8], [2.0, -1.0], [2.0, -1.0]])
    y_rel = np.array([[0.0, 0.0], [2.3, -0.6], [2.1, -1.1], [2.0, -1.0]])
    y_bar = np.array([3.0, 2.0])
    dy0 = np.array([0.2, -0.2])
    p = StepPair(t, y_rel + y_bar + dy0, lin + dy0, y_bar)
    assert j_o(p) == pytest.approx(100.0 * math.sqrt(0.1) / math.sqrt(5.0), rel=1e-12)


def test_no_overshoot_is_zero() -> None:
    t = np.array([0.0, 1.0, 2.0])
    lin = np.array([[0.0], [0.5], [1.0]])
    p = StepPair(t, lin + 1.0, lin, [1.0])
    assert j_o(p) == 0.0 and j_inf(p) == 0.0 and j_2(p) == 0.0 and j_1(p) == 0.0


def test_zero_step_is_an_error() -> None:
    t = np.array([0.0, 1.0])
    with pytest.raises(ValueError, match="0/0"):
        j_inf(StepPair(t, np.ones((2, 1)), np.zeros((2, 1)), [1.0]))


@pytest.mark.parametrize(
    ("t", "y", "dy", "yb"),
    [
        ([0.0], [[1.0]], [[0.0]], [1.0]),
        ([0.0, 0.0], [[1.0], [1.0]], [[0.0], [1.0]], [1.0]),
        ([0.0, 1.0], [[1.0], [np.nan]], [[0.0], [1.0]], [1.0]),
        ([0.0, 1.0], [[1.0, 1.0], [1.0, 1.0]], [[0.0], [1.0]], [1.0]),
    ],
)
def test_step_pair_rejects_bad_input(t, y, dy, yb) -> None:
    with pytest.raises(ValueError):
        StepPair(np.asarray(t), np.asarray(y), np.asarray(dy), np.asarray(yb))


def test_costs_bundle() -> None:
    p = _smooth_case()
    c = costs(p, 0.3)
    assert c == Costs(j_inf(p), j_2(p), j_tilde(p, 0.3), j_1(p), j_o(p))


@pytest.mark.parametrize(
    ("c", "ok"),
    [
        (Costs(1.0, 1.0, 4.0, 5.0, 5.0), True),  # all exactly on the thresholds (≤)
        (Costs(1.0, 1.0, 4.01, 1.0, 1.0), False),  # (6.20)
        (Costs(1.0, 1.0, 1.0, 5.01, 1.0), False),  # (6.19a)
        (Costs(1.0, 1.0, 1.0, 1.0, 5.01), False),  # (6.19b)
    ],
)
def test_good_performance_thresholds(c: Costs, ok: bool) -> None:
    assert good_performance(c, 0.04, 0.05, 0.05) is ok


def test_step_command_6_23() -> None:
    # χ̄_j = (·, ·, 1, 0), ρ_s = (·, ·, −1, −1), ρ_f = (·, ·, 5.2, 4.8): φ = (−2, −1) before
    # t_0, φ + φ̃ = ρ_f − χ̄_j = (4.2, 4.8) from t_0 on.
    w = step_command([-1.0, -1.0], [5.2, 4.8], [1.0, 0.0], t0_s=2.0)
    assert w(0.0).tolist() == [-2.0, -1.0] and w(1.999).tolist() == [-2.0, -1.0]
    assert w(2.0).tolist() == pytest.approx([4.2, 4.8]) and w(9.0).tolist() == pytest.approx(
        [4.2, 4.8]
    )
