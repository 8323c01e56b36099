"""`wnc sweep`: parameter sweeps of the scenarios on Dask, and their contour and line plots.

``wnc sweep <scenario> --grid name=start:stop:n [...] --out DIR`` runs every grid point as
``wnc sim <scenario>`` would (no files per point) on a local Dask cluster, one worker process per
core, or on a running cluster (``--scheduler tcp://HOST:PORT``), and stores the metrics in
``DIR/sweep.zarr`` as they finish. ``wnc sweep plot DIR`` draws them.
"""

from __future__ import annotations

import inspect
import json
import re
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import typer

app = typer.Typer(
    help="Parameter sweeps of the scenarios on Dask (all local cores, or a cluster).",
    no_args_is_help=True,
)

_GRID = typer.Option(
    None, "--grid", help="Swept parameter name=start:stop:n (n values, both ends), repeatable."
)
_SEEDS = typer.Option(None, "--seeds", help="Also sweep the seed over 1..N (last dimension).")
_SET = typer.Option(None, "--set", help="Parameter fixed at every point, name=value, repeatable.")
_OUT = typer.Option(None, "--out", help="Output folder (default out/sweep-<scenario>).")
_WORKERS = typer.Option(
    None, "--workers", help="Worker processes of the local cluster (default one per core)."
)
_SCHEDULER = typer.Option(
    None, "--scheduler", help="Address tcp://HOST:PORT of a running Dask scheduler."
)
_RESUME = typer.Option(False, "--resume", help="Continue the sweep in --out (no point redone).")
_JSON = typer.Option(False, "--json", help="Print the summary as one JSON object.")

#: Largest --workers accepted (a typo guard; a cluster is the way to more).
MAX_WORKERS = 256
_ADDRESS = re.compile(r"^tcp://[A-Za-z0-9.\-\[\]:]+:(\d{1,5})$")


def _fail(message: str, code: int = 2) -> typer.Exit:
    typer.echo(f"error: {message}", err=True)
    return typer.Exit(code=code)


def _fixed(items: list[str], flag: str = "--set") -> dict[str, float]:
    out: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            if not sep or not name.strip():
                raise ValueError
            out[name.strip()] = float(value)
        except ValueError:
            raise ValueError(f"{flag} expects name=number, got {item!r}") from None
    return out


def build_spec(scenario_name: str, grid: list[str], seeds: int | None, settings: list[str]) -> Any:
    """The checked :class:`~scenarios.sweep.store.SweepSpec` of the command-line options.

    Parameters
    ----------
    scenario_name : str
        Registered scenario.
    grid : list of str
        ``--grid`` values.
    seeds : int or None
        ``--seeds``.
    settings : list of str
        ``--set`` values.

    Returns
    -------
    SweepSpec

    Raises
    ------
    ValueError
        One sentence for the first bad option.
    """
    from scenarios import get_scenario
    from scenarios.sweep.grid import parse_axis, seed_axis
    from scenarios.sweep.params import check_pairs, check_values
    from scenarios.sweep.store import SweepSpec

    scenario = get_scenario(scenario_name)
    axes = [parse_axis(g) for g in grid]
    if seeds is not None:
        axes.append(seed_axis(seeds))
    if not axes:
        raise ValueError("give at least one --grid name=start:stop:n (or --seeds N)")
    fixed = _fixed(settings)
    names = [a.name for a in axes]
    for name in names:
        if names.count(name) > 1:
            what = "--grid seed and --seeds" if name == "seed" else f"--grid {name}"
            raise ValueError(f"{what}: parameter {name} is swept twice")
        if name in fixed:
            raise ValueError(f"--set {name}: parameter {name} is also swept by --grid")
    for name, value in fixed.items():
        check_values(scenario, name, (value,), fixed)
    for axis in axes:
        check_values(scenario, axis.name, axis.values, fixed, names)
    check_pairs({a.name: a.values for a in axes}, scenario, fixed)
    return SweepSpec(scenario.name, tuple(axes), fixed)


def _check_cluster(workers: int | None, scheduler: str | None) -> None:
    if scheduler is not None:
        if workers is not None:
            raise ValueError("--workers sets the local cluster; leave it out with --scheduler")
        m = _ADDRESS.match(scheduler)
        if m is None or not 1 <= int(m.group(1)) <= 65535:
            raise ValueError(
                f"--scheduler expects tcp://HOST:PORT (port 1-65535), got {scheduler!r}"
            )
    if workers is not None and not 1 <= workers <= MAX_WORKERS:
        raise ValueError(f"--workers must be between 1 and {MAX_WORKERS}, got {workers}")


def _reporter(label: str) -> tuple[Callable[[int, int, float], None], Callable[[], None]]:
    """Progress with ETA on stderr: a bar on a terminal, else one line per second at most."""
    from rich.console import Console

    console = Console(stderr=True)
    if console.is_terminal:
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        bar = Progress(
            TextColumn(f"[bold]{label}[/]"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            console=console,
            transient=True,
        )
        task = bar.add_task(label, total=None)
        bar.start()

        def on_bar(done: int, total: int, eta_s: float) -> None:
            bar.update(task, completed=done, total=total)

        return on_bar, bar.stop
    last = [0.0]

    def on_line(done: int, total: int, eta_s: float) -> None:
        now = time.monotonic()
        if now - last[0] >= 1.0 or done == total:
            last[0] = now
            eta = f"{eta_s:.0f} s" if eta_s == eta_s else "?"
            sys.stderr.write(f"{label}: {done}/{total} points, ETA {eta}\n")
            sys.stderr.flush()

    return on_line, lambda: None


def run_command(
    scenario_name: str,
    grid: list[str],
    seeds: int | None,
    settings: list[str],
    out: Path | None,
    workers: int | None,
    scheduler: str | None,
    resume: bool,
    as_json: bool,
) -> None:
    """Check every option, then run the sweep (exit 2 on a bad option, 1 on a failed run).

    Parameters
    ----------
    scenario_name : str
        Registered scenario.
    grid, seeds, settings, out, workers, scheduler, resume, as_json
        The command-line options (see ``wnc sweep <scenario> --help``).
    """
    from scenarios.sweep.runner import plan, run_sweep

    out_dir = out if out is not None else Path("out") / f"sweep-{scenario_name}"
    try:
        spec = build_spec(scenario_name, grid or [], seeds, settings or [])
        _check_cluster(workers, scheduler)
        plan(out_dir, spec, resume)
    except ValueError as exc:
        raise _fail(str(exc)) from None
    on_progress, stop = _reporter(f"sweep {scenario_name}")
    try:
        run = run_sweep(
            out_dir,
            spec,
            resume=resume,
            workers=workers,
            scheduler=scheduler,
            progress=on_progress,
        )
    except ConnectionError as exc:
        stop()
        raise _fail(str(exc)) from None
    except KeyboardInterrupt:
        stop()
        raise _fail(
            f"interrupted; the finished points are in {out_dir}, --resume continues", 130
        ) from None
    except (ValueError, OSError, RuntimeError) as exc:
        stop()
        raise _fail(str(exc), 1) from None
    stop()
    summary = {
        "scenario": scenario_name,
        "points": run.total,
        "resumed": run.skipped,
        "run": len(run.written),
        "wall_s": run.wall_s,
        "cpu_s": _cpu_s(),
        "store": str(out_dir / "sweep.zarr"),
    }
    if run.partial:
        summary["partial_metrics"] = len(run.partial)
        typer.echo(
            f"note: {len(run.partial)} metrics are missing at some points (e.g. "
            f"{run.partial[0]}); the store's present.<metric> marks where each one exists",
            err=True,
        )
    if as_json:
        sys.stdout.write(json.dumps(summary, allow_nan=False) + "\n")
        return
    typer.echo(
        f"sweep {scenario_name}: {run.total} points ({run.skipped} already stored, "
        f"{len(run.written)} run) in {run.wall_s:.1f} s; results in {summary['store']}"
    )


def _cpu_s() -> dict[str, float]:
    """CPU seconds (user + system) of this process (the client: scheduler, store, progress) and
    of its waited-for children (the local cluster's workers; 0 with ``--scheduler``)."""
    import resource

    def total(who: int) -> float:
        ru = resource.getrusage(who)
        return ru.ru_utime + ru.ru_stime

    return {"client": total(resource.RUSAGE_SELF), "workers": total(resource.RUSAGE_CHILDREN)}


def _command(scenario: Any) -> Callable[..., None]:
    P = inspect.Parameter
    params = [
        P("grid", P.KEYWORD_ONLY, default=_GRID, annotation=list[str]),
        P("seeds", P.KEYWORD_ONLY, default=_SEEDS, annotation=int),
        P("settings", P.KEYWORD_ONLY, default=_SET, annotation=list[str]),
        P("out", P.KEYWORD_ONLY, default=_OUT, annotation=Path),
        P("workers", P.KEYWORD_ONLY, default=_WORKERS, annotation=int),
        P("scheduler", P.KEYWORD_ONLY, default=_SCHEDULER, annotation=str),
        P("resume", P.KEYWORD_ONLY, default=_RESUME, annotation=bool),
        P("as_json", P.KEYWORD_ONLY, default=_JSON, annotation=bool),
    ]

    def command(**kw: Any) -> None:
        run_command(scenario.name, **kw)

    command.__signature__ = inspect.Signature(params)  # type: ignore[attr-defined]
    command.__annotations__ = {p.name: p.annotation for p in params}
    command.__doc__ = f"Sweep {scenario.name}: {scenario.summary}"
    command.__name__ = "sweep_" + scenario.name.replace("-", "_")
    return command


_DIR = typer.Argument(..., metavar="DIR", help="Output folder of a sweep.")
_X = typer.Option(..., "--x", help="Swept parameter on the horizontal axis.")
_Y = typer.Option(None, "--y", help="Second swept parameter: a contour map.")
_Z = typer.Option(..., "--z", help="Metric to draw (a variable of the store).")
_AT = typer.Option(None, "--at", help="Pin another swept parameter, name=value, repeatable.")
_PNG = typer.Option(
    None, "--out", help="PNG file (default DIR/Z_X.png, or DIR/Z_X_Y.png with --y)."
)


@app.command("plot")
def plot(
    directory: Path = _DIR,
    x: str = _X,
    y: str = _Y,
    z: str = _Z,
    at: list[str] = _AT,
    out: Path = _PNG,
) -> None:
    """Contour map of a metric over two swept parameters (--y), or a line over one with the
    band of the other dimensions (seeds)."""
    from scenarios.sweep.plot import plot_sweep
    from scenarios.sweep.store import open_dataset

    try:
        pins = _fixed(at or [], "--at")
        ds = open_dataset(directory)
        target = (
            out
            if out is not None
            else directory / "_".join(p for p in (z, x, y) if p).replace("/", "_")
        )
        if target.suffix != ".png":
            target = target.with_name(target.name + ".png")
        path, note = plot_sweep(ds, x=x, y=y, z=z, at=pins, path=target)
    except ValueError as exc:
        raise _fail(str(exc)) from None
    except OSError as exc:
        raise _fail(str(exc), 1) from None
    if note:
        typer.echo(note, err=True)
    typer.echo(f"plot in {path}")


def _register_commands() -> None:
    from scenarios import SCENARIOS

    for scenario in SCENARIOS.values():
        app.command(scenario.name)(_command(scenario))


_register_commands()
