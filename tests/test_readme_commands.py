"""The `wnc ...` commands of README.md's code blocks run as written (issue 15).

Each command is taken from the README (continuation lines joined, comments dropped) and run with
the installed ``wnc`` in a scratch folder laid out like a fresh clone after ``make build``: the
built firmware images are linked in (``build/firmware``), nothing else of ``build/`` or ``out/``
exists, so a command that needs a folder it does not create fails here as it would for a user
(``wnc design crane --out build/controllers/crane.json`` did). Two kinds of command are adapted,
each with its reason in :data:`ADAPT`: a command that needs hardware is skipped, and the thesis
scenarios get ``--duration 1`` (their full runs take minutes; the grammar and outputs are what
this test checks, the results are checked by the scenario tests).
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
WNC = str(Path(sys.executable).with_name("wnc"))

#: Command prefix → (action, reason). "skip": needs hardware; "append ARGS": appended.
ADAPT: dict[str, tuple[str, str]] = {
    "wnc hil run": ("skip", "needs a board on a serial port"),
    "wnc sim ": (
        "append --duration 1",
        "the thesis run takes minutes",
    ),
    "wnc hil sim ": ("append --duration 1", "simavr lockstep at full length takes minutes"),
}


def readme_commands(text: str) -> list[str]:
    """`wnc ...` command lines of the README's fenced code blocks, continuations joined."""
    out: list[str] = []
    for block in re.findall(r"```[a-z]*\n(.*?)```", text, flags=re.S):
        joined = re.sub(r"\\\n\s*", " ", block)
        for line in joined.splitlines():
            cmd = line.split("  #", 1)[0].strip()
            if cmd.startswith("wnc "):
                out.append(cmd)
    return out


COMMANDS = readme_commands((ROOT / "README.md").read_text())


def test_the_readme_has_wnc_commands() -> None:
    assert len(COMMANDS) >= 6
    assert any(c.startswith("wnc design crane --out build/controllers/") for c in COMMANDS)


@pytest.mark.parametrize("command", COMMANDS, ids=[c[:50] for c in COMMANDS])
def test_readme_command_runs(command: str, tmp_path: Path, strict_json) -> None:
    args = shlex.split(command)
    for prefix, (action, reason) in ADAPT.items():
        if command.startswith(prefix):
            if action == "skip":
                pytest.skip(reason)
            args += action.split()[1:]
    (tmp_path / "build").mkdir()
    (tmp_path / "build" / "firmware").symlink_to(ROOT / "build" / "firmware")
    env = {**os.environ, "COLUMNS": "120"}
    proc = subprocess.run(
        [WNC, *args[1:]], cwd=tmp_path, capture_output=True, text=True, timeout=600, env=env
    )
    assert proc.returncode == 0, f"{command}\n{proc.stdout}\n{proc.stderr}"
    assert "Traceback" not in proc.stderr
    if "--json" in args:
        strict_json(proc.stdout)
    if "--out" in args:
        target = tmp_path / args[args.index("--out") + 1]
        assert target.exists(), target
