"""Entry point of the `wnc` command line.

Each command group lives in its own module under ``ground.cli`` and exposes a ``typer.Typer``
named ``app``; this module only assembles them. Heavy imports (numpy, the C binding, the
controller) stay inside the commands so that ``wnc --help`` answers instantly.
"""

from __future__ import annotations

import typer

from ground import __version__
from ground.cli import (
    analyze,
    design,
    flash,
    hil,
    node,
    plant,
    protocol,
    radio,
    report,
    reproduce,
    sim,
    station,
)

app = typer.Typer(
    name="wnc",
    help="WNC — wireless networked control with constant, known delays.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_show_locals=False,
)

app.add_typer(protocol.app, name="protocol")
app.add_typer(reproduce.app, name="reproduce")
app.add_typer(plant.app, name="plant")
app.add_typer(design.app, name="design")
app.add_typer(analyze.app, name="analyze")
app.add_typer(sim.app, name="sim")
app.add_typer(hil.app, name="hil")
app.add_typer(radio.app, name="radio")
app.add_typer(station.app, name="station")
app.add_typer(node.app, name="node")
app.command("report")(report.report)
app.command("flash")(flash.flash)


@app.command()
def version() -> None:
    """Print the WNC version."""
    typer.echo(f"wnc {__version__}")


if __name__ == "__main__":  # pragma: no cover
    app()
