"""Benchmark: cost of the emulated plant-side node per co-simulation step.

One step is what the co-simulation engine asks of the node every 5 ms plant step of the
quadrotor climb: ``sensors_in`` (six values, as bench SENSORS frames into the host board's UART)
and ``advance`` by one T_sub (one tick of the firmware's main loop, ``wnc_main_poll()``: uplink
frame, downlink, bench report, which the node splits into the frame and the actuator values).
Thread CPU time, best of ``--repeats`` runs of ``--steps`` steps (the machine may be shared).

Run: ``.venv/bin/python bench/cosim/bench_node.py`` (``make bench-node``).
"""

from __future__ import annotations

import argparse
import time

from emulator.node.emulated import EmulatedNode
from ground.protocol.node_config import load_node_config


def step_cost_us(plant: str, steps: int, repeats: int) -> float:
    """Best thread-CPU time of one step, in microseconds.

    Parameters
    ----------
    plant : str
        Node description (``firmware/config/<plant>.toml``).
    steps : int
        Steps per run, one node tick each.
    repeats : int
        Runs; the best is returned.

    Returns
    -------
    float
        Microseconds of thread CPU time per step.
    """
    cfg = load_node_config(plant)
    values = [0.1 * i for i in range(len(cfg.measured))]
    best = float("inf")
    for _ in range(repeats):
        node = EmulatedNode(cfg)
        t0 = time.thread_time()
        for j in range(1, steps + 1):
            node.sensors_in(values)
            node.advance(j * cfg.sub_s)
        best = min(best, time.thread_time() - t0)
    return best / steps * 1e6


def main() -> None:
    """Print the cost per step of each node given on the command line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("plants", nargs="*", default=["quadrotor", "crane"])
    parser.add_argument("--steps", type=int, default=4000)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    for plant in args.plants:
        us = step_cost_us(plant, args.steps, args.repeats)
        print(
            f"{plant}: {us:.2f} us per step (sensors_in + one tick), best of {args.repeats} x "
            f"{args.steps} steps, thread CPU time"
        )


if __name__ == "__main__":
    main()
