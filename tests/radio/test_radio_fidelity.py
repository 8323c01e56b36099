"""Issue 21 closed forms: interframe spacing, one frame at a time per receiver, time-based bursts.

Every simulation is seeded (deterministic); statistical bands are z = 4.5 unless stated, as in
``test_radio_stats.py``.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from emulator.radio import RadioNetwork, TimeGilbertElliott, load_radio_params
from emulator.radio.phy import ber_oqpsk, dbm_to_mw, noise_floor_dbm, rx_power_dbm

P = load_radio_params()
Z = 4.5
US = 1e-6
BACKOFF_US = 320.0
# One exchange without backoff: CCA 128 + turnaround 192 + airtime + turnaround 192 + ACK 352 µs.
EXCHANGE_FIXED_US = 128.0 + 192.0 + 192.0 + 352.0


def _airtime_us(psdu_bytes: int) -> float:
    return (6 + psdu_bytes) * 32.0  # 2 symbols of 16 µs per byte


def _pair(params=P, distance_m: float = 10.0, seed: int = 0) -> RadioNetwork:
    net = RadioNetwork(params, rng_seed=seed)
    net.add_node("a", 0.0)
    net.add_node("b", distance_m)
    return net


# ---------------------------------------------------------------- interframe spacing
def test_saturated_service_time_with_lifs() -> None:
    # 24 B payloads (35 B PSDU, airtime 1.312 ms) all queued at t = 0 on a clean link. Each
    # frame leaves the queue one LIFS (640 µs) after the previous ACK's last bit and then takes
    # backoff * 320 µs + 2.176 ms: mean service time 3.5 * 320 + 2176 + 640 µs = 3.936 ms (the
    # model without IFS gave 3.296 ms, i.e. a throughput 19 % too high).
    n = 3000
    net = _pair(seed=21)
    for _ in range(n):
        net.send(0.0, "a", "b", bytes(24))
    net.advance(n * 6e-3)
    trs = net.traces
    assert all(tr.mac_status == "acked" and tr.n_attempts == 1 for tr in trs)
    airtime = _airtime_us(35)
    for prev, cur in itertools.pairwise(trs):
        assert cur.t_mac_start_s == prev.t_done_s + 640 * US  # exactly one LIFS after the ACK
        busy_us = cur.backoff_units[0] * BACKOFF_US + EXCHANGE_FIXED_US + airtime
        assert (cur.t_done_s - cur.t_mac_start_s) == pytest.approx(busy_us * US, abs=1e-12)
    closed_form_s = (3.5 * BACKOFF_US + EXCHANGE_FIXED_US + airtime + 640.0) * US
    assert closed_form_s == pytest.approx(3.936e-3, abs=1e-12)
    service = np.diff([tr.t_done_s for tr in trs])
    sd = BACKOFF_US * US * math.sqrt((64 - 1) / 12 / len(service))  # U{0..7} backoff
    assert abs(service.mean() - closed_form_s) < Z * sd, service.mean()


@pytest.mark.parametrize(
    ("payload", "truetime", "ifs_us"),
    [(7, False, 192.0), (8, False, 640.0), (7, True, 640.0), (116, False, 640.0)],
)
def test_sifs_or_lifs_by_mpdu_size(payload: int, truetime: bool, ifs_us: float) -> None:
    # SIFS after an MPDU of at most aMaxSIFSFrameSize = 18 B (11 B MHR + MFR + 7 B), LIFS
    # above; TrueTime's padding to 30 B makes every frame of its profile a LIFS frame.
    net = _pair(P.truetime_compatible() if truetime else P)
    first = net.send(0.0, "a", "b", bytes(payload))
    second = net.send(0.0, "a", "b", bytes(payload))
    net.advance(0.1)
    a, b = net.traces[first], net.traces[second]
    assert a.mac_status == b.mac_status == "acked"
    assert b.t_mac_start_s - a.t_done_s == pytest.approx(ifs_us * US, abs=1e-12)


def test_ifs_follows_the_frame_without_ack_request() -> None:
    # Without ACK request: one transmission, no ACK on the air, no retry; the IFS (LIFS for a
    # 41 B PSDU) counts from the frame's last bit.
    net = _pair()
    ids = [net.send(0.0, "a", "b", bytes(30), ack_request=False) for _ in range(3)]
    out = net.advance(0.1)
    assert [d.frame_id for d in out] == ids
    trs = [net.traces[i] for i in ids]
    for tr in trs:
        assert tr.mac_status == "sent" and tr.ack_outcome == ["not_requested"]
        assert tr.t_done_s == tr.t_tx_end_s[0] == tr.t_delivery_s
    for prev, cur in itertools.pairwise(trs):
        assert cur.t_mac_start_s == prev.t_tx_end_s[0] + 640 * US
    lost = _pair(distance_m=50.0)  # beyond the range: lost, and not retried
    fid = lost.send(0.0, "a", "b", bytes(30), ack_request=False)
    assert lost.advance(0.1) == []
    tr = lost.traces[fid]
    assert tr.n_attempts == 1 and tr.mac_status == "sent" and not tr.delivered


# ---------------------------------------------------------------- one frame at a time
def _per_ppdu(sinr_bits: list[tuple[float, float]]) -> float:
    """1 - prod (1 - BER(SINR_i))^bits_i: the PER of a PPDU made of chunks (SINR_i, bits_i)."""
    ok = 1.0
    for sinr, bits in sinr_bits:
        ok *= (1.0 - float(ber_oqpsk(sinr, P))) ** bits
    return 1.0 - ok


def _two_senders(
    params, seed: int, x_m: float, n: int, period_s: float
) -> tuple[RadioNetwork, list[tuple[int, int]], float]:
    """Receiver at 0, senders s1 at -x_m and s2 at +x_m (equal power), one 30 B frame each every
    ``period_s`` (s1's queued first); run to the end. Returns the network, the frame-id pairs and
    the S / (N + S) of either sender at the receiver."""
    net = RadioNetwork(params, rng_seed=seed)
    net.add_node("rx", 0.0)
    net.add_node("s1", -x_m)
    net.add_node("s2", x_m)
    pairs = [
        (
            net.send(k * period_s, "s1", "rx", bytes(30)),
            net.send(k * period_s, "s2", "rx", bytes(30)),
        )
        for k in range(n)
    ]
    net.advance(n * period_s + 0.1)
    s_mw = float(dbm_to_mw(rx_power_dbm(x_m, P)))
    n_mw = float(dbm_to_mw(noise_floor_dbm(P)))
    return net, pairs, s_mw / (n_mw + s_mw)


def test_two_simultaneous_senders_at_equal_power_at_most_one_delivered() -> None:
    # Two senders 5 m from the receiver (equal power), macMinBE = 0: both CCAs end at the same
    # instant, both idle, both frames on the air together (10 000 overlaps in the issue: 9 147
    # decoded twice and ACKed twice by the previous model). The receiver locks on one (the one
    # scheduled first, s1), the other is interference: SINR = S / (N + S) over the whole PPDU
    # (376 bits), so s1 is delivered with probability 1 - PER and s2 never; at most one ACK.
    n = 3000
    net, pairs, sinr_overlap = _two_senders(
        P.replace(mac_min_be=0, max_frame_retries=0), 5, 5.0, n, 0.01
    )
    tr = net.traces
    for a, b in pairs:
        assert tr[a].t_tx_start_s == tr[b].t_tx_start_s  # one overlap per pair
        assert tr[b].rx_outcome == ["not_locked"] and not tr[b].delivered
        assert tr[a].rx_outcome[0] in ("ok", "bit_errors")
        assert (tr[a].mac_status == "acked") + (tr[b].mac_status == "acked") <= 1
    per = _per_ppdu([(sinr_overlap, 8 * (6 + 41))])
    delivered = sum(tr[a].delivered for a, _ in pairs)
    assert abs(delivered / n - (1 - per)) < Z * math.sqrt(per * (1 - per) / n), (delivered, per)


def test_hidden_senders_receiver_decodes_only_the_first() -> None:
    # s1 and s2 are 40 m apart (-88.7 dBm, below the -85 dBm CCA threshold: hidden), each 20 m
    # from the receiver (equal power). Queued at the same instant with independent backoffs
    # U{0..7}, their first frames (1.504 ms) overlap iff |B1 - B2| <= 4 (4 x 320 µs < 1.504 ms
    # < 5 x 320 µs): probability 52/64. In an overlap the receiver is locked on the earlier
    # frame (s1 on a tie); the later one is never decoded, and the earlier one sees SINR
    # S / (N + S) during the overlap only: PER over the PPDU chunk by chunk.
    n = 3000
    net, pairs, sinr_overlap = _two_senders(P.replace(max_frame_retries=0), 8, 20.0, n, 0.02)
    tr = net.traces
    sinr_clean = float(dbm_to_mw(rx_power_dbm(20.0, P)) / dbm_to_mw(noise_floor_dbm(P)))
    airtime_s = _airtime_us(41) * US
    n_overlap, expected_ok, var_ok, got_ok = 0, 0.0, 0.0, 0
    for a, b in pairs:
        ta, tb = tr[a], tr[b]
        delta_units = abs(ta.backoff_units[0] - tb.backoff_units[0])
        if delta_units > 4:
            continue
        n_overlap += 1
        assert ta.cca_busy[0] is False and tb.cca_busy[0] is False  # hidden from each other
        first, later = (ta, tb) if ta.t_tx_start_s[0] <= tb.t_tx_start_s[0] else (tb, ta)
        dt = later.t_tx_start_s[0] - first.t_tx_start_s[0]
        assert dt == pytest.approx(delta_units * BACKOFF_US * US, abs=1e-12)
        assert later.rx_outcome[0] in ("not_locked", "half_duplex") and not later.delivered
        assert first.rx_outcome[0] in ("ok", "bit_errors")
        overlap_bits = (airtime_s - dt) * 250e3
        per = _per_ppdu([(sinr_overlap, overlap_bits), (sinr_clean, dt * 250e3)])
        expected_ok += 1 - per
        var_ok += per * (1 - per)
        got_ok += first.rx_outcome[0] == "ok"
    assert abs(n_overlap / n - 52 / 64) < Z * math.sqrt(52 / 64 * 12 / 64 / n)
    assert abs(got_ok - expected_ok) < Z * math.sqrt(var_ok) + 1e-9, (got_ok, expected_ok)


# ---------------------------------------------------------------- time-based burst channel
def test_time_based_channel_sojourns_in_seconds() -> None:
    t_good, t_bad = 0.03, 0.01
    rng = np.random.default_rng(4)
    ch = TimeGilbertElliott(t_good, t_bad, 0.0, 1.0, lambda: float(rng.random()))
    horizon = 2000.0
    ch.overlaps_bad(horizon, horizon)  # draws the whole timeline
    periods = np.array(ch.bad_periods())
    lengths = periods[:, 1] - periods[:, 0]
    assert abs(lengths.mean() - t_bad) < Z * t_bad / math.sqrt(len(lengths))  # exponential sd
    gaps = periods[1:, 0] - periods[:-1, 1]
    assert abs(gaps.mean() - t_good) < Z * t_good / math.sqrt(len(gaps))
    # Random intervals of one frame (1.504 ms), 0.1 s apart on average (>> 1 / (1/T_G + 1/T_B)
    # = 7.5 ms: nearly independent): hit a bad period with pi_B + pi_G (1 - exp(-L / T_G)).
    q = TimeGilbertElliott(t_good, t_bad, 0.0, 1.0, lambda: float(rng.random()))
    starts = np.sort(rng.uniform(0.0, horizon, 20_000))
    hits = np.array([q.overlaps_bad(t, t + 1.504e-3) for t in starts])
    p_hit = q.p_overlaps_bad(1.504e-3)
    assert p_hit == pytest.approx(0.25 + 0.75 * -math.expm1(-1.504e-3 / t_good), rel=1e-12)
    assert abs(hits.mean() - p_hit) < Z * math.sqrt(p_hit * (1 - p_hit) / len(hits))


@pytest.mark.parametrize("period_s", [0.1, 0.01])
def test_time_based_channel_hits_data_and_acks(period_s: float) -> None:
    # Bad periods of 5 ms mean every 20 ms mean, loss 1 in bad and 0 in good. A data frame of
    # 1.504 ms is lost with pi_B + pi_G (1 - exp(-L / T_G)) whatever the traffic rate (the
    # per-transmission chain would make the burst length depend on it). Given the data frame
    # got through, the state was good at its last bit, so its ACK (turnaround 192 µs + 352 µs
    # later) is lost with 1 - exp(-544 µs / T_G): the channel hits ACKs too.
    t_good, t_bad = 0.02, 0.005
    p = P.replace(
        ge_time_mean_good_s=t_good,
        ge_time_mean_bad_s=t_bad,
        ge_time_loss_good=0.0,
        ge_time_loss_bad=1.0,
        max_frame_retries=0,
    )
    net = _pair(p, seed=13)
    n = 4000
    for k in range(n):
        net.send(k * period_s, "a", "b", bytes(30))
    net.advance(n * period_s + 0.1)
    rx = np.array([tr.rx_outcome[0] for tr in net.traces])
    assert set(rx) <= {"ok", "burst_loss"}
    pi_b = t_bad / (t_good + t_bad)
    p_data = pi_b + (1 - pi_b) * -math.expm1(-_airtime_us(41) * US / t_good)
    # Frames 10 ms apart see correlated states: variance inflated by (1 + rho) / (1 - rho),
    # rho = exp(-period (1/T_G + 1/T_B)) bounds the lag-one correlation of the indicator.
    rho = math.exp(-period_s * (1 / t_good + 1 / t_bad))
    inflate = math.sqrt((1 + rho) / (1 - rho))
    lost = float(np.mean(rx == "burst_loss"))
    assert abs(lost - p_data) < Z * inflate * math.sqrt(p_data * (1 - p_data) / n), lost
    acks = [tr.ack_outcome[0] for tr in net.traces if tr.rx_outcome[0] == "ok"]
    p_ack = -math.expm1(-(192 + 352) * US / t_good)
    ack_lost = acks.count("ack_lost") / len(acks)
    assert abs(ack_lost - p_ack) < Z * inflate * math.sqrt(p_ack * (1 - p_ack) / len(acks))
