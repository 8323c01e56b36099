"""The ``[groups]`` key of the node description (issue 16) and what is derived from it."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from jsonstrict import loads_strict

from ground.node.ground_node import link_configs
from ground.protocol import core
from ground.protocol.node_config import CONFIG_DIR, load_node_config, main, render_header
from hil import tick_cost

_BASE = (CONFIG_DIR / "bench6x3.toml").read_text()


def _with_groups(tmp_path: Path, groups: str) -> Path:
    path = tmp_path / "node.toml"
    path.write_text(_BASE.replace("[[measured]]", groups + "\n[[measured]]", 1))
    return path


def test_default_is_the_thesis_layout_and_the_grouped_bench_node() -> None:
    thesis = load_node_config("bench6x3")
    assert thesis.measured_groups == () and thesis.uplink_group_lens == (1,) * 6
    assert thesis.uplink_link_groups == ()  # n_groups = 0 in C: today's frames
    assert math.isclose(thesis.uplink_tau_s(), 0.21) and math.isclose(thesis.downlink_tau_s(), 0.12)
    grouped = load_node_config("bench6x3-grouped")
    assert grouped.uplink_group_lens == (6,) and grouped.downlink_group_lens == (3,)
    # Per-direction delays no larger than the thesis layout's (the condition on T_s).
    assert grouped.uplink_tau_s() <= thesis.uplink_tau_s() + 1e-12
    assert grouped.downlink_tau_s() <= thesis.downlink_tau_s() + 1e-12
    up, down = link_configs(grouped)
    assert up.groups == (6,) and down.groups == (3,)
    # The C core's delay function agrees with the description's formula.
    for cfg, n_s in ((up, 6), (down, 3)):
        d = core.delay(n_s, grouped.slot_s, grouped.repeats, n_groups=len(cfg.groups))
        assert d.tau_s == pytest.approx(grouped.uplink_tau_s(), rel=1e-12)
        assert cfg.cycle_ticks == d.cycle_ticks * (grouped.slot_ticks // grouped.repeats)


def test_header_carries_the_groups(tmp_path: Path) -> None:
    text = render_header(load_node_config("bench6x3-grouped"), "x")
    assert "#define WNC_APP_UPLINK_SLOTS 1u" in text
    assert "#define WNC_APP_UPLINK_N_GROUPS 1u" in text
    assert "#define WNC_APP_UPLINK_GROUP_LEN { 6u }" in text
    assert "#define WNC_APP_DOWNLINK_GROUP_LEN { 3u }" in text
    thesis = render_header(load_node_config("bench6x3"), "x")
    assert "#define WNC_APP_UPLINK_N_GROUPS 0u" in thesis
    assert "#define WNC_APP_DOWNLINK_SLOTS 3u" in thesis
    out = tmp_path / "core.flags"
    main(["core-flags", str(CONFIG_DIR / "bench6x3-grouped.toml"), str(out)])
    assert out.read_text().strip() == "-DWNC_MAX_GROUP=6"
    main(["core-flags", str(CONFIG_DIR / "bench6x3.toml"), str(out)])
    assert out.read_text().strip() == "-DWNC_MAX_GROUP=1"


def test_mixed_groups_are_accepted(tmp_path: Path) -> None:
    path = _with_groups(
        tmp_path, '[groups]\nmeasured = [["m0", "m1"], ["m2"], ["m3", "m4", "m5"]]\n'
    )
    cfg = load_node_config(path)
    assert cfg.uplink_group_lens == (2, 1, 3) and cfg.downlink_group_lens == (1, 1, 1)
    assert cfg.uplink_cycle_s() == pytest.approx(4 * cfg.slot_s)


@pytest.mark.parametrize(
    ("groups", "message"),
    [
        ('measured = [["m0", "m9"]]', "names 'm9', not a measured signal"),
        ('measured = [["m1", "m0", "m2", "m3", "m4", "m5"]]', "in the signal order"),
        ('measured = [["m0", "m1"], ["m2"]]', "every measured signal once"),
        ('measured = [["m0", "m1", "m2"], ["m2", "m3", "m4", "m5"]]', "every measured signal"),
        ("measured = []", "non-empty list"),
        ('measured = [["m0"], []]', "non-empty list"),
        ('command = "c0"', "non-empty list"),
        ('signals = [["m0"]]', "only the keys measured and command"),
    ],
)
def test_bad_groups_are_one_sentence(tmp_path: Path, groups: str, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        load_node_config(_with_groups(tmp_path, "[groups]\n" + groups + "\n"))


def test_tick_cost_options_are_checked_before_work(capsys: pytest.CaptureFixture[str]) -> None:
    for argv, word in ((["--config", "nosuch"], "--config"), (["--seconds", "0.5"], "--seconds")):
        with pytest.raises(SystemExit) as exc:
            tick_cost.main(["--board", "uno", *argv, "--json"])
        assert exc.value.code == 2
        err = capsys.readouterr().err
        assert err.startswith(f"error: {word}") and err.count("\n") == 1


def test_tick_cost_json_summary_names_the_figures() -> None:
    real = tick_cost.TickCost("uno-x", 10, 900.0, 990.0, 1000, 80000, 9.5, 7.0, 1.25)
    hil = tick_cost.TickCost("uno-x-hil", 10, 1900.0, 1990.0, 2000, 80000, 19.5, 17.0, 2.5)
    summary = tick_cost._summary("uno", "x", real, [real, hil])
    out = loads_strict(json.dumps(summary, allow_nan=False))
    assert out["cpu_load_pct"] == 9.5
    assert out["tick_cycles_median"] == 900.0 and out["tick_cycles_max"] == 1000
    assert [i["image"] for i in out["images"]] == ["uno-x", "uno-x-hil"]


def test_controller_design_takes_tau_from_the_node_description() -> None:
    from scenarios.controllers import link_delays_s

    # (tau_u, tau_psi): 3 (n_g + 1) T_s per direction, groups included.
    assert link_delays_s(load_node_config("bench6x3")) == pytest.approx((0.12, 0.21))
    assert link_delays_s(load_node_config("bench6x3-grouped")) == pytest.approx((0.12, 0.12))
    assert link_delays_s(load_node_config("bench6x3-grouped"), zoh=True) == pytest.approx(
        (0.04, 0.04)
    )
