"""The firmware benchmark tools (hil/tick_cost.py, hil/profile.py) on the real Uno image.

Both run the same benchmark loop (hil/bench_run.py); their figures come from different counts
(pin edges, the harness's sleep counter, the per-address profile) and must agree.
"""

from __future__ import annotations

import pytest

from ground.protocol.node_config import load_node_config
from hil.bench_run import bench_command
from hil.profile import IRQ_RESPONSE_ROW, measure_profile
from hil.tick_cost import measure


@pytest.fixture(scope="module")
def figures():
    return measure("uno", "bench6x3", seconds=2.0, hil=False), measure_profile(
        "uno", "bench6x3", seconds=2.0, hil=False
    )


def test_cpu_load_and_awake_pin_agree_on_the_interrupt_time(figures) -> None:
    # Two independent counts: the awake pin (main loop, from pin edges) leaves out what runs
    # while the main loop sleeps: the interrupt handlers, their response and the wake-up
    # checks in bsp_idle (pin low). That difference in the CPU load (the harness's sleep
    # count) must be most of the time the profile puts in those places (some handlers run
    # while the main loop is awake): 93 % measured.
    cost, prof = figures
    assert cost.ticks == pytest.approx(prof.ticks, abs=1)
    assert cost.cpu_load_pct == pytest.approx(prof.cpu_load_pct, abs=0.01)  # one definition
    asleep_work = (cost.cpu_load_pct - cost.main_loop_load_pct) / 100 * cost.tick_period_cycles
    places = sum(
        r.per_tick
        for r in prof.rows
        if r.name.startswith("__vector_") or r.name in ("bsp_idle", IRQ_RESPONSE_ROW)
    )
    assert 0.7 * places <= asleep_work <= places, (asleep_work, places)


def test_profile_rows_add_up_and_name_the_uart_handlers(figures) -> None:
    _, prof = figures
    assert sum(r.cycles for r in prof.rows) / prof.ticks == pytest.approx(
        prof.awake_cycles_per_tick, rel=1e-9
    )
    assert sum(r.share_pct for r in prof.rows) == pytest.approx(100.0)
    names = {r.name for r in prof.rows[:10]}
    # One 24-byte frame in and one out per tick: the UART handlers are among the top rows.
    assert {"__vector_18", "__vector_19"} <= names, names


def test_bench_commands_stay_inside_the_ranges_and_curve() -> None:
    cfg = load_node_config("bench6x3")
    cmd = bench_command(cfg)
    samples = [cmd(0.01 * k) for k in range(300)]
    for i, c in enumerate(cfg.commands):
        x = [s[i] for s in samples]
        assert c.min < min(x) and max(x) < c.max
        second = [x[k + 1] - 2 * x[k] + x[k - 1] for k in range(1, len(x) - 1)]
        assert min(abs(d) for d in second[10:50]) > 0.0
