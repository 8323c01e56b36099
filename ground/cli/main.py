"""Entry point of the `wnc` command line.

Each command group lives in its own module under ``ground.cli`` and exposes a ``typer.Typer``
named ``app``; this module only assembles them. Heavy imports (numpy, the C binding, the
controller) stay inside the commands so that ``wnc --help`` answers instantly.

Errors of every command are printed in one style by :class:`ground.cli.errors.WncGroup`
(``error: ...`` on stderr, exit 2 usage / 1 run time, a JSON error object with ``--json``, no
traceback unless ``--debug``); option values are checked with :mod:`ground.cli.validate`.
"""

from __future__ import annotations

import typer

from ground import __version__
from ground.cli import (
    analyze,
    board,
    design,
    doctor,
    flash,
    hil,
    keys,
    node,
    plant,
    protocol,
    radio,
    report,
    reproduce,
    sim,
    station,
    sweep,
    switching,
)
from ground.cli.errors import WncGroup

app = typer.Typer(
    name="wnc",
    cls=WncGroup,
    help="WNC — wireless networked control with constant, known delays.",
    no_args_is_help=True,
    pretty_exceptions_show_locals=False,
)


def _print_version(value: bool) -> None:
    if value:
        typer.echo(f"wnc {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    _version: bool = typer.Option(
        False,
        "--version",
        callback=_print_version,
        is_eager=True,
        help="Print the WNC version (from the package metadata) and exit.",
    ),
    _debug: bool = typer.Option(
        False, "--debug", help="Show the traceback of an unexpected error (for bug reports)."
    ),
    quiet: bool = typer.Option(
        False, "-q", "--quiet", help="No progress lines on stderr (errors are still printed)."
    ),
) -> None:
    """WNC — wireless networked control with constant, known delays."""
    from ground.cli.progress import set_quiet

    set_quiet(quiet)


app.add_typer(protocol.app, name="protocol")
app.add_typer(reproduce.app, name="reproduce")
app.add_typer(plant.app, name="plant")
app.add_typer(design.app, name="design")
app.add_typer(analyze.app, name="analyze")
app.add_typer(sim.app, name="sim")
app.add_typer(sweep.app, name="sweep")
app.add_typer(hil.app, name="hil")
app.add_typer(radio.app, name="radio")
app.add_typer(keys.app, name="keys")
app.add_typer(switching.app, name="switching")
app.add_typer(station.app, name="station")
app.add_typer(node.app, name="node")
app.command("report")(report.report)
app.command("flash")(flash.flash)
app.add_typer(board.app, name="board")
app.command("doctor")(doctor.doctor)


@app.command()
def version() -> None:
    """Print the WNC version."""
    typer.echo(f"wnc {__version__}")


if __name__ == "__main__":  # pragma: no cover
    app()
