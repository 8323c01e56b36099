"""Controller ↔ node description ↔ plant cross-checks (ground.controller.crosscheck, issue 15).

Expected delays are computed here from the thesis's rule τ = 3(n_s + 1)T_s per direction
(§3.2.9, DQI), not taken from the code under test.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ground.controller.crosscheck import (
    DELAY_TOL_S,
    LoopTiming,
    MismatchError,
    check_controller_node,
    check_controller_plant,
    check_node_plant,
    link_delays_s,
    timing_of_controller_file,
)
from ground.protocol.node_config import Measured, load_node_config


def _thesis_delays(cfg) -> tuple[float, float]:
    return 3 * (len(cfg.commands) + 1) * cfg.slot_s, 3 * (len(cfg.measured) + 1) * cfg.slot_s


def _timing(cfg, **change) -> LoopTiming:
    tau_u, tau_psi = _thesis_delays(cfg)
    base = LoopTiming(
        cfg.plant, len(cfg.commands), len(cfg.measured), cfg.repeats / cfg.slot_s, tau_u,
        tau_psi, "ctrl.json",
    )  # fmt: skip
    return dataclasses.replace(base, **change)


@pytest.mark.parametrize("name", ["quadrotor", "crane", "pmsm"])
def test_packaged_nodes_pass_and_link_delays_follow_the_thesis(name: str) -> None:
    cfg = load_node_config(name)
    assert link_delays_s(cfg) == pytest.approx(_thesis_delays(cfg), abs=1e-12)
    check_node_plant(cfg, name)
    check_controller_node(_timing(cfg), cfg, name)


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        ({"plant": "crane"}, "is for plant 'crane', the node description quadrotor for"),
        ({"n_commands": 3}, "has a 3x6 feedback K but the node description quadrotor has 2"),
        ({"n_measured": 5}, "(K must be 2x6)"),
        ({"rate_hz": 100.0}, "ticks at 100 Hz but the node description quadrotor ticks at"),
        ({"tau_u_s": 0.09 + 2 * DELAY_TOL_S}, "was designed for tau_u = 90.002 ms"),
        ({"tau_psi_s": 0.21 - 2 * DELAY_TOL_S}, "gives tau_u = 90 ms, tau_psi = 210 ms"),
    ],
)
def test_each_mismatch_is_one_sentence_with_both_values(change: dict, needle: str) -> None:
    cfg = load_node_config("quadrotor")
    with pytest.raises(MismatchError) as err:
        check_controller_node(_timing(cfg, **change), cfg, "quadrotor")
    assert needle in str(err.value) and "\n" not in str(err.value)


def test_delays_within_the_tolerance_are_equal() -> None:
    cfg = load_node_config("quadrotor")
    tau_u, tau_psi = _thesis_delays(cfg)
    near = _timing(cfg, tau_u_s=tau_u + 0.5 * DELAY_TOL_S, tau_psi_s=tau_psi - 0.5 * DELAY_TOL_S)
    check_controller_node(near, cfg, "quadrotor")


def test_node_with_an_unknown_plant_or_signal_is_refused() -> None:
    cfg = load_node_config("crane")
    with pytest.raises(MismatchError, match="plant 'nope', which is not registered"):
        check_node_plant(dataclasses.replace(cfg, plant="nope"), "n.toml")
    typo = Measured("psi9_m", "m", 7, 0.002, 0.0)
    with pytest.raises(MismatchError, match="measured signal 'psi9_m' is not one of the crane"):
        check_node_plant(dataclasses.replace(cfg, measured=(*cfg.measured[:4], typo)), "n.toml")
    cmd = dataclasses.replace(cfg.commands[0], name="w1")
    with pytest.raises(MismatchError, match="command 'w1' is not one of the crane plant's"):
        check_node_plant(dataclasses.replace(cfg, commands=(cmd, *cfg.commands[1:])), "n.toml")


def test_controller_file_timing_follows_its_actuation() -> None:
    from types import SimpleNamespace

    cf = SimpleNamespace(
        plant="nope", K=np.zeros((2, 6)), actuation="tau2", tau1_s=0.21, tau2_s=0.09,
        rate_hz=200.0,
    )  # fmt: skip
    t = timing_of_controller_file(cf, "x.json")
    assert (t.n_commands, t.n_measured, t.tau_u_s, t.tau_psi_s) == (2, 6, 0.09, 0.21)
    with pytest.raises(MismatchError, match=r"controller file x\.json is for plant 'nope'"):
        check_controller_plant(cf, "x.json")
