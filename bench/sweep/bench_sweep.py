"""Benchmark: wall time of a 64-point quadrotor sweep on a LocalCluster of 1 and of 2 workers.

The sweep is ``wnc sweep quadrotor-climb --grid alpha_1=0.5:2:8 --grid alpha_2=0.5:2:8`` (8 x 8
command amplitudes, thesis duration 7 s, seed 1), run through the command line in a fresh
process per worker count, so that each figure includes the cluster start-up and one loop design
per worker process. Prints the wall time of each, their ratio (acceptance: 2 workers <= 0.6 x
1 worker), the CPU seconds of the whole run (the command, its Dask nanny and worker processes:
``resource.getrusage(RUSAGE_CHILDREN)``, user + system, around it; and its split between the
command itself and its workers, from the command's ``cpu_s``), the 1-min load average before
and after each run (the machine is shared), and checks that both stores hold the same values.
With ``--warmup`` one `wnc sim quadrotor-climb` runs first (unmeasured), so that neither timed
run pays the first reading of the files and libraries from disk.

Run: ``.venv/bin/python bench/sweep/bench_sweep.py [--workers 1,2] [--json]``
(``make bench-sweep``).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

GRID = ["--grid", "alpha_1=0.5:2:8", "--grid", "alpha_2=0.5:2:8"]


def _run(workers: int, out: Path) -> dict[str, float]:
    wnc = Path(sys.executable).with_name("wnc")
    load0 = os.getloadavg()[0]
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    cmd = [str(wnc), "sweep", "quadrotor-climb", *GRID, "--workers", str(workers), "--out"]
    proc = subprocess.run(
        [*cmd, str(out), "--json"], check=True, stdout=subprocess.PIPE, text=True
    )
    wall = time.perf_counter() - t0
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    split = json.loads(proc.stdout)["cpu_s"]
    return {
        "workers": workers,
        "wall_s": wall,
        # every process of the run (the nanny and worker processes are the command's children,
        # waited for before it exits, so their time is in its children's total)
        "cpu_s": (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime),
        # of which the command itself (client, scheduler, store) and its workers
        "client_cpu_s": split["client"],
        "workers_cpu_s": split["workers"],
        "load_before": load0,
        "load_after": os.getloadavg()[0],
    }


def main() -> None:
    """Run the sweep for each worker count and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", default="1,2", help="Comma-separated worker counts.")
    ap.add_argument("--json", action="store_true", help="Print one JSON object.")
    ap.add_argument("--warmup", action="store_true", help="Run `wnc sim` once first (untimed).")
    args = ap.parse_args()
    counts = [int(w) for w in args.workers.split(",")]
    from scenarios.sweep.store import open_dataset

    if args.warmup:
        wnc = Path(sys.executable).with_name("wnc")
        with tempfile.TemporaryDirectory() as tmp:
            subprocess.run(
                [str(wnc), "sim", "quadrotor-climb", "--out", tmp, "--json"],
                check=True,
                stdout=subprocess.DEVNULL,
            )

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in counts:
            rows.append(_run(n, Path(tmp) / f"w{n}"))
        stores = [open_dataset(Path(tmp) / f"w{n}") for n in counts]
        same = all(s.equals(stores[0]) for s in stores[1:])
    result = {
        "points": 64,
        "runs": rows,
        "ratio_last_to_first": rows[-1]["wall_s"] / rows[0]["wall_s"],
        "stores_identical": same,
        "cpus": os.cpu_count(),
    }
    if args.json:
        print(json.dumps(result))
        return
    for r in rows:
        print(
            f"{r['workers']} worker(s): {r['wall_s']:.1f} s wall, {r['cpu_s']:.1f} s CPU "
            f"(client {r['client_cpu_s']:.1f} s, workers {r['workers_cpu_s']:.1f} s; "
            f"load {r['load_before']:.2f} -> {r['load_after']:.2f})"
        )
    print(
        f"ratio {counts[-1]} / {counts[0]} workers: {result['ratio_last_to_first']:.2f}; "
        f"stores identical: {same}"
    )


if __name__ == "__main__":
    main()
