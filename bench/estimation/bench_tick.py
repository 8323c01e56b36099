"""Benchmark: cost of the state estimator on the ground node's tick path (µs).

One co-simulated quadrotor climb per estimator (``none``, ``kf``, ``ukf``; 1 % sensor noise,
Gilbert–Elliott link ``ge:0.2:5`` so that partial updates and predictions occur), with timers of
the thread's CPU time (``time.thread_time_ns``: on a machine shared with other jobs the wall
clock mostly measures preemption) around

* the ground node's whole tick (``GroundNode._tick``: release, reconstruction, controller,
  transmitter, and the estimator's calls);
* the estimator's per-tick work (``before_release``: the rebuilt command path and the slot peek;
  ``sent``);
* the estimator's per-cycle filter step (``released``: prediction over 14 ticks, update).

Reported: median and 99th percentile of each, and the added cost per measurement cycle
(14 medians of the per-tick work + the median filter step) against the cycle of 70 ms and the
tick of 5 ms.

Run: ``.venv/bin/python bench/estimation/bench_tick.py [--duration 7] [--json]``
(``make bench-estimation-tick``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))


def _timed(cls: type, name: str, sink: list[int]) -> None:
    orig = getattr(cls, name)

    def wrapper(self, *a, **k):  # type: ignore[no-untyped-def]
        t0 = time.thread_time_ns()
        out = orig(self, *a, **k)
        sink.append(time.thread_time_ns() - t0)
        return out

    wrapper.__wrapped__ = orig  # type: ignore[attr-defined]
    setattr(cls, name, wrapper)


def _restore(cls: type, name: str) -> None:
    setattr(cls, name, getattr(cls, name).__wrapped__)


def _stats(ns: list[int]) -> dict[str, float] | None:
    if not ns:
        return None
    s = sorted(ns)
    return {
        "n": len(s),
        "median_us": s[len(s) // 2] / 1e3,
        "p99_us": s[min(len(s) - 1, int(0.99 * len(s)))] / 1e3,
        "mean_us": sum(s) / len(s) / 1e3,
    }


def run(kind: str, duration_s: float) -> dict:
    from ground.node.estimation.stage import EstimatorStage
    from ground.node.ground_node import GroundNode
    from scenarios import ScenarioOptions, get_scenario

    tick: list[int] = []
    before: list[int] = []
    sent: list[int] = []
    step: list[int] = []
    hooks = [
        (GroundNode, "_tick", tick),
        (EstimatorStage, "before_release", before),
        (EstimatorStage, "sent", sent),
        (EstimatorStage, "released", step),
    ]
    for cls, name, sink in hooks:
        _timed(cls, name, sink)
    try:
        opts = ScenarioOptions(seed=1, duration_s=duration_s, write=False)
        get_scenario("quadrotor-climb")(
            "out/bench-estimation-tick", opts, estimator=kind, sensor_noise=1.0, link="ge:0.2:5"
        )
    finally:
        for cls, name, _ in hooks:
            _restore(cls, name)
    out = {
        "ground_tick": _stats(tick),
        "estimator_per_tick": _stats([a + b for a, b in zip(before, sent, strict=False)]),
        "filter_step_per_cycle": _stats(step),
    }
    if before and step:
        per_tick = out["estimator_per_tick"]["median_us"]
        out["added_per_cycle_us"] = 14 * per_tick + out["filter_step_per_cycle"]["median_us"]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=7.0)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    load0 = os.getloadavg()[0]
    res = {k: run(k, a.duration) for k in ("none", "kf", "ukf")}
    res["loadavg_1min"] = [load0, os.getloadavg()[0]]
    if a.json:
        print(json.dumps(res, indent=1))
        return
    for k in ("none", "kf", "ukf"):
        r = res[k]
        gt = r["ground_tick"]
        line = f"{k:5s} ground tick median {gt['median_us']:.0f} us p99 {gt['p99_us']:.0f} us"
        if r["filter_step_per_cycle"]:
            fs, pt = r["filter_step_per_cycle"], r["estimator_per_tick"]
            line += (
                f"; estimator per tick median {pt['median_us']:.0f} us p99 {pt['p99_us']:.0f} us"
                f"; filter step median {fs['median_us']:.0f} us p99 {fs['p99_us']:.0f} us"
                f"; added per 70 ms cycle {r['added_per_cycle_us']:.0f} us"
            )
        print(line)
    print(f"load average (1 min) before/after: {res['loadavg_1min']}")


if __name__ == "__main__":
    main()
