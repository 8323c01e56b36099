"""The 60 s live acceptance run: station ↔ radio bridge ↔ emulated quadrotor node, three
processes over ptys, the climb of §5.4 (scenarios/live_climb.py).

Prints one JSON object: per-direction delays against the formula (end-to-end, spread),
incomplete cycles, tick lateness p50/p99/max of the station and of the node, the station's
tick-path cost p50/p99/max, and the trajectory against ``wnc sim quadrotor-climb`` (same seed,
no disturbance) with the derived tolerance. Figures go to docs/benchmarks.md by hand.

``--board uno-sim`` puts the Uno's HIL image on simavr, paced to real time, on the plant side
instead of the host build of the board main loop (hil/live_uno.py).

Usage: ``.venv/bin/python bench/station/bench_station.py [--duration 60] [--rt-priority 20]
[--board host|uno-sim] [--unsigned] [--out DIR]`` (``make bench-station``). The commands are
signed with the link key unless ``--unsigned`` (always unsigned with ``uno-sim``).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=60.0, help="station run time, s")
    ap.add_argument("--release", type=float, default=3.0, help="start of the climb, s")
    ap.add_argument("--rt-priority", type=int, default=20, help="SCHED_FIFO priority, 0 off")
    ap.add_argument("--out", type=Path, default=None, help="keep the records here")
    ap.add_argument(
        "--board",
        choices=("host", "uno-sim"),
        default="host",
        help="plant-side firmware: host build or the Uno's image on simavr",
    )
    ap.add_argument(
        "--unsigned", action="store_true", help="unsigned commands (default: signed, host board)"
    )
    args = ap.parse_args()
    if not args.duration > args.release + 7.5:
        print("error: --duration must exceed --release + 7.5 s (the climb)", file=sys.stderr)
        return 2
    from ground.controller.controller_file import save
    from ground.protocol.node_config import load_node_config
    from scenarios.controllers import loop_controller_file, quadrotor_loop
    from scenarios.live_climb import analyse, launch

    with tempfile.TemporaryDirectory() as tmp:
        out = args.out if args.out is not None else Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        cfg = load_node_config("quadrotor")
        controller = save(loop_controller_file(quadrotor_loop(cfg), 1.0 / cfg.sub_s),
                          out / "climb.json")  # fmt: skip
        run = launch(out / "run", controller, args.duration, args.release,
                     rt_priority=args.rt_priority, board=args.board,
                     signed=False if args.unsigned else None)  # fmt: skip
        result = analyse(run.out_dir)
    bridge = run.bridge or {}
    result["returncodes"] = run.returncodes
    result["bridge_lateness"] = {d: bridge.get(d, {}).get("lateness") for d in ("a_to_b", "b_to_a")}
    result["options"] = vars(args) | {"out": str(args.out) if args.out else None}
    print(json.dumps(result, indent=1, allow_nan=False))
    return 0 if all(c == 0 for c in run.returncodes.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
