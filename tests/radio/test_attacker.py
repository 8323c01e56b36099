"""The channel attacker (emulator/radio/attacker.py) and the jammers of the radio model."""

from __future__ import annotations

import math

import pytest

from emulator.radio import RadioNetwork, load_radio_params
from emulator.radio.attacker import ATTACKER_NODE, AttackedChannel, AttackSpec, parse_attack


def _net(seed: int = 1, **params: float) -> RadioNetwork:
    net = RadioNetwork(load_radio_params(**params), rng_seed=seed)
    net.add_node("ground", 20.0)
    net.add_node("plant", 0.0)
    return net


def test_parse_attack_forms_and_refusals() -> None:
    assert parse_attack("inject") == AttackSpec("inject", 0.0, math.inf, 1)
    assert parse_attack("jam:2:4") == AttackSpec("jam", 2.0, 4.0, 1)
    assert parse_attack("replay:1:inf:7") == AttackSpec("replay", 1.0, math.inf, 7)
    for bad in ("", "sniff", "jam:4:2", "jam:x", "jam:-1:2", "inject:0:1:0", "inject:0:1:2:3",
                "jam:nan", "replay:1:2:1.5"):  # fmt: skip
        with pytest.raises(ValueError) as exc:
            parse_attack(bad)
        assert str(exc.value).startswith("--attack takes KIND[:START[:STOP[:EVERY]]]")


def test_continuous_jammer_only_in_its_window() -> None:
    net = _net()
    net.add_interferer("jam", 10.0, 1.0, 1e-3, t_on_s=0.2, t_off_s=0.4)
    for k in range(60):
        net.send(0.01 * k, "ground", "plant", bytes(24), ack_request=False)
    net.advance(0.7)
    ours = [tr for tr in net.traces if tr.src == "ground"]
    delivered = [tr.t_delivery_s for tr in ours if tr.delivered]
    # Nothing gets through while it is on (the channel is never idle: CSMA-CA fails, or the
    # frame drowns); before, every frame does; after, the backlog and the new frames do.
    assert not [t for t in delivered if 0.2 + 0.002 <= t < 0.4]
    assert all(tr.delivered for tr in ours if tr.t_enqueue_s < 0.19)
    assert all(tr.delivered for tr in ours if tr.t_enqueue_s >= 0.45)
    assert any(tr.mac_status == "channel_access_failure" for tr in ours)
    assert net.next_event_time() == math.inf  # it stopped: nothing left to run


def test_reactive_jammer_hits_its_victims_only() -> None:
    net = _net()
    net.add_node("other", 5.0)
    net.add_reactive_jammer("jam", 10.0, 0.0, 0.3, victims=["ground"])
    for k in range(20):
        net.send(0.01 * k, "ground", "plant", bytes(24), ack_request=False)
        net.send(0.01 * k + 0.005, "other", "plant", bytes(24), ack_request=False)
    net.advance(0.5)
    by = {"ground": [], "other": []}
    for tr in net.traces:
        by[tr.src].append(tr.delivered)
    assert not any(by["ground"])  # every frame of the victim covered from 128 us on
    assert all(by["other"])  # the other sender is left alone
    with pytest.raises(ValueError, match="unknown victim"):
        _net().add_reactive_jammer("j", 1.0, 0.0, 1.0, victims=["nobody"])


def test_attacker_replays_captured_frames_byte_for_byte() -> None:
    ch = AttackedChannel(_net(), AttackSpec("replay", 0.0, math.inf), "ground", "plant",
                         replay_delay_s=0.05)  # fmt: skip
    frames = [bytes([k]) * 20 for k in range(5)]
    got = []
    for k, f in enumerate(frames):
        ch.send(0.02 * k, "ground", "plant", f)
        got += ch.advance(0.02 * k + 0.02)
    got += ch.advance(0.5)
    replayed = [d for d in got if d.src == ATTACKER_NODE]
    genuine = [d for d in got if d.src == "ground"]
    assert [d.payload for d in genuine] == frames
    assert [d.payload for d in replayed] == frames
    for g, r in zip(genuine, replayed, strict=True):
        assert r.t_s - g.t_s == pytest.approx(0.05, abs=0.005)
    assert ch.report()["captured"] == 5 and ch.report()["sent"] == 5


def test_injection_window_every_and_link_security() -> None:
    def forge(payload: bytes, t: float) -> list[tuple[float, bytes]]:
        return [(t + 0.004, b"F" + payload[1:])]

    spec = AttackSpec("inject", 0.1, 0.3, every=2)
    ch = AttackedChannel(_net(), spec, "ground", "plant", forge=forge)
    out = []
    for k in range(40):
        ch.send(0.01 * k, "ground", "plant", bytes([k]) * 10)
        out += ch.advance(0.01 * k + 0.01)
    forged = [d for d in out if d.src == ATTACKER_NODE]
    assert ch.sent == 10  # every second capture, sends in [0.1, 0.3) only
    assert len(forged) == ch.report()["delivered"] >= 8
    assert all(d.payload[0:1] == b"F" for d in forged)
    secure = AttackedChannel(_net(mac_security_bytes=9), spec, "ground", "plant", forge=forge,
                             link_security=True)  # fmt: skip
    out = []
    for k in range(40):
        secure.send(0.01 * k, "ground", "plant", bytes([k]) * 10)
        out += secure.advance(0.01 * k + 0.01)
    assert not [d for d in out if d.src == ATTACKER_NODE]
    assert secure.report()["dropped_by_link_security"] == secure.report()["delivered"] >= 8
    assert len([d for d in out if d.src == "ground"]) == 40


def test_link_security_bytes_are_charged_in_the_airtime() -> None:
    plain, secure = load_radio_params(), load_radio_params(mac_security_bytes=9)
    assert secure.psdu_bytes(24) == plain.psdu_bytes(24) + 9
    assert secure.frame_airtime_s(secure.psdu_bytes(24)) - plain.frame_airtime_s(
        plain.psdu_bytes(24)
    ) == pytest.approx(9 * 8 / 250e3)
    assert secure.max_payload_bytes == plain.max_payload_bytes - 9
    with pytest.raises(ValueError):
        load_radio_params(mac_security_bytes=-1)
