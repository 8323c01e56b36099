"""Units in `wnc ... --help` survive the rich renderer: a bracketed "[s]" or "[m]" in a typer
help text is read as console markup and silently dropped, so the options' help says "in s"."""

from __future__ import annotations

import re
from pathlib import Path

CLI = Path(__file__).resolve().parents[1] / "ground" / "cli"


def test_no_bracketed_unit_in_cli_help_texts() -> None:
    # A bracketed word without spaces, e.g. [s], [m], [rad/s]: rich takes it for a style tag.
    tag = re.compile(r'help=(?:f?"[^"]*|\'[^\']*)\[[^\]\s]+\]')
    offenders = [
        f"{p.name}:{i + 1}: {line.strip()}"
        for p in sorted(CLI.glob("*.py"))
        for i, line in enumerate(p.read_text().splitlines())
        if tag.search(line)
    ]
    assert not offenders, offenders
