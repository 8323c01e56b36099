"""AVR firmware images fit their boards: flash below the bootloader, static RAM below the stack.

``make firmware`` prints the sizes; this test makes a change that crosses a budget fail the suite.
The protocol core's own budget on the atmega328p (6 KB flash, 512 B state) is checked by the
``test-core-budget`` make target (bench/core/core_sizes.py), which ``make test`` runs too.
Board facts (flash before the bootloader, SRAM, stack reserve) are in hil/data/boards.toml.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FW = ROOT / "build" / "firmware"
BOARDS = tomllib.loads((ROOT / "hil" / "data" / "boards.toml").read_text())


def section_sizes(elf: Path) -> dict[str, int]:
    """Section name -> size in bytes (``avr-size -A``)."""
    out = subprocess.run(["avr-size", "-A", str(elf)], capture_output=True, text=True,
                         check=True).stdout
    sizes: dict[str, int] = {}
    for line in out.splitlines():
        m = re.match(r"^(\.\S+)\s+(\d+)\s+\d+", line)
        if m:
            sizes[m.group(1)] = int(m.group(2))
    return sizes


def budget_problems(name: str, sizes: dict[str, int], board: dict[str, int]) -> list[str]:
    """Sentences for every budget an image exceeds (empty when it fits)."""
    flash_b = sizes.get(".text", 0) + sizes.get(".data", 0)
    ram_b = sizes.get(".data", 0) + sizes.get(".bss", 0)
    ram_limit_b = board["sram_bytes"] - board["stack_reserve_bytes"]
    problems = []
    if flash_b > board["bootloader_start"]:
        problems.append(f"{name}: flash {flash_b} B runs into the bootloader at "
                        f"{board['bootloader_start']:#x} ({board['bootloader_start']} B)")
    if ram_b > ram_limit_b:
        reserve_b, sram_b = board["stack_reserve_bytes"], board["sram_bytes"]
        problems.append(f"{name}: static RAM {ram_b} B leaves less than {reserve_b} B of "
                        f"{sram_b} B for the stack")
    return problems


def _images() -> list[tuple[str, Path]]:
    return [(b, elf) for b in BOARDS for elf in sorted(FW.glob(f"{b}-*.elf"))]


@pytest.mark.skipif(shutil.which("avr-size") is None, reason="avr-size not installed")
def test_every_avr_image_fits_its_board() -> None:
    images = _images()
    assert len(images) >= 2 * len(BOARDS), f"no AVR images in {FW}: run make build first"
    problems = [p for board, elf in images
                for p in budget_problems(elf.stem, section_sizes(elf), BOARDS[board])]
    assert not problems, "\n".join(problems)


def test_budget_check_names_what_overflows() -> None:
    uno = BOARDS["uno"]
    fits = {".text": 30000, ".data": 200, ".bss": 1300}
    assert budget_problems("x", fits, uno) == []
    too_big = {".text": uno["bootloader_start"], ".data": 2, ".bss": 0}
    assert "bootloader" in budget_problems("x", too_big, uno)[0]
    too_much_ram = {".text": 100, ".data": 100, ".bss": uno["sram_bytes"] - 100}
    assert "stack" in budget_problems("x", too_much_ram, uno)[0]
