"""Symbolic Euler–Lagrange derivation of the tower crane (thesis §3.2.1, eq. 3.1) and codegen.

The printed ``E(x)`` and ``f(x, w)`` of §3.2.1 are unreadable after OCR, so the model is derived
here from the geometry that fits every readable fragment (READING.md, chapter 3):

* the arm frame is rotated by ``q1`` about the vertical mast; the trolley runs along the arm at
  radius ``q2``; the arm's centre of mass is at ``lc`` from the axis;
* the payload hangs at distance ``q5`` (cable length) below the trolley at
  ``q5·(−sin q4, sin q3·cos q4, −cos q3·cos q4)`` in (radial, tangential, up) arm coordinates;
* the payload's orientation is ``Rz(q1)·Rx(q3)·Ry(q4)`` with isotropic inertia ``J5``, so its
  angular velocity is ``q̇1·e_z + q̇3·Rz e_x + q̇4·Rz Rx e_y`` and ``y1 = q̇1 + sin q3·q̇4``;
* the potential is ``m5·g·(h0 − q5·cos q3·cos q4)`` (arm and trolley move horizontally);
* the approximate PIDs (READING.md): ``χ̇_i1 = χ_i2``, ``χ̇_i2 = e_i − γ_i χ_i2`` with
  ``e = (w1 − x6, w2 − x2, w3 − x5)`` and actuator effort
  ``u_i = (f_P + γ f_D) e_i + f_I γ χ_i1 + (f_I − γ² f_D) χ_i2``, a torque on ``q1`` and forces on
  ``q2`` and ``q5``.  The transfer function ``u/e`` is ``f_P + f_I/s + f_D γ s/(s + γ)``.
* the disturbance ``xi`` (not in the thesis, added for the co-simulation) is three generalized
  forces added to the actuator efforts: torque on ``q1`` [N m], forces on ``q2`` and ``q5`` [N].

The state is ``x = (q1..q5, q̇1..q̇5, χ11, χ12, χ21, χ22, χ31, χ32)`` and the model is
``E(x) ẋ = f(x, w, xi)`` with ``E = diag(I5, M(q), I6)``.  Kinetic energy is written in the
rotating arm frame (velocity ``ṙ + q̇1 e_z × r``), so ``q1`` does not appear: it is a cyclic
coordinate.  :func:`inertial_kinetic_energy` gives the same energy from inertial coordinates, the
independent check of the kinematics used by the tests.

``main()`` writes ``_generated.py``: plain numpy code, vectorized over a leading batch axis, for
``E``, ``f``, their analytic Jacobians, ``r(x)`` (performance outputs), ``ψ = L x`` and their
Jacobians.  sympy is used without ``simplify`` (slow); common subexpressions are shared by ``cse``.
Run it with ``make crane-codegen``.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import sympy as sp

__all__ = [
    "GAIN_NAMES",
    "PARAM_NAMES",
    "CraneSymbolic",
    "derive",
    "generate_c_source",
    "generate_source",
    "inertial_kinetic_energy",
    "main",
]

GENERATED_PATH = Path(__file__).resolve().parent / "_generated.py"
#: The C right-hand side (``make crane-codegen`` writes it; ``plants.crane._build`` compiles it).
GENERATED_C_PATH = Path(__file__).resolve().parent / "_rhs.c"

#: Physical parameters read by the generated code (keys of ``data/crane.toml``).
PARAM_NAMES: tuple[str, ...] = ("m1", "m2", "m5", "J1", "J2", "J5", "h0", "g", "lc")
#: PID gains read by the generated code (computed by :mod:`plants.crane.gains`).
GAIN_NAMES: tuple[str, ...] = tuple(
    f"{k}{i}" for i in (1, 2, 3) for k in ("fP", "fI", "fD", "gamma")
)


@dataclass(frozen=True)
class CraneSymbolic:
    """The symbolic crane model.

    Attributes
    ----------
    x, w, xi, v : sympy.Matrix
        State (16), PID commands (3), disturbance (3), and a free 16-vector ``v`` used to form
        the directional derivative of ``E``.
    params : dict of str to sympy.Symbol
        Physical parameters and PID gains, by name.
    E : sympy.Matrix
        16×16 "mass" matrix of eq. 3.1.
    f : sympy.Matrix
        16-vector right-hand side of eq. 3.1 (``E ẋ = f``).
    r : sympy.Matrix
        Performance outputs ``y = r(x)`` (§3.2.1).
    psi : sympy.Matrix
        Measured outputs ``ψ = L x`` (§3.2.1).
    kinetic, potential : sympy.Expr
        Kinetic and potential energy (rotating-frame form).
    omega_payload : sympy.Matrix
        Payload angular velocity in arm coordinates.
    """

    x: sp.Matrix
    w: sp.Matrix
    xi: sp.Matrix
    v: sp.Matrix
    params: dict[str, sp.Symbol]
    E: sp.Matrix
    f: sp.Matrix
    r: sp.Matrix
    psi: sp.Matrix
    kinetic: sp.Expr
    potential: sp.Expr
    omega_payload: sp.Matrix


def _rot_x(a: sp.Expr) -> sp.Matrix:
    return sp.Matrix([[1, 0, 0], [0, sp.cos(a), -sp.sin(a)], [0, sp.sin(a), sp.cos(a)]])


def _rot_y(a: sp.Expr) -> sp.Matrix:
    return sp.Matrix([[sp.cos(a), 0, sp.sin(a)], [0, 1, 0], [-sp.sin(a), 0, sp.cos(a)]])


def _rot_z(a: sp.Expr) -> sp.Matrix:
    return sp.Matrix([[sp.cos(a), -sp.sin(a), 0], [sp.sin(a), sp.cos(a), 0], [0, 0, 1]])


def _symbols() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix, sp.Matrix, dict[str, sp.Symbol]]:
    x = sp.Matrix(sp.symbols("x1:17", real=True))
    w = sp.Matrix(sp.symbols("w1:4", real=True))
    xi = sp.Matrix(sp.symbols("xi1:4", real=True))
    v = sp.Matrix(sp.symbols("v1:17", real=True))
    params = {name: sp.Symbol(name, positive=True) for name in PARAM_NAMES}
    params.update({name: sp.Symbol(name, real=True) for name in GAIN_NAMES})
    return x, w, xi, v, params


def _payload_offset(q: sp.Matrix) -> sp.Matrix:
    """Payload position relative to the trolley, arm coordinates (radial, tangential, up)."""
    q3, q4, q5 = q[2], q[3], q[4]
    return q5 * sp.Matrix([-sp.sin(q4), sp.sin(q3) * sp.cos(q4), -sp.cos(q3) * sp.cos(q4)])


def inertial_kinetic_energy(q: sp.Matrix, qd: sp.Matrix, params: dict[str, sp.Symbol]) -> sp.Expr:
    """Kinetic energy from inertial positions ``Rz(q1)·r`` and ``Ω = Ṙ Rᵀ`` (independent check).

    Parameters
    ----------
    q, qd : sympy.Matrix
        Generalized coordinates ``q1..q5`` and their rates.
    params : dict
        Parameter symbols (``m1``, ``m2``, ``m5``, ``J1``, ``J2``, ``J5``, ``lc``, ``h0``).

    Returns
    -------
    sympy.Expr
        Not simplified; compare numerically with :attr:`CraneSymbolic.kinetic`.
    """
    p = params
    rz = _rot_z(q[0])
    trolley = rz * sp.Matrix([q[1], 0, p["h0"]])
    payload = rz * (sp.Matrix([q[1], 0, p["h0"]]) + _payload_offset(q))

    def rate(expr: sp.Matrix) -> sp.Matrix:
        return expr.jacobian(q) * qd

    rot = rz * _rot_x(q[2]) * _rot_y(q[3])
    rot_dot = sp.Matrix(3, 3, lambda i, j: (sp.Matrix([rot[i, j]]).jacobian(q) * qd)[0])
    big_omega = rot_dot * rot.T  # skew-symmetric, inertial angular velocity of the payload
    omega = sp.Matrix([big_omega[2, 1], big_omega[0, 2], big_omega[1, 0]])
    v2, v5 = rate(trolley), rate(payload)
    return (
        (p["J1"] + p["lc"] ** 2 * p["m1"] + p["J2"]) * qd[0] ** 2 / 2
        + p["m2"] * v2.dot(v2) / 2
        + p["m5"] * v5.dot(v5) / 2
        + p["J5"] * omega.dot(omega) / 2
    )


def derive() -> CraneSymbolic:
    """Derive ``E(x)``, ``f(x, w, xi)``, ``r(x)`` and ``ψ(x)`` by Euler–Lagrange (§3.2.1).

    Returns
    -------
    CraneSymbolic

    Notes
    -----
    Lagrange's equations ``d/dt ∂T/∂q̇ − ∂T/∂q + ∂V/∂q = Q`` with momenta ``p = ∂T/∂q̇`` are
    written as ``M(q) q̈ = Q − (∂p/∂q) q̇ + ∂T/∂q − ∂V/∂q`` where ``M = ∂²T/∂q̇²``.
    """
    x, w, xi, v, p = _symbols()
    q, qd, chi = x[0:5, 0], x[5:10, 0], x[10:16, 0]
    q1d, q2 = qd[0], q[1]
    ez = sp.Matrix([0, 0, 1])

    # Rotating arm frame: inertial velocity of a point at arm coordinates r is ṙ + q̇1 e_z × r.
    r_trolley = sp.Matrix([q2, 0, p["h0"]])
    r_payload = r_trolley + _payload_offset(q)
    v_trolley = r_trolley.jacobian(q) * qd + (q1d * ez).cross(r_trolley)
    v_payload = r_payload.jacobian(q) * qd + (q1d * ez).cross(r_payload)
    omega = q1d * ez + qd[2] * sp.Matrix([1, 0, 0]) + qd[3] * _rot_x(q[2]) * sp.Matrix([0, 1, 0])

    kinetic = (
        (p["J1"] + p["lc"] ** 2 * p["m1"] + p["J2"]) * q1d**2 / 2
        + p["m2"] * v_trolley.dot(v_trolley) / 2
        + p["m5"] * v_payload.dot(v_payload) / 2
        + p["J5"] * omega.dot(omega) / 2
    )
    kinetic = sp.expand(kinetic)
    potential = p["m5"] * p["g"] * (p["h0"] - q[4] * sp.cos(q[2]) * sp.cos(q[3]))

    # Approximate PIDs (READING.md): states (χ_i1, χ_i2), errors e_i, actuator efforts u_i.
    errors = [w[0] - qd[0], w[1] - q2, w[2] - q[4]]
    efforts = []
    pid_rows = []
    for i, e in enumerate(errors, start=1):
        fp, fi, fd, gam = (p[f"{k}{i}"] for k in ("fP", "fI", "fD", "gamma"))
        c1, c2 = chi[2 * (i - 1)], chi[2 * (i - 1) + 1]
        efforts.append((fp + gam * fd) * e + fi * gam * c1 + (fi - gam**2 * fd) * c2)
        pid_rows += [c2, e - gam * c2]
    u1, u2, u5 = efforts[0] + xi[0], efforts[1] + xi[1], efforts[2] + xi[2]
    generalized_force = sp.Matrix([u1, u2, 0, 0, u5])

    momenta = sp.Matrix([kinetic]).jacobian(qd).T
    mass = momenta.jacobian(qd)
    dT_dq = sp.Matrix([kinetic]).jacobian(q).T
    dV_dq = sp.Matrix([potential]).jacobian(q).T
    mech = generalized_force - momenta.jacobian(q) * qd + dT_dq - dV_dq

    E = sp.eye(16)
    E[5:10, 5:10] = mass
    f = sp.Matrix([*qd, *mech, *pid_rows])

    y1 = qd[0] + sp.sin(q[2]) * qd[3]
    horizontal = r_payload[0:2, 0]
    y2 = sp.sqrt(horizontal.dot(horizontal))
    y3 = r_payload[2]
    r = sp.Matrix([y1, y2, y3])
    psi = sp.Matrix([x[1], x[4], x[5], x[6], x[9]])
    return CraneSymbolic(x, w, xi, v, p, E, f, r, psi, kinetic, potential, omega)


# ------------------------------------------------------------------------------------------
# Code generation. Hand-written because sympy's lambdify produces per-call closures that are
# neither committed, reviewable text nor batched matrices; this emitter writes plain numpy.


def _emit_function(
    name: str,
    args: str,
    doc: str,
    shape: tuple[int, ...],
    entries: list[tuple[tuple[int, ...], sp.Expr]],
    used: list[sp.Symbol],
    params: dict[str, sp.Symbol],
) -> str:
    printer = sp.printing.numpy.NumPyPrinter(
        {"fully_qualified_modules": True, "allow_unknown_functions": False}
    )
    nonzero = [(idx, e) for idx, e in entries if e != 0]
    replacements, reduced = sp.cse([e for _, e in nonzero], symbols=sp.numbered_symbols("t"))
    lines = [f"def {name}({args}) -> Array:", f'    """{doc}"""']
    body_symbols = set().union(*(e.free_symbols for _, e in nonzero)) if nonzero else set()
    for _, e in replacements:
        body_symbols |= e.free_symbols
    for s in used:
        if s in body_symbols:
            lines.append(f"    {s.name} = {_source_of(s.name)}")
    for pname, psym in params.items():
        if psym in body_symbols:
            lines.append(f'    {pname} = p["{pname}"]')
    lines.append(f"    out = numpy.zeros((x.shape[0], {', '.join(map(str, shape))}))")
    for sym, e in replacements:
        lines.append(f"    {sym} = {printer.doprint(e)}")
    for (idx, _), e in zip(nonzero, reduced, strict=True):
        index = ", ".join(map(str, idx))
        lines.append(f"    out[:, {index}] = {printer.doprint(e)}")
    lines.append("    return out")
    return "\n".join(lines) + "\n"


def _source_of(name: str) -> str:
    """Column of a batched argument that holds symbol ``name`` (``x3`` → ``x[:, 2]``)."""
    for prefix in ("xi", "x", "w", "v"):
        if name.startswith(prefix) and name[len(prefix) :].isdigit():
            return f"{prefix}[:, {int(name[len(prefix) :]) - 1}]"
    raise ValueError(name)


def _matrix_entries(m: sp.Matrix) -> list[tuple[tuple[int, ...], sp.Expr]]:
    return [((i, j), m[i, j]) for i in range(m.rows) for j in range(m.cols)]


def _vector_entries(m: sp.Matrix) -> list[tuple[tuple[int, ...], sp.Expr]]:
    return [((i,), m[i]) for i in range(m.rows)]


HEADER = '''"""Generated by ``make crane-codegen`` (plants/crane/derive.py): do not edit.

Plain numpy code for the tower crane model ``E(x) ẋ = f(x, w, xi)`` of thesis eq. 3.1, derived
by Euler–Lagrange in :mod:`plants.crane.derive`.  Every function takes batched arrays
(leading batch axis): ``x`` (B, 16), ``w`` (B, 3), ``xi`` (B, 3), ``v`` (B, 16), and ``p``, a
mapping with the physical parameters of ``data/crane.toml`` and the PID gains
``fP1, fI1, fD1, gamma1, …`` (see :mod:`plants.crane.gains`).
"""

# ruff: noqa: E501
# fmt: off

from __future__ import annotations

from collections.abc import Mapping

import numpy
from numpy.typing import NDArray

__all__ = [
    "forcing",
    "forcing_jacobian_w",
    "forcing_jacobian_x",
    "forcing_jacobian_xi",
    "mass_matrix",
    "mass_matrix_directional",
    "measured",
    "measured_jacobian",
    "outputs",
    "outputs_jacobian",
]

Array = NDArray[numpy.float64]

'''


def generate_source(model: CraneSymbolic | None = None) -> str:
    """Return the text of ``_generated.py`` for ``model`` (derived if not given).

    Parameters
    ----------
    model : CraneSymbolic, optional

    Returns
    -------
    str
        Python source.
    """
    m = model or derive()
    x, w, xi, v = list(m.x), list(m.w), list(m.xi), list(m.v)
    state_args = "x: Array, p: Mapping[str, float]"
    full_args = "x: Array, w: Array, xi: Array, p: Mapping[str, float]"
    e_dir = (m.E * m.v).jacobian(m.x)
    specs = [
        ("mass_matrix", state_args, "E(x), shape (B, 16, 16).", (16, 16), _matrix_entries(m.E)),
        (
            "mass_matrix_directional",
            "x: Array, v: Array, p: Mapping[str, float]",
            "N[b, i, k] = sum_j ∂E_ij/∂x_k · v_j, shape (B, 16, 16).",
            (16, 16),
            _matrix_entries(e_dir),
        ),
        ("forcing", full_args, "f(x, w, xi), shape (B, 16).", (16,), _vector_entries(m.f)),
        (
            "forcing_jacobian_x",
            full_args,
            "∂f/∂x, shape (B, 16, 16).",
            (16, 16),
            _matrix_entries(m.f.jacobian(m.x)),
        ),
        (
            "forcing_jacobian_w",
            full_args,
            "∂f/∂w, shape (B, 16, 3).",
            (16, 3),
            _matrix_entries(m.f.jacobian(m.w)),
        ),
        (
            "forcing_jacobian_xi",
            full_args,
            "∂f/∂xi, shape (B, 16, 3).",
            (16, 3),
            _matrix_entries(m.f.jacobian(m.xi)),
        ),
        ("outputs", state_args, "y = r(x), shape (B, 3).", (3,), _vector_entries(m.r)),
        (
            "outputs_jacobian",
            state_args,
            "∂r/∂x, shape (B, 3, 16).",
            (3, 16),
            _matrix_entries(m.r.jacobian(m.x)),
        ),
        ("measured", state_args, "ψ = L x, shape (B, 5).", (5,), _vector_entries(m.psi)),
        (
            "measured_jacobian",
            state_args,
            "L = ∂ψ/∂x, shape (B, 5, 16).",
            (5, 16),
            _matrix_entries(m.psi.jacobian(m.x)),
        ),
    ]
    parts = [HEADER]
    for name, args, doc, shape, entries in specs:
        parts.append(_emit_function(name, args, doc, shape, entries, x + w + xi + v, m.params))
    return "\n\n".join(parts).replace("\n\n\n\n", "\n\n\n")

C_HEADER = """/* Generated by `make crane-codegen` (plants/crane/derive.py): do not edit.
 *
 * The tower crane's right-hand side xdot = E(x)^-1 f(x, w, xi) of thesis eq. 3.1 in C99, from
 * the same sympy derivation as _generated.py (sympy's C99 code printer after cse). Compiled into
 * plants.crane._crane_c by plants/crane/_build.py (make build) and called through cffi by
 * plants.crane.fast for one state at a time, where numpy's per-call overhead dominated.
 *
 * E = diag(I5, M(q), I6) (derive.py), so only the 5 x 5 block M of the velocities is solved,
 * by Cholesky (M is the kinetic-energy Hessian: symmetric positive definite).
 */

#include <math.h>
#include <stddef.h>

#define CRANE_N_PARAMS %(n_params)d

/* Name of parameter i of p[] (0 <= i < CRANE_N_PARAMS), NULL outside that range. */
const char *crane_param_name(int i);

/* xdot = E(x)^-1 f(x, w, xi).
 * Pre: x[16], w[3], xi[3], p[CRANE_N_PARAMS] (order of crane_param_name), xdot[16] writable;
 *      no aliasing of xdot with the inputs.
 * Returns 0, or -1 if M(q) is not positive definite or not finite (xdot then unspecified).
 * Cost: fixed (no loops over data), no allocation, re-entrant. */
int crane_xdot(const double *x, const double *w, const double *xi, const double *p,
               double *xdot);

static const char *const crane_param_names[CRANE_N_PARAMS] = {%(names)s};

const char *crane_param_name(int i)
{
    return (i >= 0 && i < CRANE_N_PARAMS) ? crane_param_names[i] : NULL;
}
"""

C_SOLVE = """
    /* Cholesky M = L L^T (lower triangle of M used), then L L^T a = b. */
    double L[5][5] = {{0.0}};
    for (int j = 0; j < 5; ++j) {
        double d = M[j][j];
        for (int k = 0; k < j; ++k) {
            d -= L[j][k] * L[j][k];
        }
        if (!(d > 0.0) || !isfinite(d)) {
            return -1;
        }
        L[j][j] = sqrt(d);
        for (int i = j + 1; i < 5; ++i) {
            double s = M[i][j];
            for (int k = 0; k < j; ++k) {
                s -= L[i][k] * L[j][k];
            }
            L[i][j] = s / L[j][j];
        }
    }
    double y[5];
    for (int i = 0; i < 5; ++i) {
        double s = b[i];
        for (int k = 0; k < i; ++k) {
            s -= L[i][k] * y[k];
        }
        y[i] = s / L[i][i];
    }
    for (int i = 4; i >= 0; --i) {
        double s = y[i];
        for (int k = i + 1; k < 5; ++k) {
            s -= L[k][i] * xdot[5 + k];
        }
        xdot[5 + i] = s / L[i][i];
    }
    return 0;
}
"""


def generate_c_source(model: CraneSymbolic | None = None) -> str:
    """Return the text of ``_rhs.c``: ``crane_xdot`` (``ẋ = E⁻¹ f``) for ``model``.

    Parameters
    ----------
    model : CraneSymbolic, optional
        Derived if not given.

    Returns
    -------
    str
        C99 source (sympy's ``C99CodePrinter``, subexpressions shared by ``cse``).
    """
    m = model or derive()
    names = [*PARAM_NAMES, *GAIN_NAMES]
    if set(names) != set(m.params):
        raise ValueError("the parameter list of the C code differs from the model's")
    from sympy.printing.c import C99CodePrinter

    printer = C99CodePrinter()
    mass = [((i, j), m.E[5 + i, 5 + j]) for i in range(5) for j in range(i + 1)]
    forcing = [((i,), m.f[i]) for i in range(16)]
    exprs = [e for _, e in mass] + [e for _, e in forcing]
    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("t"))
    used = set().union(*(e.free_symbols for e in reduced))
    for _, e in replacements:
        used |= e.free_symbols
    lines = [
        C_HEADER % {"n_params": len(names), "names": ", ".join(f'"{n}"' for n in names)},
        "int crane_xdot(const double *x, const double *w, const double *xi, const double *p,",
        "               double *xdot)",
        "{",
    ]
    for sym in [*m.x, *m.w, *m.xi]:
        if sym in used:
            lines.append(f"    const double {sym.name} = {_c_source_of(sym.name)};")
    for i, name in enumerate(names):
        if m.params[name] in used:
            lines.append(f"    const double {name} = p[{i}];")
    for sym, e in replacements:
        lines.append(f"    const double {sym} = {printer.doprint(e)};")
    lines.append("    double M[5][5];")
    lines.append("    double b[5];")
    for ((i, j), _), e in zip(mass, reduced[: len(mass)], strict=True):
        lines.append(f"    M[{i}][{j}] = {printer.doprint(e)};")
    for ((i,), _), e in zip(forcing, reduced[len(mass) :], strict=True):
        target = f"b[{i - 5}]" if 5 <= i < 10 else f"xdot[{i}]"
        lines.append(f"    {target} = {printer.doprint(e)};")
    return "\n".join(lines) + "\n" + C_SOLVE


def _c_source_of(name: str) -> str:
    """Element of a C argument array that holds symbol ``name`` (``x3`` → ``x[2]``)."""
    for prefix in ("xi", "x", "w"):
        if name.startswith(prefix) and name[len(prefix) :].isdigit():
            return f"{prefix}[{int(name[len(prefix) :]) - 1}]"
    raise ValueError(name)


def main(argv: list[str] | None = None) -> int:
    """Write ``_generated.py`` and ``_rhs.c`` (or into the folder given as the only argument)."""
    args = sys.argv[1:] if argv is None else argv
    folder = Path(args[0]) if args else GENERATED_PATH.parent
    model = derive()
    for target, text in (
        (folder / GENERATED_PATH.name, generate_source(model)),
        (folder / GENERATED_C_PATH.name, generate_c_source(model)),
    ):
        target.write_text(text)
        print(f"wrote {target}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
