"""`wnc sim`: Closed-loop co-simulation scenarios (C protocol, radio, plant, controller)."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import typer

app = typer.Typer(
    help="Closed-loop co-simulation scenarios (C protocol, radio, plant, controller).",
    no_args_is_help=True,
)

_OUT = typer.Option(None, "--out", help="Output folder (default out/<scenario>).")
_SEED = typer.Option(1, "--seed", help="Seed of the radio networks and disturbances.")
_DUR = typer.Option(None, "--duration", help="Simulated time after release, in s (default thesis).")
_JSON = typer.Option(False, "--json", help="Print the metrics as one JSON object.")
_DIST = typer.Option(None, "--distance", help="Plant-ground distance, in m (default 20).")
_RADIO = typer.Option(
    None,
    "--radio",
    help="Radio parameter override KEY=VALUE, repeatable (e.g. ge_p_good_to_bad=0.05).",
)
_NOSCHEME = typer.Option(
    False, "--no-scheme", help="Baseline: plain periodic sends, ZOH at the receivers."
)


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return "-" if v is None else str(v)


def _radio(items: list[str] | None) -> dict[str, float] | None:
    if not items:
        return None
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        try:
            if not sep:
                raise ValueError
            out[key.strip()] = float(value)
        except ValueError:
            raise typer.BadParameter(f"--radio expects KEY=NUMBER, got {item!r}") from None
    return out


def run_scenario(name: str, out: Path | None, as_json: bool, **kwargs: Any) -> None:
    """Run scenario ``name`` with a progress bar, then print its table or JSON.

    Shared by ``wnc sim`` and ``wnc hil sim`` (which passes a ``node_factory``).

    Parameters
    ----------
    name : str
        Key of :data:`emulator.cosim.scenarios.SCENARIOS`.
    out : pathlib.Path or None
        Output folder (default ``out/<name>``).
    as_json : bool
        Print the metrics as one JSON object instead of the table.
    **kwargs
        Passed to the scenario function (seed, duration_s, node_factory, ...).
    """
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
    from rich.table import Table

    from emulator.cosim.scenarios import SCENARIOS

    out_dir = out if out is not None else Path("out") / name
    console = Console(stderr=True)
    try:
        with Progress(
            TextColumn(f"[bold]{name}[/] t ="),
            TextColumn("{task.completed:6.2f} s"),
            BarColumn(),
            TimeElapsedColumn(),
            console=console,
            transient=True,
            disable=as_json or not console.is_terminal,
        ) as bar:
            task = bar.add_task(name, total=None)
            result = SCENARIOS[name](
                out_dir, progress=lambda t: bar.update(task, completed=max(t, 0.0)), **kwargs
            )
    except (ValueError, ImportError, OSError, RuntimeError) as exc:
        console.print(f"[red]error:[/] {exc}")
        raise typer.Exit(code=2) from None
    if as_json:
        sys.stdout.write(json.dumps({**result["metrics"], "out_dir": result["out_dir"]}) + "\n")
        return
    table = Table(title=f"{name} (thesis {result['metrics']['thesis']})")
    for col in ("metric", "ours", "thesis"):
        table.add_column(col)
    for metric, ours, thesis in result["table"]:
        table.add_row(metric, _fmt(ours), _fmt(thesis))
    Console().print(table)
    rtf = result["metrics"]["run"]["real_time_factor"]
    speed = f"real-time factor {rtf:.1f}x; " if rtf == rtf else ""  # NaN: several runs
    typer.echo(f"{speed}plots, trace and metrics in {result['out_dir']}/")


@app.command("quadrotor-climb")
def quadrotor_climb(
    out: Path = _OUT,
    seed: int = _SEED,
    duration: float = _DUR,
    as_json: bool = _JSON,
    no_scheme: bool = _NOSCHEME,
    distance: float = _DIST,
    radio: list[str] = _RADIO,
) -> None:
    """Climbing manoeuvre with random air disturbances (thesis §5.4, Figs 5.1-5.8)."""
    run_scenario(
        "quadrotor-climb",
        out,
        as_json,
        seed=seed,
        duration_s=duration,
        scheme=not no_scheme,
        distance_m=distance,
        radio=_radio(radio),
    )


@app.command("crane-steps")
def crane_steps(
    out: Path = _OUT,
    seed: int = _SEED,
    duration: float = _DUR,
    as_json: bool = _JSON,
    no_scheme: bool = _NOSCHEME,
    compare_delayless: bool = typer.Option(
        False, "--compare-delayless", help="Also run G(s,1,1) (§3.2.11 comparison)."
    ),
    compare_zoh: bool = typer.Option(
        False, "--compare-zoh", help="Also run ZOH reconstruction (§3.2.11 comparison)."
    ),
    distance: float = _DIST,
    radio: list[str] = _RADIO,
) -> None:
    """Step commands of the tower crane, nonlinear vs linear loop (thesis §3.2.11)."""
    run_scenario(
        "crane-steps",
        out,
        as_json,
        seed=seed,
        duration_s=duration,
        scheme=not no_scheme,
        compare_delayless=compare_delayless,
        compare_zoh=compare_zoh,
        distance_m=distance,
        radio=_radio(radio),
    )


def _plain_scenario(name: str, doc: str) -> None:
    """Register ``wnc sim <name>``: a scenario with only the common options."""

    def command(
        out: Path = _OUT,
        seed: int = _SEED,
        duration: float = _DUR,
        as_json: bool = _JSON,
        no_scheme: bool = _NOSCHEME,
    ) -> None:
        run_scenario(name, out, as_json, seed=seed, duration_s=duration, scheme=not no_scheme)

    command.__doc__ = doc
    command.__name__ = name.replace("-", "_")
    app.command(name)(command)


_plain_scenario(
    "quadrotor-contours",
    "eps1, eps2 contour maps over small beta and alpha grids (thesis §5.4, Figs 5.9-5.12).",
)
_plain_scenario(
    "robot-meander",
    "Planar robot drawing a meander under random forces (thesis §4.4, Figs 4.2-4.4).",
)
_plain_scenario(
    "robot-spiral", "Planar robot drawing an Archimedean spiral (thesis §4.4, Figs 4.5-4.7)."
)


@app.command("pmsm-speed")
def pmsm_speed(
    out: Path = _OUT,
    seed: int = _SEED,
    duration: float = _DUR,
    as_json: bool = _JSON,
    no_scheme: bool = _NOSCHEME,
    psi_r: float = typer.Option(
        None, "--psi-r", help="Magnet flux, in N m/A (default 0.031 suspected; 0.9 printed)."
    ),
    distance: float = _DIST,
    radio: list[str] = _RADIO,
) -> None:
    """PMSM speed tracking, zero and random load torque (thesis §2.4, Figs 2.4-2.6)."""
    if psi_r is not None and not psi_r > 0:
        raise typer.BadParameter("--psi-r must be > 0")
    run_scenario(
        "pmsm-speed",
        out,
        as_json,
        seed=seed,
        duration_s=duration,
        scheme=not no_scheme,
        psi_r=psi_r,
        distance_m=distance,
        radio=_radio(radio),
    )
