"""`wnc flash`: the image ↔ board check refuses before anything is sent (also with --dry-run).

The refusals of issue 15: a Mega 2560 image for an Uno (the build sidecar's MCU), a missing or
garbage file, an ELF, a HEX record with a wrong checksum, an image larger than the flash below
the boot section, a stale sidecar, a baud rate out of range.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from jsonstrict import loads_strict
from typer.testing import CliRunner

from ground.cli.main import app
from hil.flash import BOARDS
from hil.image import ImageError, check_image, read_sidecar, sidecar_path, write_sidecar

ROOT = Path(__file__).resolve().parents[2]
FW = ROOT / "build" / "firmware"
UNO = FW / "uno-quadrotor.hex"
MEGA = FW / "mega2560-quadrotor.hex"

runner = CliRunner()


def _dry(image: Path, *extra: str):
    return runner.invoke(
        app, ["flash", str(image), "--board", "uno", "--port", "/dev/null", "--dry-run", *extra]
    )


def _one_error(r, needle: str) -> None:
    assert r.exit_code == 2, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0], r.stderr
    assert "Traceback" not in r.output and r.stdout == ""


def test_build_writes_a_sidecar_that_names_the_mcu() -> None:
    side = read_sidecar(UNO)
    assert side is not None and side["mcu"] == "atmega328p" and side["plant"] == "quadrotor"
    assert side["board"] == "uno" and side["hil"] is False
    assert read_sidecar(FW / "mega2560-crane-hil.hex")["hil"] is True  # type: ignore[index]


def test_good_image_passes_and_the_command_is_printed() -> None:
    r = _dry(UNO)
    assert r.exit_code == 0, r.output
    assert r.stdout.strip().endswith(f"-U flash:w:{UNO}:i")
    info = check_image(UNO, BOARDS["uno"])
    assert 0 < info.size_bytes <= info.end_address <= BOARDS["uno"].bootloader_start


def test_mega_image_is_refused_on_an_uno() -> None:
    _one_error(_dry(MEGA), "built for atmega2560")


def test_elf_garbage_and_missing_are_refused(tmp_path: Path) -> None:
    _one_error(_dry(UNO.with_suffix(".elf")), "ELF")
    junk = tmp_path / "junk.hex"
    junk.write_bytes(b"\x00\x01 not a hex file\n")
    _one_error(_dry(junk), "not an Intel HEX file")
    _one_error(_dry(tmp_path / "none.hex"), "does not exist")
    _one_error(_dry(tmp_path), "is a folder")


def test_bad_checksum_is_refused(tmp_path: Path) -> None:
    bad = tmp_path / "bad.hex"
    lines = UNO.read_text().splitlines()
    rec = lines[3]
    lines[3] = rec[:-2] + f"{(int(rec[-2:], 16) + 1) % 256:02X}"  # the record's checksum byte
    bad.write_text("\n".join(lines) + "\n")
    _one_error(_dry(bad), "not a valid Intel HEX file")


def test_image_over_the_boot_section_is_refused(tmp_path: Path) -> None:
    from intelhex import IntelHex

    ih = IntelHex()
    ih[0] = 0x0C
    ih[BOARDS["uno"].bootloader_start] = 0xFF  # one byte into optiboot's section
    big = tmp_path / "big.hex"
    ih.write_hex_file(str(big))
    _one_error(_dry(big), "does not fit")


def test_stale_sidecar_is_refused(tmp_path: Path) -> None:
    img = tmp_path / "uno-quadrotor.hex"
    shutil.copy(UNO, img)
    shutil.copy(sidecar_path(UNO), sidecar_path(img))
    img.write_bytes(UNO.read_bytes().replace(b"\n", b"\r\n"))  # same data, other bytes
    _one_error(_dry(img), "SHA-256 differs")
    write_sidecar(
        img, "uno", "atmega328p", "quadrotor", ROOT / "firmware/config/quadrotor.toml", False
    )
    assert _dry(img).exit_code == 0


def test_no_sidecar_is_reported_not_fatal(tmp_path: Path) -> None:
    img = tmp_path / "hand.hex"
    shutil.copy(UNO, img)
    r = _dry(img)
    assert r.exit_code == 0 and "no build sidecar" in r.stderr


@pytest.mark.parametrize("baud", ["-1", "0", "99999999"])
def test_baud_out_of_range(baud: str) -> None:
    _one_error(_dry(UNO, "--baud", baud), "--baud must be an integer in")


def test_library_refuses_too(tmp_path: Path) -> None:
    from hil.flash import FlashError, flash

    with pytest.raises(FlashError, match="built for atmega2560"):
        flash("uno", str(tmp_path / "tty"), MEGA)
    with pytest.raises(ImageError):
        check_image(UNO.with_suffix(".elf"), BOARDS["uno"])


@pytest.mark.parametrize("stem", ["pic32mk-quadrotor", "pic32mk-crane-hil"])
def test_pic32_images_get_the_same_sidecar(stem: str) -> None:
    import hashlib

    image = FW / f"{stem}.hex"
    side = read_sidecar(image)
    assert side is not None, f"make firmware writes {sidecar_path(image)}"
    assert (side["board"], side["mcu"]) == ("pic32mk", "pic32mk1024mcm100")
    assert side["plant"] == stem.split("-")[1] and side["hil"] is stem.endswith("-hil")
    assert side["hex_sha256"] == hashlib.sha256(image.read_bytes()).hexdigest()
    assert side["firmware_version"] == read_sidecar(UNO)["firmware_version"]  # type: ignore[index]


def test_pic32_dry_run_checks_the_image_and_its_sidecar(tmp_path: Path) -> None:
    pic32 = FW / "pic32mk-quadrotor.hex"
    r = CliRunner().invoke(app, ["flash", str(pic32), "--board", "pic32mk", "--dry-run", "--json"])
    assert r.exit_code == 0, r.output
    out = loads_strict(r.stdout)
    assert out["board"] == "pic32mk" and out["sidecar"]["mcu"] == "pic32mk1024mcm100"
    # A PIC32 image whose sidecar names an AVR (a copied or stale sidecar) is refused.
    img = tmp_path / "pic32mk-quadrotor.hex"
    shutil.copy(pic32, img)
    shutil.copy(sidecar_path(UNO), sidecar_path(img))
    r = CliRunner().invoke(app, ["flash", str(img), "--board", "pic32mk", "--dry-run"])
    assert r.exit_code == 2 and "was built for atmega328p (uno)" in r.stderr, r.output
