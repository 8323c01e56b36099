"""MAC timing against closed forms: airtime, ACK timing/timeout, backoff bounds, queueing, API."""

from __future__ import annotations

import csv
import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from emulator.radio import RadioNetwork, load_radio_params, trace_to_csv
from emulator.radio.params import RadioParams
from emulator.radio.report import stream_delays

P = load_radio_params()
NEAR_M = 10.0  # well inside the 34.1 m range of the §3.2.11 link budget: PER ~ 1e-30
FAR_M = 50.0  # beyond the range: every frame below the -85 dBm threshold


def _pair(params: RadioParams = P, distance_m: float = NEAR_M, seed: int = 0) -> RadioNetwork:
    net = RadioNetwork(params, rng_seed=seed)
    net.add_node("a", 0.0)
    net.add_node("b", distance_m)
    return net


@pytest.mark.parametrize("truetime", [False, True])
@pytest.mark.parametrize("payload", [1, 19, 30, 116])
def test_delivery_time_is_tx_start_plus_airtime(payload: int, truetime: bool) -> None:
    net = _pair(P.truetime_compatible() if truetime else P)
    fid = net.send(0.0, "a", "b", bytes(range(payload)))
    (d,) = net.advance(0.05)
    tr = net.traces[fid]
    # 11 B MHR + MFR; TrueTime's profile pads the PSDU to 30 B (thesis §3.2.11), the standard not.
    psdu = max(11 + payload, 30) if truetime else 11 + payload
    assert tr.psdu_bytes == psdu
    assert d.payload == bytes(range(payload)) and d.frame_id == fid and d.dst == "b"
    # Closed form: (6 + N) * 8 / 250 kbit/s from the first bit to the last bit.
    assert d.t_s - tr.t_tx_start_s[0] == pytest.approx((6 + psdu) * 8 / 250e3, abs=1e-12)
    # First transmission: backoff * 320 µs + CCA 128 µs + turnaround 192 µs after the enqueue.
    expected_start = tr.backoff_units[0] * 320e-6 + 128e-6 + 192e-6
    assert tr.t_tx_start_s[0] == pytest.approx(expected_start, abs=1e-12)


def test_ack_timing() -> None:
    net = _pair()
    fid = net.send(0.0, "a", "b", b"\x00" * 30)
    net.advance(0.05)
    tr = net.traces[fid]
    assert tr.mac_status == "acked" and tr.ack_outcome == ["acked"]
    # Sender released at turnaround (192 µs) + ACK airtime (11 B = 352 µs) after its last bit,
    # which is inside macAckWaitDuration = 0.864 ms.
    assert tr.t_done_s - tr.t_tx_end_s[0] == pytest.approx(192e-6 + 352e-6, abs=1e-12)
    assert tr.t_done_s - tr.t_tx_end_s[0] < 0.864e-3


def test_ack_timeout_and_retry_limit() -> None:
    net = _pair(distance_m=FAR_M)
    fid = net.send(0.0, "a", "b", b"\x00" * 30)
    assert net.advance(0.2) == []
    tr = net.traces[fid]
    assert not tr.delivered and tr.mac_status == "no_ack"
    assert tr.n_attempts == 1 + 3  # first try + macMaxFrameRetries = 3 (thesis retry limit 3)
    assert tr.rx_outcome == ["below_sensitivity"] * 4
    # Each retry repeats CSMA-CA after the 0.864 ms ACK wait.
    for k in range(1, 4):
        gap = tr.t_tx_start_s[k] - tr.t_tx_end_s[k - 1]
        assert gap == pytest.approx(0.864e-3 + tr.backoff_units[k] * 320e-6 + 320e-6, abs=1e-12)
    assert tr.t_done_s == pytest.approx(tr.t_tx_end_s[-1] + 0.864e-3, abs=1e-12)


def test_backoff_bounds_and_mean() -> None:
    net = _pair(seed=3)
    n = 3000
    for k in range(n):
        net.send(k * 0.01, "a", "b", b"\x00" * 20)
    net.advance(n * 0.01 + 1.0)
    units = np.array([tr.backoff_units[0] for tr in net.traces])
    assert all(tr.backoff_exponents == [3] for tr in net.traces)  # idle channel: one CCA
    assert units.min() == 0 and units.max() == 2**3 - 1  # U{0 .. 2^BE - 1}
    # Mean of U{0..7} is 3.5, sd 2.29: 4.5 sigma band for 3000 draws.
    assert abs(units.mean() - 3.5) < 4.5 * math.sqrt((64 - 1) / 12 / n)
    counts = np.bincount(units, minlength=8)
    assert counts.min() > n / 8 * 0.8  # every value drawn roughly uniformly


def test_busy_channel_backoff_sequence_and_access_failure() -> None:
    # An interferer always on (duty 1) keeps every CCA busy: BE = 3, 4, 5, 5, 5, then failure
    # after macMaxCSMABackoffs + 1 = 5 CCAs (IEEE 802.15.4-2006 Fig. 69).
    net = RadioNetwork(P, rng_seed=5)
    net.add_node("a", 0.0)
    net.add_node("b", NEAR_M)
    net.add_interferer("wifi", 5.0, duty_cycle=1.0, burst_s=1e-3)
    for k in range(200):
        net.send(k * 0.05, "a", "b", b"\x00" * 20)
    net.advance(200 * 0.05)
    for tr in net.traces:
        assert tr.mac_status == "channel_access_failure" and tr.n_attempts == 0
        assert tr.backoff_exponents == [3, 4, 5, 5, 5]
        assert tr.cca_busy == [True] * 5
        assert all(
            0 <= u <= 2**be - 1
            for u, be in zip(tr.backoff_units, tr.backoff_exponents, strict=True)
        )
        # Max total CSMA time: sum (2^BE - 1) * 320 µs + 5 CCAs.
        bound = sum(2**be - 1 for be in tr.backoff_exponents) * 320e-6 + 5 * 128e-6
        assert tr.t_done_s - tr.t_mac_start_s <= bound + 1e-12
        spent = sum(tr.backoff_units) * 320e-6 + 5 * 128e-6
        assert tr.t_done_s - tr.t_mac_start_s == pytest.approx(spent, abs=1e-12)


def test_truetime_compatible_has_no_initial_backoff() -> None:
    net = _pair(P.truetime_compatible())
    for k in range(200):
        net.send(k * 0.01, "a", "b", b"\x00" * 20)
    net.advance(3.0)
    assert all(tr.backoff_units == [0] for tr in net.traces)
    delays = np.array([tr.t_tx_start_s[0] - tr.t_enqueue_s for tr in net.traces])
    assert np.allclose(delays, 128e-6 + 192e-6, rtol=0, atol=1e-12)


def test_queue_is_fifo_and_waits_for_previous_frame() -> None:
    net = _pair(seed=2)
    for k in range(50):
        net.send(k * 1e-3, "a", "b", bytes([k]) * 100)  # 117 B PSDU: 3.9 ms each, queue grows
    out = net.advance(1.0)
    assert [d.frame_id for d in out] == list(range(50))
    assert [d.payload[0] for d in out] == list(range(50))
    trs = net.traces
    for prev, cur in itertools.pairwise(trs):
        # The next CSMA-CA starts one LIFS (640 µs; 117 B > aMaxSIFSFrameSize) after the ACK.
        assert prev.mac_status == "acked"
        assert cur.t_mac_start_s == max(cur.t_enqueue_s, prev.t_done_s + 640e-6)
    assert all(a.t_s <= b.t_s for a, b in itertools.pairwise(out))


def test_simultaneous_senders_receiver_locks_on_one() -> None:
    # macMinBE = 0: two frames queued at the same instant have their CCAs in the same window, see
    # an idle channel and transmit together. The receiver locks on the one scheduled first (near,
    # 2 m); the far one (25 m, 50 dB weaker) is only interference to it, is not ACKed, and is
    # retried, then delivered.
    net = RadioNetwork(P.truetime_compatible(), rng_seed=1)
    net.add_node("rx", 0.0)
    net.add_node("near", 2.0)
    net.add_node("far", 25.0)
    f_near = net.send(0.0, "near", "rx", b"\x01" * 30)
    f_far = net.send(0.0, "far", "rx", b"\x02" * 30)
    net.advance(0.1)
    near, far = net.traces[f_near], net.traces[f_far]
    assert near.t_tx_start_s[0] == far.t_tx_start_s[0]
    assert near.rx_outcome[0] == "ok"
    assert far.rx_outcome[0] == "not_locked" and far.ack_outcome[0] == "no_ack"
    assert far.delivered and far.n_attempts >= 2


@pytest.mark.parametrize(("capture_db", "near_ok"), [(math.inf, False), (10.0, True)])
def test_stronger_late_frame_captures_only_when_enabled(capture_db: float, near_ok: bool) -> None:
    # The far sender (25 m) starts 100 µs before the near one (2 m, 50 dB stronger at rx): its
    # CCA ends before the far frame is on the air. Without capture the receiver stays locked on
    # the far frame, which drowns at SINR -50 dB (PER 1), and the near frame is not received:
    # both lost. With a 10 dB capture threshold the near frame takes the lock over and is
    # received; the far one is then not locked.
    p = P.replace(mac_min_be=0, max_frame_retries=0, capture_threshold_db=capture_db)
    net = RadioNetwork(p, rng_seed=1)
    net.add_node("rx", 0.0)
    net.add_node("near", 2.0)
    net.add_node("far", 25.0)
    f_far = net.send(0.0, "far", "rx", b"\x02" * 30)
    f_near = net.send(100e-6, "near", "rx", b"\x01" * 30)
    net.advance(0.1)
    near, far = net.traces[f_near], net.traces[f_far]
    assert near.t_tx_start_s[0] - far.t_tx_start_s[0] == pytest.approx(100e-6, abs=1e-12)
    if near_ok:
        assert near.rx_outcome == ["ok"] and near.mac_status == "acked"
        assert far.rx_outcome == ["not_locked"]
    else:
        assert near.rx_outcome == ["not_locked"] and far.rx_outcome == ["bit_errors"]
    assert far.mac_status == "no_ack"


def test_first_attempt_collision_probability_is_one_in_2_to_minbe() -> None:
    # Standard MAC, two senders queued at the same instant: backoffs that differ by >= 1 period
    # make the later CCA see the earlier frame (its start is exactly one period after the CCA
    # start), so the first attempts overlap iff both draw the same U{0..7}: probability 1/8.
    net = RadioNetwork(P, rng_seed=11)
    net.add_node("rx", 0.0)
    net.add_node("s1", 5.0)
    net.add_node("s2", (0.0, 5.0))
    n = 2000
    pairs = []
    for k in range(n):
        pairs.append(
            (
                net.send(k * 0.04, "s1", "rx", b"\x00" * 30),
                net.send(k * 0.04, "s2", "rx", b"\x00" * 30),
            )
        )
    net.advance(n * 0.04 + 1)
    tr = net.traces
    same = sum(tr[a].backoff_units[0] == tr[b].backoff_units[0] for a, b in pairs)
    overlap = sum(
        tr[a].cca_busy[0] is False
        and tr[b].cca_busy[0] is False
        and tr[a].t_tx_start_s[0] == tr[b].t_tx_start_s[0]
        for a, b in pairs
    )
    assert overlap == same
    assert abs(same / n - 1 / 8) < 4.5 * math.sqrt(1 / 8 * 7 / 8 / n)


def test_api_errors_and_time_contract() -> None:
    net = _pair()
    net.send(0.0, "a", "b", b"x")
    net.advance(0.01)
    with pytest.raises(ValueError, match="already advanced"):
        net.send(0.005, "a", "b", b"x")
    with pytest.raises(ValueError, match="advance back"):
        net.advance(0.001)
    with pytest.raises(ValueError, match="does not fit"):
        net.send(0.02, "a", "b", b"x" * 117)
    with pytest.raises(ValueError, match="unknown node"):
        net.send(0.02, "a", "zz", b"x")
    with pytest.raises(RuntimeError):
        net.add_node("c", 1.0)
    # Deliveries returned by advance never lie beyond its argument.
    net.send(0.02, "a", "b", b"y")
    t_next = net.next_event_time()
    assert t_next == 0.02
    out = net.advance(0.0215)
    assert all(d.t_s <= 0.0215 for d in out)


def test_trace_export(tmp_path: Path) -> None:
    net = _pair(distance_m=FAR_M)
    net.send(0.0, "a", "b", b"x" * 10)
    net2 = _pair()
    for k in range(5):
        net2.send(k * 0.01, "a", "b", b"x" * 10)
    net.advance(0.1)
    net2.advance(0.1)
    traces = net.traces + net2.traces
    arr = net2.trace_array()
    assert arr.shape == (5,) and arr["delivered"].all()
    assert np.allclose(arr["delay_s"], arr["t_delivery_s"] - arr["t_enqueue_s"])
    path = tmp_path / "trace.csv"
    trace_to_csv(traces, path)
    rows = list(csv.DictReader(path.open()))
    assert len(rows) == 6
    assert rows[0]["mac_status"] == "no_ack" and rows[0]["n_attempts"] == "4"
    assert rows[0]["rx_outcome"] == ";".join(["below_sensitivity"] * 4)
    assert rows[1]["delivered"] == "True"


def test_send_rounding_tolerance_for_fixed_step_engines() -> None:
    net = _pair()
    net.advance(0.1 + 0.2)  # 0.30000000000000004
    fid = net.send(0.3, "a", "b", b"x")  # a few ulps earlier: accepted, enqueued at now_s
    assert net.traces[fid].t_enqueue_s == net.now_s
    with pytest.raises(ValueError):
        net.send(0.3 - 1e-6, "a", "b", b"x")


def test_thesis_packet_stream_outruns_a_standard_mac() -> None:
    # Thesis §3.2.11: 126 B packets every T_s / r_p = 5 ms. Even without any backoff
    # (TrueTime's macMinBE = 0) one frame occupies the MAC for CCA 128 µs + turnaround 192 µs +
    # airtime 4.224 ms + turnaround 192 µs + ACK 352 µs = 5.088 ms, then LIFS 640 µs before the
    # next CSMA-CA: 5.728 ms > 5 ms, so frame k waits k * 728 µs longer than frame 0: the queue
    # grows without bound (closed form, no randomness).
    p = P.truetime_compatible()
    stream = stream_delays(p, payload_bytes=115, duration_s=0.1)
    assert stream["service_min_s"] == pytest.approx(5.088e-3, abs=1e-12)
    assert stream["ifs_s"] == pytest.approx(640e-6, abs=1e-12)
    net = _pair(p)
    n = 200
    for k in range(n):
        net.send(k * 5e-3, "a", "b", bytes(p.packet_bytes - p.mac_overhead_bytes))
    net.advance(n * 5.728e-3 + 0.01)
    delays = net.trace_array()["delay_s"]
    # Delivery = end of the data frame; the ACK exchange (544 µs) and the LIFS follow it.
    expected = 320e-6 + 4.224e-3 + np.arange(n) * 728e-6
    assert np.allclose(delays, expected, rtol=0, atol=1e-9)
    # The product's 30 B payloads (41 B PSDU) with the standard MAC: one attempt takes at most
    # backoff 7 x 320 µs + CCA + turnaround + 1.504 ms airtime = 4.064 ms to its last bit, and
    # occupies the MAC 4.608 ms with the ACK exchange, 5.248 ms with the LIFS: more than 5 ms,
    # so after a frame with the longest backoff the next one can wait (up to 248 µs) and its
    # delay exceed 4.064 ms. The mean occupancy (backoff 3.5 x 320 µs: 4.128 ms < 5 ms) keeps
    # the queue stable: every frame delivered.
    small = stream_delays(P, payload_bytes=30, duration_s=5.0)
    assert small["delivered_by_end_fraction"] == 1.0
    assert small["delay_max_s"] > 7 * 320e-6 + 320e-6 + 1.504e-3
