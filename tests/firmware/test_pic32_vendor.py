"""The PIC32 port's addresses, bits, vectors and configuration words against Microchip's files.

Reference: tests/firmware/data/pic32mk1024mcm100_dfp.txt, the subset of Microchip's device family
pack PIC32MK-MC_DFP 1.11.151 the port uses (its header names the files). Checked here:

- every object-like ``#define`` of firmware/pic32/pic32mk_regs.h is a vendor fact with the same
  value (register address, field mask or position, vector number, configuration field or
  setting), or is listed in ``NOT_IN_DFP`` with the reason it cannot be;
- every interrupt descriptor of bsp_pic32.c uses the IFS/IEC/IPC/OFF registers and bits that
  belong to its vector number;
- every register address the BSP touches on the host (tests/c/pic32/test_bsp_host.c against a
  fake register file) is a vendor register, every CLR/SET/INV access goes to a register that has
  those aliases, and the only 16-bit access is the WDTCLRKEY half of WDTCON;
- the ADC accepts exactly the analog inputs the part has;
- the configuration words in every image equal the words computed from configuration.data.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FACTS = ROOT / "tests/firmware/data/pic32mk1024mcm100_dfp.txt"
REGS_H = ROOT / "firmware/pic32/pic32mk_regs.h"
BSP_C = ROOT / "firmware/pic32/bsp_pic32.c"
FW = ROOT / "build" / "firmware"

# Constants of pic32mk_regs.h that no DFP file holds, each with the reason.
NOT_IN_DFP = {
    "PIC32_PFLASH_KSEG0": "memory map; tests/firmware/test_pic32_image.py checks it",
    "PIC32_PFLASH_SIZE": "memory map; tests/firmware/test_pic32_image.py checks it",
    "PIC32_BOOT_KSEG1": "memory map; tests/firmware/test_pic32_image.py checks it",
    "PIC32_RAM_KSEG0": "memory map; tests/firmware/test_pic32_image.py checks it",
    "PIC32_RAM_SIZE": "memory map; tests/firmware/test_pic32_image.py checks it",
    "PIC32_SYSCLK_HZ": "follows from the DEVCFG2 PLL fields (checked below)",
    "PIC32_CORE_TIMER_HZ": "MIPS32: Count runs at SYSCLK/2",
    "PIC32_PBCLK2_HZ": "PB2DIV reset divider (datasheet)",
    "PIC32_PBCLK3_HZ": "PB3DIV reset divider (datasheet)",
    "PIC32_CAN_CLK_HZ": "CAN clock source: needs silicon (docs/pic32.md)",
    "CP0_COUNT": "MIPS32 PRA",
    "CP0_COMPARE": "MIPS32 PRA",
    "CP0_STATUS": "MIPS32 PRA",
    "CP0_INTCTL": "MIPS32 PRA",
    "CP0_CAUSE": "MIPS32 PRA",
    "CP0_EBASE": "MIPS32 PRA",
    "CP0_STATUS_IE": "MIPS32 PRA",
    "PIC32_SYSKEY_UNLOCK1": "unlock key: datasheet, not a register field",
    "PIC32_SYSKEY_UNLOCK2": "unlock key: datasheet, not a register field",
    "PIC32_WDT_CLEAR_KEY": "clear key value: datasheet (its field WDTCLRKEY is checked)",
    "PIC32_CFD_MODE_CONFIG": "OPMOD/REQOP code: datasheet (the fields are checked)",
    "PIC32_CFD_MODE_CLASSIC": "OPMOD/REQOP code: datasheet (the fields are checked)",
    "PIC32_CFD_OBJ_DLC_MASK": "message-RAM object layout, not an SFR",
    "PIC32_CFD_OBJ_IDE": "message-RAM object layout, not an SFR",
    "PIC32_CFD_OBJ_RTR": "message-RAM object layout, not an SFR",
    "PIC32_CFD_OBJ_FDF": "message-RAM object layout, not an SFR",
    "PIC32_OCM_PWM": "OCM code: datasheet (the OCM field is checked)",
    "PIC32_ADCDATA_STRIDE": "checked against every ADCDATAn below",
    "PIC32_ADC_BITS": "converter resolution: datasheet",
    "PIC32_PPS_U6RX_CODE": "PPS input code: datasheet table, not in the header",
    "PIC32_PPS_C1RX_CODE": "PPS input code: datasheet table, not in the header",
    "PIC32_PPS_U6TX_CODE": "PPS output code: datasheet table, not in the header",
    "PIC32_PPS_C1TX_CODE": "PPS output code: datasheet table, not in the header",
}
# The interrupt descriptors of bsp_pic32.c and the vendor vector each belongs to.
DESCRIPTORS = {
    "IRQ_CT": "CORE_TIMER",
    "IRQ_U6RX": "UART6_RX",
    "IRQ_U6TX": "UART6_TX",
    "IRQ_CAN1": "CAN1",
}
# DEVCFG3..0 as computed when the issue was filed (issue 11), to catch a drift of the facts.
ISSUE_WORDS = {
    "DEVCFG3": 0xDFFFFFFF,
    "DEVCFG2": 0xFFFABB98,
    "DEVCFG1": 0x7F68FFF9,
    "DEVCFG0": 0xFFFFFFFB,
}
DEFINE = re.compile(r"^#define\s+(\w+)(\([^)]*\))?\s*(.*?)\s*(?:/\*.*)?$")
LITERAL = re.compile(r"^(0x[0-9A-Fa-f]+|\d+)u?l?$")


def _facts() -> dict[str, dict]:
    """Sections of the vendor-facts file, parsed."""
    out: dict[str, dict] = {
        "vectors": {},
        "registers": {},
        "adc_data": {},
        "fields": {},
        "config": {},
        "config_words": {},
        "shadows": {},
        "no_shadows": {},
    }
    section = None
    for line in FACTS.read_text().splitlines():
        if line.startswith("## "):
            section = line[3:].split(":")[0]
            continue
        if not line.strip() or line.startswith("#"):
            continue
        parts = line.split()
        if section in ("vectors",):
            out[section][parts[0]] = int(parts[1])
        elif section in ("registers", "adc_data"):
            out[section][parts[0]] = int(parts[1], 16)
        elif section == "fields":
            out[section][parts[0]] = (int(parts[1]), int(parts[2], 16))
        elif section == "config":
            word, field, mask, setting, value = parts
            out[section].setdefault(f"{word}_{field}", {"mask": int(mask, 16), "values": {}})
            out[section][f"{word}_{field}"]["values"][setting] = int(value, 16)
        elif section == "config_words":
            out[section][parts[0]] = (int(parts[1], 16), int(parts[3], 16))
        elif section in ("shadows", "no_shadows"):
            out[section][parts[0]] = True
    return out


def _defines() -> dict[str, str]:
    """Every object-like #define of pic32mk_regs.h (name -> body); function-like ones skipped."""
    defs, body, name = {}, "", None
    for line in REGS_H.read_text().splitlines():
        if name is not None:  # continuation of a multi-line macro
            body += " " + line.rstrip("\\").strip()
            if not line.endswith("\\"):
                defs[name], name = body, None
            continue
        m = DEFINE.match(line)
        if not m or m.group(1) in ("PIC32MK_REGS_H",) or m.group(2):
            continue
        if line.endswith("\\"):
            name, body = m.group(1), m.group(3).rstrip("\\").strip()
        else:
            defs[m.group(1)] = m.group(3)
    return defs


def _literal(body: str) -> int | None:
    m = LITERAL.match(body.strip())
    return int(m.group(1), 0) if m else None


def _values() -> dict[str, int]:
    """Literal value of every PIC32_* define that is a plain number."""
    return {k: v for k, b in _defines().items() if (v := _literal(b)) is not None}


def mismatches() -> list[str]:
    """One line per define of pic32mk_regs.h that disagrees with, or is absent from, the facts."""
    f = _facts()
    defs, vals = _defines(), _values()
    bad = []
    registers = f["registers"] | f["adc_data"]
    config_fields = sorted(f["config"], key=len, reverse=True)
    for name, body in defs.items():
        if name in NOT_IN_DFP or name.endswith("_WORD") or name == "PIC32_CFG_SET":
            continue
        if name not in vals:
            bad.append(f"{name}: not a literal ({body!r}) and not in NOT_IN_DFP")
            continue
        v = vals[name]
        key = name.removeprefix("PIC32_")
        if key.startswith("VEC_"):
            want = f["vectors"].get(key[4:])
            if want != v:
                bad.append(f"{name} = {v}, vendor vector {key[4:]} = {want}")
        elif key.startswith("DEVCFG") and "_" in key:
            field = next((c for c in config_fields if key == c or key.startswith(c + "_")), None)
            if field is None:
                bad.append(f"{name}: no such configuration field in configuration.data")
            elif key == field:
                if f["config"][field]["mask"] != v:
                    bad.append(f"{name} = {v:#x}, vendor mask {f['config'][field]['mask']:#x}")
            else:
                setting = key[len(field) + 1 :]
                want = f["config"][field]["values"].get(setting)
                if want != v:
                    bad.append(f"{name} = {v:#x}, vendor {field}={setting}: {want}")
        elif key.endswith("_POS"):
            want = f["fields"].get(key[:-4], (None,))[0]
            if want != v:
                bad.append(f"{name} = {v}, vendor position {want}")
        elif key.endswith("_ARDY_ALL"):
            reg = key[: -len("_ARDY_ALL")]
            want = 0
            for fld, (_, mask) in f["fields"].items():
                if fld.startswith(reg + "_ARDY"):
                    want |= mask
            if want != v:
                bad.append(f"{name} = {v:#x}, vendor ARDY fields {want:#x}")
        elif key in registers:
            if registers[key] != v:
                bad.append(f"{name} = {v:#010x}, vendor {key} at {registers[key]:#010x}")
        elif key in f["fields"]:
            if f["fields"][key][1] != v:
                bad.append(f"{name} = {v:#x}, vendor mask {f['fields'][key][1]:#x}")
        else:
            bad.append(f"{name}: no vendor register, field or vector of that name")
    for name in NOT_IN_DFP:
        if name not in defs:
            bad.append(f"NOT_IN_DFP lists {name}, which pic32mk_regs.h no longer defines")
    return bad


def test_every_define_matches_the_vendor_facts() -> None:
    bad = mismatches()
    assert not bad, "\n".join(bad)


def test_interrupt_descriptors_belong_to_their_vectors() -> None:
    f, vals = _facts(), _values()
    src = BSP_C.read_text()
    for desc, vector in DESCRIPTORS.items():
        m = re.search(rf"static const irq_t {desc} = IRQ_DESC\((\w+), (\w+), (\w+), (\w+)\);", src)
        assert m, desc
        w, p, o, s = m.groups()  # expanded as the IRQ_DESC macro of bsp_pic32.c does
        ifs, iec, ipc, off = (
            vals[f"PIC32_{r}"] for r in (f"IFS{w}", f"IEC{w}", f"IPC{p}", f"OFF{o}")
        )
        flag, enable = vals[f"PIC32_IFS{w}_{s}IF"], vals[f"PIC32_IEC{w}_{s}IE"]
        ipc_field = vals[f"PIC32_IPC{p}_{s}IP"] | vals[f"PIC32_IPC{p}_{s}IS"]
        ip_pos = vals[f"PIC32_IPC{p}_{s}IP_POS"]
        v = f["vectors"][vector]
        word, bit, slot = v // 32, v % 32, v % 4
        assert ifs == f["registers"][f"IFS{word}"], desc
        assert iec == f["registers"][f"IEC{word}"], desc
        assert ipc == f["registers"][f"IPC{v // 4}"], desc
        assert off == f["registers"][f"OFF{v:03d}"] == f["registers"]["OFF000"] + 4 * v, desc
        assert flag == enable == 1 << bit, desc
        assert ip_pos == 8 * slot + 2, desc  # priority bits 2..4 of the source's byte
        assert ipc_field == 0x1F << 8 * slot, desc  # priority and sub-priority, nothing else


def test_adc_accepts_exactly_the_inputs_the_part_has() -> None:
    f, vals = _facts(), _values()
    channels = {int(n[len("ADCDATA") :]) for n in f["adc_data"]}
    assert channels == set(range(28)) | set(range(33, 42)) | set(range(45, 54))
    lo, hi = vals["PIC32_ADCDSTAT1_ARDY_ALL"], vals["PIC32_ADCDSTAT2_ARDY_ALL"]
    accepted = {n for n in range(32) if lo >> n & 1} | {
        n for n in range(32, 64) if hi >> (n - 32) & 1
    }
    assert accepted == channels
    for n in channels:
        addr = vals["PIC32_ADCDATA0"] + vals["PIC32_ADCDATA_STRIDE"] * n
        assert addr == f["adc_data"][f"ADCDATA{n}"], n


def _make(target: str) -> None:
    r = subprocess.run(
        ["make", "--no-print-directory", "-s", target], cwd=ROOT, capture_output=True, text=True
    )
    assert r.returncode == 0, r.stdout + r.stderr


@pytest.fixture(scope="module")
def touched(tmp_path_factory: pytest.TempPathFactory) -> list[tuple[str, int]]:
    """(kind, address) of every register access of the BSP under the host test."""
    _make("build/pic32/test_bsp_host")
    out = tmp_path_factory.mktemp("bsp") / "addresses.txt"
    r = subprocess.run(
        [str(ROOT / "build/pic32/test_bsp_host"), str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 0, r.stdout[-3000:]
    rows = [line.split() for line in out.read_text().splitlines()]
    return [(kind, int(addr, 16)) for kind, addr in rows]


def test_every_touched_address_is_a_vendor_register(touched: list[tuple[str, int]]) -> None:
    f = _facts()
    by_addr = {a: n for n, a in f["registers"].items()} | {a: n for n, a in f["adc_data"].items()}
    kinds = {k for k, _ in touched}
    assert kinds == {"reg", "shadow", "reg16"}, kinds  # the dump covers all three
    for kind, a in touched:
        if kind == "reg":
            assert a in by_addr, f"{a:#010x} is none of the vendor registers in {FACTS.name}"
        elif kind == "shadow":
            base, alias = a & ~0xF, a & 0xF
            assert alias in (4, 8, 12) and base in by_addr, f"{a:#010x}: not a CLR/SET/INV"
            assert by_addr[base] in f["shadows"], f"{by_addr[base]} has no CLR/SET/INV alias"
        else:
            want = f["registers"]["WDTCON"] + f["fields"]["WDTCON_WDTCLRKEY"][0] // 8
            assert a == want, f"16-bit access at {a:#010x}"


def _config_words() -> dict[str, int]:
    """DEVCFG3..0 from the defaults of configuration.data and the settings pic32mk_regs.h names."""
    f, vals = _facts(), _values()
    words = {w: default for w, (_, default) in f["config_words"].items()}
    for field, spec in f["config"].items():
        word = field.split("_")[0]
        chosen = [s for s in spec["values"] if f"PIC32_{field}_{s}" in vals]
        assert len(chosen) <= 1, (field, chosen)
        if chosen:
            words[word] = (words[word] & ~spec["mask"]) | spec["values"][chosen[0]]
    return words


def test_configuration_words_from_configuration_data() -> None:
    words = _config_words()
    assert words == ISSUE_WORDS, {k: hex(v) for k, v in words.items()}
    # The PLL the words select gives the SYSCLK the port assumes (FRC = 8 MHz, datasheet); the
    # factors are read from the vendor's names of the chosen settings (DIV_1, MUL_60, DIV_4).
    vals = _values()

    def factor(field: str) -> int:
        (name,) = [k for k in vals if k.startswith(f"PIC32_DEVCFG2_{field}_")]
        return int(name.rsplit("_", 1)[1])

    idiv, mult, odiv = factor("FPLLIDIV"), factor("FPLLMULT"), factor("FPLLODIV")
    assert "PIC32_DEVCFG2_FPLLICLK_PLL_FRC" in vals  # FRC is the PLL input
    assert "PIC32_DEVCFG1_FNOSC_SPLL" in vals  # the PLL is the system clock
    sysclk = 8_000_000 // idiv * mult // odiv
    assert sysclk == int(_defines()["PIC32_SYSCLK_HZ"].split()[0].rstrip("ul"))


def test_images_carry_the_configuration_words() -> None:
    _make("firmware-pic32")
    f, words = _facts(), _config_words()
    elfs = sorted(FW.glob("pic32mk-*.elf"))
    assert elfs
    for elf in elfs:
        raw = subprocess.run(
            ["mipsel-linux-gnu-objcopy", "-O", "binary", "-j", ".devcfg", str(elf), "/dev/stdout"],
            capture_output=True,
            check=True,
        ).stdout
        got = {
            w: int.from_bytes(raw[a - 0xBFC03FC0 : a - 0xBFC03FC0 + 4], "little")
            for w, (a, _) in f["config_words"].items()
        }
        assert got == words, (elf.name, {k: hex(v) for k, v in got.items()})
