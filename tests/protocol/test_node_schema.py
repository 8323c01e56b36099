"""Node descriptions are checked against one schema before any header, DBC or link is made.

Issue 15: ``slot_s = 0``, ``tick_hz = 0``, a misspelt key, a wrong type or a PIC32 ADC channel
without a data register still generated a firmware header (``SLOT_TICKS 0ul``). Each bad
description here is refused with one sentence naming the file and the key.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from ground.protocol.node_config import ADC_CHANNELS, CONFIG_DIR, load_node_config

GOOD = (CONFIG_DIR / "crane.toml").read_text()


@pytest.mark.parametrize(
    ("old", "new", "needle"),
    [
        ("slot_s = 0.01", "slot_s = 0", "link.slot_s must be in (0, 10]"),
        ("slot_s = 0.01", "slot_s = nan", "link.slot_s must be in (0, 10]"),
        ("slot_s = 0.01", 'slot_s = "10 ms"', "link.slot_s must be a number"),
        ("tick_hz = 250000", "tick_hz = 0", "firmware.tick_hz must be in [1,"),
        ("tick_hz = 250000", "tick_hz = 2.5e5", "firmware.tick_hz must be an integer"),
        ("repeats = 2", "repeats = 1", "link.repeats must be in [2, 255]"),
        ("repeats = 2", "repeat = 2", "unknown key 'repeat'"),
        ("adc_channel = 0", "adc_channel = 30", "no ADC data register on the PIC32MK"),
        ("adc_channel = 0", "adc_channel = 43", "no ADC data register on the PIC32MK"),
        ("adc_channel = 0", "adc_channel = -1", "adc_channel must be in [0, 53]"),
        ("sysid = 1", "sysid = true", "firmware.sysid must be an integer"),
        ('plant = "crane"', 'plant = ""', "plant must be a non-empty string"),
        ("[link]", "[link\n", "not valid TOML"),
    ],
)
def test_bad_description_is_refused(tmp_path: Path, old: str, new: str, needle: str) -> None:
    assert old in GOOD
    bad = tmp_path / "bad.toml"
    bad.write_text(GOOD.replace(old, new, 1))
    with pytest.raises(ValueError) as err:
        load_node_config(bad)
    assert needle in str(err.value) and str(bad) in str(err.value)


def test_the_generator_prints_one_error_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(GOOD.replace("slot_s = 0.01", "slot_s = 0", 1))
    out = tmp_path / "h.h"
    proc = subprocess.run(
        [sys.executable, "-m", "ground.protocol.node_config", "header", str(bad), str(out)],
        capture_output=True, text=True,
    )  # fmt: skip
    assert proc.returncode == 1 and not out.exists()
    assert proc.stderr.strip().splitlines() == [
        f"error: {bad}: link.slot_s must be in (0, 10], got 0"
    ]


def test_pic32_channel_list_is_the_vendor_list() -> None:
    data = (Path(__file__).resolve().parents[1] / "firmware" / "data").joinpath(
        "pic32mk1024mcm100_dfp.txt"
    )
    section = data.read_text().split("## adc_data", 1)[1].split("##", 1)[0]
    vendor = {int(w[7:]) for w in section.split() if w.startswith("ADCDATA") and w[7:].isdigit()}
    assert vendor == set(ADC_CHANNELS)


def test_the_shipped_descriptions_pass() -> None:
    for path in sorted(CONFIG_DIR.glob("*.toml")):
        plant = load_node_config(path).plant
        # a node is named after its plant, or plant-variant (bench6x3-grouped: issue 16)
        assert path.stem == plant or path.stem.startswith(plant + "-"), path
