"""Settling-time equation of §6.5.2: closed forms, the independent state-space root, the CLI."""

from __future__ import annotations

import math

import numpy as np
import pytest
from jsonstrict import loads_strict
from typer.testing import CliRunner

from ground.cli.main import app
from ground.controller.switching.settling_time import (
    check_lags,
    settling_error,
    settling_time,
    settling_time_expm,
    settling_times,
)

runner = CliRunner()
LAGS = [0.3, 0.4, 0.5, 0.6, 0.7]  # §6.4.2, T_{v,1..5}


def test_two_lags_closed_form() -> None:
    # 1/((T1 s+1)(T2 s+1)): error = (T1 e^{-t/T1} − T2 e^{-t/T2}) / (T1 − T2); the printed sum
    # gives e^{-t/T1}/(1 − T2/T1) + e^{-t/T2}/(1 − T1/T2), the same function.
    T1, T2, tau, t = 0.3, 0.7, 0.25, 1.9
    x = t - tau
    closed = (T1 * math.exp(-x / T1) - T2 * math.exp(-x / T2)) / (T1 - T2)
    assert float(settling_error(t, [T1, T2], tau)) == pytest.approx(closed, rel=1e-13)


def test_sum_is_one_at_the_delay() -> None:
    # Partial-fraction identity Σ_q 1/Π_{i≠q}(1 − T_i/T_q) = 1 (the step has not started yet).
    assert float(settling_error(0.3, LAGS, 0.3)) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("eps", [0.5, 0.05, 0.01, 1e-4])
@pytest.mark.parametrize("tau", [0.0, 0.09, 0.3])
def test_brent_root_matches_the_state_space_root(eps: float, tau: float) -> None:
    # Independent method: expm step response of a cascade of lags, bisection to 1e-10 s.
    a = settling_time(LAGS, tau, eps)
    b = settling_time_expm(LAGS, tau, eps)
    assert a == pytest.approx(b, abs=1e-8)
    assert float(settling_error(a, LAGS, tau)) == pytest.approx(eps, abs=1e-12)


def test_delay_shifts_the_root() -> None:
    assert settling_time(LAGS, 0.3, 0.01) - settling_time(LAGS, 0.0, 0.01) == pytest.approx(0.3)


def test_thesis_value_follows_only_without_the_delay() -> None:
    # §6.5.3.2 prints t_s = 6.0075 s; the equation as printed (τ1 + τ2 = 0.3 s) gives 6.3074 s;
    # with the delay left out the root is 6.00738 s (docs/reproduction.md).
    assert settling_time(LAGS, 0.3, 0.01) == pytest.approx(6.307378, abs=1e-6)
    assert settling_time(LAGS, 0.0, 0.01) == pytest.approx(6.0075, abs=2e-4)


def test_max_over_outputs() -> None:
    r = settling_times([LAGS, [0.1, 0.2]], 0.3, 0.01)
    assert r.t_s == r.per_output[0] > r.per_output[1]


@pytest.mark.parametrize("lags", [[], [0.3, 0.3], [0.3, -0.1], [0.3, float("nan")], [0.1] * 11])
def test_bad_lags_rejected(lags: list[float]) -> None:
    with pytest.raises(ValueError):
        check_lags(lags)


def test_cli_json_as_in_the_issue() -> None:
    args = [
        "switching",
        "settling-time",
        "--T1",
        "0.3,0.4,0.5,0.6,0.7",
        "--T2",
        "0.3,0.4,0.5,0.6,0.7",
        "--tau",
        "0.3",
        "--eps",
        "0.01",
        "--json",
    ]
    r = runner.invoke(app, args)
    assert r.exit_code == 0, r.output
    out = loads_strict(r.stdout)
    assert set(out) == {"t_s", "t_s_1", "t_s_2"}
    assert out["t_s"] == pytest.approx(settling_time_expm(LAGS, 0.3, 0.01), abs=1e-8)
    lower = runner.invoke(app, [a.lower() for a in args])
    assert lower.exit_code == 0 and loads_strict(lower.stdout) == out


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--t1", "0.3,x"], "--t1"),
        (["--t2", "0.3,0.3"], "--t2"),
        (["--tau", "-1"], "--tau"),
        (["--tau", "nan"], "--tau"),
        (["--eps", "1.5"], "--eps"),
        (["--eps", "0"], "--eps"),
    ],
)
def test_cli_rejects_bad_options(args: list[str], needle: str) -> None:
    r = runner.invoke(app, ["switching", "settling-time", *args, "--json"])
    assert r.exit_code == 2
    assert r.stderr.startswith("error: ") and needle in r.stderr
    assert "Traceback" not in r.output and len(r.stderr.strip().splitlines()) == 1


def test_error_decreases_monotonically() -> None:
    t = np.linspace(0.3, 10.0, 2000)
    e = settling_error(t, LAGS, 0.3)
    assert np.all(np.diff(e) < 0.0)
