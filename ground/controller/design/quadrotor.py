"""Quadrotor controller design of ch. 5–6: pole placement of row k1, J_d, the §6.3.2 search.

Loop (eqs. 6.4–6.7): ``x' = A x + B u(t − τ1) + Q ξ``, ``u = K x(t − τ2) + …``, so the closed
loop is ``x' = A x + BK x(t − τ) + Q ξ`` with the total delay ``τ = τ1 + τ2``; all six states
are measured (§6.2). The linear model comes from the plant (``get_plant("quadrotor")``).

* **Pole placement of row k1** (eqs. 6.13–6.14, §5.3.2): for fixed ``k2`` the delay-free
  closed-loop characteristic polynomial ``det(sI − A − b1 k1 − b2 k2)`` is affine in ``k1``:
  with ``Ā = A + b2 k2`` it equals ``det(sI − Ā) − k1 adj(sI − Ā) b1``. The coefficients of
  ``adj(sI − Ā)`` come from the Faddeev–LeVerrier recursion, and ``k1`` solves the 6×6 linear
  system that matches ``Π_{j=0}^{5}(s + ρ + jδρ)``. This replaces the garbled Ã, B̃ of
  Appendix A; the solve is ill-conditioned (``b ≈ 280``), so it is done in full double precision
  and checked on the polynomial coefficients, not on the (ill-conditioned) poles.
* **J_d** (eq. 6.9): ``max_{i,j} ‖(h_Ξ)_{i,j}‖∞`` of ``H_Ξ = C (sI − A − e^{−sτ} BK)⁻¹ Q``
  (grid with ω = 0 + golden refinement, :mod:`ground.controller.delay_loop`).
* **Stability on [0, τ_max]**: ``A + BK`` Hurwitz and no imaginary-axis crossing for
  ``τ ≤ τ_max`` (loop-eigenvalue sweep during the search; exact Kronecker + spectral margins
  for the reported design).
* **Search** (§6.3.2): :func:`ground.controller.metaheuristic.contracting_random_search` over
  ``(k2, ρ, δρ)`` with the thesis's settings of §6.4.2 as defaults.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ground.controller.dde import DEFAULT_N_CHEB
from ground.controller.delay_loop import DelayedStateFeedback
from ground.controller.metaheuristic import SearchReport, contracting_random_search

__all__ = [
    "PARAM_NAMES",
    "QuadrotorDesign",
    "SearchSettings",
    "char_poly_coefficients",
    "linear_model",
    "place_row",
    "target_coefficients",
]

Array = NDArray[np.float64]

#: Search variables of §6.3.2, in this order.
PARAM_NAMES = ("k21", "k22", "k23", "k24", "k25", "k26", "rho", "delta_rho")


def target_coefficients(rho: ArrayLike, delta_rho: ArrayLike, n: int = 6) -> Array:
    """Coefficients ``[1, α_{d,6}, …, α_{d,1}]`` of ``Π_{j=0}^{n−1} (s + ρ + jδρ)`` (eq. 6.13).

    Parameters
    ----------
    rho, delta_rho : array_like, shape (batch,) or scalar
    n : int
        Degree.

    Returns
    -------
    ndarray, shape (batch, n + 1)
        Highest power first (numpy ``poly`` convention).
    """
    rho = np.atleast_1d(np.asarray(rho, dtype=float))
    delta_rho = np.atleast_1d(np.asarray(delta_rho, dtype=float))
    coeffs = np.zeros((rho.size, n + 1))
    coeffs[:, 0] = 1.0
    for j in range(n):
        root = rho + j * delta_rho  # multiply by (s + root)
        coeffs[:, 1:] = coeffs[:, 1:] + root[:, None] * coeffs[:, :-1]
    return coeffs


def _faddeev(Abar: Array) -> tuple[Array, Array]:
    """Faddeev–LeVerrier: char. poly ``[1, c1..cn]`` and ``N_k`` with
    ``adj(sI − Ā) = Σ_{k=0}^{n−1} N_k s^{n−1−k}``; batched over the leading axis."""
    nb, n, _ = Abar.shape
    eye = np.eye(n)
    c = np.zeros((nb, n + 1))
    c[:, 0] = 1.0
    N = np.zeros((n, nb, n, n))
    Nk = np.broadcast_to(eye, (nb, n, n)).copy()
    for k in range(1, n + 1):
        N[k - 1] = Nk
        AN = Abar @ Nk
        c[:, k] = -np.trace(AN, axis1=1, axis2=2) / k
        Nk = AN + c[:, k, None, None] * eye
    return c, N


def char_poly_coefficients(M: ArrayLike) -> Array:
    """Characteristic polynomial ``det(sI − M)`` (highest power first), batched (Faddeev).

    Parameters
    ----------
    M : array_like, shape (n, n) or (batch, n, n)
        Square matrices.

    Returns
    -------
    ndarray, shape (n + 1,) or (batch, n + 1)
        Coefficients, leading 1 first.

    Examples
    --------
    >>> char_poly_coefficients([[2.0, 0.0], [0.0, 3.0]]).tolist()  # (s − 2)(s − 3)
    [1.0, -5.0, 6.0]
    """
    M = np.asarray(M, dtype=float)
    c, _ = _faddeev(M[None] if M.ndim == 2 else M)
    return c[0] if M.ndim == 2 else c


def place_row(A: ArrayLike, B: ArrayLike, K: ArrayLike, coeffs: ArrayLike, row: int = 0) -> Array:
    """Choose row ``row`` of ``K`` so that ``det(sI − A − BK)`` has the given coefficients.

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
    K : array_like, shape (batch, m, n) or (m, n)
        Gains; row ``row`` is ignored (overwritten), the other rows are kept.
    coeffs : array_like, shape (batch, n + 1) or (n + 1,)
        Desired monic polynomial, highest power first.
    row : int
        Row to place (``0`` = k1 of eq. 6.14).

    Returns
    -------
    ndarray, same shape as ``K``
        ``K`` with the placed row.

    Raises
    ------
    numpy.linalg.LinAlgError
        If ``(A + Σ_{r≠row} b_r k_r, b_row)`` is not controllable (singular system).
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    K = np.array(K, dtype=float)
    single = K.ndim == 2
    K = K[None] if single else K
    coeffs = np.atleast_2d(np.asarray(coeffs, dtype=float))
    Kz = K.copy()
    Kz[:, row, :] = 0.0
    Abar = A + B @ Kz
    c, N = _faddeev(Abar)
    b = B[:, row]
    # Coefficient of s^{n-1-k} of det(sI − Ā − b k) is c_{k+1} − k · (N_k b).
    W = np.einsum("kbij,j->bki", N, b)  # (batch, n, n): row k is (N_k b)ᵀ
    rhs = c[:, 1:] - coeffs[:, 1:]
    Kz[:, row, :] = np.linalg.solve(W, rhs[..., None])[..., 0]
    return Kz[0] if single else Kz


def linear_model(vx_m_s: float, vz_m_s: float) -> DelayedStateFeedback:
    """The closed-loop analysis object at the trim ``(v_x, v_z)`` (§6.2) of the plant.

    Parameters
    ----------
    vx_m_s, vz_m_s : float
        Trim horizontal and vertical velocities (m/s).
    """
    from plants.registry import get_plant

    plant = get_plant("quadrotor")
    op = plant.trim(vx_m_s=vx_m_s, vz_m_s=vz_m_s)
    lm = plant.linearize(op)
    return DelayedStateFeedback(lm.A, lm.B, lm.Q, lm.C)


@dataclass(frozen=True)
class SearchSettings:
    """Metaheuristic settings; defaults are §6.4.2's (trim (1, 0) m/s).

    Attributes
    ----------
    center, half_width : tuple of float
        Initial box, in the order of :data:`PARAM_NAMES`.
    e_max : float
        ``e_{d,max}`` (Step 9 early stop).
    threshold : float
        Convergence threshold λ (Step 14).
    n_loop, n_rep, n_total : int
        Iteration parameters.
    tau_s : float
        Total delay τ1 + τ2 at which J_d is evaluated (s).
    tau_max_s : float
        Stability required on ``[0, tau_max_s]``.
    width_factor : float
        Step 13 factor (1.0 as printed in §6.3.2).
    convergence : str
        Step 14 rule (``"relative"`` as printed in §6.3.2).
    """

    center: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0)
    half_width: tuple[float, ...] = (2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 1.0, 1.0)
    e_max: float = 0.2
    threshold: float = 0.01
    n_loop: int = 30
    n_rep: int = 20
    n_total: int = 3_000_000
    tau_s: float = 0.3
    tau_max_s: float = 0.3
    width_factor: float = 1.0
    convergence: str = "relative"


class QuadrotorDesign:
    """Ch. 5–6 design at one trim: pole placement, cost, search, analysis.

    Parameters
    ----------
    vx_m_s, vz_m_s : float
        Trim velocities (§6.2).
    loop : DelayedStateFeedback, optional
        Prebuilt loop (default: from the plant at the trim).
    """

    def __init__(
        self, vx_m_s: float, vz_m_s: float, loop: DelayedStateFeedback | None = None
    ) -> None:
        self.trim = (float(vx_m_s), float(vz_m_s))
        self.loop = loop if loop is not None else linear_model(vx_m_s, vz_m_s)

    def gains(self, params: ArrayLike) -> Array:
        """``K`` (batch, 2, 6) from ``(k2, ρ, δρ)`` rows by eq. 6.13–6.14.

        Parameters
        ----------
        params : array_like, shape (batch, 8)
            Rows ``(k21..k26, ρ, δρ)``.
        """
        p = np.atleast_2d(np.asarray(params, dtype=float))
        K = np.zeros((p.shape[0], 2, 6))
        K[:, 1, :] = p[:, :6]
        coeffs = target_coefficients(p[:, 6], p[:, 7], 6)
        return place_row(self.loop.A, self.loop.B, K, coeffs, row=0)

    def cost(self, params: ArrayLike, tau_s: float = 0.3, tau_max_s: float = 0.3) -> Array:
        """Vectorized search cost: J_d at ``tau_s`` if stable on ``[0, tau_max_s]``, else inf.

        Infeasible also when ``ρ ≤ 0`` or ``δρ ≤ 0`` (§6.3.2: positive reals) or the
        placement is singular.

        Parameters
        ----------
        params : array_like, shape (batch, 8)
            Rows ``(k21..k26, ρ, δρ)``.
        tau_s : float
            Total delay for J_d (s).
        tau_max_s : float
            Stability interval ``[0, tau_max_s]``.
        """
        p = np.atleast_2d(np.asarray(params, dtype=float))
        J = np.full(p.shape[0], np.inf)
        ok = (p[:, 6] > 0.0) & (p[:, 7] > 0.0)
        if not ok.any():
            return J
        idx = np.flatnonzero(ok)
        try:
            K = self.gains(p[idx])
        except np.linalg.LinAlgError:
            return J
        finite = np.all(np.isfinite(K), axis=(1, 2))
        idx, K = idx[finite], K[finite]
        margin = self.loop.margin_sweep(K)
        stable = margin > tau_max_s
        if stable.any():
            J[idx[stable]] = self.loop.disturbance_norm(K[stable], tau_s)[0]
        return J

    def search(
        self,
        settings: SearchSettings | None = None,
        rng: np.random.Generator | int | None = None,
        progress: bool | Callable[[int, int, float], None] = True,
        batch_size: int = 256,
        max_time_s: float | None = None,
    ) -> SearchReport:
        """Run the §6.3.2 metaheuristic; returns the report (``x`` = (k2, ρ, δρ)).

        Parameters
        ----------
        settings : SearchSettings, optional
            Default: §6.4.2's.
        rng : numpy.random.Generator or int, optional
            Random stream or seed.
        progress : bool or callable
            Show a progress bar (stderr), or a callback (see
            :func:`~ground.controller.metaheuristic.contracting_random_search`).
        batch_size : int
            Candidates per cost call.
        max_time_s : float, optional
            Wall-clock cap (stop reason ``"time_budget"``).
        """
        s = settings or SearchSettings()
        return contracting_random_search(
            lambda x: self.cost(x, s.tau_s, s.tau_max_s),
            s.center,
            s.half_width,
            n_loop=s.n_loop,
            n_rep=s.n_rep,
            n_total=s.n_total,
            threshold=s.threshold,
            e_max=s.e_max,
            width_factor=s.width_factor,
            convergence=s.convergence,  # type: ignore[arg-type]
            rng=rng,
            batch_size=batch_size,
            max_time_s=max_time_s,
            progress=progress,
            names=PARAM_NAMES,
        )

    def analyze(self, K: ArrayLike, tau_s: float, n_roots: int = 6) -> dict[str, Any]:
        """Delay margins (three methods), J_d at ``tau_s`` and rightmost roots for one K.

        ``J_d`` is ``None`` when the loop is unstable at ``tau_s`` (its norm is infinite).

        Parameters
        ----------
        K : array_like, shape (2, 6)
        tau_s : float
            Total delay τ1 + τ2 (s).
        n_roots : int
            Number of rightmost roots reported.
        """
        K = np.asarray(K, dtype=float)
        from ground.controller.stability import stability_verdict

        m = self.loop.margin(K)
        # The spectrum at tau_s decides, not tau_s < margin (a loop may be stable past a window).
        stable = stability_verdict(self.loop.A, self.loop.B @ K, tau_s, self.loop.C).stable
        certified = self.loop.closed_loop_dde(K, tau_s).rightmost(n_roots, DEFAULT_N_CHEB)
        roots = certified.roots
        poles = np.linalg.eigvals(self.loop.A + self.loop.B @ K)
        poles = poles[np.lexsort((-poles.imag, -poles.real))]
        return {
            "plant": "quadrotor",
            "trim": list(self.trim),
            "K": K.tolist(),
            "tau_s": tau_s,
            "delay_margin_s": m.margin_s,
            "delay_margin_kronecker_s": m.kronecker_s,
            "delay_margin_spectral_s": m.spectral_s,
            "margin_methods_agree": m.methods_agree,
            "delay_margin_sweep_s": float(self.loop.margin_sweep(K)[0]),
            "crossing_omega_rad_s": m.omega_rad_s,
            "stable_at_tau": stable,
            "J_d": self.loop.disturbance_norm_single(K, tau_s) if stable else None,
            "J_d_batched": float(self.loop.disturbance_norm(K, tau_s)[0][0]) if stable else None,
            "delay_free_poles": [[float(r.real), float(r.imag)] for r in poles],
            "rightmost_roots": [[float(r.real), float(r.imag)] for r in roots],
            "warnings": [w.to_json() for w in (*m.warnings, *certified.warnings)],
        }
