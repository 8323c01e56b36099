"""Rightmost characteristic roots of a retarded DDE with a certificate (issue 14).

The spectral discretization of :mod:`ground.controller.dde` gives *estimates*; Newton polishes
each to machine precision, but neither step proves that no root lies further right (a coarse
discretization can miss the rightmost root entirely, failure A of issue 14). Here:

1. every rightmost discretization eigenvalue (not just the first that converges) is polished,
   duplicates merged;
2. **argument-principle count**: every root with ``Re s ≥ σ`` satisfies
   ``|s| ≤ R(σ) = ‖A0‖₂ + Σ_k ‖A_k‖₂ e^{−σθ_k}`` (from ``s v = A0 v + Σ A_k e^{−sθ_k} v``), so the
   number of roots right of ``σ`` (with multiplicity) is the winding number of ``det M(s)``
   along the rectangle ``[σ, R'] × [−R', R']``, ``R' > R`` (sampled adaptively until successive
   phase steps are below π/4). ``σ`` is placed in the gap below the requested roots; the root
   set is certified when the count equals the number of polished roots right of ``σ``;
3. otherwise the discretization is doubled (``N → 2N``) until the count matches, up to
   ``MAX_CHEB``; when the contour is too long to sample (``R(σ)·θ`` huge: strongly stable roots
   with a long delay), agreement of the polished sets at ``N`` and ``2N`` is the certificate
   (``method = "discretization_doubling"``);
4. **multiplicity** of each returned root: winding number on a small circle around it.

A result that cannot be certified carries an
:class:`~ground.controller.analysis_warnings.AnalysisWarning` (``roots_not_certified``); a
multiple root carries ``multiple_root`` (its accuracy is ``~ε^{1/m}``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ground.controller.analysis_warnings import AnalysisWarning

if TYPE_CHECKING:
    from ground.controller.dde import RetardedDDE

__all__ = [
    "RightmostRoots",
    "certified_rightmost_roots",
    "count_roots_right_of",
    "root_radius_bound",
]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]

#: Largest discretization tried before giving up with a warning.
MAX_CHEB = 128
#: At most this many contour points for one argument-principle count (beyond: not affordable).
MAX_CONTOUR_POINTS = 400_000
#: Refine a contour segment while the phase of det M changes by more than this (rad) along it.
MAX_PHASE_STEP = np.pi / 4
#: Two polished roots closer than this (relative to 1 + |s|) are the same root.
MERGE_RTOL = 1e-7
#: An unconverged Newton end point is still a root (near a multiple root, where Newton is only
#: linear) if σ_min(M)/σ_max(M) is below this.
NEAR_SINGULAR_RTOL = 1e-7
#: Two root sets (N and 2N) agree if matched roots differ by less than this (relative).
AGREE_RTOL = 1e-8
#: Real parts closer than this (relative to 1 + |s|) are a tie (a conjugate pair: polished
#: partners agree to rounding).
TIE_RTOL = 1e-11
#: Matrix entries of size n² × points evaluated per batch (memory bound of the contour).
_BATCH_ENTRIES = 4_000_000


@dataclass(frozen=True)
class RightmostRoots:
    """Rightmost characteristic roots with multiplicities and their certificate.

    Attributes
    ----------
    roots : ndarray of complex
        Distinct roots, sorted by decreasing real part (ties: decreasing imaginary part).
    multiplicity : tuple of int
        Multiplicity of each root (argument principle on a small circle).
    n_cheb : int
        Discretization that produced them.
    certified : bool
        Whether the set is proven to contain every root right of ``sigma``.
    method : str
        ``"argument_principle"``, ``"discretization_doubling"``, ``"matrix_eigenvalues"``
        (no delay) or ``"none"``.
    sigma : float
        Every root with ``Re s > sigma`` is in ``roots`` (when certified).
    warnings : tuple of AnalysisWarning
    """

    roots: CArray
    multiplicity: tuple[int, ...]
    n_cheb: int
    certified: bool
    method: str
    sigma: float
    warnings: tuple[AnalysisWarning, ...]

    @property
    def abscissa(self) -> float:
        """Largest real part (``-inf`` if there are no roots)."""
        return float(self.roots[0].real) if self.roots.size else float("-inf")


def _phase_and_log_derivative(dde: RetardedDDE, s: CArray) -> tuple[Array, Array, CArray]:
    """Phase and log-modulus of ``det M(s)`` and ``(log det M)'(s) = tr(M⁻¹M')`` (batched)."""
    batch = max(1, _BATCH_ENTRIES // (dde.n * dde.n))
    phase = np.empty(s.size)
    logabs = np.empty(s.size)
    dlog = np.empty(s.size, dtype=complex)
    for i in range(0, s.size, batch):
        M = dde.char_matrix(s[i : i + batch])
        sign, la = np.linalg.slogdet(M)
        phase[i : i + batch] = np.angle(sign)
        logabs[i : i + batch] = la
        with np.errstate(all="ignore"):
            try:
                X = np.linalg.solve(M, dde.char_matrix_ds(s[i : i + batch]))
                dlog[i : i + batch] = np.trace(X, axis1=-2, axis2=-1)
            except np.linalg.LinAlgError:  # a sample exactly on a root
                dlog[i : i + batch] = np.nan
    return phase, logabs, dlog


def _winding(
    dde: RetardedDDE, path: Callable[[Array], CArray], n_init: int, max_points: int
) -> int | None:
    """Winding number of ``det M`` along the closed path ``path(t)``, ``t ∈ [0, 1]``.

    Adaptive (after Kravanja & Van Barel, *Computing the Zeros of Analytic Functions*, LNM
    1727, 2000): a segment is halved while ``|g|·|Δs|`` at either end (``g = tr(M⁻¹M')``, the
    logarithmic derivative) or the phase step predicted by the trapezoid rule on ``Im ∫ g ds``
    exceeds ``MAX_PHASE_STEP``, or the prediction differs from the observed (wrapped) step —
    the last catches a whole turn hidden between two samples. Returns ``None`` if a sample
    hits a root, the budget is exhausted, or the total is not near an integer.
    """
    t = np.linspace(0.0, 1.0, max(n_init, 8) + 1)
    s = path(t)
    phase, logabs, dlog = _phase_and_log_derivative(dde, s)
    for _ in range(60):
        if not (np.all(np.isfinite(logabs)) and np.all(np.isfinite(dlog))):
            return None
        d = np.angle(np.exp(1j * np.diff(phase)))
        ds = np.diff(s)
        pred = (0.5 * (dlog[1:] + dlog[:-1]) * ds).imag
        # |g|·|Δs| bounds the change of log det M (modulus and phase) to first order: a root
        # close to the path between two samples makes it large at both ends.
        size = np.maximum(np.abs(dlog[1:]), np.abs(dlog[:-1])) * np.abs(ds)
        bad = np.flatnonzero(
            (size > MAX_PHASE_STEP) | (np.abs(pred) > MAX_PHASE_STEP) | (np.abs(pred - d) > 0.25)
        )
        if bad.size == 0:
            total = float(d.sum()) / (2.0 * np.pi)
            k = round(total)
            return int(k) if abs(total - k) < 0.05 else None
        if t.size + bad.size > max_points:
            return None
        t_new = 0.5 * (t[bad] + t[bad + 1])
        s_new = path(t_new)
        p_new, l_new, g_new = _phase_and_log_derivative(dde, s_new)
        t = np.insert(t, bad + 1, t_new)
        s = np.insert(s, bad + 1, s_new)
        phase = np.insert(phase, bad + 1, p_new)
        logabs = np.insert(logabs, bad + 1, l_new)
        dlog = np.insert(dlog, bad + 1, g_new)
    return None


def _balanced(dde: RetardedDDE) -> tuple[Array, list[tuple[Array, float]]]:
    """``D⁻¹A0D`` and ``D⁻¹A_kD`` for one diagonal D balancing ``|A0| + Σ|A_k|`` (LAPACK
    gebal via :func:`scipy.linalg.matrix_balance`). The roots do not change under the
    similarity, but the norms in the bounds below shrink for badly scaled (stiff) plants."""
    import scipy.linalg

    total = np.abs(dde.A0) + sum((np.abs(A) for A, _ in dde.delays), np.zeros_like(dde.A0))
    _, (scale, _) = scipy.linalg.matrix_balance(total, permute=False, separate=True)
    inv = 1.0 / scale
    A0 = inv[:, None] * dde.A0 * scale[None, :]
    return A0, [(inv[:, None] * A * scale[None, :], th) for A, th in dde.delays]


def root_radius_bound(dde: RetardedDDE, sigma: float) -> float:
    """``R(σ) = ‖A0‖₂ + Σ ‖A_k‖₂ e^{−σθ_k}`` (balanced matrices): every root with
    ``Re s ≥ σ`` has ``|s| ≤ R(σ)``.

    Parameters
    ----------
    dde : RetardedDDE
    sigma : float
    """
    A0, delayed = _balanced(dde)
    r = float(np.linalg.norm(A0, 2))
    for A_k, theta in delayed:
        r += float(np.linalg.norm(A_k, 2)) * float(np.exp(min(-sigma * theta, 700.0)))
    return r


def _eigen_box(dde: RetardedDDE, sigma: float) -> tuple[float, float] | None:
    """A tighter box for the roots with ``Re s ≥ σ`` when ``A0`` is diagonalizable.

    From ``(sI − A0) v = Σ A_k e^{−sθ_k} v`` and ``‖(sI − A0)⁻¹‖ ≤ κ(V)/min_i |s − λ_i|``
    (Bauer–Fike; ``A0 = VΛV⁻¹``): every such root lies within ``r = κ(V) Σ ‖A_k‖ e^{−σθ_k}`` of
    an eigenvalue λ_i of A0. Returns ``(right, top)``: ``Re s ≤ right``, ``|Im s| ≤ top`` over
    the disks that reach ``Re s ≥ σ`` (κ doubled against rounding); ``None`` if V is singular.
    Stiff plants (‖A0‖ ~ 10⁵ from a fast mode far left) get a box of their slow scale.
    """
    A0, delayed = _balanced(dde)
    lam, V = np.linalg.eig(A0)
    kappa = float(np.linalg.cond(V))
    if not np.isfinite(kappa) or kappa > 1e12:
        return None
    r = (
        2.0
        * kappa
        * sum(
            float(np.linalg.norm(A_k, 2)) * float(np.exp(min(-sigma * theta, 700.0)))
            for A_k, theta in delayed
        )
    )
    near = lam[lam.real + r >= sigma]
    if near.size == 0:
        return (sigma, 0.0)
    right = float(near.real.max()) + r
    top = float(np.abs(near.imag).max()) + r
    return right + 0.05 * (abs(right) + r) + 1e-9, 1.05 * top + 1e-9


def count_roots_right_of(
    dde: RetardedDDE, sigma: float, max_points: int = MAX_CONTOUR_POINTS
) -> int | None:
    """Number of characteristic roots with ``Re s > σ`` (with multiplicity), by the argument
    principle on ``[σ, R'] × [−R', R']``.

    Parameters
    ----------
    dde : RetardedDDE
    sigma : float
        Abscissa; must not carry a root (else ``None``).
    max_points : int
        Sampling budget.

    Returns
    -------
    int or None
        ``None`` when not affordable within ``max_points`` or not resolvable.
    """
    R = 1.05 * root_radius_bound(dde, sigma) + 1e-9
    if sigma >= R:
        return 0
    right, top = R, R
    box = _eigen_box(dde, sigma)
    if box is not None:
        right, top = min(R, box[0]), min(R, box[1])
    if sigma >= right:
        return 0
    theta = max(dde.tau_max_s, 1e-300)
    width, height = right - sigma, 2.0 * top
    perimeter = 2.0 * (width + height)
    # e^{−sθ} turns once per 2π/θ along the vertical edges: start with ~8 points per turn.
    n_init = int(64 + 8.0 * (2.0 * height) * theta / (2.0 * np.pi) + 16.0 * dde.n)
    if n_init > max_points:
        return None
    corners = np.array(
        [sigma - 1j * top, right - 1j * top, right + 1j * top, sigma + 1j * top, sigma - 1j * top]
    )
    seg = np.array([width, height, width, height]) / perimeter
    cum = np.concatenate([[0.0], np.cumsum(seg)])

    def path(t: Array) -> CArray:
        i = np.clip(np.searchsorted(cum, t, side="right") - 1, 0, 3)
        u = (t - cum[i]) / seg[i]
        return corners[i] + u * (corners[i + 1] - corners[i])

    return _winding(dde, path, n_init, max_points)


def _multiplicity(dde: RetardedDDE, s: complex, radius: float) -> int | None:
    def circle(t: Array) -> CArray:
        return s + radius * np.exp(2j * np.pi * t)

    return _winding(dde, circle, 32, 20_000)


def _polished_set(
    dde: RetardedDDE, n_cheb: int, n_cand: int, n_enough: int | None = None
) -> list[complex]:
    """Distinct polished roots from the ``n_cand`` rightmost eigenvalues of the generator
    (stopping once ``n_enough`` distinct roots are found: the argument-principle count decides
    whether any root was skipped)."""
    from ground.controller.dde import NEWTON_MAX_JUMP

    lam = np.linalg.eigvals(dde.generator_matrix(n_cheb))
    lam = lam[np.lexsort((-lam.imag, -lam.real))]
    roots: list[complex] = []
    for est in lam[: min(lam.size, n_cand)]:
        with np.errstate(over="ignore", invalid="ignore"):
            s, _, ok = dde.newton_polish(est)
        if not np.isfinite(s) or abs(s - est) > NEWTON_MAX_JUMP * (1.0 + abs(est)):
            continue
        if not ok:
            M = dde.char_matrix(s)
            if not np.all(np.isfinite(M)):
                continue
            sv = np.linalg.svd(M, compute_uv=False)
            if sv[-1] > NEAR_SINGULAR_RTOL * sv[0]:
                continue
        if any(abs(s - r) <= MERGE_RTOL * (1.0 + abs(s)) for r in roots):
            continue
        roots.append(complex(s))
        if n_enough is not None and len(roots) >= n_enough:
            break
    return sorted(roots, key=lambda r: (-r.real, -r.imag))


def _top(roots: list[complex], n_roots: int) -> list[complex]:
    """The ``n_roots`` rightmost roots, extended by ties in real part (conjugate partners)."""
    if len(roots) <= n_roots:
        return list(roots)
    k = n_roots
    last = roots[k - 1].real
    while k < len(roots) and abs(roots[k].real - last) <= TIE_RTOL * (1.0 + abs(roots[k])):
        k += 1
    return roots[:k]


def _agree(a: list[complex], b: list[complex]) -> bool:
    if len(a) != len(b):
        return False
    return all(min(abs(x - y) for y in b) <= AGREE_RTOL * (1.0 + abs(x)) for x in a)


def _cut(roots: list[complex], k: int, theta: float) -> float:
    """An abscissa σ below the ``k`` returned roots, in the gap to the next one."""
    last = roots[k - 1].real
    # Beyond half a turn of e^{−sθ} per unit real part the bound R(σ) grows as e^{−σθ}: keep
    # the gap ≤ 0.5/θ so the contour stays short.
    gap = 0.5 / theta if theta > 0 else 1.0
    if k < len(roots):
        gap = min(gap, 0.5 * (last - roots[k].real))
    else:  # no known next root: stay on the roots' own scale (tiny θ makes 0.5/θ huge)
        gap = min(gap, 0.5 * (1.0 + abs(roots[k - 1])))
    return last - max(gap, 1e-12 * (1.0 + abs(last)))


def _no_delay_roots(dde: RetardedDDE, n_roots: int) -> RightmostRoots:
    lam = np.linalg.eigvals(dde.generator_matrix(1))
    lam = lam[np.lexsort((-lam.imag, -lam.real))]
    distinct: list[complex] = []
    mult: list[int] = []
    for s in lam:
        for i, r in enumerate(distinct):
            if abs(s - r) <= 1e-6 * (1.0 + abs(s)):
                mult[i] += 1
                break
        else:
            distinct.append(complex(s))
            mult.append(1)
    k = min(n_roots, len(distinct))
    sigma = distinct[k].real if k < len(distinct) else float("-inf")
    warns = _multiple_root_warnings(distinct[:k], mult[:k])
    return RightmostRoots(
        np.array(distinct[:k], dtype=complex),
        tuple(mult[:k]),
        0,
        True,
        "matrix_eigenvalues",
        float(sigma),
        warns,
    )


def _multiple_root_warnings(roots: list[complex], mult: list[int]) -> tuple[AnalysisWarning, ...]:
    out = []
    for s, m in zip(roots, mult, strict=True):
        if m > 1:
            out.append(
                AnalysisWarning(
                    "multiple_root",
                    f"root {s.real:.9g}{s.imag:+.9g}j has multiplicity {m}; its accuracy is "
                    f"about {np.finfo(float).eps ** (1.0 / m) * (1.0 + abs(s)):.1e}",
                )
            )
    return tuple(out)


def _multiplicities(dde: RetardedDDE, roots: list[complex]) -> list[int] | None:
    mult = []
    for i, s in enumerate(roots):
        others = [abs(s - r) for j, r in enumerate(roots) if j != i]
        radius = min([1e-4 * (1.0 + abs(s)), *(0.3 * d for d in others)])
        m = _multiplicity(dde, s, radius)
        if m is None or m < 1:
            return None
        mult.append(m)
    return mult


def certified_rightmost_roots(
    dde: RetardedDDE, n_roots: int, n_cheb: int = 16, max_cheb: int = MAX_CHEB
) -> RightmostRoots:
    """The ``n_roots`` rightmost roots (plus ties), certified, with multiplicities.

    Parameters
    ----------
    dde : RetardedDDE
    n_roots : int
        Number of distinct roots wanted (at least 1); conjugate partners and ties in real part
        are added.
    n_cheb : int
        First discretization tried.
    max_cheb : int
        Largest discretization tried.

    Returns
    -------
    RightmostRoots
        With a ``roots_not_certified`` warning if no certificate was obtained up to
        ``max_cheb`` (the roots of the finest discretization are returned).
    """
    if dde.tau_max_s == 0.0:
        return _no_delay_roots(dde, n_roots)
    theta = dde.tau_max_s
    N = max(int(n_cheb), 2)
    prev: list[complex] | None = None
    last: tuple[list[complex], list[int], float, int] | None = None
    n_cand = 2 * n_roots + 2 * dde.n + 6
    while True:
        # n_roots and a conjugate partner, plus one more pair to place σ in the gap below.
        roots = _polished_set(dde, N, n_cand, n_roots + 3 if prev is None else None)
        if roots:
            top = _top(roots, n_roots)
            sigma = _cut(roots, len(top), theta)
            right = [r for r in roots if r.real > sigma]
            mult = _multiplicities(dde, right)
            count = count_roots_right_of(dde, sigma)
            if mult is not None:
                last = (right, mult, sigma, N)
                if count is not None and count == sum(mult):
                    return _result(right, mult, N, True, "argument_principle", sigma, n_roots)
                if count is None and prev is not None and _agree(prev, top):
                    return _result(right, mult, N, True, "discretization_doubling", sigma, n_roots)
            prev = top
        if N >= max_cheb:
            break
        N = min(2 * N, max_cheb)
        n_cand *= 2
    if last is None:
        lam = np.linalg.eigvals(dde.generator_matrix(N))
        lam = lam[np.lexsort((-lam.imag, -lam.real))][:n_roots]
        warn = AnalysisWarning(
            "roots_not_certified",
            f"no discretization eigenvalue polished to a root up to N = {N}; returning "
            "unpolished estimates",
        )
        return RightmostRoots(lam.astype(complex), (1,) * lam.size, N, False, "none", float("nan"),
                              (warn,))
    right, mult, sigma, n_used = last
    out = _result(right, mult, n_used, False, "none", sigma, n_roots)
    warn = AnalysisWarning(
        "roots_not_certified",
        f"the rightmost roots could not be certified up to N = {n_used} Chebyshev intervals "
        f"(argument-principle count right of Re s = {sigma:.6g} does not match)",
    )
    return RightmostRoots(
        out.roots, out.multiplicity, n_used, False, "none", sigma, (warn, *out.warnings)
    )


def _result(
    right: list[complex],
    mult: list[int],
    N: int,
    certified: bool,
    method: str,
    sigma: float,
    n_roots: int,
) -> RightmostRoots:
    top = _top(right, n_roots)
    m = mult[: len(top)]
    return RightmostRoots(
        np.array(top, dtype=complex),
        tuple(m),
        N,
        certified,
        method,
        sigma,
        _multiple_root_warnings(top, m),
    )
