"""Benchmark: the real-time board bridges against the byte-level board emulator.

No hardware: :class:`hil.pty_board.PtyBoard` runs the firmware app's C code behind a pty (and,
for CAN, its bench link on python-can's ``virtual`` bus), :mod:`hil.run` drives it as
``wnc hil run`` does. Per configuration, ``--repeats`` runs; reported: median and worst.

* link check (serial pty; pty radio + virtual CAN bench), ``--link-s`` each: the bridge's link
  latency as the ideal-loop downlink delay minus 3·C (C the downlink cycle; the network delay of
  the loop is 0), the spread of that delay over the run, the host's longest lateness and how
  many ``advance`` calls returned later than a tick T_s / r_p;
* closed loop (quadrotor-climb, ``--loop-s``), ``wnc hil run`` in a fresh process as a user
  runs it, with :func:`hil.realtime.realtime_section` (collector frozen) and without it: host
  lateness, late advances, advances with the node in its safe state after release.

Run: ``.venv/bin/python bench/hil/bench_bridge.py [--repeats N] [--json]`` (``make bench-hil``).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))


def _link(kind: str, duration_s: float) -> dict[str, Any]:
    from ground.protocol.node_config import load_node_config
    from hil.pty_board import PtyBoard
    from hil.run import link_check

    cfg = load_node_config("quadrotor")
    if kind == "serial":
        from hil.serial_link import SerialBoardNode

        with PtyBoard(cfg) as board, SerialBoardNode(cfg, board.port) as node:
            res = link_check(node, cfg, duration_s)
    else:
        from hil.can_link import CanBoardNode

        with PtyBoard(cfg, can_channel="bench") as board:
            with CanBoardNode(cfg, board.port, "bench", "virtual") as node:
                res = link_check(node, cfg, duration_s)
    st = res["node_stats"]
    return {
        "ok": res["ok"],
        "latency_ms": (res["downlink_delay_s"] - res["downlink_delay_expected_s"]) * 1e3,
        "spread_ms": (res["downlink_delay_spread_s"] or float("nan")) * 1e3,
        "late_max_ms": st["late_max_s"] * 1e3,
        "late_advances": st["late_over_sub"],
    }


#: The CLI in a fresh process, optionally with the collector left alone (the comparison).
_CLI = (
    "import contextlib, sys, hil.run\n"
    "if sys.argv.pop(1) == 'plain':\n"
    "    hil.run.realtime_section = contextlib.nullcontext\n"
    "from ground.cli.main import app\n"
    "app(prog_name='wnc')\n"
)


def _closed(frozen: bool, duration_s: float) -> dict[str, Any]:
    import subprocess

    args = [sys.executable, "-c", _CLI, "frozen" if frozen else "plain", "hil", "run", "--port",
            "emulated", "--scenario", "quadrotor-climb", "--duration", str(duration_s),
            "--json"]  # fmt: skip
    res = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, check=False)
    if res.returncode != 0:
        raise RuntimeError(f"wnc hil run failed: {res.stderr}")
    out = json.loads(res.stdout.strip().splitlines()[-1])
    st = out["node_stats"]
    return {
        "late_max_ms": st["late_max_s"] * 1e3,
        "late_advances": st["late_over_sub"],
        "safe_advances": out["safe_state_advances_after_release"],
        "eps_vz_pct": out["eps2_vz_printed_pct"],
    }


def _summary(runs: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key in runs[0]:
        vals = [r[key] for r in runs]
        if isinstance(vals[0], bool):
            out[key] = f"{sum(vals)}/{len(vals)}"
        else:
            out[key] = {"median": statistics.median(vals), "worst": max(vals)}
    return out


def main() -> None:
    """Run the benchmark and print the table (or one JSON object)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--link-s", type=float, default=3.0)
    ap.add_argument("--loop-s", type=float, default=3.0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    results = {
        "link serial (pty)": _summary([_link("serial", args.link_s) for _ in range(args.repeats)]),
        "link CAN (virtual) + pty radio": _summary(
            [_link("can", args.link_s) for _ in range(args.repeats)]
        ),
        "closed loop, collector frozen": _summary(
            [_closed(True, args.loop_s) for _ in range(args.repeats)]
        ),
        "closed loop, collector not frozen": _summary(
            [_closed(False, args.loop_s) for _ in range(args.repeats)]
        ),
    }
    if args.json:
        sys.stdout.write(json.dumps(results) + "\n")
        return
    for name, summary in results.items():
        cells = []
        for key, v in summary.items():
            if isinstance(v, dict):
                cells.append(f"{key} {v['median']:.3g} (worst {v['worst']:.3g})")
            else:
                cells.append(f"{key} {v}")
        print(f"{name}: " + "; ".join(cells))


if __name__ == "__main__":
    main()
