"""The paced real-time loop (ground/protocol/pacing.py) on a fake clock: no real time passes."""

from __future__ import annotations

import math
import os

import pytest
from hypothesis import given
from hypothesis import strategies as st

from ground.protocol.pacing import Pacer, next_grid_s, wait_readable


class FakeLink:
    """A clock and a port: the wait moves the clock to its timeout, or to the next arrival."""

    def __init__(self, t0: float, arrivals: list[float] | None = None) -> None:
        self.t = t0
        self.arrivals = sorted(arrivals or [])
        self.timeouts: list[float] = []

    def clock(self) -> float:
        return self.t

    def wait(self, fd: int, timeout_s: float) -> bool:
        assert timeout_s >= 0.0
        self.timeouts.append(timeout_s)
        if self.arrivals and self.arrivals[0] <= self.t + timeout_s:
            self.t = max(self.t, self.arrivals.pop(0))
            return True
        self.t += timeout_s
        return False


def test_waits_to_the_instant_in_loop_time() -> None:
    link = FakeLink(1000.0)
    p = Pacer(3, 1.0, link.clock, link.wait)
    assert p.start() == 1000.0
    link.t += 0.0013  # work after the start
    ready, now = p.wait_until(0.005)
    assert not ready
    assert link.timeouts == [pytest.approx(0.0037, abs=1e-12)]
    assert now == pytest.approx(0.005, abs=1e-12)


def test_an_instant_in_the_past_only_looks_at_the_port() -> None:
    link = FakeLink(5.0)
    p = Pacer(3, None, link.clock, link.wait)
    p.start()
    link.t += 0.02
    ready, now = p.wait_until(0.01)
    assert (ready, link.timeouts) == (False, [0.0])
    assert now == pytest.approx(0.02, abs=1e-12)


def test_the_longest_wait_is_capped() -> None:
    link = FakeLink(0.0)
    p = Pacer(3, None, link.clock, link.wait, max_wait_s=0.05)
    p.start()
    assert p.wait_until(10.0) == (False, 0.05)
    assert link.timeouts == [0.05]


def test_bytes_wake_the_wait_and_are_stamped_at_their_arrival() -> None:
    link = FakeLink(200.0, arrivals=[200.0021, 200.0089])
    p = Pacer(3, 0.01, link.clock, link.wait)
    p.start()
    stamps = []
    while not p.expired(p.now_s()):
        ready, now = p.wait_until(next_grid_s(p.now_s(), 0.005))
        if ready:
            stamps.append(now)
    assert stamps == [pytest.approx(0.0021, abs=1e-9), pytest.approx(0.0089, abs=1e-9)]
    # the loop stopped at the duration's grid instant (float rounding of the loop time may
    # leave it a hair short, and one more grid step is waited)
    assert 0.01 - 1e-9 <= p.now_s() <= 0.015 + 1e-9


def test_duration() -> None:
    p = Pacer(3, 2.0, lambda: 0.0)
    assert not p.expired(1.999999)
    assert p.expired(2.0)
    assert not Pacer(3, None, lambda: 0.0).expired(1e9)


@given(
    now=st.floats(min_value=0.0, max_value=1e4, allow_nan=False),
    period=st.sampled_from([1e-3, 2.5e-3, 5e-3, 0.03]),
)
def test_next_grid_point_is_the_first_after_now(now: float, period: float) -> None:
    t = next_grid_s(now, period)
    k = round(t / period)
    assert t == k * period
    # after now, at most one period on, up to the 1e-9-period on-the-grid allowance and the
    # rounding of now / period (a few ulps of now)
    eps = 1e-9 * period + 4 * math.ulp(now) + 4 * math.ulp(t)
    assert t > now - eps
    assert t - now <= period + eps


def test_wait_readable_on_a_pipe() -> None:
    r, w = os.pipe()
    try:
        assert not wait_readable(r, 0.0)
        os.write(w, b"x")
        assert wait_readable(r, 0.0)
    finally:
        os.close(r)
        os.close(w)


def test_next_grid_point_on_the_grid_moves_on() -> None:
    assert next_grid_s(0.0, 0.005) == 0.005
    assert next_grid_s(3 * 0.001, 0.001) == pytest.approx(0.004, abs=0)
    assert math.isclose(next_grid_s(0.0049999999999, 0.005), 0.01)
