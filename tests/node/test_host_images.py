"""Every node description has its own host image (issue 16): ``emulator/node/_app_<name>``,
named after the description, not after its plant, so that ``quadrotor-grouped.toml`` (same plant
and signals as ``quadrotor.toml``, other slot groups) runs its own firmware build.

The check is on the air: a description's image must send, per cycle, one frame per slot group
of that description (WNC_GROUP frames of the group's length; WNC_SLOT frames, one value each,
in the thesis layout), which the other description's image of the same plant would not.
"""

from __future__ import annotations

from collections import Counter

import pytest

from emulator.node.emulated import EmulatedNode
from emulator.node.image_name import module_name, module_suffix
from ground.protocol.core import Decoder, FrameKind
from ground.protocol.node_config import CONFIG_DIR, load_node_config

NODES = sorted(p.stem for p in CONFIG_DIR.glob("*.toml"))


def test_module_names_are_identifiers() -> None:
    assert module_suffix("quadrotor-grouped") == "quadrotor_grouped"
    assert module_name("bench6x3-grouped") == "emulator.node._app_bench6x3_grouped"
    assert module_suffix("quadrotor") == "quadrotor"
    with pytest.raises(ValueError):
        module_suffix("")


def test_the_grouped_quadrotor_shares_the_plant_and_signals() -> None:
    plain, grouped = load_node_config("quadrotor"), load_node_config("quadrotor-grouped")
    assert (grouped.plant, grouped.node_name, plain.node_name) == (
        "quadrotor",
        "quadrotor-grouped",
        "quadrotor",
    )
    assert grouped.measured == plain.measured and grouped.commands == plain.commands
    assert grouped.uplink_group_lens == (6,) and grouped.downlink_group_lens == (2,)
    # tau = 3 (n_g + 1) T_s per direction: 0.06 s both ways against 0.21 s up, 0.09 s down
    assert grouped.uplink_tau_s() == pytest.approx(0.06)
    assert grouped.downlink_tau_s() == pytest.approx(0.06)
    assert (plain.uplink_tau_s(), plain.downlink_tau_s()) == pytest.approx((0.21, 0.09))


@pytest.mark.parametrize("name", NODES)
def test_each_description_runs_its_own_image(name: str) -> None:
    cfg = load_node_config(name)
    node = EmulatedNode(cfg)
    values = [0.25 * (i + 1) for i in range(len(cfg.measured))]
    node.sensors_in(values)
    n_cycles = 3
    out = node.advance(n_cycles * cfg.uplink_cycle_s())
    dec = Decoder()
    kinds: Counter[tuple[FrameKind, int]] = Counter()
    for _, frame in out.radio:
        for fr in dec.push(frame):
            if fr.kind is FrameKind.GROUP:
                kinds[(fr.kind, len(fr.values))] += 1
            else:
                kinds[(fr.kind, 1)] += 1
    value_frames = {k: v for k, v in kinds.items() if k[0] is not FrameKind.DONE}
    if cfg.measured_groups:
        expected = Counter((FrameKind.GROUP, n) for n in cfg.uplink_group_lens)
    else:
        expected = Counter({(FrameKind.SLOT, 1): len(cfg.measured)})
    # every slot group of the description, r_p copies each, in each of the cycles run
    assert set(value_frames) == set(expected), kinds
    per_cycle = {k: v / (n_cycles * cfg.repeats) for k, v in value_frames.items()}
    assert per_cycle == pytest.approx({k: float(v) for k, v in expected.items()}, abs=0.5)
