"""``make demo``: the quadrotor climbing manoeuvre and the crane steps, end to end.

``python -m scenarios.demo [OUT_DIR]`` runs both scenarios on the embedded default (the
firmware application's C code as the plant-side node, the C protocol core at the ground, the
802.15.4 radio model, the nonlinear plants), prints one table (metric, ours, thesis) and the
folders holding the plots, traces and metrics.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    """Run the demo; return the exit code.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments without the program name (``sys.argv[1:]`` when ``None``); the
        first, if any, is the output folder (default ``out/demo``), one sub-folder per scenario.

    Returns
    -------
    int
        0 (a failing scenario raises).
    """
    from rich.console import Console
    from rich.table import Table

    from scenarios import get_scenario

    args = sys.argv[1:] if argv is None else argv
    root = Path(args[0]) if args else Path("out") / "demo"
    console = Console()
    table = Table(title="WNC demo: closed loops through the C protocol and the radio model")
    for col in ("scenario", "metric", "ours", "thesis"):
        table.add_column(col)
    folders = []
    t0 = time.perf_counter()
    for name in ("quadrotor-climb", "crane-steps"):
        console.print(f"running {name} ...")
        t1 = time.perf_counter()
        result = get_scenario(name)(root / name)
        run = result.metrics["run"]
        for metric, ours, thesis in result.table:
            table.add_row(name, metric, _fmt(ours), _fmt(thesis))
        table.add_row(
            name, "real-time factor (simulated s per wall s)", _fmt(run["real_time_factor"]), "-"
        )
        folders.append((name, result.out_dir, time.perf_counter() - t1))
    console.print(table)
    for name, folder, wall in folders:
        console.print(
            f"{name}: plots (PNG), trace.npz/.csv, metrics.json in {folder}/ ({wall:.1f} s)"
        )
    console.print(f"total {time.perf_counter() - t0:.1f} s")
    return 0


def _fmt(v: object) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return "-" if v is None else str(v)


if __name__ == "__main__":
    raise SystemExit(main())
