"""Link supervision (ground/station/supervision.py): lock, loss after N cycles, recovery,
no link at start, rate-limited counter events."""

from __future__ import annotations

from ground.station.supervision import LinkSupervisor, rejected_frames

CYCLE = 0.07


def _kinds(events: list[dict]) -> list[str]:
    return [e["event"] for e in events]


def test_link_up_loss_after_n_cycles_and_recovery() -> None:
    sup = LinkSupervisor(cycle_s=CYCLE, loss_cycles=3, start_grace_s=2.0)
    assert _kinds(sup.on_release(0.3, complete=True)) == ["link_up"]
    assert sup.link.state == "up"
    # exactly N cycles after the last complete one: not yet lost; just after: lost, once
    assert sup.check(0.3 + 3 * CYCLE - 1e-9) == []
    assert _kinds(sup.check(0.3 + 3 * CYCLE + 1e-6)) == ["link_lost"]
    assert sup.check(1.0) == []
    assert sup.link.losses == 1
    # incomplete releases do not recover the link
    assert sup.on_release(1.1, complete=False) == []
    assert sup.link.state == "lost"
    assert _kinds(sup.on_release(1.2, complete=True)) == ["link_recovered"]
    assert (sup.link.complete, sup.link.incomplete) == (2, 1)


def test_no_link_at_start_is_reported_once() -> None:
    sup = LinkSupervisor(cycle_s=CYCLE, loss_cycles=3, start_grace_s=1.0)
    assert sup.check(0.99) == []
    events = sup.check(1.01)
    assert _kinds(events) == ["link_not_up"]
    assert "plant side" in events[0]["message"]
    assert sup.check(5.0) == []
    assert sup.link.state == "waiting"


def test_counter_events_are_rate_limited_and_carry_the_increase() -> None:
    sup = LinkSupervisor(cycle_s=CYCLE, loss_cycles=3, start_grace_s=1.0, event_interval_s=1.0)
    first = sup.on_counters(0.1, {"dec_bad_crc": 4, "dec_bytes_discarded": 100})
    assert sorted(_kinds(first)) == ["discarded_bytes", "rejected_frames"]
    assert any("(+4)" in e["message"] for e in first)
    # within the interval: counted, not raised
    assert sup.on_counters(0.5, {"dec_bad_crc": 9, "dec_bytes_discarded": 100}) == []
    again = sup.on_counters(1.2, {"dec_bad_crc": 9, "dec_bytes_discarded": 100})
    assert _kinds(again) == ["rejected_frames"]
    assert "9 frames rejected" in again[0]["message"] and "(+5)" in again[0]["message"]
    assert sup.link.rejected == 9
    assert _kinds(sup.on_counters(3.0, {"resyncs": 2})) == ["resync"]


def test_rejected_frames_sums_decoder_and_receiver_rejections() -> None:
    counters = {"dec_bad_crc": 1, "dec_bad_length": 2, "bad_slot": 3, "wrong_link": 4}
    assert rejected_frames({**counters, "frames_ok": 100, "duplicates": 50}) == 10
