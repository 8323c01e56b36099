"""Slot groups (issue 16): several signals in one frame per slot, through the C core's binding.

* Receiver properties (hypothesis): for random group layouts, loss patterns (whole groups lost in
  some cycles, any non-empty subset of the r_p copies otherwise) and per-frame delays anywhere
  inside the slot, (a) no released vector mixes cycles: its values are exactly the samples of
  one cycle (the released cycle when complete, the last complete one when held); (b) a cycle is
  released complete if and only if every one of its groups had a copy delivered; (c) the release
  instant is the same for any arrival pattern: sample-to-release = (n_g + 1) T_s + guard + d_floor.
* Frames: the C transmitter's group frames parse with pymavlink (an independent implementation)
  to the sampled values; C and pymavlink encodings of random group frames are byte-identical; a
  group of one and the thesis layout send today's WNC_SLOT frames; the largest group fits one
  IEEE 802.15.4 frame with the MAC overhead of the radio model, signed.
* The delay function and ``wnc protocol delay --n-groups``: tau = 3 (n_g + 1) T_s.
"""

from __future__ import annotations

import heapq
import itertools
import struct

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from jsonstrict import loads_strict
from typer.testing import CliRunner

from ground.cli.main import app
from ground.protocol import core, mavlink_dialect
from ground.protocol.node_config import MAX_GROUP_SIGNALS

_SETTINGS = settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
N_CYCLES = 12
WARMUP = 2
_MASK = 0xFFFFFFFF


def _f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


@st.composite
def _grouped_links(draw: st.DrawFn) -> dict:
    n_s = draw(st.integers(1, core.MAX_SIGNALS))
    # A random split of the n_s signals into consecutive runs of at most MAX_GROUP.
    cuts = sorted(draw(st.sets(st.integers(1, n_s - 1), max_size=n_s - 1))) if n_s > 1 else []
    bounds = [0, *cuts, n_s]
    groups = tuple(b - a for a, b in itertools.pairwise(bounds))
    if max(groups) > core.MAX_GROUP:
        groups = tuple([1] * n_s)
    return {
        "groups": groups,
        "rp": draw(st.integers(2, 4)),
        "sub": draw(st.integers(1, 4)),
        "d_floor": draw(st.integers(0, 7)),
        "offset": draw(st.sampled_from([0, 12_345, 2**31 + 7, 2**32 - 100])),
        "loss": draw(st.floats(0.0, 0.4)),
        "seed": draw(st.integers(0, 2**32 - 1)),
    }


@_SETTINGS
@given(link=_grouped_links())
def test_receiver_with_groups_never_mixes_cycles_and_releases_on_time(link: dict) -> None:
    groups, rp, sub = link["groups"], link["rp"], link["sub"]
    n_s, n_g = sum(groups), len(groups)
    slot = rp * sub
    cfg = core.LinkConfig(slot_ticks=slot, n_signals=n_s, repeats=rp, link_id=3, groups=groups)
    cycle = (n_g + 1) * slot
    assert cfg.cycle_ticks == cycle
    guard = slot - sub  # tolerates any delay jitter below T_s
    rng = np.random.default_rng(link["seed"])
    samples = [[_f32(v) for v in rng.normal(size=n_s)] for _ in range(N_CYCLES + 2)]

    # Copies delivered: every copy with prob. 1 - loss, at least one per slot, except that
    # some whole groups are lost in some cycles (completeness per group).
    keep = rng.random((N_CYCLES + 2, n_g + 1, rp)) >= link["loss"]
    keep[np.arange(N_CYCLES + 2)[:, None], np.arange(n_g + 1), rng.integers(0, rp, n_g + 1)] = True
    lost = rng.random((N_CYCLES + 2, n_g)) < link["loss"] / 2
    lost[:WARMUP] = False
    keep[:, :n_g, :] &= ~lost[:, :, None]
    floor_copy = rng.integers(0, rp, N_CYCLES + 2)  # this completion copy travels at d_floor
    keep[np.arange(N_CYCLES + 2), n_g, floor_copy] = True

    tx = core.Transmitter(cfg, t0=0, first_cycle=0)
    rx = core.Receiver(cfg, guard_ticks=guard)
    in_flight: list[tuple[int, int, bytes]] = []
    released: list[core.Released] = []
    horizon = (N_CYCLES + 1) * cycle + guard + link["d_floor"] + slot
    for now in range(horizon):
        c, k = divmod(now, cycle)
        frame = tx.tick(now, samples[min(c, N_CYCLES + 1)])
        if frame is not None and c <= N_CYCLES:
            s_idx, rep = divmod(k // sub, rp)
            if keep[c, s_idx, rep]:
                at_floor = s_idx == n_g and rep == floor_copy[c]
                jitter = 0 if at_floor else int(rng.integers(0, slot))
                heapq.heappush(in_flight, (now + link["d_floor"] + jitter, now, frame))
        t_rx = (now + link["offset"]) & _MASK
        while in_flight and in_flight[0][0] == now:
            rx.push_bytes(t_rx, heapq.heappop(in_flight)[2])
        out = rx.tick(t_rx)
        if out is not None:
            released.append(out)

    assert len(released) >= N_CYCLES - 1
    cycles = [r.cycle for r in released]
    assert cycles == list(range(cycles[0], cycles[0] + len(cycles)))
    last_complete = None
    for r in released:
        group_arrived = not lost[r.cycle].any()
        assert r.complete == group_arrived, r  # completeness per group
        if r.complete:
            assert r.values == tuple(samples[r.cycle]), r  # the cycle's own values
            last_complete = r.cycle
        elif last_complete is not None:
            assert r.values == tuple(samples[last_complete]), r  # held whole, never mixed
    expected_delay = cycle + guard + link["d_floor"]
    for r in released[WARMUP:]:
        sampled_at = (r.cycle * cycle + link["offset"]) & _MASK
        assert (r.t_release - sampled_at) & _MASK == expected_delay, (r, expected_delay)
    assert rx.counters["bad_slot"] == 0 and rx.decoder_counters["bad_crc"] == 0
    assert rx.counters["incomplete"] == int(lost[cycles[0] : cycles[-1] + 1].any(axis=1).sum())


def _frames_of_one_cycle(cfg: core.LinkConfig, sample: list[float]) -> list[bytes]:
    tx = core.Transmitter(cfg)
    per_cycle = (cfg.n_slots + 1) * cfg.repeats
    sub = cfg.slot_ticks // cfg.repeats
    frames = [tx.tick(k * sub, sample) for k in range(per_cycle)]
    assert all(f is not None for f in frames)
    return [f for f in frames if f is not None]


def test_thesis_layout_as_groups_of_one_sends_todays_frames() -> None:
    sample = [1.5, -2.0, 0.25, 3.0, 4.0, 5.5]
    thesis = core.LinkConfig(slot_ticks=10, n_signals=6, repeats=2, link_id=1)
    ones = core.LinkConfig(slot_ticks=10, n_signals=6, repeats=2, link_id=1, groups=(1,) * 6)
    assert _frames_of_one_cycle(thesis, sample) == _frames_of_one_cycle(ones, sample)
    frames = b"".join(_frames_of_one_cycle(thesis, sample))
    names = [m.get_type() for m in mavlink_dialect.decode(frames)]
    assert names == ["WNC_SLOT"] * 12 + ["WNC_DONE"] * 2


def test_group_frames_of_the_transmitter_parse_with_pymavlink() -> None:
    sample = [_f32(v) for v in (0.1, -0.2, 0.3, 1e-3, 7.0, -8.5)]
    cfg = core.LinkConfig(slot_ticks=10, n_signals=6, repeats=2, link_id=4, groups=(2, 1, 3))
    msgs = mavlink_dialect.decode(b"".join(_frames_of_one_cycle(cfg, sample)))
    assert [m.get_type() for m in msgs] == (
        ["WNC_GROUP"] * 2 + ["WNC_SLOT"] * 2 + ["WNC_GROUP"] * 2 + ["WNC_DONE"] * 2
    )
    first = {0: 0, 1: 2, 2: 3}
    for m in msgs:
        assert m.link_id == 4 and m.n_slots == 3
        if m.get_type() == "WNC_GROUP":
            n = m.n_values
            assert n == cfg.groups[m.slot]
            assert list(m.values[:n]) == sample[first[m.slot] : first[m.slot] + n]
            assert not any(m.values[n:])
        elif m.get_type() == "WNC_SLOT":
            assert m.slot == 1 and m.value == sample[2]


@settings(max_examples=60, deadline=None)
@given(
    cycle=st.integers(0, 2**32 - 1),
    values=st.lists(st.floats(width=32, allow_nan=False), min_size=1, max_size=core.MAX_GROUP),
    ids=st.tuples(*[st.integers(0, 255)] * 7),
)
def test_random_group_frames_pymavlink_and_c_encodings_are_identical(
    cycle: int, values: list[float], ids: tuple[int, ...]
) -> None:
    link_id, slot, repeat, n_slots, seq, sysid, compid = ids
    fields = {"cycle": cycle, "link_id": link_id, "slot": slot, "repeat": repeat}
    fields |= {"n_slots": n_slots, "n_values": len(values)}
    fields["values"] = [*values] + [0.0] * (20 - len(values))
    py = mavlink_dialect.encode("WNC_GROUP", fields, seq, sysid, compid)
    frame = core.Frame.from_fields("WNC_GROUP", fields, seq, sysid, compid)
    assert core.encode_frame(frame) == py
    # The C decoder returns what pymavlink encoded, when the fields are in range.
    got = core.decode_frames(py)
    if 1 <= n_slots <= core.MAX_SIGNALS and slot < n_slots and repeat < 16:
        assert got == [frame]
    else:
        assert got == []


def _group_fields(n_values: int, values: list[float]) -> dict:
    return {"cycle": 9, "link_id": 1, "slot": 0, "repeat": 0, "n_slots": 1,
            "n_values": n_values, "values": values + [0.0] * (20 - len(values))}  # fmt: skip


def test_decoder_rejects_values_past_n_values_and_groups_longer_than_the_build() -> None:
    # A foreign encoder's frame whose payload runs past n_values: rejected as bad length.
    past = mavlink_dialect.encode("WNC_GROUP", _group_fields(1, [1.0, 2.0]), 0, 1, 1)
    dec = core.Decoder()
    assert dec.push(past) == []
    assert dec.counters["bad_length"] == 1 and dec.counters["bad_crc"] == 0
    # n_values 0: out of range.
    zero = mavlink_dialect.encode("WNC_GROUP", _group_fields(0, []), 0, 1, 1)
    dec = core.Decoder()
    assert dec.push(zero) == [] and dec.counters["slot_out_of_range"] == 1
    # A group of 20 (the dialect's largest) is longer than this build's WNC_MAX_GROUP (8).
    if core.MAX_GROUP < MAX_GROUP_SIGNALS:
        big = mavlink_dialect.encode(
            "WNC_GROUP", _group_fields(20, [float(i + 1) for i in range(20)]), 0, 1, 1
        )
        dec = core.Decoder()
        assert dec.push(big) == [] and dec.counters["bad_length"] == 1
        assert len(mavlink_dialect.decode(big)) == 1  # pymavlink takes it


def test_largest_group_fits_one_802154_frame_signed() -> None:
    from emulator.radio.params import load_radio_params

    params = load_radio_params()
    full = mavlink_dialect.encode(
        "WNC_GROUP", _group_fields(MAX_GROUP_SIGNALS, [1.0] * MAX_GROUP_SIGNALS), 0, 1, 1
    )
    assert len(full) == 10 + 9 + 4 * MAX_GROUP_SIGNALS + 2  # header, payload, CRC
    signed = len(full) + 13  # MAVLink 2 signature
    assert params.mac_overhead_bytes == 11 and params.max_psdu_bytes == 127
    assert params.psdu_bytes(signed) == 11 + 114 <= 127
    with pytest.raises(ValueError):
        params.psdu_bytes(signed + 4)  # a 21st value does not fit a signed frame


def test_delay_with_groups_follows_the_formula() -> None:
    for n_s, n_g, ts in [(6, 1, 0.035), (6, 6, 0.01), (6, 3, 0.02), (3, 1, 0.02), (8, 2, 0.005)]:
        r = core.delay(n_s, ts, 2, n_groups=n_g)
        assert r.cycle_s == pytest.approx((n_g + 1) * ts, rel=1e-12)
        assert r.tau_s == pytest.approx(3 * (n_g + 1) * ts, rel=1e-12)
        assert r.tau_ticks == 3 * (n_g + 1) * 2
    assert core.delay(6, 0.01).n_groups == 6
    for bad in (0, 7):
        with pytest.raises(core.WncError):
            core.delay(6, 0.01, 2, n_groups=bad)


def test_cli_protocol_delay_n_groups() -> None:
    runner = CliRunner()
    args = ["protocol", "delay", "--n-signals", "6", "--n-groups", "1", "--ts", "0.035"]
    res = runner.invoke(app, [*args, "--rp", "2", "--json"])
    assert res.exit_code == 0, res.output
    out = loads_strict(res.stdout)
    assert out["cycle_s"] == pytest.approx(0.07, abs=1e-12)
    assert out["tau_s"] == pytest.approx(0.21, abs=1e-12)
    assert out["n_groups"] == 1
    plain = ["protocol", "delay", "--n-signals", "6", "--ts", "0.01"]
    default = loads_strict(runner.invoke(app, [*plain, "--json"]).stdout)
    assert default["n_groups"] == 6 and default["tau_s"] == pytest.approx(0.21, abs=1e-12)
    bad = runner.invoke(app, [*plain, "--n-groups", "7"])
    assert bad.exit_code == 2
    assert "--n-groups" in bad.stderr and "Traceback" not in bad.output
