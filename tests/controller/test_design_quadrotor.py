"""Ch. 5–6 quadrotor design checks: pole placement (6.13–6.14), J_d (6.9), delay margins."""

from __future__ import annotations

import numpy as np
import pytest

from ground.controller.delay_margin import delay_margin
from ground.controller.design.quadrotor import (
    QuadrotorDesign,
    SearchSettings,
    char_poly_coefficients,
    place_row,
    target_coefficients,
)

# Thesis §5.4 (ch. 5, trim (1, 0) m/s): metaheuristic result (k2, ρ, δρ) and the resulting k1.
CH5_K2 = [-2.1102, -0.3553, -0.4750, -0.8488, -0.2222, 0.2370]
CH5_RHO, CH5_DRHO = 0.8615, 0.7612
CH5_K1 = [-1.9777, -0.3511, -0.4755, -0.7356, -0.2202, 0.2351]
# Thesis §6.4.2 (trim (1, 0)) and §6.5 (trim (4, 3)): printed K, both rows.
CH6_K_TRIM1 = [
    [0.795026, 0.00664283, -0.666126, 0.418422, -1.48802, 1.50202],
    [0.613156, 0.000427085, -0.665786, 0.266778, -1.48116, 1.49513],
]
CH6_K_TRIM2 = [
    [0.0018, -0.2805, -0.6201, -0.3187, -0.7016, 0.7163],
    [-0.2047, -0.2879, -0.6205, -0.4822, -0.6936, 0.7083],
]


@pytest.fixture(scope="module")
def trim1() -> QuadrotorDesign:
    return QuadrotorDesign(1.0, 0.0)


@pytest.fixture(scope="module")
def trim2() -> QuadrotorDesign:
    return QuadrotorDesign(4.0, 3.0)


def test_target_coefficients_match_printed_alpha_d() -> None:
    # Independent closed forms: α_{d,i} printed below eq. 6.14.
    r, d = 0.77, 0.31
    alpha = {
        1: 120 * r * d**5
        + 274 * r**2 * d**4
        + 225 * r**3 * d**3
        + 85 * r**4 * d**2
        + 15 * r**5 * d
        + r**6,
        2: 120 * d**5
        + 548 * r * d**4
        + 675 * r**2 * d**3
        + 340 * r**3 * d**2
        + 75 * r**4 * d
        + 6 * r**5,
        3: 274 * d**4 + 675 * r * d**3 + 510 * r**2 * d**2 + 150 * r**3 * d + 15 * r**4,
        4: 225 * d**3 + 340 * r * d**2 + 150 * r**2 * d + 20 * r**3,
        5: 85 * d**2 + 75 * r * d + 15 * r**2,
        6: 15 * d + 6 * r,
    }
    c = target_coefficients(r, d)[0]
    # c = [1, α_{d,6}, α_{d,5}, …, α_{d,1}] (highest power first)
    np.testing.assert_allclose(c[1:], [alpha[i] for i in range(6, 0, -1)], rtol=1e-13)


def test_ch5_pole_placement_reproduces_printed_k1(trim1: QuadrotorDesign) -> None:
    K = trim1.gains([[*CH5_K2, CH5_RHO, CH5_DRHO]])[0]
    np.testing.assert_array_equal(K[1], CH5_K2)
    # READING.md: reproduces to 3 decimals (printed values are rounded to 4).
    np.testing.assert_allclose(K[0], CH5_K1, atol=5e-4)
    # Independent check of the placement on the polynomial (not the ill-conditioned poles):
    # numpy's eigenvalue-based np.poly of the delay-free closed loop. Tolerance 1e-7: the
    # open-loop coefficients of A + b2 k2 are ~10³ times the target's constant term, and
    # b ≈ 280 scales k1, so double precision leaves ~1e-9 relative on the smallest
    # coefficient (measured 7e-9).
    closed = trim1.loop.A + trim1.loop.B @ K
    target = target_coefficients(CH5_RHO, CH5_DRHO)[0]
    np.testing.assert_allclose(np.poly(closed), target, rtol=1e-7)
    np.testing.assert_allclose(char_poly_coefficients(closed), target, rtol=1e-7)


def test_place_row_general_shape() -> None:
    # Second row placed instead of the first, random controllable system; check by np.poly.
    rng = np.random.default_rng(3)
    A, B = rng.standard_normal((4, 4)), rng.standard_normal((4, 2))
    K = rng.standard_normal((2, 4))
    target = np.poly([-1.0, -2.0, -3.0, -4.0])
    K2 = place_row(A, B, K, target, row=1)
    np.testing.assert_array_equal(K2[0], K[0])
    np.testing.assert_allclose(np.poly(A + B @ K2), target, rtol=1e-9, atol=1e-9)


def test_ch6_J_d_at_trim1(trim1: QuadrotorDesign) -> None:
    K = np.array(CH6_K_TRIM1)
    # Thesis §6.4.2: J_d = 0.192425 at τ1 + τ2 = 0.3 s (tolerance 1e-4, the brief).
    J_single = trim1.loop.disturbance_norm_single(K, 0.3)
    assert J_single == pytest.approx(0.192425, abs=1e-4)
    # Two evaluation paths (Woodbury + batched golden vs direct solves + scalar golden).
    J_batched, w_peak = trim1.loop.disturbance_norm(K, 0.3)
    assert J_batched[0] == pytest.approx(J_single, rel=1e-9)
    # READING.md: the peak sits at ω → 0; there H_Ξ(0) = −C(A + BK)⁻¹Q.
    assert w_peak[0] < 1e-3
    H0 = -trim1.loop.C @ np.linalg.solve(trim1.loop.A + trim1.loop.B @ K, trim1.loop.Q)
    assert np.abs(H0).max() == pytest.approx(J_single, rel=1e-6)


@pytest.mark.parametrize(
    ("fixture", "K", "thesis_margin"),
    [("trim1", CH6_K_TRIM1, 0.395371), ("trim2", CH6_K_TRIM2, 0.307299)],
)
def test_ch6_delay_margins_agree_across_methods(
    request: pytest.FixtureRequest, fixture: str, K: list, thesis_margin: float
) -> None:
    design: QuadrotorDesign = request.getfixturevalue(fixture)
    K = np.array(K)
    report = design.loop.margin(K)
    sweep = design.loop.margin_sweep(K)[0]
    # The brief: the two methods agree to 1e-6 s; the sweep used in the search agrees too.
    assert abs(report.kronecker_s - report.spectral_s) < 1e-6
    assert abs(report.kronecker_s - sweep) < 1e-6
    # READING.md: the printed margins do not reproduce from the rounded K; ours differ by
    # more than rounding would explain (documented in docs/reproduction.md).
    assert abs(report.kronecker_s - thesis_margin) > 1e-2
    # At the margin a root is on the imaginary axis (independent residual check).
    w, t = report.omega_rad_s, report.kronecker_s
    M = 1j * w * np.eye(6) - design.loop.A - np.exp(-1j * w * t) * design.loop.B @ K
    sv = np.linalg.svd(M, compute_uv=False)
    assert sv[-1] < 1e-9 * sv[0]


def test_cost_marks_infeasible_candidates(trim1: QuadrotorDesign) -> None:
    params = np.array(
        [
            [*CH5_K2, CH5_RHO, CH5_DRHO],
            [*CH5_K2, -0.5, CH5_DRHO],  # ρ ≤ 0: infeasible by definition (§6.3.2)
        ]
    )
    J = trim1.cost(params, tau_s=0.3, tau_max_s=0.3)
    assert np.isinf(J[1])
    K = trim1.gains(params[:1])[0]
    margin = delay_margin(trim1.loop.A, trim1.loop.B @ K)  # exact (Kronecker)
    if margin > 0.3:
        assert J[0] == pytest.approx(trim1.loop.disturbance_norm_single(K, 0.3), rel=1e-9)
    else:
        assert np.isinf(J[0])


def test_bounded_search_returns_a_verified_design(trim1: QuadrotorDesign) -> None:
    # A short §6.3.2 run in a box around a feasible point; the result is verified with the
    # exact margin methods (the search itself uses the loop-eigenvalue sweep).
    center = np.array([0.6, 0.0, -0.66, 0.27, -1.48, 1.49, 0.77, 0.05])
    settings = SearchSettings(
        center=tuple(center),
        half_width=tuple(0.05 * np.abs(center) + 0.01),
        n_loop=5,
        n_rep=3,
        n_total=60,
    )
    report = trim1.search(settings, rng=1, progress=False, batch_size=64)
    assert report.stop_reason in ("budget", "converged", "early_stop")
    assert np.isfinite(report.cost)
    K = trim1.gains(report.x[None])[0]
    assert delay_margin(trim1.loop.A, trim1.loop.B @ K) > 0.3
    assert report.cost == pytest.approx(trim1.loop.disturbance_norm_single(K, 0.3), rel=1e-8)


def test_non_normal_loop_crossing_at_tiny_delay(trim1: QuadrotorDesign) -> None:
    # A candidate of the §6.4.2 initial box (seed 5) whose placed closed loop is extremely
    # non-normal (eigenvector condition ~6e10, KB has an eigenvalue +27): a root crosses at
    # τ ≈ 1e-7 s. The Kronecker pencil cannot resolve z = e^{−jωτ} ≈ 1 there; the frequency
    # sweep and the spectral scan see it: the earlier, confirmed crossing is reported with a
    # warning that the Kronecker method missed it (issue 14: never a silent pick).
    params = [
        -1.1164690204783865, 1.4551146581055145, 1.5495631862167327, -1.248198912189094,
        -0.5104619675229558, -0.020514776251460365, 0.1341282365582379, 0.01830669641069993,
    ]  # fmt: skip
    K = trim1.gains([params])[0]
    report = trim1.loop.margin(K)
    assert report.margin_s < 1e-5
    assert [w.code for w in report.warnings] == ["method_missed_crossing"]
    assert trim1.loop.margin_sweep(K)[0] < 1e-5
    assert np.isinf(trim1.cost([params])[0])  # infeasible for the search
    # Independent check: at τ = 1e-6 s a root is in the right half-plane (Newton on det M).
    s, _, ok = trim1.loop.closed_loop_dde(K, 1e-6).newton_polish(0.2628j)
    assert ok and s.real > 0.0


def test_sweep_screening_matches_exact_margins_on_random_candidates(
    trim1: QuadrotorDesign,
) -> None:
    # The fast sweep used by the search vs the exact margin (min of Kronecker and spectral) on
    # candidates of the §6.4.2 initial box, including large gains whose crossing bound
    # ω_b = ‖A‖ + ‖K‖‖B‖ lies beyond the default grid (swept on the grid extension).
    rng = np.random.default_rng(0)
    s = SearchSettings()
    P = np.array(s.center) + np.array(s.half_width) * rng.uniform(-1, 1, (400, 8))
    P = P[(P[:, 6] > 0) & (P[:, 7] > 0)]
    K = trim1.gains(P)
    omega_b = np.linalg.norm(trim1.loop.A, 2) + 280.19 * np.linalg.norm(K, 2, axis=(1, 2))
    far = np.flatnonzero(omega_b > trim1.loop.omega_grid[-1])[:3]
    near = np.flatnonzero(omega_b <= trim1.loop.omega_grid[-1])[:5]
    assert far.size == 3
    idx = np.concatenate([far, near])
    sweep = trim1.loop.margin_sweep(K[idx])
    for k, i in enumerate(idx):
        exact = trim1.loop.margin(K[i]).margin_s
        assert abs(min(exact, 10.0) - min(sweep[k], 10.0)) < 1e-6
