"""Station ↔ radio bridge ↔ the simulated Uno (``wnc node emulate quadrotor --board uno-sim``)
as three processes over ptys: the link comes up, the delays equal the formula, the records read.

The 60 s run with the trajectory check is ``bench/station/bench_station.py --board uno-sim``.
Bounds (module docstring of scenarios/live_climb.py, hil/live_uno.py): each link's end-to-end
delay to its scheduled release is ``τ + guard + d_floor`` with ``d_floor`` below one tick (the
command link's ``R_c`` from the Uno's shadow receiver, plus the board's fixed radio-input
latency ``lead_s``); the Uno's actual release, the first board tick at or after ``R_c``, is up
to one tick later. Spreads below one tick, as in test_live_climb.py (the issue's 1 ms is checked
by the 60 s benchmark: one host stall of a few hundred microseconds moves a min-filter estimate).

Plus what needs no station: a station that signs its commands is refused in one sentence
(the Uno image has no signing code), and a bad ``--board`` is an input error.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time
import tty
from pathlib import Path

import pytest

from scenarios.live_climb import analyse, launch

DURATION_S = 8.0
RELEASE_S = 2.0
TICK_S = 0.005
ATTEMPTS = 2
_ROOT = Path(__file__).resolve().parents[2]


def _pty() -> tuple[int, str]:
    master, slave = os.openpty()
    tty.setraw(slave)
    path = os.ttyname(slave)
    os.close(slave)
    return master, path


def _node(*args: str, timeout_s: float = 60.0) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", "ground.cli.main", "node", "emulate", "quadrotor", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s, cwd=_ROOT)


@pytest.mark.slow
def test_three_processes_with_the_simulated_uno(
    climb_controller: Path, tmp_path: Path, rt_priority: int
) -> None:
    why = []
    for k in range(ATTEMPTS):
        run = launch(tmp_path / f"run{k}", climb_controller, DURATION_S, RELEASE_S,
                     rt_priority=rt_priority, board="uno-sim")  # fmt: skip
        assert run.returncodes == {"station": 0, "node": 0, "bridge": 0}, run.returncodes
        # the records read: both traces and metrics (analyse loads them), no trajectory here
        a = analyse(run.out_dir, trajectory=False)
        inc = {d: a["delays"][d]["incomplete"] for d in ("uplink", "downlink")}
        if not any(inc.values()):
            break
        why.append(f"incomplete cycles {inc}, node lateness {a['lateness']['node']}")
    else:
        pytest.fail(f"the host did not keep real time in {ATTEMPTS} runs: {why}")
    assert a["station"]["link"]["state"] == "up"
    assert a["node"]["board"] == "uno-sim"
    assert a["node"]["uno_sim"]["first_cycle"] == 0  # the station's first cycle
    from hil.live_uno import LEAD_S  # the board's radio-input latency

    bounds = {"uplink": TICK_S, "downlink": TICK_S + LEAD_S}  # docstring
    for link, key in (("uplink", "uplink_end_to_end_s"), ("downlink", "downlink_end_to_end_s")):
        e2e = a["delays"][link]["end_to_end"]
        assert e2e["n"] > 40, link
        tau = a["formula"][key]
        assert tau <= e2e["min_s"] and e2e["max_s"] < tau + bounds[link], (link, e2e)
        assert e2e["spread_s"] < TICK_S, (link, e2e)
    # the actual release moves by a whole tick when R_c's sub-ms jitter crosses a board tick
    actual = a["delays"]["downlink"]["sample_to_release_actual"]
    assert actual["spread_s"] < 2 * TICK_S, actual


def test_signed_commands_are_refused(tmp_path: Path) -> None:
    """A signed command frame on the radio stops the Uno plant side with one sentence."""
    from ground.node.ground_node import link_configs
    from ground.protocol.core import Transmitter
    from ground.protocol.node_config import load_node_config

    cfg = load_node_config("quadrotor")
    _, down = link_configs(cfg)
    tx = Transmitter(down)
    tx.set_signing(bytes(range(32)), link_id=cfg.downlink_id)
    sub_ticks = down.slot_ticks // down.repeats
    frames = b"".join(tx.tick(k * sub_ticks, [6.0, 6.0]) or b"" for k in range(8))
    assert frames[0] == 0xFD and frames[2] & 0x01, "the transmitter signs"
    master, path = _pty()
    ready = tmp_path / "ready"
    cmd = [sys.executable, "-m", "ground.cli.main", "node", "emulate", "quadrotor",
           "--board", "uno-sim", "--radio", f"serial:{path}", "--duration", "20",
           "--ready-file", str(ready)]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=_ROOT)  # fmt: skip
    try:
        deadline = time.monotonic() + 60.0
        while not ready.exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        os.write(master, frames)  # the port is open: the plant side reads them
        _, stderr = proc.communicate(timeout=60.0)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        os.close(master)
    r = subprocess.CompletedProcess(cmd, proc.returncode, "", stderr)
    assert r.returncode == 1, r.stderr
    err = r.stderr.strip().splitlines()[-1]
    assert err.startswith("error: the station sends signed commands"), err
    assert "Traceback" not in r.stderr


def test_bad_board_is_an_input_error() -> None:
    r = _node("--board", "mega", "--radio", "serial:/dev/null", "--duration", "1")
    assert r.returncode == 2
    assert r.stderr.strip() == "error: --board must be one of host, uno-sim (got 'mega')"


def test_release_cycles_come_from_the_shadow_receiver() -> None:
    """Each board release gets the cycle of the shadow receiver's release at the same tick (a
    resynchronization's jump included); shadow releases the board did not make are skipped; a
    release without a match follows the one before (hil/live_uno.py)."""
    from hil.live_uno import number_releases

    board = [(0.1, 1, math.nan), (0.13, 2, math.nan), (0.25, 3, math.nan), (0.28, 4, math.nan)]
    # the shadow released one more cycle (0.19 s) and re-locked two cycles on at 0.25 s
    shadow = [(0.1, 5, 0.0987), (0.135, 6, 0.1317), (0.19, 7, 0.1887), (0.25, 10, 0.2481)]
    numbered = number_releases(board, shadow, 0.005)
    assert [c for _, c, _ in numbered] == [5, 6, 10, 11]
    assert [t for t, _, _ in numbered] == [0.1, 0.13, 0.25, 0.28]
    # each matched release has the shadow's scheduled instant, the unmatched one none
    assert [r for _, _, r in numbered][:3] == [0.0987, 0.1317, 0.2481]
    assert math.isnan(numbered[3][2])
