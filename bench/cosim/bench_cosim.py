"""Benchmark: co-simulation real-time factor with the protocol and the radio in the loop.

For the quadrotor climbing manoeuvre (§5.4) and the crane steps (§3.2.11), nonlinear plant,
emulated firmware (C), two 802.15.4 networks, ground node (C core + controller runtime):

* real-time factor = simulated seconds (after release) / wall seconds of the timeline loop
  (median of ``--repeats`` runs; the 1 s warm-up runs the protocol and radio too and is included
  in the wall time);
* CPU real-time factor = simulated seconds / CPU seconds of the loop's thread
  (``time.thread_time``): what one core delivers when the process has it, much less sensitive to
  the other jobs on a shared machine than the wall figure (cache and frequency effects remain);
* the load average (``os.getloadavg``, 1 min) before and after the repeats;
* profile (cProfile of the timeline loop ``Cosim.run`` only, one extra run): where the time goes,
  split into the C code reached through cffi (functions ``wnc_*`` of the core and the firmware
  app), numpy built-ins and Python; cProfile's own overhead (per Python call) inflates the Python
  share, so the split is indicative.

Run: ``.venv/bin/python bench/cosim/bench_cosim.py [--repeats N] [--json]`` (``make bench-cosim``).
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

DURATIONS_S = {"quadrotor-climb": 7.0, "crane-steps": 5.0}


def _loop(name: str):
    import numpy as np

    from emulator.cosim.loop import run_loop
    from ground.protocol.node_config import load_node_config
    from plants.disturbances import quadrotor_random_air
    from plants.registry import get_plant
    from scenarios.common import half_step_samples
    from scenarios.controllers import crane_loop, quadrotor_loop, scenario_data
    from scenarios.quadrotor import quadrotor_command

    d = scenario_data()
    T = DURATIONS_S[name]
    if name == "quadrotor-climb":
        cfg = load_node_config("quadrotor")
        loop = quadrotor_loop(cfg)
        plant = get_plant("quadrotor")
        dt = float(d["quad_dt"])
        omega = quadrotor_command(np.asarray(d["quad_alpha"], dtype=float), d)
        xi = loop.op.xi + half_step_samples(
            quadrotor_random_air(plant.params, 1, T + dt, dt), T, dt
        )
    else:
        cfg = load_node_config("crane")
        loop = crane_loop(cfg)
        plant = get_plant("crane")
        dt = float(d["crane_dt"])
        step = np.asarray(d["crane_step_fraction"]) * loop.op.y

        def omega(t):
            return step if t >= 0 else np.zeros(3)

        xi = None

    def run():
        return run_loop(
            loop,
            cfg,
            plant,
            loop.op.x,
            omega,
            T,
            dt,
            xi_half_steps=xi,
            seed=1,
            warmup_s=float(d["warmup"]),
            distance_m=float(d["distance"]),
        )

    return run


def _profile_split(run) -> dict:
    from emulator.cosim import engine

    prof = cProfile.Profile()
    loop_run = engine.Cosim.run

    def profiled(self, *args, **kwargs):
        prof.enable()
        try:
            return loop_run(self, *args, **kwargs)
        finally:
            prof.disable()

    engine.Cosim.run = profiled  # only the timeline loop, not the set-up and delay analysis
    try:
        run()
    finally:
        engine.Cosim.run = loop_run
    st = pstats.Stats(prof)
    c_s = numpy_s = py_s = 0.0
    rows = []
    for (file, _line, func), (_cc, _nc, tt, _ct, _callers) in st.stats.items():
        builtin = file == "~"
        if builtin and "wnc" in func:
            c_s += tt
            kind = "C (cffi)"
        elif builtin and (
            "numpy" in func
            or "ndarray" in func
            or ("method '" in func and any(k in func for k in ("dot", "matmul", "copy", "reduce")))
        ):
            numpy_s += tt
            kind = "numpy"
        elif builtin:
            py_s += tt
            kind = "builtin"
        else:
            py_s += tt
            kind = "python"
        rows.append((tt, kind, f"{Path(file).name}:{func}"))
    rows.sort(reverse=True)
    total = c_s + numpy_s + py_s
    return {
        "total_profiled_s": total,
        "c_cffi_s": c_s,
        "numpy_builtins_s": numpy_s,
        "python_and_other_builtins_s": py_s,
        "c_share": c_s / total,
        "top": [{"tottime_s": round(t, 4), "kind": k, "function": f} for t, k, f in rows[:12]],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    out = {}
    for name in DURATIONS_S:
        run = _loop(name)
        run()  # warm-up: imports, first-call caches
        rtfs, cpu_rtfs, parts = [], [], []
        load_before = os.getloadavg()[0]
        for _ in range(args.repeats):
            r = run()
            rtfs.append(r.rtf)
            cpu_rtfs.append(DURATIONS_S[name] / r.result.cpu_s)
            parts.append(r.result.timing_s)
        out[name] = {
            "simulated_s": DURATIONS_S[name],
            "rtf_median": statistics.median(rtfs),
            "rtf_max": max(rtfs),
            "cpu_rtf_median": statistics.median(cpu_rtfs),
            "cpu_rtf_max": max(cpu_rtfs),
            "load_average_1min": [load_before, os.getloadavg()[0]],
            "timing_s_of_last_run": parts[-1],
            "profile": _profile_split(run),
        }
    if args.json:
        print(json.dumps(out, indent=1))
        return
    for name, r in out.items():
        p = r["profile"]
        load = r["load_average_1min"]
        print(
            f"{name}: real-time factor {r['rtf_median']:.1f}x median (best {r['rtf_max']:.1f}x), "
            f"per CPU second of the loop {r['cpu_rtf_median']:.1f}x "
            f"(best {r['cpu_rtf_max']:.1f}x), "
            f"{r['simulated_s']} s simulated, load average {load[0]:.2f} -> {load[1]:.2f}"
        )
        print(
            "  engine phases (last run, s): "
            + ", ".join(f"{k} {v:.3f}" for k, v in r["timing_s_of_last_run"].items())
        )
        print(
            f"  profile of the loop: C via cffi {p['c_cffi_s']:.3f} s "
            f"({100 * p['c_share']:.0f} %), numpy "
            f"{p['numpy_builtins_s']:.3f} s, Python + other built-ins "
            f"{p['python_and_other_builtins_s']:.3f} s"
        )
        for row in p["top"][:8]:
            print(f"    {row['tottime_s']:8.4f} s  {row['kind']:9s} {row['function']}")


if __name__ == "__main__":
    main()
