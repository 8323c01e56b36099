"""Docs of the public API (STYLE.md, "numerics like python-control"): in every module of the
product that declares ``__all__``, the docstring Examples run, every public function, class and
method has a docstring, and every parameter of a public function or method appears in it."""

from __future__ import annotations

import doctest
import importlib
import inspect
import pkgutil
from collections.abc import Iterator
from typing import Protocol

import pytest

PACKAGES = ("ground", "emulator", "hil", "plants", "scenarios")
# Generated or build-only modules: no hand-written API to document.
SKIP = ("_generated", "_build", "_cdef", "_app_", "_wnc_core", "derive")


def _modules() -> list[str]:
    names = []
    for pkg in PACKAGES:
        root = importlib.import_module(pkg)
        for info in pkgutil.walk_packages(root.__path__, prefix=f"{pkg}."):
            if not any(part in info.name for part in SKIP):
                names.append(info.name)
    return sorted(names)


MODULES = [m for m in _modules() if hasattr(importlib.import_module(m), "__all__")]


class _AnyProtocol(Protocol):
    pass


# typing gives every Protocol the same placeholder ``__init__(self, *args, **kwargs)``; it is not
# part of the protocol's API (a protocol is not instantiated), so it has nothing to document.
_PROTOCOL_INIT = vars(_AnyProtocol)["__init__"]


def _public(module) -> Iterator[tuple[str, object]]:
    for attr in module.__all__:
        obj = getattr(module, attr)
        if inspect.isfunction(obj):
            yield attr, obj
        elif inspect.isclass(obj) and obj.__module__ == module.__name__:
            yield attr, obj
            for meth_name, meth in vars(obj).items():
                if inspect.isfunction(meth) and not meth_name.startswith("_"):
                    yield f"{attr}.{meth_name}", meth


def test_the_product_has_documented_modules() -> None:
    assert len(MODULES) > 40  # the discovery itself works


@pytest.mark.parametrize("name", MODULES)
def test_examples_run(name: str) -> None:
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.failed == 0


@pytest.mark.parametrize("name", MODULES)
def test_every_public_parameter_is_documented(name: str) -> None:
    module = importlib.import_module(name)
    missing = []
    for qual, obj in _public(module):
        doc = inspect.getdoc(obj) or ""
        if not doc:
            missing.append(f"{qual}: no docstring")
            continue
        if inspect.isclass(obj) and vars(obj).get("__init__", _PROTOCOL_INIT) is _PROTOCOL_INIT:
            continue  # no own __init__, or a protocol's placeholder: nothing to document
        target = obj.__init__ if inspect.isclass(obj) else obj
        try:
            params = inspect.signature(target).parameters
        except (TypeError, ValueError):
            continue
        missing += [f"{qual}({p})" for p in params if p not in ("self", "cls") and p not in doc]
    assert not missing, f"undocumented: {missing}"
