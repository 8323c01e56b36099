"""Live station runs with the switching supervisor or a state estimator: station ↔ radio bridge
↔ emulated quadrotor node, three processes over ptys, a zenoh client written here.

Two modes:

* ``--mode switching``: ``wnc station run --bank`` with the plant resting at ``ρ_0 = (−1, −1)``
  and, at ``--request-at`` s, the operator request ``{"trim": [5.2, 4.8]}`` (``ρ_2`` of §6.5.3.2)
  published on ``wnc/<node>/command``; prints the plan, every switch (instant, command cycle,
  whether the instant is a cycle start), each leg's wait, the measured trims and the completion.
* ``--mode climb``: the climb of §5.4 (controller of ``wnc sim quadrotor-climb``) with
  ``--estimator none|kf|ukf``.
* ``--mode ukf-step``: no real time, in this process: the UKF stage's release step with its
  propagation run ahead (``EstimatorStage.idle``) and without, and one unit of that work.

Both print the station's tick lateness and tick-path cost p50/p99/max (its record), late ticks,
link counters and the estimator's counts. Figures go to docs/benchmarks.md by hand.

Usage: ``.venv/bin/python bench/station/bench_station_modes.py --mode switching|climb
[--estimator kf] [--duration S] [--rt-priority 20]`` (``make bench-station-modes``).
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
BANK = ROOT / "scenarios" / "data" / "switching" / "quadrotor_bank.json"
RHO_0, RHO_2 = (-1.0, -1.0), (5.2, 4.8)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _run(args: argparse.Namespace, out: Path) -> dict[str, Any]:
    from scenarios.live_climb import _wait_file, _wait_line, _wait_text, _wnc

    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    rt = ["--rt-priority", str(args.rt_priority)]
    rt_st = ["--rt-priority", str(args.rt_priority + 10 if args.rt_priority else 0)]
    procs: dict[str, subprocess.Popen[Any]] = {}
    files = []
    endpoint = f"tcp/127.0.0.1:{_free_port()}"
    events: list[dict[str, Any]] = []
    tele: list[dict[str, Any]] = []
    try:
        err = (out / "bridge.err").open("w")
        files.append(err)
        bridge = subprocess.Popen(
            _wnc("radio", "bridge", "--make-ptys", "--json", "--seed", "1", *rt),
            stdout=subprocess.PIPE, stderr=err, text=True, env=env,
        )  # fmt: skip
        procs["bridge"] = bridge
        pty_a = _wait_line(bridge, "A ", "the radio bridge")
        pty_b = _wait_line(bridge, "B ", "the radio bridge")
        ready = out / "node.ready"
        trim = ["--trim", f"{RHO_0[0]:g},{RHO_0[1]:g}"] if args.mode == "switching" else []
        n_out, n_err = (out / "node.out").open("w"), (out / "node.err").open("w")
        files += [n_out, n_err]
        procs["node"] = subprocess.Popen(
            _wnc("node", "emulate", "quadrotor", "--radio", f"serial:{pty_b}", *trim,
                 "--ready-file", str(ready), "--json", *rt),
            stdout=n_out, stderr=n_err, env=env,
        )  # fmt: skip
        _wait_file(ready, procs["node"], "the emulated node")
        if args.mode == "switching":
            mode = ["--bank", str(BANK), *trim]
        else:
            mode = ["--controller", str(out / "climb.json"), "--profile", "quadrotor-climb",
                    "--release", "3"]  # fmt: skip
        st_out, st_err = (out / "station.out").open("w"), (out / "station.err").open("w")
        files += [st_out, st_err]
        from ground.station.bus import open_session

        procs["station"] = subprocess.Popen(
            _wnc("station", "run", "--node", "quadrotor", *mode, "--radio", f"serial:{pty_a}",
                 "--duration", f"{args.duration:g}", "--record", str(out / "station"),
                 "--json-lines", "--zenoh-listen", endpoint, "--name", "quad",
                 "--estimator", args.estimator, *rt_st),
            stdout=st_out, stderr=st_err, env=env,
        )  # fmt: skip
        client = open_session([], [endpoint])
        subs = [
            client.declare_subscriber(
                "wnc/quad/events", lambda s: events.append(json.loads(s.payload.to_bytes()))
            ),
            client.declare_subscriber(
                "wnc/quad/telemetry", lambda s: tele.append(json.loads(s.payload.to_bytes()))
            ),
        ]
        if args.mode == "switching":
            # station time from its telemetry: the request once the bus carries it
            deadline = time.monotonic() + args.duration + 90.0
            while time.monotonic() < deadline and procs["station"].poll() is None:
                if tele and tele[-1]["t_s"] >= args.request_at:
                    client.put("wnc/quad/command", json.dumps({"trim": list(RHO_2)}))
                    break
                time.sleep(0.02)
        _wait_text(out / "station.err", "station: loop stopped", procs["station"],
                   args.duration + 90.0)  # fmt: skip
        for s in subs:
            s.undeclare()
        client.close()
        for name in ("node", "bridge"):
            procs[name].terminate()
        codes = {name: p.wait(timeout=120) for name, p in procs.items()}
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
        for f in files:
            f.close()
    metrics = json.loads((out / "station" / "metrics.json").read_text())
    return {
        "events": events,
        "telemetry": tele,
        "metrics": metrics,
        "returncodes": codes,
        "ticks": _release_ticks(out / "station" / "trace.npz"),
    }


def _q_ms(a: Any) -> dict[str, float | None]:
    import numpy as np

    if a.size == 0:
        return {"p50_ms": None, "p99_ms": None, "max_ms": None}
    p50, p99 = np.percentile(a, [50.0, 99.0])
    return {"p50_ms": 1e3 * p50, "p99_ms": 1e3 * p99, "max_ms": 1e3 * float(a.max())}


def _release_ticks(trace: Path) -> dict[str, Any]:
    """Tick cost at the release ticks (the estimator's update) and at the others, the work
    after the frame (UKF propagation) and the lateness of the tick after a release."""
    import numpy as np

    z = np.load(trace)
    t, cost, late, idle = z["t_ground"], z["tick_cost_s"], z["lateness_s"], z["estimator_idle_s"]
    idx = np.searchsorted(t, z["releases"][:, 0] - 1e-9)
    idx = idx[idx < t.size]
    rel = np.zeros(t.size, dtype=bool)
    rel[idx] = True
    return {
        "cost_release_ticks": _q_ms(cost[rel]),
        "cost_other_ticks": _q_ms(cost[~rel]),
        "idle_work": _q_ms(idle[idle > 0.0]),
        "lateness_after_release": _q_ms(late[np.minimum(idx + 1, t.size - 1)]),
    }


def _ukf_step(n_cycles: int) -> dict[str, Any]:
    """In-process (no real time): CPU time of the thread (``time.thread_time_ns``, so that
    preemption by other processes is left out) of the UKF stage's release step with and without
    the propagation run ahead (one unit of :meth:`EstimatorStage.idle` after each tick), and of
    one unit, on a complete-cycle sequence at the quadrotor's trim."""
    import numpy as np

    from ground.node.estimation import estimator_stage
    from ground.protocol.node_config import load_node_config
    from plants.registry import get_plant

    cfg = load_node_config("quadrotor")
    plant = get_plant("quadrotor")
    lm = plant.linearize(plant.trim())
    n_sub, sub_ticks = 14, round(cfg.sub_s * cfg.tick_hz)
    full = (1 << len(cfg.measured)) - 1
    rng = np.random.default_rng(1)

    class Rx:  # the C receiver's slot peek: every slot of the due cycle
        due = False
        z = lm.op.psi

        def slots_due(self, now: int, values: Any) -> int:
            if not self.due:
                return -1
            values[:] = self.z
            return full

    out: dict[str, Any] = {}
    for staged in (False, True):
        stage = estimator_stage("ukf", cfg, lm, xi_bound=[0.1, 0.1], plant=plant)
        assert stage is not None
        rx, step, unit = Rx(), [], []
        for c in range(1, n_cycles + 1):
            for j in range(n_sub):
                now = (c * n_sub + j + 1) * sub_ticks
                rx.due = j == n_sub - 1
                rx.z = lm.op.psi + rng.normal(size=lm.op.psi.size) * 1e-3
                stage.before_release(rx, now)
                if rx.due:
                    t0 = time.thread_time_ns()
                    stage.released(now, c, now - 300, 1)
                    step.append(1e-9 * (time.thread_time_ns() - t0))
                stage.sent(now, None)
                if staged:
                    t0 = time.thread_time_ns()
                    if stage.idle(1):
                        unit.append(1e-9 * (time.thread_time_ns() - t0))
        key = "staged" if staged else "at_release"
        out[key] = {"release_step": _q_ms(np.asarray(step[2:]))}
        if staged:
            out[key]["idle_unit"] = _q_ms(np.asarray(unit))
    return out


def _switching_summary(res: dict[str, Any], cycle_s: float) -> dict[str, Any]:
    evs = res["events"]
    keep = ("plan", "switching_step", "controller_switch", "switch_deferred",
            "switching_settled", "switching_replan", "switching_done", "refused")  # fmt: skip
    out = []
    for e in evs:
        if e["event"] not in keep:
            continue
        row = {k: e[k] for k in ("t_s", "event", "cycle", "controller", "wait_s") if k in e}
        if e["event"] == "plan":
            row["legs"] = [
                (leg["controller"], leg["to"]["vx_m_s"], leg["to"]["vz_m_s"])
                for leg in e["plan"]["legs"]
            ]
        if "rho_star" in e:
            row["rho_star"] = e["rho_star"]
        if e["event"] == "controller_switch":
            row["on_cycle_start"] = abs(e["t_s"] / cycle_s - round(e["t_s"] / cycle_s)) < 1e-6
        out.append(row)
    names = [m["controller"] for m in res["telemetry"]]
    changes = [n for i, n in enumerate(names) if i == 0 or names[i - 1] != n]
    return {"events": out, "telemetry_controllers": changes}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mode", choices=("switching", "climb", "ukf-step"), default="switching")
    ap.add_argument("--estimator", choices=("none", "kf", "ukf"), default="none")
    ap.add_argument("--duration", type=float, default=None, help="station run time, s")
    ap.add_argument(
        "--request-at", type=float, default=8.0, help="switching: station time of the request, s"
    )
    ap.add_argument("--rt-priority", type=int, default=20, help="SCHED_FIFO priority, 0 off")
    ap.add_argument("--out", type=Path, default=None, help="keep the records here")
    args = ap.parse_args()
    if args.duration is None:
        args.duration = 30.0 if args.mode == "switching" else 12.0
    if not 1.0 <= args.duration <= 600.0:
        print("error: --duration must be 1 to 600 s", file=sys.stderr)
        return 2
    from ground.controller.controller_file import save
    from ground.protocol.node_config import load_node_config
    from scenarios.controllers import loop_controller_file, quadrotor_loop

    cfg = load_node_config("quadrotor")
    if args.mode == "ukf-step":
        res = {"load_avg_1min": os.getloadavg()[0], **_ukf_step(200)}
        print(json.dumps(res, indent=1, allow_nan=False))
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out if args.out is not None else Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        if args.mode == "climb":
            save(loop_controller_file(quadrotor_loop(cfg), 1.0 / cfg.sub_s), out / "climb.json")
        res = _run(args, out)
    m = res["metrics"]
    result: dict[str, Any] = {
        "options": vars(args) | {"out": str(args.out) if args.out else None},
        "load_avg_1min": os.getloadavg()[0],
        "returncodes": res["returncodes"],
        "lateness": m["lateness"],
        "tick_cost": m["tick_cost"],
        "late_ticks": m["late_ticks"],
        "ticks": m["ticks"],
        "link": m["link"],
        "estimator": m.get("estimator"),
        "estimator_idle": m.get("estimator_idle"),
        "ticks_by_kind": res["ticks"],
    }
    tele = res["telemetry"]
    if tele:
        ups = [t["delay_up_s"] for t in tele if t.get("delay_up_s") is not None]
        lates = [t["delay_up_late_s"] for t in tele if t.get("delay_up_late_s") is not None]
        result["telemetry"] = {
            "messages": len(tele),
            "estimator": sorted({t["estimator"] for t in tele}),
            "delay_up_s": sorted(set(ups)),
            "delay_up_late_max_s": max(lates) if lates else None,
        }
    if args.mode == "switching":
        result["switching"] = _switching_summary(res, cfg.downlink_cycle_s())
    print(json.dumps(result, indent=1, allow_nan=False))
    return 0 if all(c == 0 for c in res["returncodes"].values()) else 1


if __name__ == "__main__":
    sys.exit(main())
