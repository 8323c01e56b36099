"""Tower crane (thesis ch. 3): every readable number of §3.2.1–3.2.3 against the model.

Reference values are transcribed from ``thesis.md`` with their section; each tolerance is half a
unit of the last printed digit unless stated.  Where the thesis does not reproduce, the test
asserts what is true and the comment says why (see also docs/reproduction.md).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from plants.crane import Crane
from plants.crane import _generated as gen
from plants.crane.gains import pid_gains, subsystem_polynomials
from plants.params import load_params

PARAMS = load_params("crane")

# §3.2.3, "the inner controller coefficients are computed to be" (printed digits).
PRINTED_GAINS = {
    "fP1": "431.01",
    "fI1": "2570.35",
    "fD1": "-8.13227",
    "gamma1": "53",
    "fP2": "97.476",
    "fI2": "121.22",
    "fD2": "23.5511",
    "gamma2": "35.2",
    "fP3": "1095.58",
    "fI3": "4617.42",
    "fD3": "80.3857",
    "gamma3": "83.1",
}


def _half_ulp(printed: str) -> float:
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return 0.5 * 10.0**-decimals


def _matches_printed(value: float, printed: str) -> bool:
    return abs(value - float(printed)) <= _half_ulp(printed) * (1 + 1e-9)


@pytest.fixture(scope="module")
def crane() -> Crane:
    return Crane()


@pytest.fixture(scope="module")
def op(crane: Crane):
    return crane.trim()


@pytest.mark.parametrize("name", [k for k in PRINTED_GAINS if k[-1] in "12"])
def test_gains_of_subsystems_1_and_2_match_printed_digits(name: str) -> None:
    # λ formulas of §3.2.1 with the parameters of §3.2.3 (data/crane.toml).
    gains = pid_gains(PARAMS)
    assert _matches_printed(gains[name], PRINTED_GAINS[name]), (name, gains[name])


@pytest.mark.parametrize("name", ["fP3", "fI3", "fD3", "gamma3"])
def test_gains_of_subsystem_3_match_printed_digits_only_with_m5_pi(name: str) -> None:
    # READING.md: the printed subsystem-3 gains imply m5 = π, not the printed 3.1415.
    with_pi = pid_gains(PARAMS.replace(m5=np.pi))
    assert _matches_printed(with_pi[name], PRINTED_GAINS[name]), (name, with_pi[name])


def test_printed_m5_does_not_reproduce_subsystem_3_gains() -> None:
    printed_m5 = pid_gains(PARAMS)
    assert PARAMS["m5"] == 3.1415  # the data file keeps the printed value (with a note)
    misses = [
        k for k in ("fP3", "fI3", "fD3") if not _matches_printed(printed_m5[k], PRINTED_GAINS[k])
    ]
    assert misses == ["fP3", "fI3", "fD3"]


def test_gains_place_the_lambda_polynomials_of_the_isolated_loops() -> None:
    # Independent of the printed formulas: close each loop (plant 1/(J s) or 1/(m s²) with the
    # PID u/e = fP + fI/s + fD γ s/(s+γ)) and compare with p_i(s) of §3.2.1.
    gains = pid_gains(PARAMS)
    polys = subsystem_polynomials(PARAMS, gains)
    expected = [
        [1.0] + [PARAMS[f"lambda_{j}_1"] for j in (2, 1, 0)],
        [1.0] + [PARAMS[f"lambda_{j}_2"] for j in (3, 2, 1, 0)],
        [1.0] + [PARAMS[f"lambda_{j}_3"] for j in (3, 2, 1, 0)],
    ]
    for got, want in zip(polys, expected, strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-12)
    # "increase the properness" of loop 1: the direct feedthrough fP1 + γ1 fD1 vanishes.
    assert abs(gains["fP1"] + gains["gamma1"] * gains["fD1"]) < 1e-9 * gains["fP1"]


def test_nominal_x4_solves_eq_3_2_and_matches_printed(op) -> None:
    # Independent: eq. 3.2 solved on its own (not through the model's q4 row).
    g, omega, x2, x5 = PARAMS["g"], PARAMS["omega_nominal"], 0.5, 0.5

    def eq32(a: float) -> float:
        return g * np.sin(a) + omega**2 * np.cos(a) * (x2 - x5 * np.sin(a))

    root = brentq(eq32, -0.5, 0.5, xtol=1e-16)
    assert abs(op.x[3] - root) < 1e-14
    assert abs(op.x[3] - (-0.00125918)) < 1e-8  # §3.2.3: x̄4 = −0.00125918 rad


def test_nominal_outputs(op) -> None:
    x4 = op.x[3]
    assert abs(op.y[0] - np.pi / 20) < 1e-15  # §3.2.3: ȳ1 = π/20
    assert abs(op.y[1] - (0.5 - 0.5 * np.sin(x4))) < 1e-15  # §3.2.2: ȳ2 = x2* − x5* s(x̄4)
    assert _matches_printed(op.y[1], "0.5006")  # §3.2.3: ȳ2 = 0.5006 m
    # §3.2.2 formula ȳ3 = h0 − x5* c(x̄4) holds, but its printed value 2.05016 m (§3.2.3) does
    # not follow from it: h0 − x5*·cos x̄4 = 2.0500004 m. Does not reproduce (READING.md).
    assert abs(op.y[2] - (PARAMS["h0"] - 0.5 * np.cos(x4))) < 1e-15
    assert abs(op.y[2] - 2.0500004) < 1e-7
    assert not _matches_printed(op.y[2], "2.05016")


def test_nominal_pid_states_against_printed_formulas(crane: Crane, op) -> None:
    # §3.2.2 prints x̄13 = −(m2+m5) x2* ω²/(fI2 γ2), x̄15 = −m5 g/(fI3 γ3); they drop the
    # payload's offset (terms in sin x̄4 ~ 1e-3), so agreement is to 1e-3 relative; §3.2.3 then
    # lists both as 0 (contradiction, READING.md). Exact values from the trim equations:
    k = crane.gains
    p = PARAMS
    omega, x2, x5, s4, c4 = p["omega_nominal"], 0.5, 0.5, np.sin(op.x[3]), np.cos(op.x[3])
    x13 = -(omega**2) * (p["m2"] * x2 + p["m5"] * (x2 - x5 * s4)) / (k["fI2"] * k["gamma2"])
    x15 = p["m5"] * (omega**2 * s4 * (x2 - x5 * s4) - p["g"] * c4) / (k["fI3"] * k["gamma3"])
    np.testing.assert_allclose(op.x[[12, 14]], [x13, x15], rtol=1e-12)
    printed13 = -(p["m2"] + p["m5"]) * x2 * omega**2 / (k["fI2"] * k["gamma2"])
    printed15 = -p["m5"] * p["g"] / (k["fI3"] * k["gamma3"])
    np.testing.assert_allclose(op.x[[12, 14]], [printed13, printed15], rtol=1e-3)
    expected_zero = np.delete(op.x, [0, 1, 3, 4, 5, 12, 14])
    assert np.all(expected_zero == 0.0)


def _tilde(crane: Crane, op):
    """Ẽ, Ã, B̃ of §3.2.2 (A = Ẽ⁻¹Ã): E and the linearized right-hand side at the trim."""
    p = crane._p
    x, w, xi = op.x[None], op.u[None], op.xi[None]
    xdot = crane.f(op.x, op.u, op.xi)[None]
    E = gen.mass_matrix(x, p)[0]
    A = gen.forcing_jacobian_x(x, w, xi, p)[0] - gen.mass_matrix_directional(x, xdot, p)[0]
    B = gen.forcing_jacobian_w(x, w, xi, p)[0]
    return E, A, B


def _symbols(crane: Crane, op) -> dict[str, float]:
    p, k = PARAMS, crane.gains
    return {
        "J1": p["J1"], "J2": p["J2"], "J5": p["J5"], "lc": p["lc"], "m1": p["m1"],
        "m2": p["m2"], "m5": p["m5"], "g": p["g"], "w": p["omega_nominal"],
        "x2": 0.5, "x5": 0.5, "s4": np.sin(op.x[3]), "c4": np.cos(op.x[3]), **k,
    }  # fmt: skip


# Readable nonzero entries of Ẽ (§3.2.2), 1-based (row, col) as printed.  OCR turned some
# indices into others; where the printed label is impossible we give the entry it must be.
E_TILDE = {
    (6, 6): "J1 + J2 + J5 + lc**2*m1 + x5*s4*(x5*s4 - 2*x2)*m5 + x2**2*(m2 + m5)",
    (6, 8): "x5*c4*(x2 - x5*s4)*m5",
    (7, 7): "m2 + m5",
    (7, 9): "-x5*c4*m5",
    (7, 10): "-s4*m5",
    (8, 6): "x5*c4*(x2 - x5*s4)*m5",  # printed as ẽ_{5,8}
    (8, 8): "J5 + x5**2*c4**2*m5",  # printed as ẽ_{5,8} (second one)
    (9, 7): "-x5*c4*m5",
    (9, 9): "J5 + x5**2*m5",
    (10, 7): "-s4*m5",
    (10, 10): "m5",
}

# Readable entries of Ã (§3.2.2). Relabelled ones: printed index in the comment.
A_TILDE = {
    (7, 2): "w**2*(m2 + m5) - gamma2*fD2 - fP2",
    (9, 2): "-x5*w**2*c4*m5",
    (10, 2): "-w**2*s4*m5",
    (14, 2): "-1",
    (8, 3): "x5*c4*(x5*w**2*c4 - g)*m5",
    (7, 4): "-x5*w**2*c4*m5",
    (7, 5): "-w**2*s4*m5",  # printed as the second "ã_{10,5} = −ω² s m5" (row 10 impossible)
    (9, 5): "(w**2*c4*(2*x5*s4 - x2) - g*s4)*m5",  # printed ã_{0,5}
    (16, 5): "-1",
    (1, 6): "1",
    (6, 6): "-gamma1*fD1 - fP1",  # = 0 by the properness design of PID 1
    (7, 6): "2*w*(x2*(m2 + m5) - x5*s4*m5)",
    (9, 6): "2*x5*w*c4*(x5*s4 - x2)*m5",  # printed ã_{0,6}
    (10, 6): "2*w*s4*(x5*s4 - x2)*m5",
    (12, 6): "-1",
    (2, 7): "1",
    (8, 7): "-2*x5*w*c4*m5",  # printed ã_{13,6} (row 13 is χ̇21 = χ22: impossible)
    (6, 9): "2*x5*w*c4*(x2 - x5*s4)*m5",
    (8, 10): "2*x5*w*s4*m5",  # printed ã_{6,7}; our ã_{6,7} = −ã_{7,6} (gyroscopic)
    (9, 8): "-w*(J5 + 2*x5**2*c4**2*m5)",  # printed ã_{8,9} = −ω(J5 + 2 x5 c m5): squares lost
    (5, 10): "1",
    (4, 9): "1",
}
# Not matched, printed as "ã_{10,5} = ω² s m5": ours is ã_{10,5} = ω² s² m5 − γ3 fD3 − fP3
# (−7775.4); no entry of Ã equals +ω² s4 m5 (only −ω² s4 m5, above). Garbled.


@pytest.mark.parametrize(("ij", "expr"), list(E_TILDE.items()))
def test_readable_e_tilde_entries(crane: Crane, op, ij, expr) -> None:
    E, _, _ = _tilde(crane, op)
    want = eval(expr, {}, _symbols(crane, op))  # transcribed formula, §3.2.2
    assert E[ij[0] - 1, ij[1] - 1] == pytest.approx(want, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize(("ij", "expr"), list(A_TILDE.items()))
def test_readable_a_tilde_entries(crane: Crane, op, ij, expr) -> None:
    _, A, _ = _tilde(crane, op)
    want = eval(expr, {}, _symbols(crane, op))  # transcribed formula, §3.2.2
    assert A[ij[0] - 1, ij[1] - 1] == pytest.approx(want, rel=1e-10, abs=1e-9)


def test_gyroscopic_entry_a67_is_minus_a76(crane: Crane, op) -> None:
    # The printed ã_{6,7} (2 x5 ω s m5) lacks the −2ω x2 (m2+m5) term that the Coriolis torque on
    # the arm must carry; ours satisfies the gyroscopic skew symmetry ã_{6,7} = −ã_{7,6}.
    _, A, _ = _tilde(crane, op)
    assert A[5, 6] == pytest.approx(-A[6, 5], rel=1e-12)


def test_e_tilde_has_no_other_nonzero_entries(crane: Crane, op) -> None:
    E, _, _ = _tilde(crane, op)
    listed = {(i - 1, j - 1) for i, j in E_TILDE} | {(i, i) for i in range(16)}
    others = [(i + 1, j + 1) for i, j in zip(*np.nonzero(E), strict=True) if (i, j) not in listed]
    assert others == []


def test_c_matrix_entries(crane: Crane, op) -> None:
    # §3.2.2: c_{1,6}=1, c_{2,2}=1, c_{2,4}=−x5* c, c_{2,5}=−s, c_{3,4}=x5* s, c_{3,5}=−c.
    C = crane.linearize(op).C
    s4, c4 = np.sin(op.x[3]), np.cos(op.x[3])
    want = np.zeros((3, 16))
    want[0, 5], want[1, 1], want[1, 3], want[1, 4] = 1.0, 1.0, -0.5 * c4, -s4
    want[2, 3], want[2, 4] = 0.5 * s4, -c4
    np.testing.assert_allclose(C, want, rtol=1e-12, atol=1e-15)


def test_measured_matrix(crane: Crane, op) -> None:
    # §3.2.1: l_{1,2} = l_{2,5} = l_{3,6} = l_{4,7} = l_{5,10} = 1.
    want = np.zeros((5, 16))
    want[[0, 1, 2, 3, 4], [1, 4, 5, 6, 9]] = 1.0
    np.testing.assert_array_equal(crane.linearize(op).L, want)


def test_eigenstructure(crane: Crane, op) -> None:
    # READING.md: one zero eigenvalue (q1 cyclic), a very lightly damped tangential swing mode;
    # the rest stable.  Check the zero column and the swing mode ζ < 0.01 at ω_n ≈ √(g/x5*).
    A = crane.linearize(op).A
    assert np.all(A[:, 0] == 0.0)
    ev = np.linalg.eigvals(A)
    ev = ev[np.argsort(np.abs(ev))]
    assert abs(ev[0]) < 1e-9
    assert np.all(ev[1:].real < 0)
    swing = ev[np.argmin(np.abs(np.abs(ev) - np.sqrt(PARAMS["g"] / 0.5)) + (ev.imag <= 0))]
    zeta = -swing.real / abs(swing)
    assert 0 < zeta < 0.01
