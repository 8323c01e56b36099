"""Open-loop batch-simulation throughput: the delay simulator vs a ``solve_ivp`` loop.

For each plant (by registry name; default the tower crane and the quadrotor, those registered):
trim point from ``plant.trim()`` (packaged defaults), ``dt`` from
:func:`~plants.sim_step.suggest_step` (made to divide the plant's delays if it declares
``delays_s``), seeded random bounded smooth inputs around ``ū`` (a sum of sinusoids per channel,
|u − ū| <= amplitude), the same scenarios for both methods, measured **in the same run**:

* ours: ``simulate`` on the whole batch at once (batch 1 and batch N);
* baseline: ``scipy.integrate.solve_ivp`` (RK45, stated rtol/atol; the same rtol sets the RK4
  accuracy criterion of ``suggest_step``) called once per scenario on
  ``plant.f`` with the same delayed input ``u(t − τ1)``. At batch N only ``--baseline-subset``
  scenarios are integrated and the wall time is extrapolated linearly (a loop is linear in the
  number of scenarios); the output says so.

Throughput = scenario-seconds simulated per wall-second (batch · horizon / wall time). The
accuracy of both against a tight DOP853 reference (rtol 1e-10) is printed too, so that the speed
is not bought with a coarser answer.

Run: ``.venv/bin/python bench/plants/bench_batch.py`` (``make bench-plants``); ``--json`` for one
JSON object on stdout.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from plants.base import OperatingPoint, Plant
from plants.registry import PLANTS, get_plant
from plants.sim_step import suggest_step
from plants.simulator import simulate

Array = NDArray[np.float64]

DEFAULT_PLANTS = ("crane", "quadrotor")
# Tight reference for the accuracy column (DOP853, 8th order).
REF_RTOL, REF_ATOL = 1e-10, 1e-12


@dataclass(frozen=True)
class Row:
    """One line of the results table."""

    plant: str
    batch: int
    horizon_s: float
    dt_s: float
    ours_wall_s: float
    ours_throughput: float
    baseline_scenarios_timed: int
    baseline_wall_s: float
    baseline_extrapolated: bool
    baseline_throughput: float
    speedup: float
    ours_max_err: float
    baseline_max_err: float


class Inputs:
    """Seeded bounded inputs ``u = ū + a ⊙ Σ_j c_j sin(ω_j t + φ_j)`` with ``Σ_j |c_j| = 1``."""

    def __init__(
        self, op: OperatingPoint, batch: int, seed: int, rel_amp: float, abs_amp: float, terms: int
    ) -> None:
        rng = np.random.default_rng(seed)
        n_u = op.u.size
        self.u_bar = op.u
        amp = rel_amp * np.abs(op.u) + abs_amp  # per channel
        c = rng.uniform(-1.0, 1.0, (batch, n_u, terms))
        c /= np.abs(c).sum(axis=2, keepdims=True)
        self.coef = c * amp[None, :, None]
        self.omega = rng.uniform(0.2, 5.0, (batch, n_u, terms))  # rad/s
        self.phase = rng.uniform(0.0, 2.0 * np.pi, (batch, n_u, terms))

    def batch_fn(self, t: float) -> Array:
        """All scenarios at time ``t``: shape (batch, n_u)."""
        return self.u_bar + np.sum(self.coef * np.sin(self.omega * t + self.phase), axis=2)

    def one_fn(self, i: int):
        """Scenario ``i`` only (for the solve_ivp loop): ``t -> (n_u,)``."""
        coef, omega, phase = self.coef[i], self.omega[i], self.phase[i]
        return lambda t: self.u_bar + np.sum(coef * np.sin(omega * t + phase), axis=1)


def _solve_one(
    plant: Plant,
    x0: Array,
    u_one,
    u_hist: Array,
    xi: Array,
    tau1_s: float,
    t_eval: Array,
    method: str,
    rtol: float,
    atol: float,
) -> Array:
    def fun(t: float, x: Array) -> Array:
        u = u_one(t - tau1_s) if t >= tau1_s else u_hist
        return plant.f(x[None, :], u[None, :], xi[None, :])[0]

    sol = solve_ivp(fun, (0.0, t_eval[-1]), x0, method=method, t_eval=t_eval, rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed on {plant.name}: {sol.message}")
    return sol.y.T


def bench_plant(name: str, args: argparse.Namespace) -> list[Row]:
    """Run both methods for batch 1 and the large batch; return the table rows."""
    plant = get_plant(name)
    op = plant.trim()
    tau1_s, tau2_s = getattr(plant, "delays_s", (0.0, 0.0))
    # Same tolerance for both methods: the RK4 accuracy criterion uses the RK45 rtol.
    step = suggest_step(plant, op, rtol=args.rtol, divides_s=(tau1_s, tau2_s, args.horizon_s))
    dt = step.dt_s
    print(f"# {name}: {step.explain()}", file=sys.stderr)
    horizon = args.horizon_s
    record_every = max(1, round(args.record_dt_s / dt))
    rows: list[Row] = []
    for batch in args.batch:
        inputs = Inputs(op, batch, args.seed, args.rel_amp, args.abs_amp, args.terms)
        x0 = np.repeat(op.x[None, :], batch, axis=0)
        wall = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            res = simulate(
                plant,
                x0,
                horizon,
                dt,
                tau1_s=tau1_s,
                tau2_s=tau2_s,
                op=op,
                u_fn=inputs.batch_fn,
                record_every=record_every,
            )
            wall.append(time.perf_counter() - t0)
        ours_wall = min(wall)
        t_eval = res.t  # the baseline reports at the same instants
        n_base = min(batch, args.baseline_subset)
        t0 = time.perf_counter()
        base = [
            _solve_one(
                plant,
                op.x,
                inputs.one_fn(i),
                op.u,
                op.xi,
                tau1_s,
                t_eval,
                "RK45",
                args.rtol,
                args.atol,
            )
            for i in range(n_base)
        ]
        base_wall = (time.perf_counter() - t0) * batch / n_base
        # Accuracy against a tight reference on the first scenarios (not timed).
        n_ref = min(n_base, args.accuracy_scenarios)
        err_ours = err_base = 0.0
        for i in range(n_ref):
            ref = _solve_one(
                plant,
                op.x,
                inputs.one_fn(i),
                op.u,
                op.xi,
                tau1_s,
                t_eval,
                "DOP853",
                REF_RTOL,
                REF_ATOL,
            )
            scale = np.abs(ref).max(axis=0) + 1e-300  # each state's peak magnitude
            err_ours = max(err_ours, float(np.max(np.abs(res.x[i] - ref) / scale)))
            err_base = max(err_base, float(np.max(np.abs(base[i] - ref) / scale)))
        ours_tp = batch * horizon / ours_wall
        base_tp = batch * horizon / base_wall
        rows.append(
            Row(
                plant=name,
                batch=batch,
                horizon_s=horizon,
                dt_s=dt,
                ours_wall_s=ours_wall,
                ours_throughput=ours_tp,
                baseline_scenarios_timed=n_base,
                baseline_wall_s=base_wall,
                baseline_extrapolated=n_base < batch,
                baseline_throughput=base_tp,
                speedup=ours_tp / base_tp,
                ours_max_err=err_ours,
                baseline_max_err=err_base,
            )
        )
        print(f"#   batch {batch}: done", file=sys.stderr)
    return rows


def _table(rows: list[Row], args: argparse.Namespace) -> str:
    lines = [
        "| plant | batch | horizon (s) | dt (s) | ours (scen·s/s) | solve_ivp RK45 (scen·s/s) "
        "| speed-up | max rel. error ours / RK45 |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        ext = (
            f" ({r.baseline_scenarios_timed} timed, extrapolated)"
            if r.baseline_extrapolated
            else ""
        )
        lines.append(
            f"| {r.plant} | {r.batch} | {r.horizon_s:g} | {r.dt_s:.4g} | {r.ours_throughput:.4g} "
            f"| {r.baseline_throughput:.4g}{ext} | {r.speedup:.1f}x "
            f"| {r.ours_max_err:.1e} / {r.baseline_max_err:.1e} |"
        )
    lines.append(
        f"\nRK45 rtol={args.rtol:g}, atol={args.atol:g}; errors vs DOP853 rtol={REF_RTOL:g} on "
        f"{args.accuracy_scenarios} scenario(s), relative to each state's peak |x|; "
        f"ours = best of {args.repeats}; seed {args.seed}."
    )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; returns the exit code."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("plants", nargs="*", help=f"registered plant names (default {DEFAULT_PLANTS})")
    ap.add_argument("--batch", type=int, nargs="+", default=[1, 400])
    ap.add_argument("--horizon-s", type=float, default=10.0)
    ap.add_argument("--record-dt-s", type=float, default=0.1, help="output interval")
    ap.add_argument("--baseline-subset", type=int, default=20, help="solve_ivp runs timed")
    ap.add_argument("--accuracy-scenarios", type=int, default=2)
    ap.add_argument("--rtol", type=float, default=1e-6, help="RK45 relative tolerance")
    ap.add_argument("--atol", type=float, default=1e-9, help="RK45 absolute tolerance")
    ap.add_argument("--rel-amp", type=float, default=0.05, help="input amplitude / |ū|")
    ap.add_argument("--abs-amp", type=float, default=0.01, help="added absolute amplitude")
    ap.add_argument("--terms", type=int, default=3, help="sinusoids per input channel")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true", help="one JSON object on stdout")
    args = ap.parse_args(argv)
    names = args.plants or [p for p in DEFAULT_PLANTS if p in PLANTS]
    missing = [p for p in DEFAULT_PLANTS if p not in PLANTS and not args.plants]
    unknown = [p for p in names if p not in PLANTS]
    if unknown:
        print(f"error: unknown plant(s) {unknown}; known: {sorted(PLANTS)}", file=sys.stderr)
        return 2
    if not names:
        print(f"error: none of {DEFAULT_PLANTS} is registered yet", file=sys.stderr)
        return 2
    rows = [row for name in names for row in bench_plant(name, args)]
    if args.json:
        print(json.dumps({"rows": [asdict(r) for r in rows], "not_registered": missing}))
    else:
        if missing:
            print(f"(not registered yet, skipped: {', '.join(missing)})")
        print(_table(rows, args))
    return 0


if __name__ == "__main__":
    sys.exit(main())
