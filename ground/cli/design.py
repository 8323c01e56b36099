"""`wnc design`: Design a multi-delay controller for a plant and write a controller file."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

app = typer.Typer(
    help="Design a multi-delay controller for a plant and write a controller file.",
    invoke_without_command=True,
    # A group normally stops parsing options at its first positional; `wnc design PLANT --json`
    # must accept options after the plant name.
    context_settings={"allow_interspersed_args": True},
)

#: Plants with an I/O-decoupling design procedure here (module ground.controller.design.<name>).
DESIGNS = ("crane", "robot", "quadrotor")


def _parse_trim(items: list[str]) -> dict[str, float]:
    out: dict[str, float] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep:
            raise typer.BadParameter(f"--trim expects KEY=VALUE, got {item!r}")
        try:
            out[key.strip()] = float(value)
        except ValueError:
            raise typer.BadParameter(f"--trim {key}: {value!r} is not a number") from None
    return out


@app.callback()
def design(
    plant: Annotated[str, typer.Argument(help=f"Plant to design for: {', '.join(DESIGNS)}.")],
    trim: Annotated[
        list[str] | None, typer.Option("--trim", help="Trim option KEY=VALUE (repeatable).")
    ] = None,
    tau1: Annotated[float | None, typer.Option("--tau1", help="Delay τ1 in s (thesis).")] = None,
    tau2: Annotated[float | None, typer.Option("--tau2", help="Delay τ2 in s (thesis).")] = None,
    seed: Annotated[
        int | None, typer.Option("--seed", help="Seed of the search (implies --search).")
    ] = None,
    search: Annotated[
        bool,
        typer.Option(
            "--search",
            help="Design K by the metaheuristic (robot §4.3.3, quadrotor "
            "§6.3.2) instead of the printed K.",
        ),
    ] = False,
    budget: Annotated[
        int | None, typer.Option("--budget", help="Search budget n_total (implies --search).")
    ] = None,
    rate: Annotated[float | None, typer.Option("--rate", help="Controller tick rate, Hz.")] = None,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out", help="Controller file to write [default: build/controllers/PLANT.json]."
        ),
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="JSON summary on stdout.")] = False,
    check: Annotated[
        float | None,
        typer.Option(
            "--check",
            help="Also run the realized controller on the linear delayed "
            "plant for this many seconds per command and report step errors.",
        ),
    ] = None,
    check_plant: Annotated[
        str | None,
        typer.Option(
            "--check-plant",
            help="Comma-separated step amplitudes: run the realized controller on the plant "
            "model itself (RK4 delay simulator) for --check seconds (default 30) per command.",
        ),
    ] = None,
) -> None:
    """Design the controller of PLANT (I/O decoupling, eqs. 3.15/4.11); write a controller file."""
    if plant not in DESIGNS:
        typer.echo(
            f"error: no design procedure for plant {plant!r}; known: {', '.join(DESIGNS)}", err=True
        )
        raise typer.Exit(2)
    from importlib import import_module

    from ground.controller.controller_file import save

    name = "quadrotor_decoupling" if plant == "quadrotor" else plant
    module = import_module(f"ground.controller.design.{name}")
    kwargs: dict = {
        "tau1_s": tau1,
        "tau2_s": tau2,
        "trim": _parse_trim(trim or []),
        "seed": seed,
        "rate_hz": rate,
    }
    wants_search = search or seed is not None or budget is not None
    if plant in ("robot", "quadrotor"):
        kwargs.update(search=wants_search, n_total=budget)
    elif wants_search:
        typer.echo(f"error: {plant}: the design has no search (K is printed, eq. 3.17)", err=True)
        raise typer.Exit(2)
    try:
        cf, summary = module.design(**kwargs)
    except (ValueError, TypeError, KeyError) as exc:
        typer.echo(f"error: design failed: {exc}", err=True)
        raise typer.Exit(1) from None
    if check is not None:
        from ground.controller.runtime import step_check

        res: dict[str, Any] = step_check(cf, check)
        summary.update({f"runtime_{k}": v for k, v in res.items()})
        cf.achieved.update({f"runtime_{k}": v for k, v in res.items()})
    if check_plant is not None:
        from ground.controller.runtime import plant_step_check

        try:
            amps = [float(a) for a in check_plant.split(",")]
        except ValueError:
            typer.echo(f"error: --check-plant expects numbers, got {check_plant!r}", err=True)
            raise typer.Exit(2) from None
        res = plant_step_check(cf, amps, 30.0 if check is None else check)
        summary.update({f"plant_check_{k}": v for k, v in res.items()})
        cf.achieved.update({f"plant_check_{k}": v for k, v in res.items()})
    if out is None:
        out = Path("build") / "controllers" / f"{plant}.json"
        out.parent.mkdir(parents=True, exist_ok=True)
    save(cf, out)
    summary["out"] = str(out)
    if as_json:
        typer.echo(json.dumps(summary, default=float))
    else:
        from rich.console import Console
        from rich.table import Table

        table = Table(title=f"wnc design {plant}")
        table.add_column("quantity")
        table.add_column("value")
        for key, value in summary.items():
            table.add_row(key, f"{value:.6g}" if isinstance(value, float) else str(value))
        Console().print(table)
