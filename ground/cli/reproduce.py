"""`wnc reproduce`: Reproduce the thesis's figures and tables."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ground.cli import validate
from ground.cli.errors import fail
from ground.cli.output import echo_json

app = typer.Typer(
    help="Reproduce the thesis's figures and tables.",
    no_args_is_help=True,
)

_DEFAULT_OUT = Path("out/fig3.3")


@app.command("fig3.3")
def fig3_3(
    json_out: Annotated[
        bool, typer.Option("--json", help="Print one JSON object instead of a table.")
    ] = False,
    out: Annotated[
        Path, typer.Option("--out", help="Directory for fig3_3.csv and fig3_3.png.")
    ] = _DEFAULT_OUT,
) -> None:
    """Thesis Fig. 3.3: reconstruction error p [%] of ZOH, FOH and delayed interpolation vs T.

    The reconstruction runs in the C core (firmware/core, through the cffi binding); the numpy
    reference of ground.protocol.reference is run alongside and their largest difference printed.
    """
    out = validate.output_dir("--out", out, "fig3.3")
    import numpy as np

    from ground.protocol import fig33
    from ground.protocol.reference import reconstruct

    try:
        from ground.protocol.core import reconstruct_c
    except ImportError as exc:
        raise fail(f"C binding not available ({exc}); run `make build`", 1) from None

    max_diff = [0.0]

    def evaluator(scheme, samples, period_ticks, grid_ticks, first_index):
        c_out = reconstruct_c(scheme, samples, period_ticks, grid_ticks, first_index)
        ref = reconstruct(scheme, samples, period_ticks, grid_ticks, first_index)
        max_diff[0] = max(max_diff[0], float(np.max(np.abs(c_out - ref))))
        return c_out

    rows = fig33.fig33_rows(evaluator)
    csv_path, png_path = out / "fig3_3.csv", out / "fig3_3.png"
    fig33.write_csv(rows, csv_path)
    fig33.write_png(rows, png_path)
    dqi_best = all(r["delayed_quadratic_pct"] < min(r["zoh_pct"], r["foh_pct"]) for r in rows)
    dqi_vs_lin = [r["linear_delayed_pct"] - r["delayed_quadratic_pct"] for r in rows]
    result = {
        "rows": rows,
        "schemes": {s.value: label for s, label in fig33.SCHEME_LABELS.items()},
        "foh": "foh_pct is the causal predictive first-order hold; linear_delayed_pct is the "
        "linear interpolation delayed by T (compared with phi(t - T))",
        "horizon_s": fig33.HORIZON_S,
        "grid_s": fig33.GRID_S,
        "backend": "C core firmware/core (float32) via cffi",
        "max_abs_diff_c_vs_numpy": max_diff[0],
        "delayed_quadratic_beats_zoh_and_foh_at_every_T": dqi_best,
        "delayed_quadratic_beats_linear_delayed_at_T_s": [
            r["T_s"] for r, d in zip(rows, dqi_vs_lin, strict=True) if d > 0
        ],
        "csv": str(csv_path),
        "png": str(png_path),
    }
    if json_out:
        echo_json(result)
        return

    from rich.console import Console
    from rich.table import Table

    table = Table(
        title="Thesis Fig. 3.3 — reconstruction error p [%] (compensated / uncompensated)"
    )
    table.add_column("T \\[s]", justify="right")
    for scheme in fig33.SCHEME_LABELS:
        table.add_column(scheme.value, justify="right")
    for r in rows:
        cells = [f"{r['T_s']:.2f}"]
        for scheme in fig33.SCHEME_LABELS:
            comp = r[f"{scheme.value}_pct"]
            unc = r[f"{scheme.value}_uncompensated_pct"]
            cells.append(f"{comp:.3f}" if comp == unc else f"{comp:.3f} / {unc:.2f}")
        table.add_row(*cells)
    console = Console()
    console.print(table)
    for scheme, label in fig33.SCHEME_LABELS.items():
        console.print(f"  {scheme.value}: {label}")
    console.print(
        f"C vs numpy reference: max |Δ| = {max_diff[0]:.2e}; "
        f"DQI beats ZOH and FOH at every T: {dqi_best}; wrote {csv_path}, {png_path}"
    )
