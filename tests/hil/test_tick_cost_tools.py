"""The firmware benchmark tools (hil/tick_cost.py, hil/profile.py) on the real Uno image.

Both run the same benchmark loop (hil/bench_run.py); their figures come from different counts
(pin edges, the harness's sleep counter, the per-address profile) and must agree.
"""

from __future__ import annotations

import pytest

from hil.bench_run import bench_command
from hil.node_config import load_node_config
from hil.profile import measure_profile
from hil.tick_cost import measure


@pytest.fixture(scope="module")
def figures():
    return measure("uno", "bench6x3", seconds=2.0, hil=False), measure_profile(
        "uno", "bench6x3", seconds=2.0, hil=False
    )


def test_cpu_load_agrees_between_sleep_counter_and_profile(figures) -> None:
    cost, prof = figures
    assert cost.ticks == pytest.approx(prof.ticks, abs=1)
    assert cost.cpu_load_pct == pytest.approx(prof.cpu_load_pct, abs=0.01)
    # The main loop's awake pin leaves out the interrupts served while it sleeps.
    assert 0.0 < cost.main_loop_load_pct < cost.cpu_load_pct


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
