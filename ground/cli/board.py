"""`wnc board`: the firmware image on a simulated board: tick cost and cycle profile (simavr).

Thin wrappers: every option after the command goes unchanged to ``python -m hil.tick_cost``
and ``python -m hil.profile`` (which keep working on their own), so a new option there is a new
option here. ``wnc board tick-cost --help`` prints their own help.
"""

from __future__ import annotations

import typer

app = typer.Typer(
    help="The firmware image on a simulated board: tick cost and cycle profile (simavr).",
    no_args_is_help=True,
)

_PASS = {"allow_extra_args": True, "ignore_unknown_options": True, "help_option_names": []}


@app.command("tick-cost", context_settings=_PASS)
def tick_cost(ctx: typer.Context) -> None:
    """AVR cycles per tick and CPU load of the images (hil.tick_cost; its options pass through:
    --board uno|mega2560 (repeatable), --plant NAME, --seconds S, --json)."""
    from hil.tick_cost import main

    main(list(ctx.args))


@app.command("profile", context_settings=_PASS)
def profile(ctx: typer.Context) -> None:
    """Where the AVR's cycles go, by function (hil.profile; its options pass through:
    --board, --plant, --real, --seconds S, --top N, --json)."""
    from hil.profile import main

    main(list(ctx.args))
