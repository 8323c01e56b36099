"""Lateness of the real-time radio bridge (`wnc radio bridge`), as a separate process.

The bridge runs as its own process with ``--make-ptys``; this script opens both ptys and sends
one frame of ``--payload`` bytes every ``--period`` s in each direction (default 30 B every
5 ms: the quadrotor link's T_s / r_p), draining both sides. The bridge's own counters give the
lateness (last byte handed to the kernel minus the model's delivery instant), p50/p99/max.

Usage: ``.venv/bin/python bench/radio/bench_bridge.py [--duration 20] [--period 0.005]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import serial

ROOT = Path(__file__).resolve().parents[2]


def _writer(port: serial.Serial, payload: bytes, period_s: float, stop: threading.Event) -> None:
    t_next = time.monotonic()
    try:
        while not stop.is_set():
            port.write(payload)
            t_next += period_s
            time.sleep(max(0.0, t_next - time.monotonic()))
    except serial.SerialException:
        pass  # the bridge has finished and closed its side


def _reader(port: serial.Serial, stop: threading.Event, count: list[int]) -> None:
    try:
        while not stop.is_set():
            count[0] += len(port.read(4096))
    except serial.SerialException:
        pass


def _ms(stats: dict[str, float | None]) -> str:
    vals = [stats[k] for k in ("p50_s", "p99_s", "max_s")]
    return " / ".join("-" if v is None else f"{v * 1e3:.3f}" for v in vals) + " ms"


def main() -> None:
    """Run the bridge for ``--duration`` s under two-way periodic traffic; print its figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=20.0, help="bridge run, s")
    ap.add_argument("--period", type=float, default=0.005, help="one frame per direction every s")
    ap.add_argument("--payload", type=int, default=30, help="frame payload, B")
    args = ap.parse_args()
    cmd = [sys.executable, "-m", "ground.cli.main", "radio", "bridge", "--make-ptys"]
    cmd += ["--duration", str(args.duration), "--json"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    names = dict(proc.stdout.readline().split() for _ in range(2))
    stop = threading.Event()
    counts = [[0], [0]]
    with (
        serial.Serial(names["A"], timeout=0.05) as pa,
        serial.Serial(names["B"], timeout=0.05) as pb,
    ):
        threads = [
            threading.Thread(target=_writer, args=(pa, b"a" * args.payload, args.period, stop)),
            threading.Thread(target=_writer, args=(pb, b"b" * args.payload, args.period, stop)),
            threading.Thread(target=_reader, args=(pb, stop, counts[0])),
            threading.Thread(target=_reader, args=(pa, stop, counts[1])),
        ]
        for th in threads:
            th.start()
        out, _ = proc.communicate()
        stop.set()
        for th in threads:
            th.join()
    rep = json.loads(out.strip().splitlines()[-1])
    load = os.getloadavg()[0]
    every = f"{args.payload} B every {args.period * 1e3:g} ms each way"
    print(f"load average {load:.1f}, {rep['elapsed_s']:.1f} s, {every}")
    for key in ("a_to_b", "b_to_a"):
        d = rep[key]
        print(
            f"{key}: offered {d['frames_offered']} delivered {d['frames_delivered']} lost"
            f" {d['frames_lost']}; lateness p50/p99/max {_ms(d['lateness'])};"
            f" delay p50/p99/max {_ms(d['delay'])}"
        )
    print(f"both: lateness p50/p99/max {_ms(rep['lateness'])}")


if __name__ == "__main__":
    main()
