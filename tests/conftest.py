"""Fixtures shared by the test folders: a minimal controller file and a strict JSON parser."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from jsonstrict import loads_strict


@pytest.fixture
def strict_json() -> Callable[[str], Any]:
    """:func:`jsonstrict.loads_strict`: refuses ``NaN``, ``Infinity`` and ``-Infinity``."""
    return loads_strict


@pytest.fixture
def write_controller(tmp_path: Path) -> Callable[..., str]:
    """Writer of a minimal valid controller file (schema of ground.controller.controller_file).

    ``write_controller(K, A=..., tau1_s=..., tau2_s=..., name=..., plant=...)``: single-input loop
    ``x' = A x + B K x(t − τ1 − τ2) + Q ξ`` with ``B = Q = [0, 1]ᵀ``, ``C = [1, 0]``, ``L = I``
    and a trivial realization of G; returns the path as a string. ``plant`` only has to be a
    registered name (``wnc analyze`` refuses an unknown plant); the loop is not that plant's.
    """

    def write(
        K: list[list[float]],
        A: list[list[float]] | None = None,
        tau1_s: float = 0.1,
        tau2_s: float = 0.2,
        rate_hz: float = 100.0,
        name: str = "ctrl.json",
        plant: str = "crane",
    ) -> str:
        data = {
            "format": "wnc-controller",
            "version": 1,
            "plant": plant,
            "trim": {},
            "tau1_s": tau1_s,
            "tau2_s": tau2_s,
            "actuation": "tau1",
            "rate_hz": rate_hz,
            "K": K,
            "G": {"basis_s": [tau1_s, tau2_s], "entries": [[{"den": [1.0], "terms": []}]]},
            "realization": {
                "A": [[-1.0]],
                "B": [[1.0]],
                "outputs": [{"exponents": [0, 0], "C": [[1.0]], "D": [[0.0]]}],
            },
            "linear_model": {
                "A": A if A is not None else [[0.0, 1.0], [0.0, -0.1]],
                "B": [[0.0], [1.0]],
                "C": [[1.0, 0.0]],
                "L": [[1.0, 0.0], [0.0, 1.0]],
                "Q": [[0.0], [1.0]],
            },
            "design": {},
            "achieved": {},
        }
        path = tmp_path / name
        path.write_text(json.dumps(data))
        return str(path)

    return write
