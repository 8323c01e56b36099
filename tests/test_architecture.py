"""Import directions along the data path (docs/architecture.md, "Who may import whom").

Every product module is parsed (``ast``, nothing is imported or run) and each of its imports of a
product package is checked against :data:`ALLOWED`: the layer of the importing module names the
layers it may use. A new folder must be added to the table (the test fails on a module it cannot
place), so the table stays the whole picture.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: Product packages (top-level folders of the Python product).
PRODUCT = ("plants", "ground", "emulator", "hil", "scenarios")

#: Layer -> layers it may import (its own layer always). A module belongs to the longest layer
#: name that prefixes its dotted name.
ALLOWED: dict[str, set[str]] = {
    "plants": set(),
    "ground.protocol": set(),
    "ground.controller": {"ground.protocol", "plants"},
    "ground.node": {"ground.protocol", "ground.controller"},
    "ground.station": {"ground.protocol", "ground.controller", "ground.node"},
    # the radio bridge opens its serial ports with the protocol layer's opener (the station's)
    "emulator.radio": {"ground.protocol"},
    # the real-time plant side shares the station's serial-port and real-time helpers
    "emulator.node": {"ground.protocol", "ground.node", "ground.station"},
    "emulator.cosim": {
        "emulator.radio",
        "emulator.node",
        "ground.protocol",
        "ground.controller",
        "ground.node",
        "plants",
    },
    "hil": {"emulator.node", "ground.protocol", "ground.node", "plants"},
    "scenarios": {
        "emulator.cosim",
        "emulator.radio",
        "emulator.node",
        "ground.protocol",
        "ground.controller",
        "ground.node",
        "ground.station",
        "plants",
    },
    # parameter sweeps on Dask: the registry's scenarios, radio parameter names, figure style
    "scenarios.sweep": {"scenarios", "emulator.radio", "emulator.cosim"},
    "ground.cli": {"ground", "emulator", "hil", "plants", "scenarios"},
    # the machine check of `make doctor`: standard library only (it runs before the .venv exists)
    "ground.doctor": set(),
    # package markers: their __init__ imports nothing of the product
    "ground": set(),
    "emulator": set(),
}


#: Layers that are only a package's ``__init__`` (a module below them is in a sub-layer).
MARKERS = ("ground", "emulator")


def _layer(module: str) -> str | None:
    """Longest layer of :data:`ALLOWED` that is ``module`` or a dotted prefix of it."""
    best = None
    for name in ALLOWED:
        covers = module == name or (name not in MARKERS and module.startswith(name + "."))
        if covers and (best is None or len(name) > len(best)):
            best = name
    return best


def _within(layer: str, names: set[str]) -> bool:
    return any(layer == n or layer.startswith(n + ".") for n in names)


def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def product_modules(root: Path = ROOT) -> list[Path]:
    """Every ``.py`` file of the product packages (generated and build helpers included)."""
    return sorted(p for pkg in PRODUCT for p in (root / pkg).rglob("*.py"))


def _literal_prefix(arg: ast.expr) -> str:
    """The module a dynamic import names: a string literal, or an f-string's literal head up
    to its last dot (``f"emulator.node._app_{plant}"`` -> ``emulator.node``); else ``""``."""
    if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
        return arg.value
    if isinstance(arg, ast.JoinedStr) and arg.values:
        head = arg.values[0]
        if isinstance(head, ast.Constant) and isinstance(head.value, str):
            return head.value.rpartition(".")[0]
    return ""


def imports_of(path: Path, root: Path = ROOT) -> list[tuple[int, str]]:
    """``(line, module)`` of every import in ``path``, relative ones resolved, at any depth
    (imports inside functions count: they are the easiest place to hide a wrong direction).

    ``__import__`` and ``importlib.import_module`` count with the module their literal names.

    Raises
    ------
    AssertionError
        On a dynamic import of a computed name (one the table cannot see).
    """
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = _module_name(path, root).split(".")
    if path.name != "__init__.py":
        package = package[:-1]
    found: list[tuple[int, str]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                mod = ".".join([*base, node.module] if node.module else base)
            else:
                mod = node.module or ""
            found.append((node.lineno, mod))
            # ``from pkg import sub``: sub may be a module of another layer
            found += [(node.lineno, f"{mod}.{a.name}") for a in node.names if a.name != "*"]
        elif isinstance(node, ast.Call):
            f = node.func
            name = getattr(f, "id", None) or getattr(f, "attr", "")
            if name in ("__import__", "import_module"):
                target = _literal_prefix(node.args[0]) if node.args else ""
                if not target:
                    raise AssertionError(
                        f"{path.relative_to(root)}:{node.lineno}: dynamic import ({name}) of a "
                        "computed name hides an import from the direction check"
                    )
                found.append((node.lineno, target))
    return found


def violations(path: Path, root: Path = ROOT) -> list[str]:
    """One message per import of ``path`` that goes against :data:`ALLOWED`."""
    mod = _module_name(path, root)
    own = _layer(mod)
    rel = path.relative_to(root)
    if own is None:
        return [f"{rel}: module {mod} is in no layer of ALLOWED (add its folder to the table)"]
    out = []
    seen = set()
    for line, target in imports_of(path, root):
        if target.split(".")[0] not in PRODUCT:
            continue
        layer = _layer(target)
        if layer is None or layer == own or _within(layer, ALLOWED[own]) or (line, layer) in seen:
            continue
        seen.add((line, layer))
        allowed = ", ".join(sorted(ALLOWED[own])) or "nothing of the product"
        out.append(f"{rel}:{line}: {own} may not import {target} ({own} may import: {allowed})")
    return out


def test_every_import_follows_the_allowed_directions() -> None:
    problems = [msg for p in product_modules() for msg in violations(p)]
    assert not problems, "imports against docs/architecture.md:\n" + "\n".join(problems)


def _tree(tmp_path: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        f = tmp_path / name
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(text)
    return tmp_path


def test_a_wrong_import_is_reported(tmp_path: Path) -> None:
    """The checker on a made-up tree: hil importing the co-simulation (inside a function), plants
    importing the ground station, a relative import that climbs into another layer."""
    root = _tree(
        tmp_path,
        {
            "hil/probe.py": "def f():\n    from emulator.cosim.engine import Cosim\n    return 1\n",
            "plants/probe.py": "import ground.controller.runtime\n",
            "ground/node/probe.py": "from ..cli import main\n",
            "ground/node/fine.py": "from ground.protocol import core\nfrom . import interface\n",
        },
    )
    msgs = {p.relative_to(root).as_posix(): violations(p, root) for p in product_modules(root)}
    assert msgs["hil/probe.py"] == [
        "hil/probe.py:2: hil may not import emulator.cosim.engine (hil may import: "
        "emulator.node, ground.node, ground.protocol, plants)"
    ]
    assert len(msgs["plants/probe.py"]) == 1
    assert "ground.cli" in msgs["ground/node/probe.py"][0]
    assert msgs["ground/node/fine.py"] == []


def test_a_dynamic_import_is_checked_or_refused(tmp_path: Path) -> None:
    root = _tree(
        tmp_path,
        {
            "hil/probe.py": "m = __import__('emulator.cosim.scenarios')\n",
            "hil/probe2.py": "import importlib\nm = importlib.import_module(name)\n",
        },
    )
    (msg,) = violations(root / "hil" / "probe.py", root)
    assert "hil may not import emulator.cosim.scenarios" in msg
    with pytest.raises(AssertionError, match="computed name"):
        violations(root / "hil" / "probe2.py", root)


def test_a_module_outside_the_table_is_reported(tmp_path: Path) -> None:
    root = _tree(tmp_path, {"emulator/newthing/x.py": "import numpy\n"})
    (msg,) = violations(root / "emulator" / "newthing" / "x.py", root)
    assert "no layer" in msg


def _docs_table() -> list[tuple[str, ...]]:
    text = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    section = text.split("## Registered scenarios", 1)[1]
    rows = [ln for ln in section.splitlines() if ln.startswith("| ") and "---" not in ln]
    return [tuple(c.strip() for c in ln.strip("|").split("|")) for ln in rows[1:]]


def test_the_docs_list_the_registered_scenarios() -> None:
    from scenarios import SCENARIOS

    yes = {True: "yes", False: "no"}
    expected = [(s.name, s.plant, yes[s.board], yes[s.realtime]) for s in SCENARIOS.values()]
    assert _docs_table() == expected


def test_every_scenario_command_in_the_docs_is_registered() -> None:
    import re

    from scenarios import SCENARIOS

    named = set()
    for doc in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        named |= set(re.findall(r"wnc (?:hil )?sim ([a-z][a-z0-9-]+)", doc.read_text()))
    assert named, "the docs name no scenario command"
    assert named <= set(SCENARIOS), named - set(SCENARIOS)
