"""Figs 5.9–5.12 at real resolution: the big sweep maps checked against the small grids of
``wnc sim quadrotor-contours`` (issue 19: the small grid's values must be points of the big map,
bit for bit).

The maps of docs/reproduction.md are two sweeps of ``quadrotor-climb`` (one over ``beta_1``,
``beta_2`` at the §5.4 amplitudes, one over ``alpha_1``, ``alpha_2`` with ``beta_1 = beta_2 =
0``) whose grids contain the small grids' values as the same floats; each of their points is the
run ``quadrotor-contours`` makes at that point, so ε must agree exactly.

``python -m scenarios.sweep.contours CONTOURS_JSON BETA_DIR ALPHA_DIR`` prints the comparison as
JSON and exits 1 if a value differs or a point is missing.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

__all__ = ["MAP_METRICS", "compare"]

#: ``quadrotor-contours`` map keys and the climb's metric of the same ε.
MAP_METRICS = {"eps1_printed_pct": "eps1_vx_printed_pct", "eps2_printed_pct": "eps2_vz_printed_pct"}


def compare(small: Mapping[str, Any], big: Mapping[str, Any]) -> dict[str, Any]:
    """Compare every value of the small maps with the big maps' value at the same point.

    Parameters
    ----------
    small : mapping
        ``metrics["maps"]`` of ``quadrotor-contours``: ``{"beta" | "alpha": {"grid_m_s": [...],
        "eps1_printed_pct": rows, ...}}``, rows the second coordinate.
    big : mapping
        ``{"beta": Dataset, "alpha": Dataset}``: the sweeps' stores
        (:func:`scenarios.sweep.store.open_dataset`), dims ``<kind>_1``, ``<kind>_2``.

    Returns
    -------
    dict
        ``{"compared": n, "equal": n, "mismatches": [...], "missing": [...]}``; a mismatch
        lists the point, the metric and both values.
    """
    out: dict[str, Any] = {"compared": 0, "equal": 0, "mismatches": [], "missing": []}
    for kind, maps in small.items():
        ds = big[kind]
        grid = [float(v) for v in maps["grid_m_s"]]
        for key, metric in MAP_METRICS.items():
            for i, v2 in enumerate(grid):
                for j, v1 in enumerate(grid):
                    point = {f"{kind}_1": v1, f"{kind}_2": v2}
                    want = maps[key][i][j]
                    out["compared"] += 1
                    try:
                        sel = ds.sel(point)  # exact float match of both coordinates
                    except KeyError:
                        out["missing"].append(point)
                        continue
                    if int(sel["done"]) != 1:
                        out["missing"].append(point)
                        continue
                    got = float(sel[metric])
                    same = got == want or (math.isnan(got) and want is None)
                    if same:
                        out["equal"] += 1
                    else:
                        out["mismatches"].append({**point, "metric": metric, "small": want,
                                                  "big": got})  # fmt: skip
    return out


def main(argv: list[str] | None = None) -> int:
    """Command line: compare, print JSON, exit 1 on any difference."""
    from scenarios.sweep.store import open_dataset

    ap = argparse.ArgumentParser(prog="python -m scenarios.sweep.contours")
    ap.add_argument("contours_json", type=Path, help="wnc sim quadrotor-contours --json output")
    ap.add_argument("beta_dir", type=Path, help="sweep over beta_1, beta_2")
    ap.add_argument("alpha_dir", type=Path, help="sweep over alpha_1, alpha_2 (beta = 0)")
    args = ap.parse_args(argv)
    try:
        small = json.loads(args.contours_json.read_text())["maps"]
        big = {"beta": open_dataset(args.beta_dir), "alpha": open_dataset(args.alpha_dir)}
        res = compare(small, big)
    except (OSError, ValueError, KeyError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(res, allow_nan=False))
    return 0 if res["equal"] == res["compared"] else 1


if __name__ == "__main__":
    sys.exit(main())
