"""Delayed state feedback loop ``x' = A x + B K x(t − τ) + Q ξ``, ``y = C x``, batched over K.

This is the closed loop of ch. 4–6: the controller ``δU = z2 K δX + G δΩ`` (eq. 5.6/6.6) closes
``x' = A x + B u(t − τ1)`` with ``z1 z2 = e^{−s(τ1+τ2)}``, so stability and the disturbance
transfer matrix ``H_Ξ = C (sI − A − e^{−sτ} BK)⁻¹ Q`` (eq. 6.7c) depend on the total delay
``τ = τ1 + τ2`` only. Everything here is driven by the plant's linear model ``(A, B, Q, C)``.

Speed for the metaheuristic (thousands of gains) comes from the low rank of ``BK``
(``m`` inputs ≪ ``n`` states): with the resolvent ``R(jω) = (jωI − A)⁻¹`` precomputed once on a
frequency grid (it does not depend on K),

* Woodbury: ``H_Ξ(jω) = C R Q + z C R B (I_m − z K R B)⁻¹ K R Q`` with ``z = e^{−jωτ}``,
  so each gain costs ``m × m`` solves per frequency; ω = 0 is evaluated directly (``A`` may be
  singular there: the quadrotor's pitch angle is a pure integrator);
* crossings: ``det(jωI − A − zBK) = det(jωI − A) det(I_m − z K R B)``, so ``s = jω`` is a root at
  delay τ iff ``K R(jω) B`` has an eigenvalue ``μ = e^{jωτ}``. The sweep follows the
  eigenvalue moduli (sorted, hence continuous in ω) across ``|μ| = 1``, refines each crossing
  frequency by bisection and reads ``τ = arg(μ) / ω`` (mod 2π/ω). This is the fast screening
  test (:meth:`DelayedStateFeedback.margin_sweep`, used by the metaheuristic); the reported
  margins use the exact crossing-set methods (frequency sweep on ``(jωI − A)⁻¹BK`` and, for
  n ≤ 10, the Kronecker sum) and the certified spectral method of
  :mod:`ground.controller.delay_margin` (:meth:`DelayedStateFeedback.margin`), which raises
  when they disagree.

Limits of the sweep (documented, checked in tests against the exact methods): a modulus that
touches 1 between two grid points without crossing is not seen; ``A`` must have no eigenvalue on
the imaginary axis except at 0. Crossings above the grid are excluded by the bound
``ω_b = ‖A‖ + ‖K‖‖B‖`` (gains with ``ω_b`` beyond the grid are swept on an extension of it);
a crossing below the lowest grid frequency (1e-3 rad/s) would need ``|μ(0)| ≈ 1``, i.e.
``A + BK`` nearly singular, and would come with ``τ = arg μ/ω`` far above the delays of interest
unless ``arg μ ≈ 0``, which is the delay-free instability the Hurwitz test catches.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ground.controller.analysis_warnings import (
    AnalysisWarning,
    MethodDisagreementError,
    UnstableLoopError,
)
from ground.controller.dde import RetardedDDE
from ground.controller.delay_margin import delay_margin_report, delay_margin_spectral
from ground.controller.hinf import (
    HinfResult,
    Measure,
    frequency_grid,
    hinf_norm,
    peak_gain_batched,
    system_frequency_grid,
)

__all__ = ["DelayedStateFeedback", "MarginReport"]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]

#: Bisection steps refining each crossing frequency of the sweep (bracket shrinks by 2⁻³⁴).
SWEEP_BISECTIONS = 34
#: The spectral margin (a τ scan with Brent) must agree with the crossing-set methods to this.
SPECTRAL_AGREE_S = 1e-6
#: Default frequency grid of the loop analysis (rad/s): 0, then log-spaced.
DEFAULT_OMEGA_MIN = 1e-3
DEFAULT_OMEGA_MAX = 1e4
DEFAULT_N_GRID = 340


@dataclass(frozen=True)
class MarginReport:
    """Delay margin of one gain by independent methods, checked against each other.

    Attributes
    ----------
    kronecker_s : float
        Kronecker-sum method (exact crossing set, n ≤ ``KRONECKER_MAX_N``), else the sweep.
    spectral_s : float
        Spectral rightmost root (certified) tracked over τ, Brent at the first sign change.
    omega_rad_s : float
        Crossing frequency of the first crossing, NaN if none.
    sweep_s : float
        Frequency-sweeping test (O(n³) per frequency).
    degenerate : bool
        The first crossing is a tangential touch (the spectral scan cannot see it; it is then
        only required not to find an earlier crossing).
    warnings : tuple of AnalysisWarning

    Notes
    -----
    :meth:`DelayedStateFeedback.margin` raises
    :class:`~ground.controller.analysis_warnings.MethodDisagreementError` when the methods
    disagree, so a returned report always has :attr:`methods_agree`.
    """

    kronecker_s: float
    spectral_s: float
    omega_rad_s: float
    sweep_s: float = float("nan")
    degenerate: bool = False
    warnings: tuple[AnalysisWarning, ...] = ()

    @property
    def margin_s(self) -> float:
        """The reported margin (first crossing of the exact crossing-set methods)."""
        return self.kronecker_s

    @property
    def methods_agree(self) -> bool:
        """Whether the spectral value agrees with the crossing-set value to 1e-6 s (a
        degenerate touch: the spectral scan finds no earlier crossing)."""
        if self.degenerate:
            return bool(self.spectral_s >= self.kronecker_s - SPECTRAL_AGREE_S)
        return self.agree <= SPECTRAL_AGREE_S

    @property
    def agree(self) -> float:
        """``|kronecker − spectral|`` (0 if both are infinite)."""
        if np.isinf(self.kronecker_s) and np.isinf(self.spectral_s):
            return 0.0
        return abs(self.kronecker_s - self.spectral_s)


def _gain_times(K: Array, X: CArray) -> CArray:
    """``K_b @ X_k`` for every gain b and frequency k: (b, m, n) × (k, n, j) → (b, k, m, j).

    ``tensordot`` (one BLAS call) is several times faster than ``einsum`` or broadcast
    ``matmul`` here."""
    return np.tensordot(K, X, axes=([2], [1])).transpose(0, 2, 1, 3)


def _eigvals_small(M: CArray) -> CArray:
    """Eigenvalues of a stack of ``m × m`` matrices; closed form for m ≤ 2 (the common case:
    two actuators), LAPACK otherwise. Closed form: ``μ = t/2 ± sqrt(t²/4 − d)``."""
    m = M.shape[-1]
    if m == 1:
        return M[..., 0]
    if m == 2:
        half_tr = 0.5 * (M[..., 0, 0] + M[..., 1, 1])
        det = M[..., 0, 0] * M[..., 1, 1] - M[..., 0, 1] * M[..., 1, 0]
        root = np.sqrt(half_tr * half_tr - det)
        return np.stack([half_tr + root, half_tr - root], axis=-1)
    return cast(CArray, np.linalg.eigvals(M))


class DelayedStateFeedback:
    """Analysis of ``x' = A x + B K x(t − τ) + Q ξ``, ``y = C x`` for batches of gains K.

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
    Q : array_like, shape (n, q)
    C : array_like, shape (p, n)
    omega_grid : ndarray, optional
        Increasing frequency grid starting at 0 (rad/s).

    Examples
    --------
    Scalar loop ``x' = −x(t − τ)`` (A = 0, B = 1, K = −1): margin π/2.

    >>> import numpy as np
    >>> loop = DelayedStateFeedback([[0.0]], [[1.0]], [[1.0]], [[1.0]])
    >>> round(float(loop.margin_sweep(np.array([[[-1.0]]]))[0]), 9)
    1.570796327
    """

    def __init__(
        self,
        A: ArrayLike,
        B: ArrayLike,
        Q: ArrayLike,
        C: ArrayLike,
        omega_grid: Array | None = None,
    ) -> None:
        self.A = np.atleast_2d(np.asarray(A, dtype=float))
        self.B = np.atleast_2d(np.asarray(B, dtype=float))
        self.Q = np.atleast_2d(np.asarray(Q, dtype=float))
        self.C = np.atleast_2d(np.asarray(C, dtype=float))
        self.n, self.m = self.B.shape
        grid = (
            frequency_grid(DEFAULT_OMEGA_MIN, DEFAULT_OMEGA_MAX, DEFAULT_N_GRID)
            if omega_grid is None
            else np.asarray(omega_grid, dtype=float)
        )
        if grid[0] != 0.0:
            raise ValueError("omega_grid must start at 0")
        self.omega_grid = grid
        w = grid[1:]
        RB, RQ = self._resolvent_products(w)
        self._RB, self._RQ = RB, RQ
        self._CRB = self.C @ RB
        self._CRQ = self.C @ RQ

    # ---------------------------------------------------------------- helpers
    def _resolvent_products(self, omega: Array) -> tuple[CArray, CArray]:
        M = 1j * np.asarray(omega)[..., None, None] * np.eye(self.n) - self.A
        rhs = np.concatenate([self.B, self.Q], axis=1).astype(complex)
        X = np.linalg.solve(M, np.broadcast_to(rhs, M.shape[:-2] + rhs.shape))
        return X[..., : self.m], X[..., self.m :]

    @staticmethod
    def _as_batch(K: ArrayLike) -> Array:
        K = np.asarray(K, dtype=float)
        return K[None] if K.ndim == 2 else K

    def closed_loop_dde(self, K: ArrayLike, tau_s: float) -> RetardedDDE:
        """The retarded DDE ``x' = A x + BK x(t − τ)``.

        Parameters
        ----------
        K : array_like, shape (m, n)
        tau_s : float
            Total delay (s).
        """
        return RetardedDDE(self.A, [(self.B @ np.asarray(K, dtype=float), tau_s)])

    def rightmost_roots(self, K: ArrayLike, tau_s: float, n_roots: int = 6) -> CArray:
        """Rightmost closed-loop characteristic roots at total delay ``tau_s``.

        Parameters
        ----------
        K : array_like, shape (m, n)
        tau_s : float
        n_roots : int
            How many roots (sorted by decreasing real part).
        """
        return self.closed_loop_dde(K, tau_s).rightmost_roots(n_roots)

    def delay_free_stable(self, K: ArrayLike) -> NDArray[np.bool_]:
        """Whether ``A + BK`` is Hurwitz, per gain of the batch.

        Parameters
        ----------
        K : array_like, shape (m, n) or (batch, m, n)
            Feedback gains.

        Returns
        -------
        ndarray of bool, shape (batch,)
            ``True`` where every eigenvalue has a negative real part (delay-free loop).
        """
        K = self._as_batch(K)
        return np.linalg.eigvals(self.A + self.B @ K).real.max(axis=-1) < 0.0

    # ---------------------------------------------------------------- disturbance gain
    def disturbance_response(self, K: ArrayLike, tau_s: float) -> CArray:
        """``H_Ξ(jω)`` (eq. 6.7c) on the grid, shape ``(batch, k, p, q)`` (ω = 0 first).

        Parameters
        ----------
        K : array_like, shape (batch, m, n) or (m, n)
        tau_s : float
            Total delay (s).
        """
        K = self._as_batch(K)
        w = self.omega_grid[1:]
        z = np.exp(-1j * w * tau_s)[None, :, None, None]
        KRB = _gain_times(K, self._RB)
        KRQ = _gain_times(K, self._RQ)
        eye = np.eye(self.m)
        X = np.linalg.solve(eye - z * KRB, KRQ)
        H = self._CRQ[None] + z * (self._CRB[None] @ X)
        H0 = -self.C @ np.linalg.solve(
            self.A + self.B @ K, np.broadcast_to(self.Q, K.shape[:1] + self.Q.shape)
        )
        return np.concatenate([H0[:, None].astype(complex), H], axis=1)

    def disturbance_at(self, K: ArrayLike, tau_s: float, omega: Array) -> CArray:
        """``H_Ξ(jω_b)`` for gain ``b`` at its own frequency ``ω_b``: shape (batch, p, q).

        Parameters
        ----------
        K : array_like, shape (batch, m, n)
        tau_s : float
        omega : ndarray, shape (batch,)
        """
        K = self._as_batch(K)
        omega = np.asarray(omega, dtype=float)
        z = np.exp(-1j * omega * tau_s)[:, None, None]
        M = 1j * omega[:, None, None] * np.eye(self.n) - self.A - z * (self.B @ K)
        X = np.linalg.solve(M, np.broadcast_to(self.Q.astype(complex), M.shape[:1] + self.Q.shape))
        return self.C @ X

    def disturbance_norm(
        self, K: ArrayLike, tau_s: float, measure: Measure = "elementwise"
    ) -> tuple[Array, Array]:
        """Peak of ``H_Ξ`` per gain: ``max_{i,j} ‖(h_Ξ)_{i,j}‖∞`` (J_d of eq. 6.9) by default.

        Grid sweep (ω = 0 included) plus 30 vectorized golden-section steps around each gain's
        grid peak (:func:`ground.controller.hinf.peak_gain_batched`).

        Parameters
        ----------
        K : array_like, shape (batch, m, n) or (m, n)
        tau_s : float
            Total delay (s).
        measure : {"elementwise", "sigma"}
            Largest element modulus (J_d) or largest singular value (H∞ norm).

        Returns
        -------
        norm, omega_peak_rad_s : ndarray, shape (batch,)
        """
        K = self._as_batch(K)
        H = self.disturbance_response(K, tau_s)
        return peak_gain_batched(
            H, self.omega_grid, lambda w: self.disturbance_at(K, tau_s, w), measure=measure
        )

    def disturbance_norm_single(
        self, K: ArrayLike, tau_s: float, measure: Measure = "elementwise"
    ) -> float:
        """Same as :meth:`disturbance_norm` for one gain, by :meth:`disturbance_hinf` (an
        independent evaluation path: direct solves, system-scaled grid, several peaks refined).

        Parameters
        ----------
        K : array_like, shape (m, n)
        tau_s : float
        measure : {"elementwise", "sigma"}

        Raises
        ------
        UnstableLoopError
            If the loop is not stable at ``tau_s`` (the norm is infinite).
        """
        return self.disturbance_hinf(K, tau_s, measure).norm

    def disturbance_hinf(
        self, K: ArrayLike, tau_s: float, measure: Measure = "sigma"
    ) -> HinfResult:
        """Peak gain of ``H_Ξ`` for one gain, refusing unstable loops (issue 14, failure E).

        The grid is :func:`~ground.controller.hinf.system_frequency_grid` of the loop's own
        scales (moduli of the eigenvalues of ``A`` and ``A + BK``, ``‖A‖ + ‖BK‖``, ``1/τ``)
        merged with the loop's grid; a peak at the top edge is reported as a warning.

        Parameters
        ----------
        K : array_like, shape (m, n)
        tau_s : float
        measure : {"sigma", "elementwise"}

        Returns
        -------
        HinfResult
            Its warnings include those of the stability certificate.

        Raises
        ------
        UnstableLoopError
            If the certified spectral abscissa at ``tau_s`` is ``≥ 0``.
        """
        K = np.asarray(K, dtype=float)
        BK = self.B @ K
        roots = self.closed_loop_dde(K, tau_s).rightmost(1)
        if roots.abscissa >= 0.0:
            raise UnstableLoopError(
                f"the loop is unstable at τ = {tau_s:g} s (rightmost root real part "
                f"{roots.abscissa:.6g}); its H∞ norm is infinite"
            )
        scales = np.concatenate(
            [
                np.abs(np.linalg.eigvals(self.A)),
                np.abs(np.linalg.eigvals(self.A + BK)),
                [np.linalg.norm(self.A, 2) + np.linalg.norm(BK, 2), 1.0 / max(tau_s, 1e-300)],
            ]
        )
        grid = np.union1d(system_frequency_grid(scales), self.omega_grid)

        def H(w: Array) -> CArray:
            z = np.exp(-1j * w * tau_s)[:, None, None]
            M = 1j * w[:, None, None] * np.eye(self.n) - self.A - z * BK
            X = np.linalg.solve(
                M, np.broadcast_to(self.Q.astype(complex), M.shape[:1] + self.Q.shape)
            )
            return self.C @ X

        res = hinf_norm(H, grid, measure=measure)
        return HinfResult(
            res.norm, res.omega_peak_rad_s, res.n_evals, (*roots.warnings, *res.warnings)
        )

    # ---------------------------------------------------------------- delay margin
    def _loop_eigs(self, K: Array, omega: Array) -> CArray:
        """Eigenvalues of ``K R(jω) B`` sorted by decreasing modulus; K (b, m, n), ω (b,)."""
        RB, _ = self._resolvent_products(omega)
        mu = _eigvals_small(K @ RB)
        order = np.argsort(-np.abs(mu), axis=-1)
        return np.take_along_axis(mu, order, axis=-1)

    def _sweep(self, K: Array, w: Array, RB: CArray) -> Array:
        """Smallest crossing delay per gain seen on the frequency points ``w`` (with ``RB``)."""
        mu = _eigvals_small(_gain_times(K, RB))
        mod = -np.sort(-np.abs(mu), axis=-1)  # (b, k, m), decreasing modulus per frequency
        f = mod - 1.0
        change = (f[:, :-1, :] > 0.0) != (f[:, 1:, :] > 0.0)  # (b, k−1, m)
        bi, ki, ri = np.nonzero(change)
        margin = np.full(K.shape[0], np.inf)
        if bi.size:
            lo, hi = w[ki].copy(), w[ki + 1].copy()
            f_lo = f[bi, ki, ri]
            Kc = K[bi]
            for _ in range(SWEEP_BISECTIONS):
                mid = np.sqrt(lo * hi)
                f_mid = np.abs(self._loop_eigs(Kc, mid)[np.arange(bi.size), ri]) - 1.0
                same = (f_mid > 0.0) == (f_lo > 0.0)
                lo = np.where(same, mid, lo)
                f_lo = np.where(same, f_mid, f_lo)
                hi = np.where(same, hi, mid)
            wc = np.sqrt(lo * hi)
            mu_c = self._loop_eigs(Kc, wc)[np.arange(bi.size), ri]
            tau = np.mod(np.angle(mu_c), 2.0 * np.pi) / wc
            np.minimum.at(margin, bi, tau)
        return margin

    def _extension(self, omega_needed: float) -> tuple[Array, CArray]:
        """Log grid from the last grid point up to ``omega_needed`` (same density), cached."""
        cached = getattr(self, "_ext", None)
        if cached is None or cached[0][-1] < omega_needed:
            w_top = self.omega_grid[-1]
            per_decade = (self.omega_grid.size - 2) / np.log10(w_top / self.omega_grid[1])
            top = 2.0 * omega_needed
            n = max(int(np.ceil(per_decade * np.log10(top / w_top))) + 1, 2)
            w = np.logspace(np.log10(w_top), np.log10(top), n)
            cached = (w, self._resolvent_products(w)[0])
            self._ext = cached
        return cached

    def margin_sweep(self, K: ArrayLike) -> Array:
        """Delay margin per gain from the loop-eigenvalue sweep (fast screening test).

        Parameters
        ----------
        K : array_like, shape (batch, m, n) or (m, n)

        Returns
        -------
        ndarray, shape (batch,)
            Smallest crossing delay (s); ``0`` where ``A + BK`` is not Hurwitz; ``inf`` where no
            crossing exists.

        Notes
        -----
        Above ``ω_b = ‖A‖ + ‖K‖‖B‖``, ``‖K R(jω) B‖ ≤ ‖K‖‖B‖/(ω − ‖A‖) < 1``: no crossing.
        Gains whose ``ω_b`` lies beyond the grid are swept again on a cached logarithmic
        extension of the grid up to ``2 ω_b``.
        """
        K = self._as_batch(K)
        margin = self._sweep(K, self.omega_grid[1:], self._RB)
        omega_b = np.linalg.norm(self.A, 2) + np.linalg.norm(K, 2, axis=(1, 2)) * np.linalg.norm(
            self.B, 2
        )
        far = np.flatnonzero(omega_b > self.omega_grid[-1])
        if far.size:
            w_ext, RB_ext = self._extension(float(omega_b[far].max()))
            margin[far] = np.minimum(margin[far], self._sweep(K[far], w_ext, RB_ext))
        margin[~self.delay_free_stable(K)] = 0.0
        return margin

    def margin(self, K: ArrayLike, tau_upper_s: float | None = None) -> MarginReport:
        """Delay margin of one gain: sweep and Kronecker (n ≤ 10) and the spectral method.

        Parameters
        ----------
        K : array_like, shape (m, n)
        tau_upper_s : float, optional
            Search interval of the spectral method; default 1.5 × the crossing-set margin
            (or 5 s if that is infinite).

        Returns
        -------
        MarginReport

        Raises
        ------
        MethodDisagreementError
            If the methods disagree (:func:`~ground.controller.delay_margin.delay_margin_report`
            for the crossing-set methods; the spectral value to ``SPECTRAL_AGREE_S``).
        """
        K = np.asarray(K, dtype=float)
        A1 = self.B @ K
        if not bool(self.delay_free_stable(K)[0]):
            return MarginReport(0.0, 0.0, float("nan"), 0.0)
        rep = delay_margin_report(self.A, A1)
        tau = rep.tau_s
        upper = tau_upper_s or (1.5 * tau if np.isfinite(tau) else 5.0)
        spec = delay_margin_spectral(self.A, A1, upper)
        report = MarginReport(
            tau,
            spec,
            rep.omega_rad_s,
            rep.by_method.get("sweep", float("nan")),
            rep.degenerate,
            rep.warnings,
        )
        covered = tau_upper_s is None or tau <= tau_upper_s or spec < tau_upper_s
        if covered and not report.methods_agree:
            raise MethodDisagreementError(
                f"delay margin: the crossing-set methods give {tau:.12g} s but the spectral "
                f"scan gives {spec:.12g} s"
            )
        return report
