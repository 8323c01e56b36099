"""H∞ norm of delay transfer matrices given as frequency-response callables.

Delay transfer functions such as ``C (sI − A − e^{−sτ} BK)⁻¹ Q`` (eqs. 5.7c, 6.7c) are not
rational, so the Hamiltonian bisection behind python-control's ``system_norm`` does not apply.
The norm is computed here as ``sup_{ω ≥ 0} g(H(jω))`` by

1. a sweep on a grid that **includes ω = 0** (the disturbance peaks of ch. 5–6 sit at ω → 0,
   READING.md) and is logarithmic above it, then
2. a golden-section refinement on ``[ω_{i−1}, ω_{i+1}]`` around each of the largest grid
   peaks, until the bracket is below ``rtol · (ω_peak + ω_1)`` (``ω_1`` the first nonzero grid
   point); the gain error is then second order in that width.

``g`` is the largest singular value (``measure="sigma"``, the H∞ norm proper) or the largest
element modulus (``measure="elementwise"``, the criterion ``max_{i,j} ‖(h)_{i,j}‖∞`` of
eqs. 4.9/5.9/6.9 — the max over elements commutes with the sup over ω).

Caveat of any sweep: a peak narrower than the grid spacing between two grid points of lower
gain can be missed; the default grid (400 log points per 7 decades, ratio 1.04) resolves
resonances with damping ratio down to about 0.02.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ground.controller.analysis_warnings import AnalysisWarning

__all__ = [
    "HinfResult",
    "frequency_grid",
    "gain",
    "hinf_norm",
    "peak_gain_batched",
    "system_frequency_grid",
]

Array = NDArray[np.float64]
Measure = Literal["sigma", "elementwise"]

#: Golden ratio conjugate (bracket shrink factor per golden-section step).
_INV_PHI = (np.sqrt(5.0) - 1.0) / 2.0
#: Default relative tolerance of the refinement (on the peak frequency bracket).
DEFAULT_RTOL = 1e-9


@dataclass(frozen=True)
class HinfResult:
    """Peak gain and where it is.

    Attributes
    ----------
    norm : float
        ``sup_ω g(H(jω))``.
    omega_peak_rad_s : float
        Frequency of the peak (0.0 when the supremum is at ω = 0).
    n_evals : int
        Frequency points evaluated.
    warnings : tuple of AnalysisWarning
        ``peak_at_grid_edge`` when the largest gain is at the top of the grid (the supremum
        may lie beyond it).
    """

    norm: float
    omega_peak_rad_s: float
    n_evals: int
    warnings: tuple[AnalysisWarning, ...] = ()


def frequency_grid(
    omega_min_rad_s: float = 1e-4, omega_max_rad_s: float = 1e3, n_grid: int = 400
) -> Array:
    """``[0, logspace(omega_min, omega_max, n_grid)]``: the sweep grid, ω = 0 included.

    Parameters
    ----------
    omega_min_rad_s, omega_max_rad_s : float
        Range of the logarithmic part (rad/s), ``0 < min < max``.
    n_grid : int
        Number of logarithmic points.

    Returns
    -------
    ndarray, shape (n_grid + 1,)
    """
    return np.concatenate(
        [[0.0], np.logspace(np.log10(omega_min_rad_s), np.log10(omega_max_rad_s), n_grid)]
    )


#: The system grid spans its scales (pole moduli, 1/τ) widened by this factor on each side.
SCALE_MARGIN = 100.0
#: Logarithmic points per decade of the system grid.
POINTS_PER_DECADE = 60


def system_frequency_grid(
    scales_rad_s: ArrayLike, points_per_decade: int = POINTS_PER_DECADE
) -> Array:
    """Sweep grid from the system's own frequency scales (issue 14, failure E).

    Parameters
    ----------
    scales_rad_s : array_like
        Characteristic frequencies: moduli of poles, ``1/τ``, norms (non-positive and
        non-finite entries are ignored).
    points_per_decade : int
        Density of the logarithmic part (60: ratio 1.039, resolves damping ratios to ≈ 0.02
        before refinement).

    Returns
    -------
    ndarray
        ``[0, logspace(min/100, max·100)]``; the default grid of :func:`frequency_grid` when no
        scale is positive.

    Examples
    --------
    >>> g = system_frequency_grid([5e3, 1.0])
    >>> round(float(g[1]), 9), round(float(g[-1]), 3)
    (0.01, 500000.0)
    """
    sc = np.asarray(scales_rad_s, dtype=float).ravel()
    sc = sc[np.isfinite(sc) & (sc > 0.0)]
    if sc.size == 0:
        return frequency_grid()
    lo, hi = float(sc.min()) / SCALE_MARGIN, float(sc.max()) * SCALE_MARGIN
    n = max(int(np.ceil(points_per_decade * np.log10(hi / lo))), 2)
    return frequency_grid(lo, hi, n)


def gain(values: NDArray[np.complex128], measure: Measure = "sigma") -> Array:
    """Gain of frequency-response samples.

    Parameters
    ----------
    values : ndarray, shape (..., p, m)
        ``H(jω)`` samples.
    measure : {"sigma", "elementwise"}
        Largest singular value, or largest element modulus.

    Returns
    -------
    ndarray, shape (...)
    """
    if measure == "sigma":
        return cast(Array, np.linalg.svd(values, compute_uv=False)[..., 0])
    if measure == "elementwise":
        return np.abs(values).max(axis=(-2, -1))
    raise ValueError(f"unknown measure {measure!r}")


def _as_matrix(values: NDArray[np.complex128]) -> NDArray[np.complex128]:
    values = np.asarray(values, dtype=complex)
    return values[..., None, None] if values.ndim == 1 else values


def hinf_norm(
    H: Callable[[Array], NDArray[np.complex128]],
    omega_grid: Array | None = None,
    *,
    measure: Measure = "sigma",
    rtol: float = DEFAULT_RTOL,
    n_peaks: int = 3,
) -> HinfResult:
    """Peak gain ``sup_{ω≥0} g(H(jω))`` by grid sweep plus golden-section refinement.

    Parameters
    ----------
    H : callable
        ``H(omega)`` with ``omega`` of shape ``(k,)`` returns ``H(jω)`` of shape ``(k, p, m)``
        (or ``(k,)`` for a scalar transfer function).
    omega_grid : ndarray, optional
        Increasing sweep grid starting at 0; default :func:`frequency_grid`.
    measure : {"sigma", "elementwise"}
        See :func:`gain`.
    rtol : float
        Stop the refinement when the bracket is below ``rtol · (ω_peak + ω_1)``.
    n_peaks : int
        Number of largest local grid maxima refined.

    Returns
    -------
    HinfResult

    Examples
    --------
    >>> import numpy as np
    >>> H = lambda w: np.exp(-0.3j * w) / (1j * w + 2.0)     # e^{−0.3s}/(s + 2)
    >>> round(hinf_norm(H).norm, 12)
    0.5
    """
    grid = frequency_grid() if omega_grid is None else np.asarray(omega_grid, dtype=float)
    if grid[0] != 0.0 or np.any(np.diff(grid) <= 0):
        raise ValueError("omega_grid must be increasing and start at 0")

    def g(w: Array) -> Array:
        return gain(_as_matrix(H(np.asarray(w, dtype=float))), measure)

    values = g(grid)
    n_evals = grid.size
    padded = np.concatenate([[-np.inf], values, [-np.inf]])
    is_peak = (padded[1:-1] >= padded[:-2]) & (padded[1:-1] >= padded[2:])
    peaks = np.flatnonzero(is_peak)
    peaks = peaks[np.argsort(values[peaks])[::-1][:n_peaks]]
    best, best_w = float(values.max()), float(grid[int(values.argmax())])
    for i in map(int, peaks):
        lo = grid[max(i - 1, 0)]
        hi = grid[min(i + 1, grid.size - 1)]
        w, v, k = _golden_max(g, float(lo), float(hi), rtol * (grid[i] + grid[1]))
        n_evals += k
        if v > best:
            best, best_w = v, w
    warns: tuple[AnalysisWarning, ...] = ()
    if int(values.argmax()) == grid.size - 1 or best_w >= grid[-1] * (1.0 - 1e-9):
        warns = (
            AnalysisWarning(
                "peak_at_grid_edge",
                f"the largest gain {best:.6g} is at the top of the frequency grid "
                f"({grid[-1]:.6g} rad/s); the supremum may lie above it",
            ),
        )
    return HinfResult(best, best_w, n_evals, warns)


def _golden_max(
    g: Callable[[Array], Array], lo: float, hi: float, xtol: float
) -> tuple[float, float, int]:
    """Golden-section maximisation of a scalar function on ``[lo, hi]`` (endpoints included)."""
    a, b = lo, hi
    c = b - _INV_PHI * (b - a)
    d = a + _INV_PHI * (b - a)
    fc, fd = g(np.array([c]))[0], g(np.array([d]))[0]
    n = 2
    while b - a > xtol:
        if fc >= fd:
            b, d, fd = d, c, fc
            c = b - _INV_PHI * (b - a)
            fc = g(np.array([c]))[0]
        else:
            a, c, fc = c, d, fd
            d = a + _INV_PHI * (b - a)
            fd = g(np.array([d]))[0]
        n += 1
    ends = g(np.array([lo, hi]))
    cands = [(fc, c), (fd, d), (ends[0], lo), (ends[1], hi)]
    v, w = max(cands)
    return float(w), float(v), n + 2


def peak_gain_batched(
    H_grid: NDArray[np.complex128],
    omega_grid: Array,
    H_at: Callable[[Array], NDArray[np.complex128]],
    *,
    measure: Measure = "sigma",
    n_refine: int = 30,
) -> tuple[Array, Array]:
    """Peak gains of a batch of transfer matrices: grid maximum then vectorized golden section.

    Parameters
    ----------
    H_grid : ndarray, shape (batch, k, p, m)
        Responses of every batch member on ``omega_grid`` (computed by the caller, typically
        with precomputed resolvents).
    omega_grid : ndarray, shape (k,)
        Increasing, starting at 0.
    H_at : callable
        ``H_at(omega)`` with ``omega`` of shape ``(batch,)`` (one frequency per member)
        returns ``(batch, p, m)``.
    measure : {"sigma", "elementwise"}
        See :func:`gain`.
    n_refine : int
        Golden-section steps on each member's bracket ``[ω_{i−1}, ω_{i+1}]`` around its grid
        maximum (each shrinks it by 0.618; 30 steps ≈ 6·10⁻⁷ of the bracket).

    Returns
    -------
    norm : ndarray, shape (batch,)
    omega_peak_rad_s : ndarray, shape (batch,)

    Notes
    -----
    Only the global grid maximum of each member is refined (the single-system
    :func:`hinf_norm` refines several local maxima).
    """
    values = gain(H_grid, measure)
    batch = values.shape[0]
    i = values.argmax(axis=1)
    best = values[np.arange(batch), i]
    best_w = omega_grid[i]
    a = omega_grid[np.maximum(i - 1, 0)].astype(float)
    b = omega_grid[np.minimum(i + 1, omega_grid.size - 1)].astype(float)

    def g(w: Array) -> Array:
        return gain(H_at(w), measure)

    c = b - _INV_PHI * (b - a)
    d = a + _INV_PHI * (b - a)
    fc, fd = g(c), g(d)
    for _ in range(n_refine):
        left = fc >= fd
        # left: keep [a, d]; right: keep [c, b]
        b = np.where(left, d, b)
        a = np.where(left, a, c)
        new_c = b - _INV_PHI * (b - a)
        new_d = a + _INV_PHI * (b - a)
        c_next = np.where(left, new_c, d)
        d_next = np.where(left, c, new_d)
        f_new = g(np.where(left, new_c, new_d))
        fc_next = np.where(left, f_new, fd)
        fd_next = np.where(left, fc, f_new)
        c, d, fc, fd = c_next, d_next, fc_next, fd_next
    for w, f in ((c, fc), (d, fd)):
        better = f > best
        best = np.where(better, f, best)
        best_w = np.where(better, w, best_w)
    return best, best_w
