"""Strict JSON for every `wnc ... --json` output: one helper, never NaN or Infinity.

``json.dumps`` writes ``NaN`` and ``Infinity`` by default, which no JSON parser has to accept.
:func:`dumps` converts numpy values, writes a NaN as ``null`` and ±inf as the strings ``"inf"``
/ ``"-inf"`` (an infinite delay margin is a meaningful answer, an absent number is not), and
then serializes with ``allow_nan=False`` so that nothing non-finite can slip through. Commands
that must explain a ``null`` add a ``*_reason`` field next to it. :func:`echo_json` prints one
object on stdout.
"""

from __future__ import annotations

import json
import math
import sys
from typing import Any

__all__ = ["dumps", "echo_json", "plain"]


def plain(value: Any) -> Any:
    """JSON-ready copy of ``value``: numpy to Python, NaN → None, ±inf → ``"inf"``/``"-inf"``.

    Parameters
    ----------
    value : any
        Nested dicts, lists, tuples, numbers, strings, numpy arrays and scalars, paths.

    Returns
    -------
    any

    Examples
    --------
    >>> plain({"a": float("nan"), "b": [1.0, float("-inf")]})
    {'a': None, 'b': [1.0, '-inf']}
    """
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if hasattr(value, "tolist") and not isinstance(value, str):  # numpy array or scalar
        return plain(value.tolist())
    if isinstance(value, complex):
        return [plain(value.real), plain(value.imag)]
    if isinstance(value, float) and not math.isfinite(value):
        return None if math.isnan(value) else ("inf" if value > 0 else "-inf")
    if hasattr(value, "__fspath__"):
        return str(value)
    return value


def dumps(value: Any, **kwargs: Any) -> str:
    """Strict JSON text of ``value`` (see :func:`plain`); ``kwargs`` go to ``json.dumps``.

    Parameters
    ----------
    value : any
    **kwargs
        ``indent`` etc.

    Returns
    -------
    str
    """
    return json.dumps(plain(value), allow_nan=False, **kwargs)


def echo_json(value: Any) -> None:
    """Print ``value`` as one strict JSON object on stdout.

    Parameters
    ----------
    value : any
    """
    sys.stdout.write(dumps(value) + "\n")
    sys.stdout.flush()
