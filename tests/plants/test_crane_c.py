"""The generated C right-hand side of the crane (plants/crane/_rhs.c through cffi) equals the
numpy code of the same derivation to 1e-12, and Crane.f uses it for one state at a time."""

from __future__ import annotations

import numpy as np
import pytest

from plants.crane.model import Crane

#: Relative to max(1, |ẋ|): the C code solves only the 5 x 5 velocity block by Cholesky where
#: numpy solves the whole 16 x 16 E by LU, so the two round differently (seen: ~2e-14).
TOL = 1e-12


@pytest.fixture(scope="module")
def crane() -> Crane:
    return Crane()


def test_extension_is_built_and_used(crane):
    # make build compiles it; without it Crane.f would silently be the slow numpy path.
    assert crane.uses_c


def test_c_equals_numpy_on_random_states(crane):
    op = crane.trim()
    rng = np.random.default_rng(19)
    worst = 0.0
    for _ in range(300):
        x = op.x + rng.normal(0.0, 0.4, 16)
        w = op.u + rng.normal(0.0, 0.3, 3)
        xi = rng.normal(0.0, 2.0, 3)
        c = crane.f(x, w, xi)
        ref = crane.f(x[None], w[None], xi[None])[0]  # batched: numpy
        worst = max(worst, float(np.max(np.abs(c - ref)) / max(1.0, np.max(np.abs(ref)))))
    assert worst <= TOL


def test_c_at_the_trim_is_the_motion(crane):
    # Independent of both codes: at the operating point ẋ = (ω, 0, …, 0) (§3.2.2).
    op = crane.trim()
    xdot = crane.f(op.x, op.u, np.zeros(3))
    expect = np.zeros(16)
    expect[0] = op.u[0]
    assert np.max(np.abs(xdot - expect)) <= 1e-9


def test_refused_state_falls_back_to_numpy(crane):
    x = crane.trim().x.copy()
    x[4] = np.nan  # cable length: M(q) not finite, the C code refuses it
    xdot = crane.f(x, np.zeros(3), np.zeros(3))
    assert xdot.shape == (16,) and np.isnan(xdot).any()
