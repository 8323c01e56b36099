"""The §5.3.2 design of the climb's feedback run again for another node's delays (issue 16).

The thesis designs ``K`` for its layout's delays (τ1 + τ2 = 0.09 + 0.21 s = 0.30 s): row k1 by
pole placement from ``(k2, ρ, δρ)``, those by the metaheuristic minimising
``J = max ‖(h_Ξ)_{i,j}‖∞`` subject to stability for delays in ``[0, τ_max]``. A node with slot
groups has smaller delays (``quadrotor-grouped.toml``: 0.06 + 0.06 s), so the same procedure may
pick a faster, more attenuating ``K``. How much faster is set by the delay margin: the §5.4 gains
are stable up to ``M`` = 0.353 s, ``M / τ`` = 1.18 times their design delay; the redesign keeps
that ratio, ``τ_max = τ · M / τ_thesis``, so both designs have the same relative robustness to
the delay.

Settings: §6.4.2's box of :class:`~ground.controller.design.quadrotor.SearchSettings`, no early
stop (``e_max = −∞``: the §5.4 run stopped at its first ``J < e_max = 0.2``, which would stop a
search at any gain set no better than the thesis's), seed 1; the search converges (box half-width
below λ) well inside the default time budget. The precompensator's lags ``T_{i,j}`` are kept: the
decoupled command response ``h_i`` does not depend on ``K`` nor on the delays except for the pure
delay τ1, so the redesign changes disturbance attenuation, not the reference model.

``python -m scenarios.quadrotor_redesign NODE`` prints the ``quad_grouped_*`` entries of
``data/scenarios.toml`` (where the result is kept, as the thesis's printed gains are) and the
figures of both designs as JSON on stderr.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

import numpy as np

__all__ = ["redesign"]


def redesign(
    node: str, seed: int = 1, max_time_s: float = 3600.0, tau_max_s: float | None = None
) -> dict[str, Any]:
    """Run the §5.3.2 search for the delays of node description ``node``.

    Parameters
    ----------
    node : str
        Node description (``firmware/config/<node>.toml``); its delays give τ = τ1 + τ2.
    seed : int
        Seed of the metaheuristic.
    max_time_s : float
        Wall-clock cap of the search (its report says whether it converged first).
    tau_max_s : float, optional
        Stability interval ``[0, tau_max_s]`` required of the new design; default
        ``τ · M / τ_thesis`` (the thesis design's relative delay margin).

    Returns
    -------
    dict
        ``tau_s``, ``tau_max_s``, the thesis design's ``margin_s`` and ``J`` at its own delay,
        the search report (``x`` = k21…k26, ρ, δρ; ``stop_reason``) and the new design's
        ``margin_s`` and ``J`` at ``tau_s``.
    """
    from ground.controller.design.quadrotor import QuadrotorDesign, SearchSettings
    from ground.protocol.node_config import load_node_config
    from scenarios.controllers import link_delays_s, scenario_data

    d = scenario_data()
    qd = QuadrotorDesign(float(d["quad_trim_vx"]), 0.0)
    thesis_tau_s = sum(link_delays_s(load_node_config("quadrotor")))
    tau_s = sum(link_delays_s(load_node_config(node)))
    k_thesis = qd.gains([*d["quad_k2"], d["quad_rho"], d["quad_delta_rho"]])[0]
    margin_s = qd.loop.margin(k_thesis).margin_s
    if tau_max_s is None:
        tau_max_s = tau_s * margin_s / thesis_tau_s
    settings = SearchSettings(e_max=-math.inf, tau_s=tau_s, tau_max_s=tau_max_s)
    rep = qd.search(settings, rng=seed, progress=False, max_time_s=max_time_s)
    k_new = qd.gains(rep.x[None])[0]
    return {
        "node": node,
        "tau_s": tau_s,
        "tau_max_s": tau_max_s,
        "thesis": {
            "tau_s": thesis_tau_s,
            "margin_s": margin_s,
            "J": float(qd.loop.disturbance_norm_single(k_thesis, thesis_tau_s)),
        },
        "search": {
            "x": rep.x.tolist(),
            "cost": float(rep.cost),
            "stop_reason": rep.stop_reason,
            "n_accepted": rep.n_accepted,
            "seed": seed,
        },
        "new": {
            "margin_s": qd.loop.margin(k_new).margin_s,
            "J": float(qd.loop.disturbance_norm_single(k_new, tau_s)),
            "K": k_new.tolist(),
        },
    }


def main(argv: list[str] | None = None) -> None:
    """Command line: the search for one node, its data-file entries on stdout."""
    ap = argparse.ArgumentParser(prog="python -m scenarios.quadrotor_redesign")
    ap.add_argument("node", help="node description, e.g. quadrotor-grouped")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--max-time", type=float, default=3600.0, help="search time cap, s")
    ap.add_argument("--tau-max", type=float, default=None, help="stability interval end, s")
    args = ap.parse_args(argv)
    if args.tau_max is not None and not (math.isfinite(args.tau_max) and args.tau_max > 0):
        ap.error("--tau-max must be a finite number > 0 (s)")
    if not (math.isfinite(args.max_time) and args.max_time > 0):
        ap.error("--max-time must be a finite number > 0 (s)")
    out = redesign(args.node, args.seed, args.max_time, args.tau_max)
    print(json.dumps(out, indent=1), file=sys.stderr)
    x = np.asarray(out["search"]["x"])
    # full precision: k1 is placed from these (ill-conditioned, b ~ 280)
    print(f"k2 = {[float(v) for v in x[:6]]}")
    print(f"rho = {float(x[6])!r}, delta_rho = {float(x[7])!r}, tau_s = {out['tau_s']!r}")


if __name__ == "__main__":
    main()
