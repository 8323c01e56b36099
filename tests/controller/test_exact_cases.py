"""Delay-system analysis against exact answers (issue 14): Lambert W, closed-form crossing sets,
the five failures A–E as printed in the issue, and a seeded random campaign.

The Haag–Münz–Allgöwer (2009) paper is not available here, so its example matrices could not be
reconstructed reliably and no values are claimed for them. In their place: the 2 × 2 benchmark
systems such comparisons of delay-stability tests use (Gu, Kharitonov & Chen, *Stability of
Time-Delay Systems*, 2003: the delay-margin example with τ* ≈ 6.1725 and the stability window
(0.10017, 1.7178)), each against a closed form computed here independently of the library, and a
loop with two stability windows (root counting by the crossing directions, Cooke & van den
Driessche 1986), which found a silent wrong answer: the design's stable-window search lost every
window after the first unstable stretch.

The campaign here is small (runtime in `make test`); `make bench-controller-campaign` runs the
same checks on ≥ 2 000 cases (bench/controller/bench_campaign.py, figures in
docs/benchmarks.md).
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import pytest
import scipy.special

from ground.controller.analysis_warnings import MethodDisagreementError, UnstableLoopError
from ground.controller.dde import RetardedDDE
from ground.controller.delay_independent import delay_independent_stability
from ground.controller.delay_loop import DelayedStateFeedback
from ground.controller.delay_margin import (
    crossings_kronecker,
    crossings_sweep,
    delay_margin,
    delay_margin_report,
    spectral_abscissa,
)
from ground.controller.design.crane import stable_delay_windows
from ground.controller.hinf import hinf_norm, system_frequency_grid

#: Lambert W branches used for the exact scalar root sets (the rightmost root is on branch 0,
#: Shinozaki & Mori, Automatica 42, 2006; more are taken to match whole sets).
BRANCHES = range(-40, 41)


def lambert_roots(a: float, b: float, tau: float) -> np.ndarray:
    """Roots of ``s = a + b e^{−sτ}``: ``s = a + W_k(bτe^{−aτ})/τ``, sorted rightmost first."""
    r = np.array(
        [a + scipy.special.lambertw(b * tau * np.exp(-a * tau), k) / tau for k in BRANCHES]
    )
    return r[np.lexsort((-r.imag, -r.real))]


def scalar_margin(a: float, b: float) -> float:
    """Exact margin of ``x' = a x + b x(t − τ)`` (Walton & Marshall 1987).

    ``a + b ≥ 0``: 0; ``|b| ≤ −a``: ∞; else ``ω = √((b − a)(b + a))`` and
    ``τ* = atan2(ω, −a·sign b)/ω`` (atan2 rather than arccos(−a/b): well conditioned when
    ``|b| ≈ |a|``).
    """
    if a + b >= 0.0:
        return 0.0
    if abs(b) <= -a:
        return float("inf")
    omega = np.sqrt((b - a) * (b + a))
    return float(np.arctan2(omega, -a * np.sign(b)) / omega)


def pd_double_integrator_margin(k: float, c: float) -> float:
    """``x'' = −k x(t − τ) − c x'(t − τ)``: ``s² + (cs + k)e^{−sτ} = 0``; at ``s = jω``,
    ``ω⁴ = c²ω² + k²`` and ``ωτ = atan2(cω, k)`` (closed form)."""
    omega = np.sqrt(0.5 * (c * c + np.sqrt(c**4 + 4.0 * k * k)))
    return float(np.arctan2(c * omega, k) / omega)


# ----------------------------------------------------------------------------- failures A–E
def test_failure_a_spectral_abscissa_is_the_rightmost_root() -> None:
    a, b, tau = -1.523681, -0.038553, 6.25907
    exact = lambert_roots(a, b, tau)[0].real  # −0.532816…
    assert exact == pytest.approx(-0.532816, abs=2e-6)  # as printed in the issue
    assert spectral_abscissa([[a]], [[b]], tau, 16) == pytest.approx(exact, abs=1e-10)


def test_failure_a_near_degenerate_long_delay_margin() -> None:
    a, b = -0.1, -0.1000001
    exact = scalar_margin(a, b)
    assert exact == pytest.approx(22204.409145, abs=1e-6)
    m = delay_margin_report([[a]], [[b]])
    assert m.tau_s == pytest.approx(exact, rel=1e-10)
    # The spectral side sees the same crossing: stable just before, unstable just after.
    assert spectral_abscissa([[a]], [[b]], exact * (1 - 1e-4)) < 0.0
    assert spectral_abscissa([[a]], [[b]], exact * (1 + 1e-4)) > 0.0


def test_failure_b_five_rightmost_roots_with_conjugates() -> None:
    a, b, tau = 2.0, -0.5, 0.01
    exact = lambert_roots(a, b, tau)
    got = RetardedDDE([[a]], [([[b]], tau)]).rightmost_roots(5, n_cheb=24)
    assert got.size == 6  # the fifth root's conjugate is kept
    np.testing.assert_allclose(got, exact[:6], rtol=1e-11)
    assert np.min(np.abs(got - (-805.96 + 1360.1j))) < 0.02


def test_failure_c_delay_independent_with_equal_coefficients() -> None:
    # a = b < 0: s + 1 + e^{−sτ} has no root in Re s ≥ 0 for any τ (|b| ≤ −a, a + b ≠ 0).
    r = delay_independent_stability([[-1.0]], [[-1.0]])
    assert r.stable and r.b and r.c
    assert delay_margin([[-1.0]], [[-1.0]]) == np.inf


def test_failure_d_root_exactly_on_the_axis() -> None:
    A0 = [[0.0, 1.0], [-1.0, -1.0]]
    A1 = [[0.0, 0.0], [0.0, -1.0]]
    # det = s² + s + 1 + s e^{−sτ}: s = j at τ = π, touching the axis (|μ(ω)| ≤ 1, = 1 at ω = 1).
    for method in ("kronecker", "sweep"):
        m = delay_margin_report(A0, A1, (method,))
        assert m.tau_s == pytest.approx(np.pi, rel=1e-7)
        assert m.degenerate
        assert any(w.code == "degenerate_crossing" for w in m.warnings)
    # Both crossing-set methods locate the touch at ω = 1.
    assert crossings_kronecker(A0, A1)[0].omega_rad_s == pytest.approx(1.0, abs=1e-7)
    assert crossings_sweep(A0, A1)[0][0].omega_rad_s == pytest.approx(1.0, abs=1e-7)


def test_failure_e_unstable_loop_refused_and_resonance_found() -> None:
    loop = DelayedStateFeedback([[0.0]], [[1.0]], [[1.0]], [[1.0]])
    # x' = −2 x(t − τ) + ξ: margin π/4 < 1.25 s, unstable, norm infinite.
    with pytest.raises(UnstableLoopError):
        loop.disturbance_hinf([[-2.0]], 1.25)
    w0, zeta = 5e3, 0.01

    def H(w: np.ndarray) -> np.ndarray:
        return w0**2 / ((1j * w) ** 2 + 2 * zeta * w0 * 1j * w + w0**2)

    exact = 1.0 / (2 * zeta * np.sqrt(1 - zeta**2))  # resonance peak, closed form
    default = hinf_norm(H)
    assert default.norm < 2.0 and [w.code for w in default.warnings] == ["peak_at_grid_edge"]
    scaled = hinf_norm(H, system_frequency_grid([w0]))
    assert scaled.norm == pytest.approx(exact, rel=1e-9) and not scaled.warnings


# ----------------------------------------------------------------------------- exact cases
@pytest.mark.parametrize(
    ("a", "b", "tau"),
    [(0.0, -1.0, 1.0), (-0.5, -2.0, 0.8), (0.3, -1.2, 0.5), (-1.0, 0.5, 2.0), (-3.0, -40.0, 0.2)],
)
def test_lambert_w_root_sets(a: float, b: float, tau: float) -> None:
    res = RetardedDDE([[a]], [([[b]], tau)]).rightmost(6)
    assert res.certified and res.method == "argument_principle"
    exact = lambert_roots(a, b, tau)[: res.roots.size]
    np.testing.assert_allclose(res.roots, exact, rtol=1e-10, atol=1e-12)
    assert set(res.multiplicity) == {1}


def test_double_root_multiplicity_reported() -> None:
    # bτe^{−aτ} = −1/e (Lambert W branch point): s = a − 1/τ is a double root.
    a, tau = 0.2, 1.0
    b = -np.exp(a * tau - 1.0) / tau
    res = RetardedDDE([[a]], [([[b]], tau)]).rightmost(1)
    assert res.roots[0] == pytest.approx(a - 1.0 / tau, abs=1e-6)
    assert res.multiplicity[0] == 2
    assert any(w.code == "multiple_root" for w in res.warnings)


@pytest.mark.parametrize(("a", "b"), [(0.0, -1.0), (-0.5, -2.0), (0.2, -0.7), (-1.0, -4.0)])
def test_scalar_margins_exact(a: float, b: float) -> None:
    m = delay_margin_report([[a]], [[b]])
    assert m.tau_s == pytest.approx(scalar_margin(a, b), rel=1e-12)
    assert m.omega_rad_s == pytest.approx(np.sqrt(b * b - a * a), rel=1e-12)


@pytest.mark.parametrize(("k", "c"), [(1.0, 1.0), (4.0, 0.5), (0.3, 2.0)])
def test_second_order_closed_form(k: float, c: float) -> None:
    A0 = [[0.0, 1.0], [0.0, 0.0]]
    A1 = [[0.0, 0.0], [-k, -c]]
    m = delay_margin_report(A0, A1)
    assert m.tau_s == pytest.approx(pd_double_integrator_margin(k, c), rel=1e-11)
    assert set(m.by_method) == {"sweep", "kronecker"}


# ----------------------------------------------------------------------------- benchmarks
def second_order_windows(
    a: float, b: float, c: float, d: float, tau_max_s: float
) -> list[tuple[float, float]]:
    """Stable delay windows of ``s² + a s + b + (c s + d) e^{−sτ} = 0`` by root counting.

    Independent of the library: with ``P(s) = s² + a s + b`` and ``Q(s) = c s + d``, a root
    reaches ``s = jω`` iff ``F(x) = |P(j√x)|² − |Q(j√x)|² = x² + (a² − c² − 2b) x + b² − d²``
    vanishes at ``x = ω²``; the delays follow from the phase of ``e^{−jωτ} = −P/Q``, every
    period ``2π/ω``; the pair crosses to the right iff ``F'(ω²) > 0`` (Cooke & van den Driessche,
    J. Math. Anal. Appl. 1986). Starting from the right-half-plane count at τ = 0 (Routh for
    ``s² + (a + c)s + b + d``), each crossing changes the count by ±2.
    """
    events: list[tuple[float, int]] = []
    for x in np.roots([1.0, a * a - c * c - 2.0 * b, b * b - d * d]):
        if abs(x.imag) > 1e-12 or x.real <= 0.0:
            continue
        w = float(np.sqrt(x.real))
        z = -complex(b - w * w, a * w) / complex(d, c * w)  # = e^{−jωτ}
        tau0 = float(np.mod(-np.angle(z), 2.0 * np.pi) / w)
        direction = 2 if 2.0 * x.real + a * a - c * c - 2.0 * b > 0.0 else -2
        k = 0
        while tau0 + k * 2.0 * np.pi / w < tau_max_s:
            events.append((tau0 + k * 2.0 * np.pi / w, direction))
            k += 1
    a0, b0 = a + c, b + d
    count = 0 if (a0 > 0.0 and b0 > 0.0) else (1 if b0 < 0.0 else 2)
    windows: list[tuple[float, float]] = []
    start = 0.0 if count == 0 else None
    for tau, step in sorted(events):
        count += step
        if count == 0 and start is None:
            start = tau
        elif count != 0 and start is not None:
            windows.append((start, tau))
            start = None
    if start is not None:
        windows.append((start, tau_max_s))
    return windows


def companion(a: float, b: float, c: float, d: float) -> tuple[np.ndarray, np.ndarray]:
    """``A0``, ``A1`` of ``x'' + a x' + b x + c x'(t − τ) + d x(t − τ) = 0``."""
    return np.array([[0.0, 1.0], [-b, -a]]), np.array([[0.0, 0.0], [-d, -c]])


def test_benchmark_delay_margin_6_1725() -> None:
    # ẋ = [[−2, 0], [0, −0.9]] x + [[−1, 0], [−1, −1]] x(t − τ): the triangular structure makes
    # the characteristic function (s + 2 + e^{−sτ})(s + 0.9 + e^{−sτ}), two scalar factors.
    A0 = [[-2.0, 0.0], [0.0, -0.9]]
    A1 = [[-1.0, 0.0], [-1.0, -1.0]]
    exact = min(scalar_margin(-2.0, -1.0), scalar_margin(-0.9, -1.0))
    assert 6.1725 <= exact < 6.1726  # the literature prints four digits, truncated
    m = delay_margin_report(A0, A1)
    assert m.tau_s == pytest.approx(exact, rel=1e-12) and not m.warnings
    assert set(m.by_method) == {"sweep", "kronecker"}


def test_benchmark_stability_window() -> None:
    # ẋ = [[0, 1], [−2, 0.1]] x + [[0, 0], [1, 0]] x(t − τ): unstable without delay, stable only
    # for τ ∈ (0.10017, 1.7178) (s² − 0.1 s + 2 − e^{−sτ}).
    a, b, c, d = -0.1, 2.0, 0.0, -1.0
    A0, A1 = companion(a, b, c, d)
    exact = second_order_windows(a, b, c, d, 12.0)
    assert len(exact) == 1
    lo, hi = exact[0]
    assert 0.10016 <= lo < 0.10017 + 1e-5 and 1.7178 <= hi < 1.7179  # printed digits, truncated
    assert delay_margin_report(A0, A1).tau_s == 0.0  # unstable at τ = 0: no margin
    got = stable_delay_windows(A0, A1, 12.0)
    np.testing.assert_allclose(np.array(got), np.array(exact), rtol=1e-9)


@pytest.mark.parametrize(
    ("a", "b", "c", "d"), [(0.25, 2.33, 0.226, 0.835), (0.1, 4.0, 0.05, 1.5), (0.2, 1.0, 0.1, 0.6)]
)
def test_every_stability_window_found(a: float, b: float, c: float, d: float) -> None:
    A0, A1 = companion(a, b, c, d)
    exact = second_order_windows(a, b, c, d, 40.0)
    got = stable_delay_windows(A0, A1, 40.0)
    assert len(got) == len(exact)
    np.testing.assert_allclose(np.array(got), np.array(exact), rtol=1e-9, atol=1e-12)
    for lo, hi in exact:  # the spectrum agrees inside and just outside each window
        assert spectral_abscissa(A0, A1, 0.5 * (lo + hi)) < 0.0
        assert spectral_abscissa(A0, A1, hi * (1.0 + 1e-4)) > 0.0


# ----------------------------------------------------------------------------- campaign
def lambert_log_roots(a: float, b: float, tau: float, branches: range) -> np.ndarray:
    """Roots ``s = a + w_k/τ`` with ``w e^{w} = bτe^{−aτ}`` solved in log form,
    ``w + log w = log(bτ) − aτ + 2πik`` (Newton; no overflow when ``−aτ`` is large, where
    ``scipy.special.lambertw``'s argument overflows)."""
    out = []
    for k in branches:
        L = np.log(complex(b * tau)) - a * tau + 2j * np.pi * k
        w = L - np.log(L) if abs(L) > 1.0 else complex(scipy.special.lambertw(np.exp(L), 0))
        for _ in range(60):
            step = (w + np.log(w) - L) / (1.0 + 1.0 / w)
            w -= step
            if abs(step) < 1e-15 * abs(w):
                break
        out.append(a + w / tau)
    r = np.array(out)
    return r[np.lexsort((-r.imag, -r.real))]


def campaign(n_scalar: int, n_pair: int, seed: int, n_degenerate: int = 0) -> dict[str, Any]:
    """Random cases against exact answers; returns counts (``wrong_silent`` must be 0).

    Scalar: certified spectral abscissa vs Lambert W (branch 0 and neighbours) and the margin vs
    :func:`scalar_margin`. 2×2: ``A0 = T diag(a) T⁻¹``, ``A1 = T diag(b) T⁻¹`` (random T), whose
    roots are the union of the two scalar sets and whose margin is the smaller scalar margin.
    A wrong answer counts as *silent* unless a warning or an error came with it.
    """
    rng = np.random.default_rng(seed)
    out: dict[str, Any] = {"cases": 0, "wrong_silent": 0, "wrong_warned": 0, "warned": 0}
    out["silent_cases"] = []

    def check_case(A0: np.ndarray, A1: np.ndarray, pairs: list[tuple[float, float]]) -> None:
        tau = float(rng.uniform(0.05, 8.0))
        exact_abscissa = max(lambert_roots(a, b, tau)[0].real for a, b in pairs)
        exact_margin = min(scalar_margin(a, b) for a, b in pairs)
        res = RetardedDDE(A0, [(A1, tau)]).rightmost(1)
        warned = bool(res.warnings)
        wrong = abs(res.abscissa - exact_abscissa) > 1e-8 * (1.0 + abs(exact_abscissa))
        try:
            m = delay_margin_report(A0, A1)
            warned |= bool(m.warnings)
            wrong |= not (
                (np.isinf(exact_margin) and np.isinf(m.tau_s))
                or abs(m.tau_s - exact_margin) <= 1e-8 * (1.0 + exact_margin)
            )
        except MethodDisagreementError:  # a loud answer, never a silent one
            warned = True
        out["cases"] += 1
        out["warned"] += int(warned)
        out["wrong_silent"] += int(wrong and not warned)
        out["wrong_warned"] += int(wrong and warned)
        if wrong and not warned:
            out["silent_cases"].append(
                {
                    "A0": A0.tolist(),
                    "A1": A1.tolist(),
                    "tau": tau,
                    "abscissa": res.abscissa,
                    "exact_abscissa": float(exact_abscissa),
                    "exact_margin": exact_margin,
                }
            )

    for _ in range(n_scalar):
        a, b = rng.uniform(-3.0, 1.0), rng.uniform(-4.0, 2.0)
        check_case(np.array([[a]]), np.array([[b]]), [(a, b)])
    for _ in range(n_pair):
        a, b = rng.uniform(-3.0, 1.0, 2), rng.uniform(-4.0, 2.0, 2)
        T = rng.standard_normal((2, 2)) + 2.0 * np.eye(2)
        Ti = np.linalg.inv(T)
        check_case(T @ np.diag(a) @ Ti, T @ np.diag(b) @ Ti, list(zip(a, b, strict=True)))
    for _ in range(n_degenerate):
        # Near-degenerate long delays (issue 14, failure A): |b| barely above −a, τ within
        # 1e-6..1e-1 (relative) of the margin; the sign of the abscissa is what matters.
        a = float(rng.uniform(-1.0, -0.05))
        b = a * (1.0 + 10.0 ** rng.uniform(-7.0, -2.0))
        tau = scalar_margin(a, b) * (1.0 + rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-6, -1))
        exact = lambert_log_roots(a, b, tau, range(-2, 2))[0].real
        res = RetardedDDE([[a]], [([[b]], tau)]).rightmost(1)
        # The sign counts where it is resolvable in double precision: s = a + w/τ cancels to
        # about ε·|a| (below that neither value has a sign).
        resolvable = abs(exact) > 1e3 * np.finfo(float).eps * abs(a)
        wrong = (resolvable and np.sign(res.abscissa) != np.sign(exact)) or abs(
            res.abscissa - exact
        ) > 1e-8 * (1.0 + abs(exact))
        warned = bool(res.warnings)
        out["cases"] += 1
        out["warned"] += int(warned)
        out["wrong_silent"] += int(wrong and not warned)
        out["wrong_warned"] += int(wrong and warned)
        if wrong and not warned:
            out["silent_cases"].append(
                {"a": a, "b": b, "tau": tau, "abscissa": res.abscissa, "exact_abscissa": exact}
            )
    return out


def test_seeded_campaign_has_no_silent_wrong_answer() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        out = campaign(60, 40, seed=14, n_degenerate=5)
    assert out["cases"] == 105
    assert out["wrong_silent"] == 0, out
