"""Shared fixtures of the protocol tests: the shared frame vectors."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from jsonstrict import loads_strict

VECTORS = Path(__file__).resolve().parents[1] / "vectors" / "frames.json"


@pytest.fixture(scope="session")
def vectors() -> dict[str, Any]:
    """The committed vectors of tests/vectors/frames.json (made by make_vectors.py)."""
    return loads_strict(VECTORS.read_text())
