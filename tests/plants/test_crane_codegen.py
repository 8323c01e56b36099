"""The committed generated crane code equals a fresh sympy derivation; kinematics cross-checked.

One derivation per test session (module fixture, ~2 s): no other crane test imports sympy.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from plants.crane import derive

GENERATED = Path(derive.__file__).with_name("_generated.py")


@pytest.fixture(scope="module")
def model() -> derive.CraneSymbolic:
    return derive.derive()


def test_committed_code_is_the_regenerated_code(model: derive.CraneSymbolic) -> None:
    # Regenerate with `make crane-codegen` if this fails after a change of derive.py.
    assert derive.generate_source(model) == GENERATED.read_text()


def test_committed_c_code_is_the_regenerated_code(model: derive.CraneSymbolic) -> None:
    # The C right-hand side (plants/crane/_rhs.c) comes from the same derivation.
    assert derive.generate_c_source(model) == derive.GENERATED_C_PATH.read_text()


def _numeric_params(rng: np.random.Generator, model: derive.CraneSymbolic) -> dict:
    return {sym: float(rng.uniform(0.5, 3.0)) for sym in model.params.values()}


def test_rotating_frame_energy_equals_inertial_energy(model: derive.CraneSymbolic) -> None:
    # Independent kinematics: positions Rz(q1)·r and angular velocity from Ω = Ṙ Rᵀ.
    q, qd = model.x[0:5, 0], model.x[5:10, 0]
    inertial = derive.inertial_kinetic_energy(q, qd, model.params)
    args = [*model.x[0:10], *model.params.values()]
    f_rot = sp.lambdify(args, model.kinetic, "numpy")
    f_in = sp.lambdify(args, inertial, "numpy")
    rng = np.random.default_rng(7)
    for _ in range(5):
        values = [*rng.uniform(-1.0, 1.0, 10), *_numeric_params(rng, model).values()]
        assert f_rot(*values) == pytest.approx(f_in(*values), rel=1e-12)


def test_payload_vertical_rate_is_y1(model: derive.CraneSymbolic) -> None:
    # READING.md: y1 = q̇1 + sin q3 q̇4 is the vertical component of the payload's angular rate.
    assert sp.simplify(model.omega_payload[2] - model.r[0]) == 0


def test_generated_functions_agree_with_lambdified_expressions(model) -> None:
    from plants.crane import _generated as gen

    rng = np.random.default_rng(9)
    pvals = _numeric_params(rng, model)
    p = {sym.name: v for sym, v in pvals.items()}
    x = rng.uniform(-1.0, 1.0, (3, 16))
    w, xi = rng.uniform(-1.0, 1.0, (3, 3)), rng.uniform(-1.0, 1.0, (3, 3))
    args = [*model.x, *model.w, *model.xi, *model.params.values()]
    f_ref = sp.lambdify(args, model.f, "numpy")
    e_ref = sp.lambdify(args, model.E, "numpy")
    for b in range(3):
        vals = [*x[b], *w[b], *xi[b], *pvals.values()]
        np.testing.assert_allclose(
            gen.forcing(x[b : b + 1], w[b : b + 1], xi[b : b + 1], p)[0],
            np.ravel(f_ref(*vals)),
            rtol=1e-12,
            atol=1e-12,
        )
        np.testing.assert_allclose(
            gen.mass_matrix(x[b : b + 1], p)[0],
            np.array(e_ref(*vals), dtype=float),
            rtol=1e-12,
            atol=1e-12,
        )
