"""PIC32MK1024MCM100 firmware images (build/firmware/pic32mk-*.elf/.hex, mk/pic32.mk).

What can be checked without the board or a PIC32 simulator: the ELF is MIPS32r2 little-endian
o32 non-PIC code; the reset entry is the boot-flash reset vector; the exception vectors sit at
EBASE + 0x180 / 0x200; every section lies in the part's memory map (virtual and physical); the
image has no undefined symbols and fits the part; the interrupt path uses no FPU instruction (the
entry in crt0.S saves only integer registers); the .hex is well formed and carries the image at
physical addresses; the tick-rate guard rejects a rate the core timer cannot produce; and the
application logic gives the same trace on MIPS (qemu-mipsel) as on the host.

Reference values: memory map of DS60001519 (PIC32MK GPK/MCM family datasheet) §4 Figure 4-1 and
the MIPS32 PRA (reset vector 0xBFC00000, EBASE-relative vectors), typed in here independently of
firmware/pic32/pic32mk.ld, which is checked against them.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FW = ROOT / "build" / "firmware"
PLANTS_REQUIRED = ("quadrotor", "crane")  # firmware/config/*.toml present when this was written

# DS60001519 §4 Figure 4-1 (PIC32MK1024MCM100): (virtual base, physical base, size).
BOOT = (0xBFC00000, 0x1FC00000, 0x480)  # reset + BEV vectors, below the debug vector 0x480
# DEVCFG3..DEVCFG0 in the lower boot alias (PIC32MK-MC_DFP configuration.data CWORDs).
DEVCFG = (0xBFC03FC0, 0x1FC03FC0, 0x10)
PFLASH = (0x9D000000, 0x1D000000, 0x100000)  # 1 MB program flash
RAM = (0x80000000, 0x00000000, 0x40000)  # 256 KB data RAM
RESET_VECTOR = 0xBFC00000  # MIPS32 PRA: reset/NMI vector (kseg1)
EBASE = 0x9D000000
MIN_STACK_B = 4096  # pic32mk.ld _min_stack_size
FPU_MNEMONIC = re.compile(
    r"\t(?:[a-z]+\.(?:s|d|w|l|ps)|mfc1|mtc1|mfhc1|mthc1|cfc1|ctc1|lwc1|swc1|ldc1|sdc1|bc1[tf]l?)\b"
)


def _run(*cmd: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, **kw)


@pytest.fixture(scope="module")
def images() -> list[Path]:
    """Build (or bring up to date) the PIC32 images and the qemu test programs."""
    assert shutil.which("mipsel-linux-gnu-gcc"), "gcc-mipsel-linux-gnu is required (make setup)"
    r = _run("make", "--no-print-directory", "-s", "firmware-pic32")
    assert r.returncode == 0, r.stdout + r.stderr
    elfs = sorted(FW.glob("pic32mk-*.elf"))
    for plant in PLANTS_REQUIRED:
        assert FW / f"pic32mk-{plant}.elf" in elfs
        assert FW / f"pic32mk-{plant}-hil.elf" in elfs
    return elfs


def _symbols(elf: Path) -> dict[str, int]:
    out = _run("mipsel-linux-gnu-nm", str(elf)).stdout
    syms = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3:
            syms[parts[2]] = int(parts[0], 16) & 0xFFFFFFFF  # nm sign-extends on MIPS
    return syms


def _sections(elf: Path) -> list[tuple[str, int, int, str]]:
    """(name, address, size, type) of every section with the ALLOC flag."""
    out = _run("mipsel-linux-gnu-readelf", "-S", "-W", str(elf)).stdout
    rows = []
    for m in re.finditer(
        r"\]\s+(\S+)\s+(\S+)\s+([0-9a-f]{8})\s+[0-9a-f]+\s+([0-9a-f]+)\s+\S+\s+([A-Z]*)", out
    ):
        name, kind, addr, size = m.group(1), m.group(2), int(m.group(3), 16), int(m.group(4), 16)
        if "A" in m.group(5):
            rows.append((name, addr, size, kind))
    return rows


def _load_segments(elf: Path) -> list[tuple[int, int, int, int]]:
    """(vaddr, paddr, filesz, memsz) of every LOAD program header."""
    out = _run("mipsel-linux-gnu-readelf", "-l", "-W", str(elf)).stdout
    return [
        (int(v, 16), int(p, 16), int(f, 16), int(s, 16))
        for v, p, f, s in re.findall(
            r"LOAD\s+0x[0-9a-f]+\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)",
            out,
        )
    ]


def _inside(addr: int, size: int, region: tuple[int, int, int], virtual: bool = True) -> bool:
    base = region[0] if virtual else region[1]
    return base <= addr and addr + size <= base + region[2]


def test_linker_script_matches_datasheet_map() -> None:
    text = (ROOT / "firmware/pic32/pic32mk.ld").read_text()
    for name, (v, p, size) in {"boot": BOOT, "devcfg": DEVCFG, "pflash": PFLASH}.items():
        assert re.search(rf"{name}_v.*ORIGIN = 0x{v:08X}, LENGTH = 0x{size:X}\b", text), name
        assert re.search(rf"{name}_p.*ORIGIN = 0x{p:08X}, LENGTH = 0x{size:X}\b", text), name
    assert re.search(rf"ram .*ORIGIN = 0x{RAM[0]:08X}, LENGTH = 0x{RAM[2]:X}\b", text)


def test_elf_header_mips32r2_little_endian(images: list[Path]) -> None:
    for elf in images:
        out = _run("mipsel-linux-gnu-readelf", "-h", str(elf)).stdout
        assert "ELF32" in out and "little endian" in out, elf.name
        assert re.search(r"Machine:\s+MIPS", out), elf.name
        flags = re.search(r"Flags:\s+(.*)", out).group(1)
        assert "mips32r2" in flags and "o32" in flags, flags
        assert "pic" not in flags.split(","), flags  # position-dependent, no abicalls
        entry = int(re.search(r"Entry point address:\s+0x([0-9a-f]+)", out).group(1), 16)
        assert entry == RESET_VECTOR, hex(entry)


def test_vectors_and_reset_code(images: list[Path]) -> None:
    for elf in images:
        s = _symbols(elf)
        assert s["_reset"] == RESET_VECTOR
        assert s["_ebase_address"] == EBASE and EBASE % 0x1000 == 0
        assert s["_gen_exception"] == EBASE + 0x180  # MIPS32 PRA: general exception, BEV = 0
        assert s["_int_vector"] == EBASE + 0x200  # special interrupt vector (Cause.IV = 1)
        assert s["_bev_exception"] == BOOT[0] + 0x380  # general exception while BEV = 1
        assert _inside(s["_startup"], 4, PFLASH)
        dis = _run("mipsel-linux-gnu-objdump", "-d", "-j", ".reset", str(elf)).stdout
        assert re.search(r"\bjr\s+k0", dis), dis  # reset jumps to _startup in program flash


def test_sections_inside_memory_map(images: list[Path]) -> None:
    for elf in images:
        for name, addr, size, _ in _sections(elf):
            inside = any(_inside(addr, size, r) for r in (BOOT, DEVCFG, PFLASH, RAM))
            assert inside, (elf.name, name)
        for vaddr, paddr, filesz, memsz in _load_segments(elf):
            if filesz == 0:
                assert _inside(vaddr, memsz, RAM), (elf.name, hex(vaddr))  # .bss only
                continue
            region = next(r for r in (BOOT, DEVCFG, PFLASH, RAM) if _inside(vaddr, filesz, r))
            stored = region if region in (BOOT, DEVCFG) else PFLASH  # .data's image: flash
            assert _inside(paddr, filesz, stored, virtual=False), (elf.name, hex(paddr))
            if region is not RAM:
                assert paddr == vaddr - region[0] + region[1], (elf.name, hex(vaddr))


def test_no_undefined_symbols_and_fits_part(images: list[Path]) -> None:
    for elf in images:
        assert _run("mipsel-linux-gnu-nm", "-u", str(elf)).stdout.strip() == "", elf.name
        secs = {name: size for name, _, size, _ in _sections(elf)}
        flash = sum(secs.get(n, 0) for n in (".vectors", ".text", ".rodata", ".data"))
        ram = secs.get(".data", 0) + secs.get(".bss", 0) + secs.get(".can_ram", 0)
        assert 0 < flash <= PFLASH[2], elf.name
        assert ram + MIN_STACK_B <= RAM[2], elf.name
        assert secs[".reset"] + secs[".bev_excpt"] <= BOOT[2]
        assert secs[".can_ram"] % 16 == 0  # whole cache lines, shared with the CAN module


def _functions(elf: Path) -> dict[str, list[str]]:
    """Disassembly lines of every function, by name."""
    dis = _run("mipsel-linux-gnu-objdump", "-d", "--no-show-raw-insn", str(elf)).stdout
    funcs: dict[str, list[str]] = {}
    current = None
    for line in dis.splitlines():
        m = re.match(r"[0-9a-f]+ <([^>]+)>:", line)
        if m:
            current = m.group(1)
            funcs[current] = []
        elif current and re.match(r"\s*[0-9a-f]+:\t", line):
            funcs[current].append(line)
    return funcs


def test_interrupt_path_uses_no_fpu(images: list[Path]) -> None:
    # The exception entry saves integer registers only: everything reachable from the dispatcher
    # must be integer code, or an interrupted float computation would be corrupted.
    for elf in images:
        funcs = _functions(elf)
        assert any(FPU_MNEMONIC.search(x) for f in funcs.values() for x in f), "no FPU code at all?"
        seen, todo = set(), ["pic32_isr_dispatch", "_exc_common"]
        while todo:
            name = todo.pop()
            if name in seen:
                continue
            seen.add(name)
            for line in funcs[name]:
                assert not FPU_MNEMONIC.search(line), (elf.name, name, line)
                todo += [c for c in re.findall(r"\bjalr?\s+[0-9a-f]+ <([^>+]+)>", line)]
        assert "wnc_bench_encode" in seen  # the CAN receive path was followed into the core


def _hex_records(path: Path) -> dict[int, int]:
    """Parse an Intel HEX file into {address: byte}; check every record's checksum."""
    data: dict[int, int] = {}
    base = 0
    for line in path.read_text().split():
        assert line.startswith(":")
        raw = bytes.fromhex(line[1:])
        assert sum(raw) & 0xFF == 0, line  # checksum
        n, addr, kind, payload = raw[0], int.from_bytes(raw[1:3], "big"), raw[3], raw[4:-1]
        assert len(payload) == n
        if kind == 0:
            for i, b in enumerate(payload):
                data[base + addr + i] = b
        elif kind == 4:
            base = int.from_bytes(payload, "big") << 16
        elif kind == 1:
            break
    return data


def test_hex_physical_addresses_match_elf(images: list[Path]) -> None:
    for elf in images:
        data = _hex_records(elf.with_suffix(".hex"))
        assert all(
            any(_inside(a, 1, r, virtual=False) for r in (BOOT, DEVCFG, PFLASH)) for a in data
        ), elf.name
        assert all(DEVCFG[1] + i in data for i in range(DEVCFG[2])), elf.name  # config words
        stored = {n: size for n, _, size, kind in _sections(elf) if kind != "NOBITS"}
        assert len(data) == sum(stored.values()), (elf.name, stored)
        reset = subprocess.run(
            ["mipsel-linux-gnu-objcopy", "-O", "binary", "-j", ".reset", str(elf), "/dev/stdout"],
            capture_output=True,
        )
        reset_bytes = reset.stdout
        assert reset.returncode == 0 and len(reset_bytes) >= 8
        assert bytes(data[BOOT[1] + i] for i in range(len(reset_bytes))) == reset_bytes


def test_tick_rate_guard_rejects_impossible_rate(tmp_path: Path, images: list[Path]) -> None:
    # 7 kHz does not divide the 60 MHz core timer: the BSP must refuse to build.
    src = (FW / "quadrotor" / "wnc_app_config.h").read_text()
    bad = re.sub(r"#define WNC_APP_TICK_HZ \S+", "#define WNC_APP_TICK_HZ 7000ul", src)
    assert bad != src
    (tmp_path / "wnc_app_config.h").write_text(bad)
    common = ["-march=m14kc", "-mno-abicalls", "-fno-pic", "-std=c99", "-ffreestanding", "-c"]
    inc = [f"-I{tmp_path}", "-Ifirmware/pic32", "-Ifirmware/core", "-Ifirmware/app"]
    r = _run("mipsel-linux-gnu-gcc", *common, *inc, "firmware/pic32/bsp_pic32.c", "-o", "/dev/null")
    assert r.returncode != 0 and "WNC_APP_TICK_HZ must divide" in r.stderr
    (tmp_path / "wnc_app_config.h").write_text(src)  # control: the real header compiles
    r = _run("mipsel-linux-gnu-gcc", *common, *inc, "firmware/pic32/bsp_pic32.c", "-o", "/dev/null")
    assert r.returncode == 0, r.stderr


def test_app_logic_on_mips_matches_host(images: list[Path]) -> None:
    # The ISA, not the peripherals: qemu-mipsel runs the Linux-user build of the same sources.
    assert shutil.which("qemu-mipsel"), "qemu-user is required (make setup)"
    mips = _run("qemu-mipsel", "build/pic32/test_app_mips", timeout=60)
    host = _run("build/pic32/test_app_host", timeout=60)
    assert mips.returncode == 0, mips.stdout[-2000:]
    assert host.returncode == 0, host.stdout[-2000:]
    assert mips.stdout == host.stdout
    lines = mips.stdout.splitlines()
    assert len(lines) == 261
    assert any("safe=0" in x for x in lines)  # commands got through the link and reconstruction
    assert "safe=1" in lines[-2]  # ground silent: back in the safe state


def test_bsp_logic_on_host(images: list[Path]) -> None:
    # tests/c/pic32/test_bsp_host.c: bsp_pic32.c against a fake register file (time base exact
    # against a 64-bit reference across both wraps and late interrupts, rings, CAN objects, ADC,
    # PWM, WDT key, idle). It exits non-zero and prints FAIL lines on any mismatch.
    r = _run("build/pic32/test_bsp_host", timeout=60)
    assert r.returncode == 0, r.stdout[-3000:]
    assert "all checks passed" in r.stdout


def test_freestanding_string_functions(images: list[Path]) -> None:
    # firmware/pic32/string.c (the image has no libc) against reference loops, memmove overlaps.
    r = _run("build/pic32/test_string_host", timeout=60)
    assert r.returncode == 0 and "all checks passed" in r.stdout, r.stdout
