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
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
WNC = str(Path(sys.executable).with_name("wnc"))

#: Command prefix → (action, reason). "skip": needs hardware; "append ARGS": appended;
#: "grid N": every ``--grid name=a:b:n`` shrunk to N points; "after PREFIX": the README command
#: starting with PREFIX (adapted too) runs first in the same folder (it makes this one's input).
ADAPT: dict[str, tuple[str, str]] = {
    "wnc hil run": ("skip", "needs a board on a serial port"),
    "wnc sim ": (
        "append --duration 1",
        "the thesis run takes minutes",
    ),
    "wnc hil sim ": ("append --duration 1", "simavr lockstep at full length takes minutes"),
    "wnc sweep quadrotor-climb": (
        "grid 2 append --set duration_s=0.5 --workers 1",
        "441 thesis-length co-simulations take hours",
    ),
    "wnc sweep plot": ("after wnc sweep quadrotor-climb", "it plots that sweep's store"),
}
#: Repository folders a command may read by a relative path, as in a fresh clone (read only).
SOURCE_DIRS = ("scenarios", "firmware")


def adapted(command: str) -> list[str]:
    """The command's arguments after its :data:`ADAPT` rule (``pytest.skip`` for "skip")."""
    args = shlex.split(command)
    for prefix, (action, reason) in ADAPT.items():
        if not command.startswith(prefix) or action.startswith("after "):
            continue
        if action == "skip":
            pytest.skip(reason)
        words = action.split()
        if words[0] == "grid":
            n = words[1]
            args = [
                re.sub(r":\d+$", f":{n}", a) if "=" in a and a.count(":") == 2 else a for a in args
            ]
            words = words[2:]
        if words and words[0] == "append":
            args += words[1:]
    return args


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
    args = adapted(command)
    (tmp_path / "build").mkdir()
    (tmp_path / "build" / "firmware").symlink_to(ROOT / "build" / "firmware")
    for name in SOURCE_DIRS:
        (tmp_path / name).symlink_to(ROOT / name)
    # The link key a fresh clone's `make build` made; `wnc keys new` must make its own.
    key = tmp_path / "keys" / "link.key"
    key.parent.mkdir(mode=0o700)
    if not command.startswith("wnc keys new"):
        shutil.copy2(ROOT / "keys" / "link.key", key)
    env = {**os.environ, "COLUMNS": "120", "WNC_KEY_FILE": str(key)}
    for prefix, (action, _) in ADAPT.items():
        if command.startswith(prefix) and action.startswith("after "):
            first = next(c for c in COMMANDS if c.startswith(action[len("after ") :]))
            pre = subprocess.run(
                [WNC, *adapted(first)[1:]],
                cwd=tmp_path,
                capture_output=True,
                text=True,
                timeout=600,
                env=env,
            )
            assert pre.returncode == 0, f"{first}\n{pre.stdout}\n{pre.stderr}"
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
