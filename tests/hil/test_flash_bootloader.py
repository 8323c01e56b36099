"""`wnc flash` against a simulated Arduino Uno: optiboot in simavr behind a pseudo-terminal.

This is the real path a user takes (avrdude talking STK500 to the board's bootloader), only the
board is simulated: ``build/hil/bootsim`` (hil/simavr/bootsim.c) runs optiboot built from
Debian's arduino-core-avr source, then the application it wrote.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from hil.flash import BOARDS, FlashError, avrdude_command, explain, flash

ROOT = Path(__file__).resolve().parents[2]
BOOTSIM = ROOT / "build" / "hil" / "bootsim"
OPTIBOOT = ROOT / "build" / "hil" / "optiboot_atmega328.hex"
BANNER = ROOT / "build" / "hil" / "banner_atmega328p.hex"
FIRMWARE = ROOT / "build" / "firmware" / "uno-quadrotor.hex"  # the product image (make firmware)


def _start_board(
    tmp_path: Path, app_seconds: float = 0.3, app_out: Path | None = None
) -> tuple[subprocess.Popen[str], Path]:
    link = tmp_path / "tty-uno"
    extra = ["--app-out", str(app_out)] if app_out else []
    proc = subprocess.Popen(
        [str(BOOTSIM), "--mcu", "atmega328p", "--boot", str(OPTIBOOT), "--pty-link", str(link),
         "--app-seconds", str(app_seconds), "--timeout", "60", *extra],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    first = proc.stdout.readline() if proc.stdout else ""
    assert first.startswith("bootsim:"), first
    assert link.exists()
    return proc, link


def test_flash_through_optiboot_then_the_image_runs(tmp_path: Path) -> None:
    proc, link = _start_board(tmp_path)
    try:
        result = flash("uno", str(link), BANNER)
        out, _ = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert result.bytes_written is not None and result.bytes_written > 0
    assert "bytes of flash verified" in result.log
    assert "bootsim: application started" in out
    app_output = out.split("bootsim: application started", 1)[1]
    assert app_output.count("WNC-BANNER") >= 2, out
    assert proc.returncode == 0


def test_flash_the_wnc_firmware_then_it_transmits_its_frames(tmp_path: Path) -> None:
    from ground.protocol.core import FrameKind, decode_frames
    from ground.protocol.node_config import load_node_config

    out_file = tmp_path / "uart0.bin"
    proc, link = _start_board(tmp_path, app_seconds=0.5, app_out=out_file)
    try:
        wnc = Path(sys.executable).with_name("wnc")
        cli = subprocess.run(
            [str(wnc), "flash", "--board", "uno", "--port", str(link), str(FIRMWARE)],
            capture_output=True, text=True, timeout=120,
        )  # fmt: skip
        proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert cli.returncode == 0, cli.stderr
    assert "written and verified" in cli.stdout
    # The flashed image runs: it sends the uplink's MAVLink frames every T_s/r_p on UART0.
    cfg = load_node_config("quadrotor")
    frames = decode_frames(out_file.read_bytes())
    slots = [f for f in frames if f.kind == FrameKind.SLOT and f.link_id == cfg.uplink_id]
    assert slots and all(f.n_slots == len(cfg.measured) for f in slots)
    per_tick = 0.5 / cfg.sub_s
    assert 0.8 * per_tick <= len(frames) <= per_tick + 1


def test_cli_dry_run_prints_the_exact_command() -> None:
    mega = ROOT / "build" / "firmware" / "mega2560-quadrotor.hex"  # checked before it is shown
    out = subprocess.run(
        [str(Path(sys.executable).with_name("wnc")), "flash", "--board", "mega2560",
         "--port", "/dev/ttyACM0", str(mega), "--dry-run"],
        capture_output=True, text=True, check=True,
    ).stdout.strip()  # fmt: skip
    assert out == f"avrdude -p m2560 -c wiring -P /dev/ttyACM0 -b 115200 -D -U flash:w:{mega}:i"
    assert avrdude_command("uno", "/dev/ttyUSB0", Path("a.hex"))[1:7] == [
        "-p", "m328p", "-c", "arduino", "-P", "/dev/ttyUSB0",
    ]  # fmt: skip
    assert BOARDS["uno"].baud == 115200


def test_no_board_on_the_port_is_explained(tmp_path: Path) -> None:
    with pytest.raises(FlashError) as err:
        flash("uno", str(tmp_path / "no-such-tty"), BANNER, timeout_s=30)
    assert "does not exist" in str(err.value)


@pytest.mark.parametrize(
    ("log", "needle"),
    [
        ("avrdude: stk500_recv(): programmer is not responding", "did not answer"),
        ('avrdude: ser_open(): can\'t open device "/dev/ttyUSB0": Permission denied', "dialout"),
        ("avrdude: verification error, first mismatch at byte 0x0040", "reading it back"),
        ("avrdude: Expected signature for ATmega328P is 1E 95 0F", "--board"),
    ],
)
def test_avrdude_failures_are_explained_in_plain_words(log: str, needle: str) -> None:
    assert needle in explain(log)
