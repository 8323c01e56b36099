"""The C core's version macros reach Python, and the core holds no platform code.

- ``CORE_VERSION`` / ``CORE_VERSION_STRING`` of the binding equal the three integers written in
  ``firmware/core/wnc_common.h`` (read here from the header text, not from the binding), and
  ``firmware/core/API_CHANGES.md`` names that version;
- no core source or header tests a platform macro (``__AVR__``, ``__mips__``, ...): platform
  choices are hooks in ``wnc_config.h`` set by a port's config header (``firmware/avr/``).
"""

from __future__ import annotations

import re
from pathlib import Path

from ground.protocol.core import CORE_VERSION, CORE_VERSION_STRING

CORE = Path(__file__).resolve().parents[2] / "firmware" / "core"


def test_version_macros_reach_python() -> None:
    text = (CORE / "wnc_common.h").read_text()
    written = tuple(
        int(m) for m in re.findall(r"^#define WNC_VERSION_(?:MAJOR|MINOR|PATCH) (\d+)$", text, re.M)
    )
    assert len(written) == 3
    assert CORE_VERSION == written
    assert CORE_VERSION_STRING == "{}.{}.{}".format(*written)
    assert f"version {CORE_VERSION_STRING}" in (CORE / "API_CHANGES.md").read_text()


def test_core_has_no_platform_code() -> None:
    platform = re.compile(r"__(?:AVR|avr|mips|MIPS|PIC32|x86_64|i386|arm|ARM|aarch64)\w*__")
    hits = [
        f"{path.name}:{n}"
        for path in sorted(CORE.glob("*.[ch]"))
        for n, line in enumerate(path.read_text().splitlines(), 1)
        if platform.search(line)
    ]
    assert hits == []
