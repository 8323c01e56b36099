"""Station ↔ radio bridge ↔ emulated quadrotor node as three processes over ptys, 12 s, the
climb of §5.4 (scenarios/live_climb.py); the 60 s acceptance run is ``make bench-station``.

Checked on the first undisturbed attempt (no incomplete cycle in either direction: a stall of
either end that matters to the loop shows as a slot missed, wnc_rx.h; a late tick alone still
computes with its nominal instant):
exit codes, per-direction delays equal to the formula up to the constant ``guard + d_floor``
below one tick, and the plant trajectory against ``wnc sim quadrotor-climb`` (same seed, no
disturbance) within the derived tolerance ``2 (T_s/r_p) max|ẋ_i|`` (module docstring of
scenarios/live_climb.py). The processes run under SCHED_FIFO when the system allows it
(ground/station/realtime.py), as the benchmark does.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from scenarios.live_climb import analyse, launch, sim_reference

DURATION_S = 12.0
ATTEMPTS = 2
TICK_S = 0.005


def _disturbance(a: dict) -> str | None:
    late = {k: round(a["lateness"][k]["max_s"], 4) for k in ("station", "node")}
    inc = {k: a["delays"][k]["incomplete"] for k in ("uplink", "downlink")}
    if any(inc.values()):
        return f"incomplete cycles {inc} (longest stalls {late} s)"
    return None


@pytest.mark.slow
def test_live_climb_three_processes(
    climb_controller: Path, tmp_path: Path, rt_priority: int
) -> None:
    sim = sim_reference()
    why = []
    for k in range(ATTEMPTS):
        run = launch(tmp_path / f"run{k}", climb_controller, DURATION_S, rt_priority=rt_priority)
        assert run.returncodes == {"station": 0, "node": 0, "bridge": 0}, run.returncodes
        a = analyse(run.out_dir, sim)
        problem = _disturbance(a)
        if problem is None:
            break
        why.append(problem)
    else:
        pytest.fail(f"the host did not keep real time in {ATTEMPTS} runs: {why}")
    assert a["station"]["link"]["state"] == "up"
    for link, key in (("uplink", "uplink_end_to_end_s"), ("downlink", "downlink_end_to_end_s")):
        e2e = a["delays"][link]["end_to_end"]
        assert e2e["n"] > 50, link
        tau = a["formula"][key]
        # the scheme's constant: guard (0) + d_floor, below one tick; spread below one tick
        assert tau <= e2e["min_s"] and e2e["max_s"] < tau + TICK_S, (link, e2e)
        assert e2e["spread_s"] < TICK_S, (link, e2e)
    traj = a["trajectory"]
    assert traj["window_s"][1] >= 6.9
    for name, s in traj["states"].items():
        assert s["max_abs_error"] <= s["tolerance"], (name, s)
