"""`wnc sim`: Closed-loop co-simulation scenarios (C protocol, radio, plant, controller)."""

from __future__ import annotations

import inspect
import json
import sys
from collections.abc import Callable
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
_ATTACK = typer.Option(
    None,
    "--attack",
    metavar="KIND[:START[:STOP]]",
    help="Attacker on the command channel: inject|replay|jam|jam-reactive, in the window"
    " START..STOP s after the release (default the whole run).",
)
_NOSIGN = typer.Option(
    False,
    "--no-signing",
    help="Unsigned commands (as the Uno); default: signed with the link key (wnc keys new).",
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
        Key of :data:`scenarios.SCENARIOS`.
    out : pathlib.Path or None
        Output folder (default ``out/<name>``).
    as_json : bool
        Print the metrics as one JSON object instead of the table.
    **kwargs
        Fields of :class:`scenarios.ScenarioOptions` (seed, duration_s, node_factory, ...) and
        the scenario's own options.
    """
    from dataclasses import fields

    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
    from rich.table import Table

    from scenarios import ScenarioOptions, get_scenario

    scenario = get_scenario(name)
    common = {f.name for f in fields(ScenarioOptions)}
    opts = {k: v for k, v in kwargs.items() if k in common}
    extra = {k: v for k, v in kwargs.items() if k not in common}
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

            def progress(t: float) -> None:
                bar.update(task, completed=max(t, 0.0))

            result = scenario(out_dir, ScenarioOptions(progress=progress, **opts), **extra)
    except (ValueError, ImportError, OSError, RuntimeError) as exc:
        console.print(f"[red]error:[/] {exc}")
        raise typer.Exit(code=2) from None
    if as_json:
        sys.stdout.write(json.dumps({**result.metrics, "out_dir": result.out_dir}) + "\n")
        return
    table = Table(title=f"{name} (thesis {result.metrics['thesis']})")
    for col in ("metric", "ours", "thesis"):
        table.add_column(col)
    for metric, ours, thesis in result.table:
        table.add_row(metric, _fmt(ours), _fmt(thesis))
    Console().print(table)
    rtf = result.metrics["run"]["real_time_factor"]
    speed = f"real-time factor {rtf:.1f}x; " if rtf == rtf else ""  # NaN: several runs
    typer.echo(f"{speed}plots, trace and metrics in {result.out_dir}/")


def _option(extra: Any) -> typer.models.OptionInfo:
    flag = "--" + extra.name.replace("_", "-")
    default = False if extra.kind is bool else None
    return typer.Option(default, flag, help=extra.help)


def _check_security(attack: str | None, no_scheme: bool, no_signing: bool) -> None:
    """Check --attack and the link key before any work: one sentence on stderr, exit 2."""
    from emulator.radio.attacker import parse_attack
    from ground.protocol.link_key import KeyFileError, load_key

    try:
        if attack is not None:
            parse_attack(attack)
            if no_scheme:
                raise ValueError("--attack needs the transmission scheme (drop --no-scheme)")
        if not no_signing and not no_scheme:
            load_key()
    except (ValueError, KeyFileError) as exc:
        sys.stderr.write(f"error: {exc}\n")
        raise typer.Exit(code=2) from None


def _command(scenario: Any) -> Callable[..., None]:
    """``wnc sim <name>``: the common options, the scenario's own, then distance and radio."""
    P = inspect.Parameter
    params = [
        P("out", P.KEYWORD_ONLY, default=_OUT, annotation=Path),
        P("seed", P.KEYWORD_ONLY, default=_SEED, annotation=int),
        P("duration", P.KEYWORD_ONLY, default=_DUR, annotation=float),
        P("as_json", P.KEYWORD_ONLY, default=_JSON, annotation=bool),
        P("no_scheme", P.KEYWORD_ONLY, default=_NOSCHEME, annotation=bool),
        P("attack", P.KEYWORD_ONLY, default=_ATTACK, annotation=str),
        P("no_signing", P.KEYWORD_ONLY, default=_NOSIGN, annotation=bool),
    ]
    for extra in scenario.extras:
        params.append(P(extra.name, P.KEYWORD_ONLY, default=_option(extra), annotation=extra.kind))
    if scenario.radio_options:
        params.append(P("distance", P.KEYWORD_ONLY, default=_DIST, annotation=float))
        params.append(P("radio", P.KEYWORD_ONLY, default=_RADIO, annotation=list[str]))

    def command(**kw: Any) -> None:
        for extra in scenario.extras:
            value = kw[extra.name]
            msg = extra.check(value) if extra.check is not None and value is not None else None
            if msg:
                raise typer.BadParameter(msg)
        _check_security(kw["attack"], kw["no_scheme"], kw["no_signing"])
        options: dict[str, Any] = {
            "seed": kw["seed"],
            "duration_s": kw["duration"],
            "scheme": not kw["no_scheme"],
            "signing": not kw["no_signing"],
            "attack": kw["attack"],
            **{e.name: kw[e.name] for e in scenario.extras},
        }
        if scenario.radio_options:
            options["distance_m"] = kw["distance"]
            options["radio"] = _radio(kw["radio"])
        run_scenario(scenario.name, kw["out"], kw["as_json"], **options)

    command.__signature__ = inspect.Signature(params)  # type: ignore[attr-defined]
    command.__annotations__ = {p.name: p.annotation for p in params}
    command.__doc__ = scenario.summary
    command.__name__ = scenario.name.replace("-", "_")
    return command


def _register_commands() -> None:
    from scenarios import SCENARIOS

    for scenario in SCENARIOS.values():
        app.command(scenario.name)(_command(scenario))


_register_commands()
