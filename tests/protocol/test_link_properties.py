"""Property tests of the C transmitter/receiver/decoder through the binding (issue 2).

* Loss and delay: for random loss patterns leaving >= 1 copy of every slot and random per-frame
  network delays below the slot length T_s, the released vectors equal the sampled ones and the
  release instants are exactly periodic, at the documented delay (wnc_rx.h):
  sample-to-release = (n_s + 1) T_s + guard + d_floor, with guard = T_s - T_sub (so that any
  jitter below T_s is tolerated) and d_floor the delay floor of the network. The network model
  reaches its floor at least once per cycle (one copy of every completion slot travels at
  d_floor); this is the condition under which the core's min-filter lock is exact.
* Untrusted bytes: random streams and mutated valid frames never crash the decoder, mutated
  frames are never returned and are counted (rejected or discarded), and the decoder resyncs.

Per-frame randomness comes from a numpy generator seeded by hypothesis, so that the example
count stays bounded (a few seconds in total).
"""

from __future__ import annotations

import heapq
import struct

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ground.protocol import core

_SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
# Cycles simulated per example; the first WARMUP releases are excluded from the timing check
# (the receiver's lock is documented exact once it has seen one window of WNC_RX_LOCK_WINDOW
# cycles; with the floor reached in every cycle it is exact earlier, the margin is generous).
N_CYCLES = 14
WARMUP = 2


def _f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


@st.composite
def _links(draw: st.DrawFn) -> dict[str, int]:
    rp = draw(st.integers(2, 4))
    return {
        "n_s": draw(st.integers(1, 6)),
        "rp": rp,
        "sub": draw(st.integers(1, 4)),
        "d_floor": draw(st.integers(0, 7)),
        "offset": draw(st.sampled_from([0, 12_345, 2**31 + 7, 2**32 - 100])),
        "seed": draw(st.integers(0, 2**32 - 1)),
    }


@_SETTINGS
@given(link=_links())
def test_released_vectors_are_the_sampled_ones_at_periodic_instants(link: dict[str, int]) -> None:
    n_s, rp, sub = link["n_s"], link["rp"], link["sub"]
    slot = rp * sub
    cfg = core.LinkConfig(slot_ticks=slot, n_signals=n_s, repeats=rp, link_id=3)
    cycle = (n_s + 1) * slot
    guard = slot - sub
    rng = np.random.default_rng(link["seed"])
    samples = [[_f32(v) for v in rng.normal(size=n_s)] for _ in range(N_CYCLES + 2)]

    # Which copies are delivered: a non-empty random subset of the r_p copies of every slot.
    keep = rng.random((N_CYCLES + 2, n_s + 1, rp)) < rng.uniform(0.2, 1.0)
    keep[np.arange(N_CYCLES + 2)[:, None], np.arange(n_s + 1), rng.integers(0, rp, n_s + 1)] = True
    floor_copy = rng.integers(0, rp, N_CYCLES + 2)  # this completion copy travels at d_floor
    keep[np.arange(N_CYCLES + 2), n_s, floor_copy] = True

    tx = core.Transmitter(cfg, t0=0, first_cycle=0)
    rx = core.Receiver(cfg, guard_ticks=guard)
    in_flight: list[tuple[int, int, bytes]] = []
    released: list[core.Released] = []
    mask = 0xFFFFFFFF
    horizon = (N_CYCLES + 1) * cycle + guard + link["d_floor"] + slot
    for now in range(horizon):
        c, k = divmod(now, cycle)
        frame = tx.tick(now, samples[min(c, N_CYCLES + 1)])
        if frame is not None and c <= N_CYCLES:
            s_idx, rep = divmod((k // sub), rp)
            if keep[c, s_idx, rep]:
                at_floor = s_idx == n_s and rep == floor_copy[c]
                jitter = 0 if at_floor else int(rng.integers(0, slot))
                heapq.heappush(in_flight, (now + link["d_floor"] + jitter, now, frame))
        t_rx = (now + link["offset"]) & mask
        while in_flight and in_flight[0][0] == now:
            _, _, data = heapq.heappop(in_flight)
            rx.push_bytes(t_rx, data)
        out = rx.tick(t_rx)
        if out is not None:
            released.append(out)

    assert len(released) >= N_CYCLES - 1
    cycles = [r.cycle for r in released]
    assert cycles == list(range(cycles[0], cycles[0] + len(cycles)))
    for r in released:
        assert r.complete, r
        assert r.values == tuple(samples[r.cycle]), r
    expected_delay = cycle + guard + link["d_floor"]
    for r in released[WARMUP:]:
        sampled_at = (r.cycle * cycle + link["offset"]) & mask
        assert (r.t_release - sampled_at) & mask == expected_delay, (r, expected_delay)
    counters = rx.counters
    assert counters["incomplete"] == 0
    assert rx.decoder_counters["bad_crc"] == 0


@_SETTINGS
@given(data=st.binary(min_size=0, max_size=600))
def test_random_bytes_never_crash_and_are_counted(data: bytes) -> None:
    dec = core.Decoder()
    frames = dec.push(data)
    c = dec.counters
    assert c["frames_ok"] == len(frames)
    assert c["bytes_discarded"] <= len(data)
    # The decoder's guarantee for what it does return (wnc_codec.h): fields in range.
    for f in frames:
        assert 1 <= f.n_slots <= core.MAX_SIGNALS and f.slot < f.n_slots
    rx = core.Receiver(core.LinkConfig(slot_ticks=4, n_signals=3, repeats=2))
    assert rx.push_bytes(0, data) >= 0
    assert rx.decoder_counters == c  # same decoder code, same bytes, same counts


_PIECES = st.one_of(
    st.binary(min_size=1, max_size=40),
    st.sampled_from([b"\xfd", b"\xfd\x0c", b"\xfd\xff\x00\x00"]),  # bare / partial headers
    st.integers(0, 1).map(lambda i: ("frame", i)),
)


@_SETTINGS
@given(pieces=st.lists(_PIECES, max_size=12))
def test_streams_mixing_garbage_and_frames(pieces: list[bytes | tuple[str, int]]) -> None:
    """Returned frames are exactly intact inserted frames, in order (a frame may be lost when
    garbage before it looks like a header, as with the reference MAVLink parser)."""
    valid = _valid_frames()
    stream, inserted = b"", []
    for piece in pieces:
        if isinstance(piece, tuple):
            stream += valid[piece[1]]
            inserted.append(valid[piece[1]])
        else:
            stream += piece
    dec = core.Decoder()
    got = [core.encode_frame(f) for f in dec.push(stream)]
    it = iter(inserted)
    assert all(any(g == x for x in it) for g in got), "a returned frame was not inserted intact"
    assert dec.counters["frames_ok"] == len(got)


def _valid_frames() -> list[bytes]:
    return [
        core.encode_frame(
            core.Frame(core.FrameKind.SLOT, cycle=9, link_id=1, n_slots=6, slot=2, value=0.75)
        ),
        core.encode_frame(core.Frame(core.FrameKind.DONE, cycle=2**31, link_id=4, n_slots=3)),
    ]


@_SETTINGS
@given(
    which=st.integers(0, 1),
    flips=st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 7)), min_size=1, max_size=2),
    cut=st.one_of(st.none(), st.integers(1, 30)),
)
def test_mutated_frames_are_rejected_and_decoder_resyncs(
    which: int, flips: list[tuple[int, int]], cut: int | None
) -> None:
    good = _valid_frames()[which]
    bad = bytearray(good)
    for pos, bit in flips:
        bad[pos % len(bad)] ^= 1 << bit
    if cut is not None:
        bad = bad[: min(cut, len(bad) - 1)]
    if bytes(bad) == good:
        return
    dec = core.Decoder()
    before = dec.counters
    frames = dec.push(bytes(bad))
    # One or two bit errors (or a truncation) are never accepted: CRC-16 detects them.
    assert frames == []
    # Filler longer than any frame the decoder may still be waiting for (unknown-id skip:
    # declared length <= 255 + CRC + signature), then an intact frame must decode.
    frames = dec.push(bytes(300) + good)
    assert len(frames) == 1 and core.encode_frame(frames[0]) == good
    after = dec.counters
    assert all(after[k] >= before[k] for k in after)
    assert dec.rejected + after["bytes_discarded"] > 0


@_SETTINGS
@given(pieces=st.lists(_PIECES, max_size=12), chunk=st.integers(1, 64), signed=st.booleans())
def test_decoder_push_equals_byte_by_byte(
    pieces: list[bytes | tuple[str, int]], chunk: int, signed: bool
) -> None:
    """``Decoder.push`` (``wnc_dec_push_bytes`` in runs) returns the frames and counts of the
    core's byte-at-a-time ``wnc_dec_push``, whatever the chunking of the stream (and with a
    key, where the unsigned frames are counted as bad signatures)."""
    valid = _valid_frames()
    stream = b"".join(valid[p[1]] if isinstance(p, tuple) else p for p in pieces)
    key = bytes(range(32)) if signed else None
    ref = core.Decoder(key)
    want = []
    for byte in stream:
        if core.lib.wnc_dec_push(ref._d, byte, ref._out) == 1:
            want.append(core.Frame._from_cdata(ref._out))
    dec = core.Decoder(key)
    got = [f for i in range(0, len(stream), chunk) for f in dec.push(stream[i : i + chunk])]
    assert got == want
    assert dec.counters == ref.counters
