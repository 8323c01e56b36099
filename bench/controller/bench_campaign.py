"""Seeded random campaign of the delay-system analysis against exact answers (issue 14).

The checks of ``tests/controller/test_exact_cases.py::campaign`` (certified spectral abscissa
vs Lambert W; delay margin vs the closed form; 2×2 cases as rotated pairs of scalar systems) on
many more cases than ``make test`` runs. A *silent* wrong answer is one that differs from the
exact value by more than 1e-8 (relative) with no warning and no error; the acceptance of issue
14 is zero of them.

Run: ``OPENBLAS_NUM_THREADS=1 .venv/bin/python bench/controller/bench_campaign.py
[--scalar 1200] [--pair 800] [--degenerate 200] [--seed 2014]``
(``make bench-controller-campaign``).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _campaign_module():  # the test module is not a package: load it by path
    spec = importlib.util.spec_from_file_location(
        "exact_cases", ROOT / "tests" / "controller" / "test_exact_cases.py"
    )
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scalar", type=int, default=1200)
    ap.add_argument("--pair", type=int, default=800)
    ap.add_argument("--degenerate", type=int, default=200, help="near-degenerate long delays")
    ap.add_argument("--seed", type=int, default=2014)
    args = ap.parse_args()
    mod = _campaign_module()
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        out = mod.campaign(args.scalar, args.pair, seed=args.seed, n_degenerate=args.degenerate)
    out["seconds"] = round(time.perf_counter() - t0, 1)
    out["seed"] = args.seed
    print(json.dumps(out))
    if out["wrong_silent"]:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
