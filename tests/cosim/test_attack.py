"""An attacker on the command channel of a co-simulated loop (issue 12 acceptance).

The quadrotor's linear approximant closed through the emulated firmware, the two 802.15.4
networks and the ground node, 0.5 s warm-up and 2 s after the release, seed 3; the attacker
(:mod:`emulator.radio.attacker`, between plant and ground) starts 0.5 s after the release. The
injector forges, for each captured first copy, the first copy of the next frame of the schedule
with full motor voltage (12 V, each command's max), sent 2 ms before the genuine one is due.

With signing (the default of ``wnc sim``): every forged or replayed frame that reaches the node is
rejected by the signature/replay check (exactly: node ``bad_signature`` = attacker frames
delivered) and no actuator ever takes the attacker's value. A quiet attacker (every 7th frame)
leaves the loop as without it (actuators within 1 mV, outputs within 1 mm/s; not bit-identical:
the extra frames shift arrival instants, and the receiver's clock lock moves by a tick now and
then). A full-rate attacker cannot command the plant either, but its frames occupy the channel:
genuine frames are lost or delayed, cycles are incomplete, the node goes safe now and then: a
denial of service that signing cannot prevent (as jamming).
Without signing (the Uno's build): the injector commands the motors (full voltage in a quarter
of the ticks, the vehicle leaves its trajectory by metres per second); a pure replay achieves
nothing beyond channel load, because the receiver refuses frames of released cycles.
Jamming: the node is in its safe state within a downlink cycle of the start, stays safe while the
jammer is on, and leaves it within five cycles of the stop.
"""

from __future__ import annotations

import numpy as np
import pytest

from emulator.cosim.affine import AffinePlant
from emulator.cosim.loop import LoopRun, run_loop
from emulator.radio import load_radio_params
from emulator.radio.attacker import parse_attack
from ground.protocol.link_key import write_key
from ground.protocol.node_config import load_node_config
from plants.registry import get_plant
from scenarios.controllers import quadrotor_loop, scenario_data
from scenarios.quadrotor import quadrotor_command

T_S, WARMUP_S, SEED = 2.0, 0.5, 3


@pytest.fixture(scope="module")
def loop(tmp_path_factory: pytest.TempPathFactory):
    cfg = load_node_config("quadrotor")
    design = quadrotor_loop(cfg)
    d = scenario_data()
    omega = quadrotor_command(np.asarray(d["quad_alpha"], dtype=float), d)
    plant = AffinePlant(get_plant("quadrotor"), design.lm)
    key = write_key(tmp_path_factory.mktemp("key") / "link.key")
    cache: dict[tuple, LoopRun] = {}

    def run(signed: bool, attack: str | None = None, **radio: float) -> LoopRun:
        k = (signed, attack, tuple(sorted(radio.items())))
        if k not in cache:
            cache[k] = run_loop(
                design, cfg, plant, design.op.x, omega, T_S, cfg.sub_s, seed=SEED,
                warmup_s=WARMUP_S, key=key if signed else None,
                attack=None if attack is None else parse_attack(attack),
                radio_params=load_radio_params(**radio) if radio else None,
            )  # fmt: skip
        return cache[k]

    return cfg, run


def _ticks(run: LoopRun) -> tuple[np.ndarray, np.ndarray]:
    t = np.array([tk[0] for tk in run.result.node_ticks]) - run.result.t_release_s
    u = np.array([tk[1] for tk in run.result.node_ticks])
    return t, u


def _at_attacker_values(cfg, run: LoopRun) -> np.ndarray:
    _, u = _ticks(run)
    return np.all(u == np.float32([c.max for c in cfg.commands]), axis=1)


@pytest.mark.parametrize("attack", ["inject:0.5:inf:7", "replay:0.5:inf:7"])
def test_signed_quiet_attack_is_rejected_and_changes_nothing(loop, attack: str) -> None:
    cfg, run = loop
    base, att = run(True), run(True, attack)
    rep, node = att.counters["attack"], att.counters["plant_node"]
    assert rep["delivered"] >= 15
    assert node["bad_signature"] == rep["delivered"]  # each one counted, none got through
    assert base.counters["plant_node"]["bad_signature"] == 0
    assert not _at_attacker_values(cfg, att).any()
    assert node["released"] == base.counters["plant_node"]["released"]
    assert node["incomplete"] == 0 and node["safe_entries"] == 0
    assert np.abs(att.result.u_applied - base.result.u_applied).max() < 1e-3  # V
    assert np.abs(att.y - base.y).max() < 1e-3  # m/s


def test_signed_full_rate_injection_cannot_command_only_deny(loop) -> None:
    cfg, run = loop
    base, att = run(True), run(True, "inject:0.5")
    rep, node = att.counters["attack"], att.counters["plant_node"]
    assert rep["delivered"] > 100 and node["bad_signature"] == rep["delivered"]
    assert not _at_attacker_values(cfg, att).any()
    # What remains is channel load (lost and late genuine frames, incomplete cycles): the
    # actuators stay within 0.1 V of the attack-free run (the unsigned attack moves them 6 V).
    assert np.abs(att.result.u_applied - base.result.u_applied).max() < 0.1
    assert node["incomplete"] > 0


def test_unsigned_injection_commands_the_motors(loop) -> None:
    cfg, run = loop
    base, att = run(False), run(False, "inject:0.5")
    t, _ = _ticks(att)
    hit = _at_attacker_values(cfg, att)
    assert att.counters["plant_node"]["signing"] == 0
    assert not hit[t < 0.5].any()
    assert hit[t >= 0.5].mean() > 0.15  # full voltage on both motors in many ticks
    assert np.abs(att.y - base.y).max() > 5.0  # m/s: the attacker flies the vehicle


def test_unsigned_replay_is_refused_by_the_cycle_numbers(loop) -> None:
    cfg, run = loop
    att = run(False, "replay:0.5")
    assert att.counters["attack"]["delivered"] > 100
    assert att.counters["plant_node"]["late"] > 100  # replayed frames of released cycles
    assert not _at_attacker_values(cfg, att).any()
    assert np.abs(att.result.u_applied - run(False).result.u_applied).max() < 0.1


def test_link_layer_security_drops_forged_frames_at_the_radio(loop) -> None:
    cfg, run = loop
    att = run(False, "inject:0.5:inf:7", mac_security_bytes=9)
    rep = att.counters["attack"]
    assert rep["delivered"] >= 15 and rep["dropped_by_link_security"] == rep["delivered"]
    assert not _at_attacker_values(cfg, att).any()
    # The 9 B of auxiliary header and MIC cost airtime but do not change the loop.
    assert np.abs(att.result.u_applied - run(False, None, mac_security_bytes=9).result.u_applied
                  ).max() < 1e-3  # fmt: skip


@pytest.mark.parametrize("kind", ["jam", "jam-reactive"])
def test_jamming_safe_state_and_recovery(loop, kind: str) -> None:
    cfg, run = loop
    att = run(True, f"{kind}:0.5:1.0")
    t, u = _ticks(att)
    safe = np.all(u == np.float32([c.safe for c in cfg.commands]), axis=1)
    cycle_s = cfg.downlink_cycle_s()
    assert not safe[(t >= 0.0) & (t < 0.5)].any()
    entered = t[safe & (t >= 0.5)].min()
    assert entered - 0.5 <= cycle_s + 1e-9  # safe within one downlink cycle of the start
    assert safe[(t >= 0.5 + cycle_s) & (t <= 1.0)].all()  # and while the jammer is on
    left = t[~safe & (t > 1.0)].min()
    assert left - 1.0 <= 5 * cycle_s + 1e-9  # recovers within five cycles of the stop
    assert not safe[t >= left].any()
    assert att.counters["plant_node"]["safe_entries"] == 1


def test_sim_cli_checks_attack_and_key_before_work(
    tmp_path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from typer.testing import CliRunner

    from ground.cli.main import app

    runner = CliRunner()
    res = runner.invoke(app, ["sim", "crane-steps", "--attack", "sniff:1"])
    assert res.exit_code == 2
    assert res.output.startswith("error: --attack takes KIND[:START[:STOP[:EVERY]]]")
    assert res.output.count("\n") == 1
    res = runner.invoke(app, ["sim", "crane-steps", "--attack", "jam", "--no-scheme"])
    assert res.exit_code == 2 and "needs the transmission scheme" in res.output
    monkeypatch.setenv("WNC_KEY_FILE", str(tmp_path / "missing.key"))
    res = runner.invoke(app, ["sim", "crane-steps", "--duration", "0.1"])
    assert res.exit_code == 2
    assert res.output.startswith("error: key file") and "wnc keys new" in res.output


def test_signed_commands_carry_13_more_bytes(loop) -> None:
    _, run = loop
    signed = {len(f) for _, f in run(True).result.downlink_sent}
    plain = {len(f) for _, f in run(False).result.downlink_sent}
    assert plain == {24, 19} and signed == {37, 32}  # WNC_SLOT, WNC_DONE (+ link id, ts, sig)
    assert run(True).counters["signed_commands"] and not run(False).counters["signed_commands"]
    assert {len(f) for _, f in run(True).result.uplink_sent} <= {24, 19}  # uplink unsigned
