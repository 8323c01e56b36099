"""The disk cache of loop designs (scenarios/design_cache.py): a cached design is the computed
one bit for bit, any change of an input or of the function is a new entry, and a corrupt file
or an unwritable folder only costs the computation."""

from __future__ import annotations

import numpy as np
import pytest

from scenarios import controllers
from scenarios.design_cache import cached_arrays, design_key


def _design(a: np.ndarray) -> dict[str, np.ndarray]:
    return {"x": np.linalg.inv(a), "y": a @ a}


def _other(a: np.ndarray) -> dict[str, np.ndarray]:
    return {"x": a}


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("WNC_DESIGN_CACHE", str(tmp_path / "c"))
    return tmp_path / "c"


def test_cached_equals_computed_and_is_keyed_by_inputs(cache):
    a = np.array([[2.0, 1.0], [0.5, 3.0]]) / 7.0
    calls = []

    def compute(m=a):
        calls.append(1)
        return _design(m)

    first = cached_arrays("t", _design, {"a": a}, compute)
    again = cached_arrays("t", _design, {"a": a}, compute)
    assert len(calls) == 1 and len(list(cache.iterdir())) == 1
    for k in first:
        assert again[k].tobytes() == _design(a)[k].tobytes()  # bit for bit
    b = a.copy()
    b[0, 0] = np.nextafter(b[0, 0], 1.0)  # one ulp
    assert design_key(_design, {"a": b}) != design_key(_design, {"a": a})
    assert design_key(_other, {"a": a}) != design_key(_design, {"a": a})
    assert design_key(_design, {"a": a.reshape(4, 1)}) != design_key(_design, {"a": a})
    cached_arrays("t", _design, {"a": b}, lambda: compute(b))
    assert len(calls) == 2


def test_corrupt_file_and_unwritable_folder(cache, tmp_path, monkeypatch):
    a = np.eye(2) * 3.0
    cached_arrays("t", _design, {"a": a}, lambda: _design(a))
    (entry,) = cache.iterdir()
    entry.write_bytes(b"PK\x03\x04 torn")
    out = cached_arrays("t", _design, {"a": a}, lambda: _design(a))
    assert out["y"].tolist() == [[9.0, 0.0], [0.0, 9.0]]
    blocked = tmp_path / "file"
    blocked.write_text("not a folder")
    monkeypatch.setenv("WNC_DESIGN_CACHE", str(blocked / "sub"))
    out = cached_arrays("t", _design, {"a": a}, lambda: _design(a))
    assert out["y"].tolist() == [[9.0, 0.0], [0.0, 9.0]]


def test_quadrotor_parts_from_cache_equal_the_design(cache):
    """The climb's precompensator read back equals the one computed (sympy), bit for bit."""
    controllers.quadrotor_parts.cache_clear()
    computed = controllers.quadrotor_parts("thesis")
    assert len(list(cache.iterdir())) == 1
    controllers.quadrotor_parts.cache_clear()
    read = controllers.quadrotor_parts("thesis")
    controllers.quadrotor_parts.cache_clear()
    for i in (2, 3, 4):  # K, A_w, B_w
        assert read[i].tobytes() == computed[i].tobytes()
    assert list(read[5]) == list(computed[5]) == [(0, 0), (1, 1)]
    for k in computed[5]:
        for j in (0, 1):
            assert read[5][k][j].tobytes() == computed[5][k][j].tobytes()
