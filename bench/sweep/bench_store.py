"""Benchmark: the client's CPU for a sweep store of the quadrotor's metric set (no cluster).

Runs one short `quadrotor-climb` point (0.2 s simulated, untimed) for its metric names and values,
then, in this one process, times (``time.process_time``: CPU of this process, user + system)
importing the store's libraries and creating the store at the first point, journaling the 63
other points of an 8 × 8 grid, and two flushes of the zarr group. This is the work the client of
`wnc sweep` does besides waiting for the workers (docs/benchmarks.md, issue 19).

Run: ``.venv/bin/python bench/sweep/bench_store.py [--json]``
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))


def main() -> None:
    """Time the store's phases and print them."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="Print one JSON object.")
    args = ap.parse_args()
    from scenarios.sweep.grid import iter_points, parse_axis
    from scenarios.sweep.store import SweepSpec
    from scenarios.sweep.task import run_point

    metrics = run_point("quadrotor-climb", {"duration_s": 0.2})
    axes = (parse_axis("alpha_1=0.5:2:8"), parse_axis("alpha_2=0.5:2:8"))
    spec = SweepSpec("quadrotor-climb", axes, {})
    points = [index for index, _ in iter_points(axes)]
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.process_time()
        from scenarios.sweep.store import SweepStore

        store = SweepStore(Path(tmp), spec)
        store.write(points[0], metrics, flush=False)  # imports zarr, creates the group
        t1 = time.process_time()
        for index in points[1:]:
            store.write(index, metrics, flush=False)
        t2 = time.process_time()
        store.flush()
        t3 = time.process_time()
        store.write(points[0], metrics, flush=False)  # the next flush has work to do
        store.flush()
        t4 = time.process_time()
    out = {
        "metrics": len(metrics),
        "first_point_cpu_s": t1 - t0,
        "next_63_points_cpu_s": t2 - t1,
        "flush_cpu_s": [t3 - t2, t4 - t3],
    }
    if args.json:
        print(json.dumps(out))
        return
    print(
        f"{out['metrics']} metrics: first point (imports, creation) {t1 - t0:.2f} s CPU, "
        f"63 more {t2 - t1:.2f} s, flushes {t3 - t2:.2f} s and {t4 - t3:.2f} s"
    )


if __name__ == "__main__":
    main()
