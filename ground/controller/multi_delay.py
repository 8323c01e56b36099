"""Two-delay systems ``x' = A0 x + A1 x(t − τ1) + A2 x(t − τ2)``: margin along a ray and the
stability region in the (τ1, τ2) plane (issue 14).

* :func:`ray_margin` — along ``τ2 = c·τ1``: the certified spectral abscissa
  (:mod:`ground.controller.root_certificate`) is sampled on a τ1 grid and the first sign change
  is refined by Brent's method; the crossing is then confirmed on the exact characteristic
  equation (a root ``jω`` with ``σ_min(M(jω)) ≈ 0`` at the returned delay).
* :func:`stability_region` — the certified spectral abscissa on a (τ1, τ2) grid; the stability
  boundary (the stability crossing curves of Gu, Niculescu & Chen, J. Math. Anal. Appl. 311,
  2005, where they bound the region) is its zero level set, traced by ``contourpy`` (the
  contouring library behind matplotlib) and drawn by :meth:`StabilityRegion.plot`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import cast

import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from ground.controller.analysis_warnings import AnalysisWarning
from ground.controller.dde import RetardedDDE

__all__ = ["RayMargin", "StabilityRegion", "ray_margin", "stability_region"]

Array = NDArray[np.float64]

#: Brent tolerance on τ1 (s).
TAU_XTOL_S = 1e-12
#: The confirmed root at the ray margin must satisfy |Re s| below this (relative to 1 + |s|).
CONFIRM_TOL = 1e-8


def _matrices(A0: ArrayLike, A1: ArrayLike, A2: ArrayLike) -> tuple[Array, Array, Array]:
    mats = [np.atleast_2d(np.asarray(M, dtype=float)) for M in (A0, A1, A2)]
    n = mats[0].shape[0]
    for M in mats:
        if M.shape != (n, n):
            raise ValueError(f"A0, A1, A2 must all be {n}×{n}, got {M.shape}")
        if not np.all(np.isfinite(M)):
            raise ValueError("matrices must be finite")
    return mats[0], mats[1], mats[2]


def _abscissa(
    A0: Array, A1: Array, A2: Array, tau1: float, tau2: float, warns: list[AnalysisWarning]
) -> float:
    res = RetardedDDE(A0, [(A1, tau1), (A2, tau2)]).rightmost(1)
    for w in res.warnings:
        if w not in warns:
            warns.append(w)
    return res.abscissa


@dataclass(frozen=True)
class RayMargin:
    """Margin along the ray ``τ2 = c·τ1``.

    Attributes
    ----------
    tau1_s, tau2_s : float
        First point of the ray where a root reaches the imaginary axis (``inf`` if none up to
        the search bound, 0 if unstable at τ = 0).
    c : float
        Slope of the ray.
    omega_rad_s : float
        Crossing frequency (NaN if none).
    residual : float
        ``σ_min(M(jω)) / (ω + ‖A0‖ + ‖A1‖ + ‖A2‖)`` at the crossing (the confirmation: ≈ 1e-16
        when ``jω`` is a root; NaN if none).
    warnings : tuple of AnalysisWarning
    """

    tau1_s: float
    tau2_s: float
    c: float
    omega_rad_s: float
    residual: float
    warnings: tuple[AnalysisWarning, ...]


def ray_margin(
    A0: ArrayLike,
    A1: ArrayLike,
    A2: ArrayLike,
    c: float,
    tau1_upper_s: float,
    n_grid: int = 40,
) -> RayMargin:
    """Smallest τ1 on the ray ``τ2 = c·τ1`` at which the system loses stability.

    Parameters
    ----------
    A0, A1, A2 : array_like, shape (n, n)
    c : float
        Ray slope, ``c ≥ 0``.
    tau1_upper_s : float
        Search interval ``[0, tau1_upper_s]`` for τ1.
    n_grid : int
        Grid intervals of the sign scan (a crossing and return within one step is missed).

    Returns
    -------
    RayMargin

    Examples
    --------
    With ``A2 = 0`` the ray margin is the single-delay margin (π/2 for ``x' = −x(t − τ1)``):

    >>> m = ray_margin([[0.0]], [[-1.0]], [[0.0]], 2.0, 3.0)
    >>> round(m.tau1_s, 9), round(m.tau2_s, 9)
    (1.570796327, 3.141592654)
    """
    A0, A1, A2 = _matrices(A0, A1, A2)
    if not (np.isfinite(c) and c >= 0.0):
        raise ValueError(f"ray slope c must be finite and >= 0, got {c}")
    if not (np.isfinite(tau1_upper_s) and tau1_upper_s > 0.0):
        raise ValueError("tau1_upper_s must be finite and positive")
    warns: list[AnalysisWarning] = []

    def f(t: float) -> float:
        return _abscissa(A0, A1, A2, t, c * t, warns)

    if f(0.0) >= 0.0:
        return RayMargin(0.0, 0.0, c, float("nan"), float("nan"), tuple(warns))
    grid = np.linspace(0.0, tau1_upper_s, n_grid + 1)
    prev = 0.0
    for t in grid[1:]:
        if f(float(t)) >= 0.0:
            t_star = float(
                scipy.optimize.brentq(
                    f, prev, float(t), xtol=TAU_XTOL_S, rtol=4 * np.finfo(float).eps
                )
            )
            return _confirmed(A0, A1, A2, c, t_star, warns)
        prev = float(t)
    return RayMargin(float("inf"), float("inf"), c, float("nan"), float("nan"), tuple(warns))


def _confirmed(
    A0: Array, A1: Array, A2: Array, c: float, t_star: float, warns: list[AnalysisWarning]
) -> RayMargin:
    dde = RetardedDDE(A0, [(A1, t_star), (A2, c * t_star)])
    s = dde.rightmost(1).roots[0]
    sv = np.linalg.svd(dde.char_matrix(1j * abs(s.imag)), compute_uv=False)
    scale = abs(s) + sum(float(np.linalg.norm(M, 2)) for M in (A0, A1, A2))
    residual = float(sv[-1] / scale)
    if abs(s.real) > CONFIRM_TOL * (1.0 + abs(s)):
        warns.append(
            AnalysisWarning(
                "roots_not_certified",
                f"ray margin τ1 = {t_star:.9g} s: the rightmost root there has real part "
                f"{s.real:.3g}, not 0 (the abscissa jumps: a crossing from far away)",
            )
        )
    return RayMargin(t_star, c * t_star, c, float(abs(s.imag)), residual, tuple(warns))


@dataclass(frozen=True)
class StabilityRegion:
    """Spectral abscissa on a (τ1, τ2) grid, the stable set and its boundary.

    Attributes
    ----------
    tau1_s, tau2_s : ndarray
        Grid axes.
    abscissa : ndarray, shape (len(tau1_s), len(tau2_s))
        Certified spectral abscissa at each grid point.
    warnings : tuple of AnalysisWarning
        Certification warnings met on the grid (each distinct one once).
    """

    tau1_s: Array
    tau2_s: Array
    abscissa: Array
    warnings: tuple[AnalysisWarning, ...] = field(default=())

    @property
    def stable(self) -> NDArray[np.bool_]:
        """Grid points with every root in ``Re s < 0``."""
        return self.abscissa < 0.0

    def boundary_curves(self) -> list[Array]:
        """Zero level set of the abscissa: polylines of ``(τ1, τ2)`` points (s), each ``(k, 2)``.

        Returns
        -------
        list of ndarray
        """
        import contourpy

        gen = contourpy.contour_generator(
            x=self.tau2_s, y=self.tau1_s, z=self.abscissa, name="serial"
        )
        # Line type Separate (the default): a list of (k, 2) arrays, one per curve.
        lines = cast(list[NDArray[np.float64]], gen.lines(0.0))
        return [np.column_stack([ln[:, 1], ln[:, 0]]) for ln in lines]

    def plot(self, path: str | Path, title: str = "") -> Path:
        """Save a picture: stable set shaded, boundary curves drawn, axes in seconds.

        Parameters
        ----------
        path : str or Path
            Output image (format from the suffix, e.g. ``.png``, ``.svg``).
        title : str
            Figure title.

        Returns
        -------
        Path
        """
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(5.5, 4.5))
        lowest = float(np.min(self.abscissa))
        if lowest < 0.0:
            ax.contourf(
                self.tau1_s,
                self.tau2_s,
                self.abscissa.T,
                levels=[lowest - 1.0, 0.0],
                colors=["#cfe8cf"],
            )
        for line in self.boundary_curves():
            ax.plot(line[:, 0], line[:, 1], color="k", lw=1.2)
        ax.set_xlabel("τ1 (s)")
        ax.set_ylabel("τ2 (s)")
        ax.set_title(title or "stability region (shaded) and boundary")
        out = Path(path)
        fig.savefig(out, dpi=120, bbox_inches="tight")
        plt.close(fig)
        return out


def stability_region(
    A0: ArrayLike, A1: ArrayLike, A2: ArrayLike, tau1_s: ArrayLike, tau2_s: ArrayLike
) -> StabilityRegion:
    """Certified spectral abscissa of ``x' = A0 x + A1 x(t − τ1) + A2 x(t − τ2)`` on a grid.

    Parameters
    ----------
    A0, A1, A2 : array_like, shape (n, n)
    tau1_s, tau2_s : array_like
        Nonnegative, increasing grid axes (s).

    Returns
    -------
    StabilityRegion

    Notes
    -----
    Cost: one certified rightmost-root computation per grid point.
    """
    A0, A1, A2 = _matrices(A0, A1, A2)
    t1 = np.asarray(tau1_s, dtype=float)
    t2 = np.asarray(tau2_s, dtype=float)
    for t in (t1, t2):
        if t.ndim != 1 or t.size < 2 or np.any(t < 0) or np.any(np.diff(t) <= 0):
            raise ValueError("delay grids must be increasing, nonnegative, at least 2 points")
    warns: list[AnalysisWarning] = []
    ab = np.empty((t1.size, t2.size))
    for i, a in enumerate(t1):
        for j, b in enumerate(t2):
            ab[i, j] = _abscissa(A0, A1, A2, float(a), float(b), warns)
    return StabilityRegion(t1, t2, ab, tuple(warns))
