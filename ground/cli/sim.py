"""`wnc sim`: Closed-loop co-simulation scenarios (C protocol, radio, plant, controller)."""

from __future__ import annotations

import inspect
from collections.abc import Callable
from pathlib import Path
from typing import Any

import typer

from ground.cli import validate
from ground.cli.errors import fail
from ground.cli.output import echo_json
from ground.cli.progress import Progress as PlainProgress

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
_FORCE = typer.Option(
    False, "--force", help="Write into an --out folder that holds another scenario's run."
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
    return validate.key_values("--radio", items) or None


def run_scenario(
    name: str, out: Path | None, as_json: bool, force: bool = False, **kwargs: Any
) -> None:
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
    force : bool
        Write into a folder that holds another scenario's run.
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
    duration = opts.get("duration_s")
    extra = {k: v for k, v in kwargs.items() if k not in common}
    out_dir = validate.output_dir(
        "--out", out if out is not None else Path("out") / name, name, force
    )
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

            # On a terminal the rich bar; piped, a plain line every few seconds (to a log).
            plain = (
                None
                if console.is_terminal
                else PlainProgress(f"sim {name}", total=duration, unit="s")
            )

            def progress(t: float) -> None:
                bar.update(task, completed=max(t, 0.0))
                if plain is not None and not as_json:
                    plain.update(max(t, 0.0))

            result = scenario(out_dir, ScenarioOptions(progress=progress, **opts), **extra)
    except ValueError as exc:
        raise fail(str(exc)) from None
    except (ImportError, OSError, RuntimeError) as exc:
        raise fail(str(exc), 1) from None
    if as_json:
        echo_json({**result.metrics, "out_dir": result.out_dir})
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
        raise fail(str(exc)) from None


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
        P("force", P.KEYWORD_ONLY, default=_FORCE, annotation=bool),
    ]
    for extra in scenario.extras:
        params.append(P(extra.name, P.KEYWORD_ONLY, default=_option(extra), annotation=extra.kind))
    if scenario.radio_options:
        params.append(P("distance", P.KEYWORD_ONLY, default=_DIST, annotation=float))
        params.append(P("radio", P.KEYWORD_ONLY, default=_RADIO, annotation=list[str]))

    def command(**kw: Any) -> None:
        validate.int_range("--seed", kw["seed"], lo=0)
        validate.finite_positive("--duration", kw["duration"], unit="s")
        for extra in scenario.extras:
            value = kw[extra.name]
            if isinstance(value, float):
                validate.finite("--" + extra.name.replace("_", "-"), value)
            msg = extra.check(value) if extra.check is not None and value is not None else None
            if msg:
                raise fail(msg)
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
            options["distance_m"] = validate.finite_positive("--distance", kw["distance"], "m")
            options["radio"] = _radio(kw["radio"])
        run_scenario(scenario.name, kw["out"], kw["as_json"], kw["force"], **options)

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
