"""`wnc flash`: write a firmware image to an Arduino board through its bootloader (avrdude)."""

from __future__ import annotations

import shlex
from pathlib import Path
from typing import Annotated

import typer

from ground.cli import validate
from ground.cli.errors import fail
from ground.cli.output import echo_json

#: Bootloader baud rates avrdude is accepted to use (bit/s): the standard rates of the boards'
#: serial bootloaders (optiboot 115200, older Uno/Nano 57600, stk500v2 115200).
BAUD_MIN, BAUD_MAX = 1200, 2_000_000


def flash(
    image: Annotated[
        Path,
        typer.Argument(help="Intel HEX image to write (e.g. build/firmware/uno-quadrotor.hex)."),
    ],
    board: Annotated[
        str,
        typer.Option(help="Board type: uno or mega2560; pic32mk: check the image (--dry-run)."),
    ] = "uno",
    port: Annotated[str, typer.Option(help="Serial port of the board, e.g. /dev/ttyUSB0.")] = "",
    baud: Annotated[
        int | None,
        typer.Option(help=f"Override the bootloader baud rate ({BAUD_MIN}..{BAUD_MAX} bit/s)."),
    ] = None,
    avrdude: Annotated[str, typer.Option(help="avrdude executable.")] = "avrdude",
    dry_run: Annotated[
        bool,
        typer.Option("--dry-run", help="Check the image and print the command; do not run it."),
    ] = False,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the image check and the command as JSON.")
    ] = False,
) -> None:
    """Write IMAGE to the board's flash through its serial bootloader and verify it.

    Before anything is sent (also with --dry-run) the image is checked against the board:
    Intel HEX with valid checksums (an ELF is refused), it fits the flash below the boot
    section (hil/data/boards.toml), and its build sidecar (IMAGE stem + .image.json, written by
    make firmware) names the board's MCU.
    """
    from hil.flash import BOARDS, FlashError, avrdude_command
    from hil.flash import flash as do_flash
    from hil.image import PIC32_BOARD, ImageError, check_image

    validate.choice("--board", board, [*sorted(BOARDS), PIC32_BOARD])
    if board == PIC32_BOARD:
        _pic32(image, dry_run, as_json)
        return
    if not port:
        raise fail("--port is required (e.g. /dev/ttyUSB0 or /dev/ttyACM0)")
    validate.int_range("--baud", baud, BAUD_MIN, BAUD_MAX)
    try:
        info = check_image(image, BOARDS[board])
    except ImageError as exc:
        raise fail(str(exc)) from None
    if info.sidecar is None:
        typer.echo(
            f"warning: {image} has no build sidecar ({image.stem}.image.json): its MCU is not "
            "checked",
            err=True,
        )
    command = avrdude_command(board, port, image, avrdude=avrdude, baud=baud)
    if dry_run:
        if as_json:
            echo_json({"board": board, "command": command, "dry_run": True, **info.to_json()})
        else:
            typer.echo(shlex.join(command))
        return
    typer.echo(f"flashing {image} to {BOARDS[board].description} on {port} ...", err=True)
    try:
        result = do_flash(board, port, image, avrdude=avrdude, baud=baud)
    except FlashError as err:
        # One line: the explanation and avrdude's last word (its whole output is long).
        last = next((ln.strip() for ln in reversed(err.log.splitlines()) if ln.strip()), "")
        raise fail(str(err) + (f" (avrdude: {last})" if last else ""), 1) from None
    if as_json:
        echo_json(
            {"board": board, "command": command, "dry_run": False,
             "bytes_written": result.bytes_written, **info.to_json()}
        )  # fmt: skip
        return
    typer.echo(f"ok: {result.bytes_written} bytes written and verified")


def _pic32(image: Path, dry_run: bool, as_json: bool) -> None:
    """``--board pic32mk``: the image check only; the PIC32 has no serial bootloader here."""
    from hil.image import PIC32_BOARD, ImageError, check_pic32_image

    try:
        info = check_pic32_image(image)
    except ImageError as exc:
        raise fail(str(exc)) from None
    if not dry_run:
        raise fail(
            f"{image} passed the check, but wnc flash writes only the Arduino boards (through "
            "their bootloader): write a PIC32 image with a PIC32 programmer (MPLAB IPE, "
            "pic32prog); --dry-run checks it"
        )
    if info.sidecar is None:
        typer.echo(
            f"warning: {image} has no build sidecar ({image.stem}.image.json): its MCU is not "
            "checked",
            err=True,
        )
    if as_json:
        echo_json({"board": PIC32_BOARD, "command": None, "dry_run": True, **info.to_json()})
    else:
        typer.echo(f"ok: {image} fits the PIC32MK1024MCM100 ({info.size_bytes} bytes)")
