"""Firmware images: the build sidecar and the image ↔ board check made before anything is written.

``make firmware`` writes next to each ``build/firmware/<board>-<plant>[-hil].hex`` a sidecar
``<same stem>.image.json`` (:func:`write_sidecar`, ``python -m hil.image``)::

    {"format": "wnc-image", "version": 1, "board": "uno", "mcu": "atmega328p",
     "plant": "quadrotor", "hil": false, "config": "firmware/config/quadrotor.toml",
     "config_sha256": "...", "hex_sha256": "...", "size_bytes": 13778,
     "firmware_version": "2.0.0"}

(``firmware_version``: the core's ``WNC_VERSION_*`` of ``firmware/core/wnc_common.h`` at build
time.) The PIC32 images (``pic32mk-<plant>[-hil].hex``, ``mk/pic32.mk``) get the same sidecar.

:func:`check_image` refuses, with one sentence each, an image that is missing, a folder, an
ELF file, not Intel HEX, a HEX file with a bad record or checksum (parsed by the ``intelhex``
package), an image that does not fit the board's application flash (``bootloader_start`` of
``hil/data/boards.toml``: the flash below the boot section), and an image whose sidecar names
another MCU or does not describe this file (its SHA-256 differs: a stale sidecar). An image
without a sidecar (built by hand) is checked for everything but the MCU, which is reported.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = [
    "CORE_HEADER",
    "PIC32_BOARD",
    "PIC32_LDS",
    "PIC32_MCU",
    "SIDECAR_SUFFIX",
    "ImageError",
    "ImageInfo",
    "check_image",
    "check_pic32_image",
    "firmware_version",
    "pic32_regions",
    "read_sidecar",
    "sidecar_path",
    "write_sidecar",
]

SIDECAR_SUFFIX = ".image.json"
FORMAT = "wnc-image"
VERSION = 1
_ELF_MAGIC = b"\x7fELF"
#: The core header whose version macros an image is built with.
CORE_HEADER = Path(__file__).resolve().parents[1] / "firmware" / "core" / "wnc_common.h"


def firmware_version(header: Path | str = CORE_HEADER) -> str | None:
    """``"MAJOR.MINOR.PATCH"`` of the ``WNC_VERSION_*`` macros of ``header`` (None if absent).

    Parameters
    ----------
    header : path-like

    Returns
    -------
    str or None
    """
    import re

    text = Path(header).read_text(encoding="utf-8")
    keys = ("MAJOR", "MINOR", "PATCH")
    parts = [re.search(rf"#define WNC_VERSION_{k}\s+(\d+)", text) for k in keys]
    return ".".join(m.group(1) for m in parts if m) if all(parts) else None


class ImageError(ValueError):
    """The image cannot be written to the board; ``str(err)`` says why in one sentence."""


@dataclass(frozen=True)
class ImageInfo:
    """An image that passed :func:`check_image`.

    Parameters
    ----------
    path : pathlib.Path
        The Intel HEX file.
    size_bytes : int
        Bytes of data in the image.
    end_address : int
        One past the highest byte address written.
    sidecar : dict or None
        The build sidecar, if there is one.
    """

    path: Path
    size_bytes: int
    end_address: int
    sidecar: dict[str, Any] | None

    def to_json(self) -> dict[str, Any]:
        """Plain-JSON summary (what a HIL output records about the image).

        Returns
        -------
        dict
        """
        return {
            "image": str(self.path),
            "size_bytes": self.size_bytes,
            "end_address": self.end_address,
            "sidecar": self.sidecar,
        }


def sidecar_path(image: Path | str) -> Path:
    """``build/firmware/uno-quadrotor.hex`` → ``build/firmware/uno-quadrotor.image.json``.

    Parameters
    ----------
    image : path-like

    Returns
    -------
    pathlib.Path
    """
    p = Path(image)
    return p.with_name(p.stem + SIDECAR_SUFFIX)


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _parse_hex(path: Path) -> tuple[int, int]:
    """(data bytes, end address) of an Intel HEX file; :class:`ImageError` if it is not one."""
    from intelhex import IntelHex, IntelHexError

    head = path.read_bytes()[:4]
    if head == _ELF_MAGIC:
        raise ImageError(
            f"{path} is an ELF file, not Intel HEX: flash the .hex next to it "
            "(make firmware writes both)"
        )
    if not head.lstrip().startswith(b":"):
        raise ImageError(f"{path} is not an Intel HEX file (it does not start with ':')")
    ih = IntelHex()
    try:
        ih.loadhex(str(path))
    except (IntelHexError, ValueError, UnicodeDecodeError) as exc:
        raise ImageError(f"{path} is not a valid Intel HEX file: {exc}") from None
    if len(ih) == 0:
        raise ImageError(f"{path} holds no data")
    return len(ih), int(ih.maxaddr()) + 1


def write_sidecar(
    image: Path | str,
    board: str,
    mcu: str,
    plant: str,
    config: Path | str,
    hil: bool,
) -> Path:
    """Write the build sidecar of ``image`` (see the module docstring); returns its path.

    Parameters
    ----------
    image : path-like
        The Intel HEX file just built.
    board : str
        Board name (``uno``, ``mega2560``).
    mcu : str
        avr-gcc ``-mmcu`` the image was compiled for.
    plant : str
        Node description (plant) of the image.
    config : path-like
        The node description file (its SHA-256 is recorded).
    hil : bool
        Board-in-the-loop image (sensors and actuators over the bench link).

    Returns
    -------
    pathlib.Path
    """
    image, config = Path(image), Path(config)
    size, _end = _parse_hex(image)
    data = {
        "format": FORMAT,
        "version": VERSION,
        "board": board,
        "mcu": mcu,
        "plant": plant,
        "hil": bool(hil),
        "config": str(config),
        "config_sha256": _sha256(config),
        "hex_sha256": _sha256(image),
        "size_bytes": size,
        "firmware_version": firmware_version(),
    }
    out = sidecar_path(image)
    out.write_text(json.dumps(data, indent=1) + "\n")
    return out


def read_sidecar(image: Path | str) -> dict[str, Any] | None:
    """The sidecar of ``image``, ``None`` if there is none; :class:`ImageError` if unreadable.

    Parameters
    ----------
    image : path-like

    Returns
    -------
    dict or None
    """
    path = sidecar_path(image)
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ImageError(f"the image sidecar {path} is not readable JSON ({exc})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ImageError(f"{path} is not a WNC image sidecar (format {FORMAT!r})")
    return data


def _existing_hex(path: Path) -> tuple[int, int]:
    """:func:`_parse_hex` of an existing file; :class:`ImageError` for a missing one or a folder."""
    if not path.exists():
        raise ImageError(f"image {path} does not exist (make firmware writes build/firmware/*.hex)")
    if not path.is_file():
        raise ImageError(f"image {path} is a folder, not an Intel HEX file")
    return _parse_hex(path)


def check_image(image: Path | str, board: Any) -> ImageInfo:
    """Check that ``image`` may be written to ``board``; nothing is sent to the board.

    Parameters
    ----------
    image : path-like
        Intel HEX image.
    board : hil.flash.Board
        Target board (its ``mcu``, ``name`` and ``bootloader_start``).

    Returns
    -------
    ImageInfo

    Raises
    ------
    ImageError
        See the module docstring for each refusal.
    """
    path = Path(image)
    size, end = _existing_hex(path)
    limit = int(board.bootloader_start)
    if end > limit:
        raise ImageError(
            f"image {path} ends at 0x{end:x} but the {board.name}'s application flash ends at "
            f"0x{limit:x} (the boot section follows): it does not fit this board"
        )
    sidecar = _check_sidecar(path, board)
    return ImageInfo(path, size, end, sidecar)


def _check_sidecar(path: Path, board: Any) -> dict[str, Any] | None:
    """The sidecar of ``path`` if it names ``board.mcu`` and describes this file."""
    sidecar = read_sidecar(path)
    if sidecar is not None:
        if sidecar.get("mcu") != board.mcu:
            raise ImageError(
                f"image {path} was built for {sidecar.get('mcu')} ({sidecar.get('board')}), "
                f"not for the {board.name}'s {board.mcu}: use --board {sidecar.get('board')} "
                f"or build/firmware/{board.name}-*.hex"
            )
        if sidecar.get("hex_sha256") != _sha256(path):
            raise ImageError(
                f"the sidecar {sidecar_path(path)} does not describe {path} (SHA-256 differs): "
                "rebuild with make firmware"
            )
    return sidecar


#: The PIC32 image's target: its MCU and the linker script whose physical regions (``*_p``:
#: program flash, boot flash, configuration words) an image must lie in.
PIC32_MCU = "pic32mk1024mcm100"
#: ``--board`` value and sidecar board name of the PIC32 images (``mk/pic32.mk``).
PIC32_BOARD = "pic32mk"
PIC32_LDS = Path(__file__).resolve().parents[1] / "firmware" / "pic32" / "pic32mk.ld"


def pic32_regions(lds: Path | str = PIC32_LDS) -> list[tuple[str, int, int]]:
    """``(name, start, end)`` of the physical memory regions (``*_p``) of the PIC32 linker script.

    Parameters
    ----------
    lds : path-like

    Returns
    -------
    list of (str, int, int)
    """
    import re

    pattern = r"(\w+_p)\s*:\s*ORIGIN\s*=\s*(0x[0-9A-Fa-f]+),\s*LENGTH\s*=\s*(0x[0-9A-Fa-f]+)"
    return [
        (m.group(1), int(m.group(2), 16), int(m.group(2), 16) + int(m.group(3), 16))
        for m in re.finditer(pattern, Path(lds).read_text(encoding="utf-8"))
    ]


def check_pic32_image(image: Path | str) -> ImageInfo:
    """:func:`check_image` for the PIC32MK1024MCM100 (no serial bootloader: nothing is written).

    Refuses what :func:`check_image` refuses for an AVR board, with the fit test replaced by:
    every byte lies in a physical region of ``firmware/pic32/pic32mk.ld`` (an AVR image starts
    at address 0, outside all of them); the sidecar must name :data:`PIC32_MCU`.

    Parameters
    ----------
    image : path-like

    Returns
    -------
    ImageInfo

    Raises
    ------
    ImageError
    """
    from intelhex import IntelHex

    path = Path(image)
    size, end = _existing_hex(path)
    ih = IntelHex()
    ih.loadhex(str(path))
    regions = pic32_regions()
    for lo, hi in ih.segments():
        if not any(start <= lo and hi <= stop for _n, start, stop in regions):
            names = ", ".join(f"{n} 0x{a:x}-0x{b:x}" for n, a, b in regions)
            raise ImageError(
                f"image {path} writes 0x{lo:x}-0x{hi:x}, outside the PIC32MK1024MCM100's flash "
                f"({names}): it is not a PIC32 image"
            )
    from types import SimpleNamespace

    _check_sidecar(path, SimpleNamespace(name=PIC32_BOARD, mcu=PIC32_MCU))
    return ImageInfo(path, size, end, read_sidecar(path))


def main(argv: list[str] | None = None) -> int:
    """``python -m hil.image IMAGE --board B --mcu M --plant P --config F [--hil]``.

    Writes the sidecar of a freshly built image (called by ``mk/firmware.mk``).

    Parameters
    ----------
    argv : list of str, optional

    Returns
    -------
    int
        Exit status (0, or 1 with one ``error:`` line).
    """
    ap = argparse.ArgumentParser(prog="python -m hil.image", description=main.__doc__)
    ap.add_argument("image", type=Path)
    ap.add_argument("--board", required=True)
    ap.add_argument("--mcu", required=True)
    ap.add_argument("--plant", required=True)
    ap.add_argument("--config", required=True, type=Path)
    ap.add_argument("--hil", action="store_true")
    a = ap.parse_args(argv)
    try:
        write_sidecar(a.image, a.board, a.mcu, a.plant, a.config, a.hil)
    except (ImageError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
