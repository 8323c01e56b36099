"""`wnc keys`: the link key that authenticates the commands (MAVLink 2 signing).

``wnc keys new [PATH]`` writes a fresh 32-byte secret (mode 0600) to ``PATH``, default
``$WNC_KEY_FILE`` or ``keys/link.key``; the firmware build compiles it into the images that verify
commands and the ground station signs with it (format: :mod:`ground.protocol.link_key`).
``wnc keys check [PATH]`` reads it back the way the build and the station do.
"""

from __future__ import annotations

import sys
from pathlib import Path

import typer

app = typer.Typer(
    help="The link key that authenticates the commands (MAVLink 2 signing).",
    no_args_is_help=True,
)

_PATH = typer.Argument(
    None,
    metavar="PATH",
    help="Key file (default: $WNC_KEY_FILE, else keys/link.key in the repository).",
    show_default=False,
)


def _fail(message: str, code: int) -> None:
    sys.stderr.write(f"error: {message}\n")
    raise typer.Exit(code=code)


@app.command("new")
def new(
    path: Path = _PATH,
    force: bool = typer.Option(False, "--force", help="Replace an existing key file."),
) -> None:
    """Write a new random link key (mode 0600); rebuild and flash the boards afterwards."""
    from ground.protocol.link_key import KeyFileError, default_key_path, write_key

    target = default_key_path() if path is None else path
    try:
        write_key(target, force=force)
    except KeyFileError as exc:
        _fail(str(exc), 2)
    except OSError as exc:
        _fail(f"cannot write key file {target} ({exc.strerror})", 1)
    typer.echo(f"new link key in {target} (mode 0600); `make firmware` builds it into the images")


@app.command("check")
def check(path: Path = _PATH) -> None:
    """Read a key file as the build and the ground station do; say whether it is usable."""
    from ground.protocol.link_key import KeyFileError, default_key_path, load_key

    target = default_key_path() if path is None else path
    try:
        load_key(target)
    except KeyFileError as exc:
        _fail(str(exc), 1)
    typer.echo(f"{target}: usable link key (32 bytes, mode 0600)")
