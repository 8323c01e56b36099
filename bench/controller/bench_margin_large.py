"""Large-n delay margin benchmark (issue 14): the frequency-sweeping test at n = 32 and n = 64.

Two systems per size, both stable without delay and with a finite margin:

* ``exact``: ``A0 = Q D0 Qᵀ``, ``A1 = Q D1 Qᵀ`` with diagonal ``D0, D1`` (random scalar pairs
  ``(a_i, b_i)``) and a random orthogonal ``Q`` — dense matrices whose margin is known in closed
  form, ``min_i τ*(a_i, b_i)`` (Walton & Marshall); the relative error is reported against it;
* ``dense``: ``A0 = G0/(2√n) − 0.5 I``, ``A1 = −I + 0.3 G1/√n`` (Gaussian ``G``): no closed
  form; checked by the certified spectral abscissa (independent method) just below and just
  above the margin (stable, then unstable), and with ``--kronecker`` (n = 32 only, ~150 s) by the
  Kronecker method.

Run on one core: ``OPENBLAS_NUM_THREADS=1 .venv/bin/python bench/controller/bench_margin_large.py``
(``make bench-controller-margin``).
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

import numpy as np
import scipy.stats

from ground.controller.delay_margin import (
    crossings_kronecker,
    delay_margin_report,
    spectral_abscissa,
)


def scalar_margin(a: float, b: float) -> float:
    """Closed-form margin of ``x' = a x + b x(t − τ)`` (∞ if ``|b| ≤ −a``)."""
    if abs(b) <= -a:
        return float("inf")
    omega = np.sqrt((b - a) * (b + a))
    return float(np.arctan2(omega, -a * np.sign(b)) / omega)


def exact_system(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Rotated diagonal system and its exact margin."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(-2.0, -0.2, n)
    b = rng.uniform(-3.0, 1.0, n)
    b = np.where(a + b < -0.05, b, -a - 0.5)  # a + b < 0: stable without delay
    Q = scipy.stats.ortho_group.rvs(n, random_state=seed)
    ref = min(scalar_margin(float(x), float(y)) for x, y in zip(a, b, strict=True))
    return Q @ np.diag(a) @ Q.T, Q @ np.diag(b) @ Q.T, ref


def dense_system(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Dense random system with a strong delayed feedback (finite margin)."""
    rng = np.random.default_rng(seed)
    A0 = rng.standard_normal((n, n)) / (2.0 * np.sqrt(n)) - 0.5 * np.eye(n)
    A1 = -np.eye(n) + 0.3 * rng.standard_normal((n, n)) / np.sqrt(n)
    return A0, A1


def timed_margin(A0: np.ndarray, A1: np.ndarray, repeat: int) -> tuple[Any, float]:
    best = np.inf
    m = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        m = delay_margin_report(A0, A1, ("sweep",))
        best = min(best, time.perf_counter() - t0)
    return m, best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="32,64")
    ap.add_argument("--seed", type=int, default=14)
    ap.add_argument("--repeat", type=int, default=3, help="timing: best of this many runs")
    ap.add_argument("--kronecker", action="store_true", help="also the O(n⁶) check (n ≤ 32)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rows = []
    for n in (int(v) for v in args.sizes.split(",")):
        A0, A1, ref = exact_system(n, args.seed + n)
        m, dt = timed_margin(A0, A1, args.repeat)
        rows.append(
            {
                "n": n,
                "system": "exact",
                "margin_s": m.tau_s,
                "reference_s": ref,
                "relative_error": abs(m.tau_s - ref) / ref,
                "seconds": dt,
                "warnings": [w.code for w in m.warnings],
            }
        )
        A0, A1 = dense_system(n, args.seed + n)
        m, dt = timed_margin(A0, A1, args.repeat)
        row: dict[str, Any] = {
            "n": n,
            "system": "dense",
            "margin_s": m.tau_s,
            "seconds": dt,
            "warnings": [w.code for w in m.warnings],
        }
        if np.isfinite(m.tau_s):
            t0 = time.perf_counter()
            row["spectral_abscissa_below"] = spectral_abscissa(A0, A1, m.tau_s * (1 - 1e-6))
            row["spectral_abscissa_above"] = spectral_abscissa(A0, A1, m.tau_s * (1 + 1e-6))
            row["spectral_check_seconds"] = time.perf_counter() - t0
        if args.kronecker and n <= 32:
            t0 = time.perf_counter()
            cr = crossings_kronecker(A0, A1)
            kron = cr[0].tau_s if cr else float("inf")
            row["kronecker_s"] = kron
            row["kronecker_relative_difference"] = abs(kron - m.tau_s) / m.tau_s
            row["kronecker_seconds"] = time.perf_counter() - t0
        rows.append(row)
    if args.json:
        print(json.dumps(rows, indent=1))
        return
    for r in rows:
        extra = ""
        if "relative_error" in r:
            extra = f"  rel. error vs closed form {r['relative_error']:.2e}"
        if "spectral_abscissa_below" in r:
            extra += (
                f"  spectral abscissa at τ*(1∓1e-6): {r['spectral_abscissa_below']:+.3e} / "
                f"{r['spectral_abscissa_above']:+.3e} ({r['spectral_check_seconds']:.1f} s)"
            )
        if "kronecker_s" in r:
            extra += f"  Kronecker rel. diff {r['kronecker_relative_difference']:.2e}"
        print(
            f"n = {r['n']:3d} {r['system']:6s} margin {r['margin_s']:.12g} s in "
            f"{r['seconds']:.2f} s{extra}  warnings {r['warnings']}"
        )


if __name__ == "__main__":
    main()
