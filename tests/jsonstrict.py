"""The one JSON parser of the test suite: standard JSON only (issue 15).

Python's ``json.loads`` accepts ``NaN``, ``Infinity`` and ``-Infinity``, which are not JSON: a
command that printed them would pass a test and break every other consumer (``jq``, a browser,
a Rust or Go client). Every test that parses JSON (a command's ``--json`` output, a
``metrics.json`` a run wrote, a bus payload) goes through :func:`loads_strict` or
:func:`load_strict`; ``tests/test_json_strict.py`` fails on a test file that calls ``json.load``
or ``json.loads`` itself.

Importable from every test folder as ``from jsonstrict import loads_strict``: pytest puts
``tests/`` on ``sys.path`` for ``tests/conftest.py`` (rootdir conftest, prepend import mode).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

__all__ = ["NonStandardJSONError", "load_strict", "loads_strict"]


class NonStandardJSONError(ValueError):
    """Raised for ``NaN``, ``Infinity`` or ``-Infinity`` in a JSON text."""


def _refuse(name: str) -> None:
    raise NonStandardJSONError(f"non-standard JSON constant {name} (NaN/Infinity are not JSON)")


def loads_strict(text: str | bytes | bytearray) -> Any:
    """``json.loads`` that refuses ``NaN``, ``Infinity`` and ``-Infinity``.

    Parameters
    ----------
    text : str or bytes
        One JSON document.

    Returns
    -------
    any
        The parsed value.

    Raises
    ------
    NonStandardJSONError
        For a non-standard constant.
    json.JSONDecodeError
        For any other invalid JSON.

    Examples
    --------
    >>> loads_strict('{"a": [1, null, "inf"]}')
    {'a': [1, None, 'inf']}
    >>> loads_strict('{"a": NaN}')
    Traceback (most recent call last):
    ...
    jsonstrict.NonStandardJSONError: non-standard JSON constant NaN (NaN/Infinity are not JSON)
    """
    return json.loads(text, parse_constant=_refuse)


def load_strict(path: str | Path) -> Any:
    """:func:`loads_strict` of a file's text (UTF-8).

    Parameters
    ----------
    path : path-like

    Returns
    -------
    any
    """
    return loads_strict(Path(path).read_text(encoding="utf-8"))
