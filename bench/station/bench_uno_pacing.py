"""The simulated Uno's pacing loop alone on a pty (no radio input): CPU and frame timing.

Runs ``hil.live_uno.SimUnoPlantSide`` with the quadrotor's HIL image for ``--duration`` seconds
at ``--lead-ms`` under ``SCHED_FIFO`` (``--rt-priority``, 0: the normal scheduler) and prints
one JSON object: CPU seconds per second of the process, simavr steps per second, the frames
written late (p50/p99/max, s) and the ticks the board passed behind the clock (p99, max, s).
Figures go to docs/benchmarks.md by hand.

Usage: ``.venv/bin/python bench/station/bench_uno_pacing.py [--lead-ms 1] [--duration 5]
[--rt-priority 20]``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import tty


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lead-ms", type=float, default=1.0, help="lead of the board, ms (> 0)")
    ap.add_argument("--duration", type=float, default=5.0, help="run time, s (> 0)")
    ap.add_argument("--rt-priority", type=int, default=20, help="SCHED_FIFO priority, 0 off")
    args = ap.parse_args()
    if not args.lead_ms > 0 or not args.lead_ms < 1e3:
        print("error: --lead-ms must be > 0 and < 1000", file=sys.stderr)
        return 2
    if not 0 < args.duration <= 3600:
        print("error: --duration must be > 0 and at most 3600 s", file=sys.stderr)
        return 2
    if not 0 <= args.rt_priority <= 99:
        print("error: --rt-priority must be 0 (off) or 1 to 99", file=sys.stderr)
        return 2
    import numpy as np

    from ground.protocol.node_config import load_node_config
    from hil.live_uno import SimUnoPlantSide, sim_uno_record
    from plants.registry import get_plant

    if args.rt_priority:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(args.rt_priority))
        except OSError as exc:
            print(f"error: --rt-priority {args.rt_priority} refused ({exc})", file=sys.stderr)
            return 1
    master, slave = os.openpty()
    tty.setraw(slave)
    os.set_blocking(master, False)
    cfg = load_node_config("quadrotor")
    model = get_plant("quadrotor")
    try:
        side = SimUnoPlantSide(cfg, model, model.trim().x, cfg.sub_s, master,
                               lead_s=args.lead_ms * 1e-3)  # fmt: skip
    except FileNotFoundError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    c0, t0 = time.process_time(), time.monotonic()
    rec = side.run(args.duration)
    c1, t1 = time.process_time(), time.monotonic()
    os.close(master)
    os.close(slave)
    behind = np.asarray(rec.tick_passed_late_s, dtype=float)
    result = {
        "lead_ms": args.lead_ms,
        "duration_s": args.duration,
        "cpu_s_per_s": (c1 - c0) / (t1 - t0),
        "steps_per_s": rec.slices / (t1 - t0),
        "write_late": sim_uno_record(rec)["write_late"],
        "ticks_behind_p99_s": float(np.quantile(behind, 0.99)) if behind.size else None,
        "ticks_behind_max_s": float(behind.max()) if behind.size else None,
        "load_average_1min": os.getloadavg()[0],
    }
    print(json.dumps(result, indent=1, allow_nan=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
