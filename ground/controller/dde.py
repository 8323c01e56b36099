"""Characteristic roots of retarded delay-differential equations.

A linear retarded DDE with discrete delays

    x'(t) = A0 x(t) + Σ_k A_k x(t − θ_k),    θ_k ≥ 0,

has the characteristic matrix ``M(s) = sI − A0 − Σ_k A_k e^{−sθ_k}``; its roots (``det M(s) = 0``)
decide stability (all roots in Re s < 0). No maintained Python library computes them
(python-control only offers ``pade``; TDS-CONTROL and DDE-BIFTOOL are MATLAB), so this module
implements the standard two-stage method:

1. **Spectral discretization of the infinitesimal generator** (Breda, Maset & Vermiglio, SIAM J.
   Sci. Comput. 27, 2005): the state ``φ ∈ C([−τ_max, 0], Rⁿ)`` is collocated at the ``N + 1``
   Chebyshev extremal points of ``[−τ_max, 0]``; ``d/dθ`` becomes the Chebyshev differentiation
   matrix and the boundary condition ``φ'(0) = A0 φ(0) + Σ A_k φ(−θ_k)`` the first block row
   (values at ``−θ_k`` by barycentric Lagrange interpolation). The eigenvalues of this
   ``n(N+1)``-square matrix approximate the rightmost roots with spectral accuracy.
2. **Newton polish** of each approximation on the eigen-pair system
   ``M(s) v = 0, cᴴ v = 1`` (quadratic convergence, to machine precision).

The thesis loops (ch. 2, 4–6) reduce to one total delay (``A1`` with ``θ = τ1 + τ2``), but the
class accepts any number of delays.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from ground.controller.root_certificate import RightmostRoots

__all__ = [
    "RetardedDDE",
    "RootsNotCertifiedWarning",
    "chebyshev_differentiation",
    "chebyshev_points",
]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]

#: Default number of Chebyshev intervals of the discretization (N + 1 collocation points).
DEFAULT_N_CHEB = 24
#: Newton polish: stop when the root step is below this relative size.
NEWTON_RTOL = 1e-13
#: Newton polish: after ``NEWTON_MAX_ITER`` steps, accept the root if the last step is below
#: this relative size (rounding in an ill-conditioned ``M(s)`` can keep steps near 1e-13).
NEWTON_ACCEPT_RTOL = 1e-8
#: Newton polish: at most this many iterations per root.
NEWTON_MAX_ITER = 30
#: Newton stops as diverged when |Re s|·τ_max exceeds this (e^{−sθ} near overflow).
_EXP_LIMIT = 600.0
#: A polished root that moved farther than this from its estimate (relative to ``1 + |s|``)
#: is treated as having jumped to another root and is discarded.
NEWTON_MAX_JUMP = 0.5


class RootsNotCertifiedWarning(UserWarning):
    """Issued by the array-returning shortcuts when the root set is not certified (the full
    result with its :class:`~ground.controller.analysis_warnings.AnalysisWarning` is
    :meth:`RetardedDDE.rightmost`)."""


def chebyshev_points(n_intervals: int) -> Array:
    """Chebyshev extremal points ``cos(jπ/N)``, ``j = 0..N``, from +1 down to −1.

    Parameters
    ----------
    n_intervals : int
        ``N`` (at least 1).

    Returns
    -------
    ndarray, shape (N + 1,)
    """
    return np.cos(np.pi * np.arange(n_intervals + 1) / n_intervals)


def chebyshev_differentiation(n_intervals: int) -> Array:
    """Chebyshev differentiation matrix on the points of :func:`chebyshev_points`.

    Trefethen, *Spectral Methods in MATLAB* (2000), program ``cheb``; the diagonal is computed
    by the negative-sum trick so that ``D @ ones = 0`` exactly.

    Parameters
    ----------
    n_intervals : int
        ``N`` (at least 1).

    Returns
    -------
    ndarray, shape (N + 1, N + 1)
    """
    t = chebyshev_points(n_intervals)
    c = np.ones(n_intervals + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(n_intervals + 1)
    dt = t[:, None] - t[None, :] + np.eye(n_intervals + 1)
    D = np.outer(c, 1.0 / c) / dt
    D -= np.diag(D.sum(axis=1))
    return D


def _barycentric_row(nodes: Array, x: float) -> Array:
    """Values at ``x`` of the Lagrange basis polynomials on Chebyshev extremal ``nodes``."""
    n = nodes.size - 1
    w = (-1.0) ** np.arange(n + 1)
    w[0] *= 0.5
    w[-1] *= 0.5
    diff = x - nodes
    hit = np.flatnonzero(np.abs(diff) < 1e-14 * max(1.0, abs(x)))
    if hit.size:
        row = np.zeros(n + 1)
        row[hit[0]] = 1.0
        return row
    terms = w / diff
    return terms / terms.sum()


@dataclass(frozen=True)
class _Delay:
    A: Array
    theta_s: float


class RetardedDDE:
    """The retarded DDE ``x' = A0 x + Σ_k A_k x(t − θ_k)``.

    Parameters
    ----------
    A0 : array_like, shape (n, n)
        Undelayed state matrix.
    delayed : sequence of (array_like (n, n), float)
        Pairs ``(A_k, θ_k)`` with ``θ_k ≥ 0`` in seconds.

    Examples
    --------
    x' = −x(t − 1) has its rightmost pair of roots at ≈ −0.3181 ± 1.3372j (Lambert W):

    >>> import numpy as np
    >>> dde = RetardedDDE([[0.0]], [([[-1.0]], 1.0)])
    >>> r = dde.rightmost_roots(2)
    >>> bool(abs(r[0].real + 0.31813) < 1e-4)
    True
    """

    def __init__(self, A0: ArrayLike, delayed: Sequence[tuple[ArrayLike, float]]) -> None:
        self.A0 = np.atleast_2d(np.asarray(A0, dtype=float))
        n = self.A0.shape[0]
        if self.A0.shape != (n, n):
            raise ValueError(f"A0 must be square, got shape {self.A0.shape}")
        delays = []
        for A_k, theta in delayed:
            A_k = np.atleast_2d(np.asarray(A_k, dtype=float))
            if A_k.shape != (n, n):
                raise ValueError(f"delayed matrix has shape {A_k.shape}, expected {(n, n)}")
            if not np.isfinite(theta) or theta < 0.0:
                raise ValueError(f"delays must be finite and >= 0, got {theta}")
            delays.append(_Delay(A_k, float(theta)))
        self._delays = tuple(delays)
        self.n = n
        self.tau_max_s = max((d.theta_s for d in delays), default=0.0)

    @property
    def delays(self) -> tuple[tuple[Array, float], ...]:
        """The ``(A_k, θ_k)`` pairs."""
        return tuple((d.A, d.theta_s) for d in self._delays)

    # ------------------------------------------------------------------ characteristic matrix
    def char_matrix(self, s: ArrayLike) -> CArray:
        """``M(s) = sI − A0 − Σ A_k e^{−sθ_k}``, vectorized over ``s``.

        Parameters
        ----------
        s : complex or array_like of complex
            Points in the complex plane, any shape ``S``.

        Returns
        -------
        ndarray, shape S + (n, n)
        """
        s = np.asarray(s, dtype=complex)
        eye = np.eye(self.n)
        M = s[..., None, None] * eye - self.A0
        for d in self._delays:
            M = M - np.exp(-s * d.theta_s)[..., None, None] * d.A
        return M

    def char_matrix_ds(self, s: ArrayLike) -> CArray:
        """Derivative ``M'(s) = I + Σ θ_k A_k e^{−sθ_k}``, vectorized like :meth:`char_matrix`.

        Parameters
        ----------
        s : complex or array_like of complex
            Points in the complex plane, any shape ``S``.

        Returns
        -------
        ndarray, shape S + (n, n)
        """
        s = np.asarray(s, dtype=complex)
        Md = np.broadcast_to(np.eye(self.n, dtype=complex), (*s.shape, self.n, self.n)).copy()
        for d in self._delays:
            Md = Md + (d.theta_s * np.exp(-s * d.theta_s))[..., None, None] * d.A
        return Md

    # ------------------------------------------------------------------ discretization
    def generator_matrix(self, n_cheb: int = DEFAULT_N_CHEB) -> Array:
        """Chebyshev collocation of the infinitesimal generator (Breda–Maset–Vermiglio).

        Parameters
        ----------
        n_cheb : int
            Number of Chebyshev intervals ``N``; the matrix has size ``n(N + 1)``.

        Returns
        -------
        ndarray, shape (n(N+1), n(N+1))
            Its eigenvalues approximate the characteristic roots. Without delays (all
            ``θ_k = 0``) it is simply ``A0 + Σ A_k`` of size ``n``.
        """
        if self.tau_max_s == 0.0:
            return self.A0 + sum((d.A for d in self._delays), np.zeros_like(self.A0))
        n, N, tau = self.n, n_cheb, self.tau_max_s
        t = chebyshev_points(N)
        theta_nodes = 0.5 * tau * (t - 1.0)  # 0 = θ_0 > θ_1 > ... > θ_N = −τ_max
        D = chebyshev_differentiation(N) * (2.0 / tau)
        G = np.kron(D, np.eye(n))
        first = np.zeros((n, n * (N + 1)))
        first[:, :n] += self.A0
        for d in self._delays:
            row = _barycentric_row(theta_nodes, -d.theta_s)
            first += np.kron(row[None, :], d.A)
        G[:n, :] = first
        return cast(Array, G)

    # ------------------------------------------------------------------ roots
    def newton_polish(
        self, s0: complex, v0: ArrayLike | None = None
    ) -> tuple[complex, CArray, bool]:
        """Newton iteration on ``M(s) v = 0, cᴴ v = 1`` starting from ``(s0, v0)``.

        Parameters
        ----------
        s0 : complex
            Root estimate.
        v0 : array_like, optional
            Null-vector estimate; by default the right singular vector of the smallest
            singular value of ``M(s0)``.

        Returns
        -------
        s : complex
            Polished root.
        v : ndarray
            Its null vector (``cᴴ v = 1`` with ``c = v0``).
        converged : bool
            Whether the step fell below ``NEWTON_RTOL · (1 + |s|)`` within ``NEWTON_MAX_ITER``
            steps, or the last step is below ``NEWTON_ACCEPT_RTOL · (1 + |s|)``.
        """
        s = complex(s0)
        if v0 is None:
            _, _, vh = np.linalg.svd(self.char_matrix(s))
            v = vh[-1].conj()
        else:
            v = np.asarray(v0, dtype=complex).copy()
        v = v / np.linalg.norm(v)
        c = v.copy()
        n = self.n
        J = np.zeros((n + 1, n + 1), dtype=complex)
        rhs = np.zeros(n + 1, dtype=complex)
        step_size = np.inf
        for _ in range(NEWTON_MAX_ITER):
            M = self.char_matrix(s)
            J[:n, :n] = M
            J[:n, n] = self.char_matrix_ds(s) @ v
            J[n, :n] = c.conj()
            J[n, n] = 0.0
            rhs[:n] = -(M @ v)
            rhs[n] = 1.0 - c.conj() @ v
            try:
                step = np.linalg.solve(J, rhs)
            except np.linalg.LinAlgError:
                return s, v, False
            v = v + step[:n]
            s = s + complex(step[n])
            step_size = float(abs(step[n]))
            if not np.isfinite(s) or abs(s.real * self.tau_max_s) > _EXP_LIMIT:
                return s, v, False  # diverged (e^{−sθ} would overflow)
            if step_size <= NEWTON_RTOL * (1.0 + abs(s)):
                return s, v, True
        return s, v, bool(step_size <= NEWTON_ACCEPT_RTOL * (1.0 + abs(s)))

    def rightmost(self, n_roots: int = 6, n_cheb: int = 16) -> RightmostRoots:
        """Certified rightmost roots and their multiplicities (see ``root_certificate``).

        Parameters
        ----------
        n_roots : int
            Distinct roots wanted (conjugate partners and ties in real part are added).
        n_cheb : int
            First discretization tried (doubled until the set is certified).

        Returns
        -------
        RightmostRoots
            Carries a ``roots_not_certified`` warning when no certificate was obtained.
        """
        from ground.controller.root_certificate import certified_rightmost_roots

        return certified_rightmost_roots(self, n_roots, n_cheb)

    def rightmost_roots(self, n_roots: int = 6, n_cheb: int = DEFAULT_N_CHEB) -> CArray:
        """Rightmost characteristic roots, sorted by decreasing real part (certified).

        Parameters
        ----------
        n_roots : int
            How many roots to return (each distinct root once, multiplicity in
            :meth:`rightmost`).
        n_cheb : int
            First Chebyshev discretization tried.

        Returns
        -------
        ndarray of complex
            ``n_roots`` roots, more when needed to keep a conjugate pair or a tie in real part
            together, sorted by real part (descending), ties by imaginary part (descending). A
            :class:`RootsNotCertifiedWarning` is issued when the set is not certified.
        """
        res = self.rightmost(n_roots, n_cheb)
        for w in res.warnings:
            if w.code == "roots_not_certified":
                warnings.warn(w.message, RootsNotCertifiedWarning, stacklevel=2)
        return res.roots

    def spectral_abscissa(self, n_cheb: int = 16) -> float:
        """Largest real part of the characteristic roots (certified rightmost root).

        Parameters
        ----------
        n_cheb : int
            First Chebyshev discretization tried.
        """
        res = self.rightmost(1, n_cheb)
        for w in res.warnings:
            if w.code == "roots_not_certified":
                warnings.warn(w.message, RootsNotCertifiedWarning, stacklevel=2)
        return res.abscissa

    def is_stable(self, n_cheb: int = DEFAULT_N_CHEB, margin: float = 0.0) -> bool:
        """Whether every characteristic root has ``Re s < margin``.

        Parameters
        ----------
        n_cheb : int
            Chebyshev intervals of the discretization.
        margin : float
            Abscissa (0 for stability, λ < 0 for regional stability).
        """
        return self.spectral_abscissa(n_cheb) < margin
