"""Property-based invariants of the MAC over random small networks (hypothesis)."""

from __future__ import annotations

import itertools
import math

from hypothesis import given, settings
from hypothesis import strategies as st

from emulator.radio import RadioNetwork, load_radio_params
from emulator.radio.trace import ACK_OUTCOMES, MAC_STATUSES, RX_OUTCOMES

P = load_radio_params()

positions = st.lists(
    st.tuples(st.floats(-40, 40), st.floats(-40, 40)), min_size=2, max_size=4, unique=True
)
sends = st.lists(
    st.tuples(
        st.floats(0.0, 0.2),
        st.integers(0, 3),
        st.integers(0, 3),
        st.integers(0, 116),
        st.booleans(),
    ),
    min_size=1,
    max_size=40,
)


@settings(max_examples=40, deadline=None)
@given(
    pos=positions,
    frames=sends,
    seed=st.integers(0, 2**32 - 1),
    min_be=st.integers(0, 3),
    interferer=st.booleans(),
)
def test_every_frame_terminates_consistently(
    pos: list[tuple[float, float]],
    frames: list[tuple[float, int, int, int, bool]],
    seed: int,
    min_be: int,
    interferer: bool,
) -> None:
    net = RadioNetwork(P.replace(mac_min_be=min_be), rng_seed=seed)
    for i, xy in enumerate(pos):
        net.add_node(f"n{i}", xy)
    if interferer:
        net.add_interferer("intf", (0.0, 0.0), duty_cycle=0.3, burst_s=1e-3)
    names = [f"n{i}" for i in range(len(pos))]
    sent = []
    for t, s, d, size, ack in sorted(frames):
        src, dst = names[s % len(names)], names[d % len(names)]
        if src != dst:
            sent.append(net.send(t, src, dst, bytes(size), ack_request=ack))
    out = []
    t = 0.0
    while t < 2.0:  # far beyond the worst case of 40 frames x 4 attempts
        t += 0.01
        out += net.advance(t)
    max_attempts = P.max_frame_retries + 1
    assert sorted(d.frame_id for d in out) == sorted(
        f for f in sent if net.traces[f].delivered
    )  # each delivered frame handed over exactly once
    for fid in sent:
        tr = net.traces[fid]
        assert tr.mac_status in MAC_STATUSES and tr.mac_status != "pending"
        assert set(tr.rx_outcome) <= set(RX_OUTCOMES)
        assert set(tr.ack_outcome) <= set(ACK_OUTCOMES)
        assert len(tr.rx_outcome) == len(tr.ack_outcome) == tr.n_attempts <= max_attempts
        assert tr.t_enqueue_s <= tr.t_mac_start_s <= tr.t_done_s
        assert all(
            0 <= u < 2**be for u, be in zip(tr.backoff_units, tr.backoff_exponents, strict=True)
        )
        assert tr.delivered == ("ok" in tr.rx_outcome)
        if tr.delivered:
            first_ok = tr.rx_outcome.index("ok")
            assert math.isclose(tr.t_delivery_s, tr.t_tx_end_s[first_ok], abs_tol=1e-12)
            assert tr.n_duplicates == tr.rx_outcome.count("ok") - 1
        if tr.mac_status == "acked":
            assert tr.ack_outcome[-1] == "acked" and tr.ack_outcome.count("acked") == 1
        if not tr.ack_request:
            assert tr.n_attempts <= 1 and tr.mac_status in ("sent", "channel_access_failure")
            assert tr.ack_outcome in ([], ["not_requested"])
        if tr.mac_status == "channel_access_failure":
            assert tr.cca_busy[-(P.mac_max_csma_backoffs + 1) :] == [True] * (
                P.mac_max_csma_backoffs + 1
            )
        for start, end in zip(tr.t_tx_start_s, tr.t_tx_end_s, strict=True):
            assert math.isclose(end - start, P.frame_airtime_s(tr.psdu_bytes), abs_tol=1e-12)
    # One frame at a time per receiver: no two frames decoded by the same node overlap in time.
    by_dst: dict[str, list[tuple[float, float]]] = {}
    for fid in sent:
        tr = net.traces[fid]
        for k, outcome in enumerate(tr.rx_outcome):
            if outcome == "ok":
                by_dst.setdefault(tr.dst, []).append((tr.t_tx_start_s[k], tr.t_tx_end_s[k]))
    for spans in by_dst.values():
        spans.sort()
        assert all(a[1] <= b[0] for a, b in itertools.pairwise(spans))
    # Interframe spacing: a node's next CSMA-CA starts no earlier than one IFS after the end of
    # the previous exchange on the air (ACK if acked, else its last frame).
    by_src: dict[str, list[int]] = {}
    for fid in sent:
        by_src.setdefault(net.traces[fid].src, []).append(fid)
    for fids in by_src.values():
        trs = sorted((net.traces[f] for f in fids), key=lambda tr: tr.t_mac_start_s)
        for prev, cur in itertools.pairwise(trs):
            if prev.t_tx_end_s:
                end = prev.t_done_s if prev.mac_status == "acked" else prev.t_tx_end_s[-1]
                assert cur.t_mac_start_s >= end + P.ifs_s(prev.psdu_bytes) - 1e-12
