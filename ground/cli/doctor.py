"""`wnc doctor`: can this machine build and test WNC? The checks of `make doctor`."""

from __future__ import annotations

import typer


def doctor(
    setup: bool = typer.Option(
        False, "--setup", help="Skip what `make build` makes; print the failures only."
    ),
) -> None:
    """Check the toolchain the way the build uses it: one line per item, the fix for a failure.

    Runs ground.doctor (the checks of `make doctor`); exit status 1 if a check failed.
    """
    from ground.doctor import main

    code = main(["--setup"] if setup else [])
    if code:
        raise typer.Exit(code)
