"""Runtime controller tick: median and p99 in µs for the crane and quadrotor controllers.

Run: ``.venv/bin/python bench/controller/bench_runtime.py [--json]``. Each tick is timed with
``time.perf_counter_ns`` around ``RuntimeController.step`` (random ψ and a step ω).

* crane: ``wnc design crane`` (K of eq. 3.17, G of eq. 3.18; order 26 after cancellation),
  500 Hz, delays 90 and 60 ticks.
* quadrotor: printed ch. 6 gains at trim (1, 0) m/s, G from the delay-rational formula
  (eq. 6.10–6.11; D* is singular, so the structured realization does not apply), realized
  with one companion block per column (``realize_delay_rational``, 18 states), 500 Hz.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

N_TICKS = 20000
WARMUP = 1000


def _time(rc, q: int, p: int) -> dict[str, float]:
    rng = np.random.default_rng(0)
    psis = rng.normal(size=(64, q))
    om = np.ones(p)
    for k in range(WARMUP):
        rc.step(psis[k % 64], om)
    t = np.empty(N_TICKS)
    clock = time.perf_counter_ns
    for k in range(N_TICKS):
        psi = psis[k % 64]
        t0 = clock()
        rc.step(psi, om)
        t[k] = clock() - t0
    us = t / 1e3
    return {
        "median_us": float(np.median(us)),
        "p99_us": float(np.percentile(us, 99)),
        "n_w": rc.n_w,
    }


def main() -> dict[str, dict[str, float]]:
    from ground.controller.decoupling import DelayedPlant, lag_shape, precompensator_delay_rational
    from ground.controller.design.crane import design
    from ground.controller.runtime import RuntimeController, realize_delay_rational
    from plants.registry import get_plant

    cf, _ = design()
    crane = RuntimeController.from_controller_file(cf)
    qp = get_plant("quadrotor")
    lm = qp.linearize(qp.trim(vx_m_s=1.0, vz_m_s=0.0))
    K = np.array(  # §6.3.3 printed gains
        [
            [0.795026, 0.00664283, -0.666126, 0.418422, -1.48802, 1.50202],
            [0.613156, 0.000427085, -0.665786, 0.266778, -1.48116, 1.49513],
        ]
    )
    plant = DelayedPlant(lm.A, lm.B, lm.C, np.eye(6), 0.09, 0.21, Q=lm.Q)  # τ of §6.3.3
    G = precompensator_delay_rational(plant, K, [lag_shape([0.3, 0.4, 0.5, 0.6, 0.7], "6.12")] * 2)
    A_w, B_w, outs = realize_delay_rational(G)
    quad = RuntimeController(K, A_w, B_w, outs, plant.basis_s, 1.0 / cf.rate_hz)
    return {"crane": _time(crane, 5, 3), "quadrotor": _time(quad, 6, 2)}


if __name__ == "__main__":
    res = main()
    if "--json" in sys.argv:
        print(json.dumps(res))
    else:
        for name, r in res.items():
            print(
                f"{name:10s} n_w={r['n_w']:3d}  median {r['median_us']:.2f} µs  "
                f"p99 {r['p99_us']:.2f} µs"
            )
