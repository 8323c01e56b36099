"""Benefit of the ground node's state estimator over many seeds (issue 20, docs/estimation.md).

For the quadrotor climbing manoeuvre of §5.4 (7 s, co-simulated: emulated firmware, two
802.15.4 networks, ground node), per seed and estimator, the rms tracking errors of v_x and v_z
against the noiseless delayed linear reference (``vx_rms_err``, ``vz_rms_err`` of
``wnc sim quadrotor-climb --json``) and the share of incomplete uplink cycles, in two
conditions:

* ``noise``: 1 % sensor noise (σ in percent of each signal's ADC full scale), default radio;
* ``ge``: no sensor noise, Gilbert–Elliott loss on both links, 20 % stationary loss, mean burst
  5 transmissions (``--link ge:0.2:5``): ``none`` holds the last complete vector, the filters
  update with the rows that arrived and predict an empty cycle;
* ``ge_up`` (diagnostic): the same loss on the uplink only (:func:`_uplink_only`).

Per condition and estimator: mean, standard deviation, min and max over the seeds; per seed the
reduction ``1 − err(est)/err(none)``, and how many seeds the estimator beats ``none``.

Run: ``.venv/bin/python bench/estimation/bench_benefit.py [--seeds 20] [--conditions noise,ge]
[--estimators none,kf] [--json OUT]`` (``make bench-estimation``; about 20 s per run on one free
core).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

CONDITIONS = {
    "noise": {"sensor_noise": 1.0},
    "ge": {"link": "ge:0.2:5"},
    "ge_up": {"link": "ge:0.2:5"},
}


def _uplink_only(cond: str) -> None:
    """Condition ``ge_up`` (a diagnostic): the Gilbert–Elliott loss on the uplink only.

    The ground rebuilds the applied inputs from its own commands assuming every command cycle
    arrives; a lost one makes the plant hold, which the ground cannot see. With a lossless
    downlink that assumption holds, so the difference between ``ge`` and ``ge_up`` is what the
    unseen command losses cost the filter.
    """
    import emulator.cosim.loop as loop

    orig = getattr(loop, "_bench_orig_networks", loop.radio_networks)
    loop._bench_orig_networks = orig  # type: ignore[attr-defined]
    if cond != "ge_up":
        loop.radio_networks = orig
        return

    def networks(seed: int, distance_m: float, radio_params: object) -> tuple:
        up, _ = orig(seed, distance_m, radio_params)
        _, down = orig(seed, distance_m, None)
        return up, down

    loop.radio_networks = networks


def _run(seed: int, estimator: str, extra: dict[str, object], duration_s: float) -> dict:
    from scenarios import ScenarioOptions, get_scenario

    opts = ScenarioOptions(seed=seed, duration_s=duration_s, write=False)
    m = get_scenario("quadrotor-climb")("out/bench-estimation", opts, estimator=estimator, **extra)
    m = m.metrics
    return {
        "seed": seed,
        "estimator": estimator,
        "vx_rms_err": m["vx_rms_err"],
        "vz_rms_err": m["vz_rms_err"],
        "incomplete_uplink": m["incomplete_cycle_share"].get("uplink"),
        "incomplete_downlink": m["incomplete_cycle_share"].get("downlink"),
        "estimation": m["estimation"],
    }


def _spread(values: list[float]) -> dict[str, float]:
    return {
        "mean": statistics.fmean(values),
        "std": statistics.stdev(values) if len(values) > 1 else 0.0,
        "min": min(values),
        "max": max(values),
    }


def summarize(runs: list[dict]) -> dict:
    """Per condition and estimator: spread of the errors and the reduction against ``none``."""
    out: dict = {}
    for cond in sorted({r["condition"] for r in runs}):
        rc = [r for r in runs if r["condition"] == cond]
        base = {r["seed"]: r for r in rc if r["estimator"] == "none"}
        out[cond] = {}
        for est in sorted({r["estimator"] for r in rc}):
            re_ = [r for r in rc if r["estimator"] == est]
            s: dict = {"n_seeds": len(re_)}
            for key in ("vx_rms_err", "vz_rms_err", "incomplete_uplink"):
                vals = [r[key] for r in re_ if r[key] is not None]
                if vals:
                    s[key] = _spread(vals)
            if est != "none" and base:
                for key in ("vx_rms_err", "vz_rms_err"):
                    red = [1.0 - r[key] / base[r["seed"]][key] for r in re_ if r["seed"] in base]
                    s[f"{key}_reduction"] = _spread(red)
                    s[f"{key}_seeds_better"] = sum(v > 0 for v in red)
            out[cond][est] = s
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--conditions", default="noise,ge")
    ap.add_argument("--estimators", default="none,kf")
    ap.add_argument("--duration", type=float, default=7.0)
    ap.add_argument("--json", type=Path, default=None, help="write runs and summary here")
    a = ap.parse_args()
    conds = a.conditions.split(",")
    ests = a.estimators.split(",")
    if a.seeds < 1 or any(c not in CONDITIONS for c in conds):
        sys.exit(f"error: --seeds >= 1 and --conditions from {', '.join(CONDITIONS)}")
    runs = []
    t0 = time.perf_counter()
    for cond in conds:
        _uplink_only(cond)
        for seed in range(a.first_seed, a.first_seed + a.seeds):
            for est in ests:
                r = _run(seed, est, CONDITIONS[cond], a.duration)
                r["condition"] = cond
                runs.append(r)
                print(
                    f"{cond} seed {seed} {est}: vx {r['vx_rms_err']:.4g} vz {r['vz_rms_err']:.4g}"
                    f" incomplete {r['incomplete_uplink']} ({time.perf_counter() - t0:.0f} s)",
                    file=sys.stderr,
                    flush=True,
                )
    summary = summarize(runs)
    doc = {"runs": runs, "summary": summary, "duration_s": a.duration}
    if a.json is not None:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps(doc, indent=1) + "\n")
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
