"""Every JSON a test parses goes through ``tests/jsonstrict.py`` (strict JSON, issue 15).

A test that calls ``json.loads`` itself would accept ``NaN`` / ``Infinity`` in a command's
output; this meta-test reads every test module (ast, so strings and comments do not count) and
names each such call, so a new test cannot slip back.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
from jsonstrict import NonStandardJSONError, load_strict, loads_strict

TESTS = Path(__file__).resolve().parent
#: The helper itself is the one place that may call the standard parser.
_ALLOWED = {TESTS / "jsonstrict.py"}
_PARSERS = {"load", "loads"}


def lax_json_calls(source: str) -> list[int]:
    """Line numbers of ``json.load(s)`` calls and ``from json import load(s)`` in ``source``."""
    lines: list[int] = []
    for node in ast.walk(ast.parse(source)):
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr in _PARSERS
            and isinstance(node.func.value, ast.Name)
            and node.func.value.id == "json"
        ):
            lines.append(node.lineno)
        elif isinstance(node, ast.ImportFrom) and node.module == "json":
            if any(alias.name in _PARSERS for alias in node.names):
                lines.append(node.lineno)
    return sorted(lines)


def _test_modules() -> list[Path]:
    files = {*TESTS.rglob("test_*.py"), *TESTS.rglob("conftest.py"), *TESTS.glob("*.py")}
    return sorted(p for p in files if p not in _ALLOWED and "__pycache__" not in p.parts)


def test_no_test_parses_json_without_the_strict_helper() -> None:
    offenders = [
        f"{p.relative_to(TESTS.parent)}:{line}"
        for p in _test_modules()
        for line in lax_json_calls(p.read_text(encoding="utf-8"))
    ]
    assert not offenders, "use jsonstrict.loads_strict / load_strict: " + ", ".join(offenders)


def test_the_scan_finds_each_form() -> None:
    src = (
        "import json\nfrom json import loads\n"
        "a = json.loads('1')\nb = json.load(open('x'))\nc = json.dumps(1)\n"
        "d = loads_strict('1')  # json.loads in a comment\ne = 'json.loads(x)'\n"
    )
    assert lax_json_calls(src) == [2, 3, 4]


@pytest.mark.parametrize("text", ['{"a": NaN}', "[Infinity]", '{"b": [-Infinity]}'])
def test_strict_parser_refuses_non_standard_constants(text: str) -> None:
    with pytest.raises(NonStandardJSONError):
        loads_strict(text)


def test_strict_parser_reads_standard_json(tmp_path: Path) -> None:
    path = tmp_path / "m.json"
    path.write_text('{"margin_s": "inf", "rms": null, "n": [1, 2.5e-3]}')
    assert load_strict(path) == {"margin_s": "inf", "rms": None, "n": [1, 2.5e-3]}
    with pytest.raises(ValueError):
        loads_strict("{'single': 'quotes'}")
