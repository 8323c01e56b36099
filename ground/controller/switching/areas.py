"""Target operating areas of thesis §6.5.2: ``J_T`` (6.24)–(6.25), ``R_j(γ)`` (6.26), ``γ*_j``
(6.27)–(6.28), adjacency ``Λ_j`` and the dense-web test.

``J_T(ω, χ̄_j) = (1 − μ) max_i |ω_i − ȳ_{j,i}| + μ ‖ω − ȳ_j‖_2``: the OCR of (6.24) prints
``[0 0 1 0]`` in both places; the second is read as ``[0 0 0 1]`` (the vertical velocity), the
only reading that makes ``J_T`` a function of both outputs as (6.25) says. ``J_T`` is a norm of
``ω − ȳ_j``, so ``R_j(γ)`` is a convex ball with a rounded-square ("circular/rectangular",
§6.1 d) boundary, and two areas of radii ``γ_j, γ_k`` overlap exactly when
``J_T(ȳ_k, χ̄_j) ≤ γ_j + γ_k`` (their intersection then contains a point of the segment).

**The search** (6.27): ``γ*_j`` is found by bisection on ``[0, γ_max]``. For a trial ``γ`` the
transitions ``χ̄_j → ω`` (command (6.23) with ``ρ_s = χ̄_j``) are simulated for every ``ω`` of a
polar grid on ``R_j(γ)`` (``n_dir`` directions, the boundary ``J_T = γ`` and inner rings at the
given fractions of it) and ``γ`` passes when every point satisfies (6.19)–(6.20). The boundary
carries the largest commands; the inner ring guards against costs that are not monotone in the
amplitude. The costs vary smoothly with ``ω`` (the loops are smooth in the command), so between
neighbouring directions (22.5° apart for 16) they change little; the density is checked by
repeating the search with twice the directions (docs/reproduction.md).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ground.controller.switching.costs import good_performance

__all__ = [
    "AreaCheck",
    "AreaSearch",
    "adjacency",
    "adjacency_graph",
    "area_grid",
    "check_area",
    "dense_web",
    "j_t",
    "overlap_point",
    "search_gamma",
]

Array = NDArray[np.float64]


def j_t(omega: ArrayLike, y_bar: ArrayLike, mu: float) -> Array:
    """``J_T(ω, χ̄_j)`` of eqs. 6.24–6.25 (m/s).

    Parameters
    ----------
    omega : array_like, shape (..., 2)
        Performance outputs ``[0 I] ρ`` of trims.
    y_bar : array_like, shape (2,)
        ``[0 I] χ̄_j``.
    mu : float
        Weight ``μ`` (the one of ``J̃``).

    Returns
    -------
    ndarray, shape (...)

    Examples
    --------
    >>> float(j_t([4.0, 4.0], [1.0, 0.0], 0.3))  # 0.7 · 4 + 0.3 · 5
    4.3
    """
    d = np.asarray(omega, dtype=float) - np.asarray(y_bar, dtype=float)
    return (1.0 - mu) * np.max(np.abs(d), axis=-1) + mu * np.linalg.norm(d, axis=-1)


def area_grid(
    y_bar: ArrayLike, gamma: float, mu: float, n_dir: int, radii: Sequence[float]
) -> Array:
    """Polar grid on ``R_j(γ)`` (eq. 6.26): ``n_dir`` directions × the given boundary fractions.

    Parameters
    ----------
    y_bar : array_like, shape (2,)
        Centre ``[0 I] χ̄_j``.
    gamma : float
        Level ``γ > 0``.
    mu : float
        Weight of ``J_T``.
    n_dir : int
        Directions, evenly spaced from 0.
    radii : sequence of float
        Fractions in (0, 1] of the boundary ``J_T = γ``.

    Returns
    -------
    ndarray, shape (n_dir · len(radii), 2)
        Points ``ω`` with ``J_T(ω) = fraction · γ``.

    Examples
    --------
    >>> g = area_grid([0.0, 0.0], 1.0, 0.3, 4, [1.0])
    >>> np.round(g, 12).tolist()  # along an axis J_T = |d|
    [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [-0.0, -1.0]]
    """
    theta = 2.0 * np.pi * np.arange(n_dir) / n_dir
    unit = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    scale = 1.0 / j_t(unit, [0.0, 0.0], mu)  # J_T is positively homogeneous
    c = np.asarray(y_bar, dtype=float)
    pts = [c + (f * gamma) * scale[:, None] * unit for f in radii]
    return np.concatenate(pts, axis=0)


@dataclass(frozen=True)
class AreaCheck:
    """Result of checking (6.19)–(6.20) on the grid of ``R_j(γ)``.

    Attributes
    ----------
    gamma : float
    ok : bool
        Every grid point passes.
    worst_j_tilde_pct, worst_j_1_pct, worst_j_o_pct : float
        Largest costs over the grid (percent).
    first_failure : list of float or None
        A failing ``ω`` (m/s), if any.
    """

    gamma: float
    ok: bool
    worst_j_tilde_pct: float
    worst_j_1_pct: float
    worst_j_o_pct: float
    first_failure: list[float] | None


#: ``evaluate(y_s, points) -> list of Costs``: the transitions χ̄_j → ω of one controller.
Evaluator = Callable[[Array, Array], list]


def check_area(
    evaluate: Evaluator,
    y_bar: ArrayLike,
    gamma: float,
    *,
    mu: float,
    eps_tilde: float,
    eps_1: float,
    eps_o: float,
    n_dir: int,
    radii: Sequence[float],
) -> AreaCheck:
    """Check the good-performance test on the grid of ``R_j(γ)`` (the condition of eq. 6.27).

    Parameters
    ----------
    evaluate : callable
        ``evaluate(y_s, points)`` returns the :class:`~ground.controller.switching.costs.Costs`
        of the transitions from ``y_s`` to every point (e.g. :func:`transition_evaluator`).
    y_bar : array_like, shape (2,)
        Centre ``[0 I] χ̄_j`` (also the start ``ρ_s`` of the transitions).
    gamma : float
        Level.
    mu, eps_tilde, eps_1, eps_o : float
        Weight and thresholds (fractions).
    n_dir : int
        Grid directions.
    radii : sequence of float
        Grid boundary fractions.

    Returns
    -------
    AreaCheck
    """
    yb = np.asarray(y_bar, dtype=float)
    pts = area_grid(yb, gamma, mu, n_dir, radii)
    cs = evaluate(yb, pts)
    good = [good_performance(c, eps_tilde, eps_1, eps_o) for c in cs]
    bad = [i for i, g in enumerate(good) if not g]
    return AreaCheck(
        gamma=float(gamma),
        ok=not bad,
        worst_j_tilde_pct=max(c.j_tilde_pct for c in cs),
        worst_j_1_pct=max(c.j_1_pct for c in cs),
        worst_j_o_pct=max(c.j_o_pct for c in cs),
        first_failure=pts[bad[0]].tolist() if bad else None,
    )


@dataclass(frozen=True)
class AreaSearch:
    """``γ*_j`` (eq. 6.27) and the checks that bracket it.

    Attributes
    ----------
    gamma_star : float
        Largest level that passed (``γ_max`` if that passed: the area is bounded only by the
        search range).
    capped : bool
        ``γ_max`` itself passed.
    gamma_fail : float or None
        Smallest level that failed (``None`` if capped).
    checks : list of AreaCheck
        Every trial, in order.
    """

    gamma_star: float
    capped: bool
    gamma_fail: float | None
    checks: list[AreaCheck]


def search_gamma(check: Callable[[float], AreaCheck], gamma_max: float, tol: float) -> AreaSearch:
    """Bisection for ``γ*`` of eq. 6.27 on ``[0, γ_max]`` (``γ = 0`` passes trivially).

    Parameters
    ----------
    check : callable
        ``check(γ) -> AreaCheck`` (e.g. :func:`check_area` with its other arguments bound).
    gamma_max : float
        Upper end of the search (> 0).
    tol : float
        Stop when the bracket is narrower than this (> 0).

    Returns
    -------
    AreaSearch

    Examples
    --------
    >>> ok = lambda g: AreaCheck(g, g <= 1.3, 0.0, 0.0, 0.0, None)
    >>> r = search_gamma(ok, 4.0, 0.01)
    >>> r.gamma_star <= 1.3 < r.gamma_fail, r.gamma_fail - r.gamma_star <= 0.01, r.capped
    (True, True, False)
    """
    if not (gamma_max > 0.0 and tol > 0.0):
        raise ValueError("gamma_max and tol must be > 0")
    checks = [check(gamma_max)]
    if checks[0].ok:
        return AreaSearch(float(gamma_max), True, None, checks)
    lo, hi = 0.0, float(gamma_max)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        c = check(mid)
        checks.append(c)
        if c.ok:
            lo = mid
        else:
            hi = mid
    return AreaSearch(lo, False, hi, checks)


def adjacency(centres: ArrayLike, gammas: Sequence[float], mu: float) -> list[list[int]]:
    """``Λ_j``: indices ``k ≠ j`` whose target area overlaps ``T(χ̄_j)`` (§6.5.2).

    Parameters
    ----------
    centres : array_like, shape (μ, 2)
        ``[0 I] χ̄_j``.
    gammas : sequence of float
        ``γ*_j``.
    mu : float
        Weight of ``J_T``.

    Returns
    -------
    list of list of int

    Examples
    --------
    >>> adjacency([[0.0, 0.0], [3.0, 0.0], [9.0, 0.0]], [2.0, 1.5, 1.0], 0.3)
    [[1], [0], []]
    """
    c = np.asarray(centres, dtype=float)
    out: list[list[int]] = []
    for j in range(len(c)):
        d = j_t(c, c[j], mu)
        out.append([k for k in range(len(c)) if k != j and d[k] <= gammas[j] + gammas[k]])
    return out


def adjacency_graph(adj: Sequence[Sequence[int]]) -> Any:
    """The adjacency lists as a sparse graph with unit weights (for :mod:`scipy.sparse.csgraph`).

    Parameters
    ----------
    adj : sequence of sequence of int
        :func:`adjacency`.

    Returns
    -------
    scipy.sparse.csr_matrix
        ``(μ, μ)``, 1 where two points are adjacent.
    """
    from scipy.sparse import csr_matrix

    n = len(adj)
    rows = [j for j in range(n) for _ in adj[j]]
    cols = [k for j in range(n) for k in adj[j]]
    return csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))


def dense_web(adj: Sequence[Sequence[int]]) -> bool:
    """The dense-web principle of §6.5.2: no isolated point (``Λ_j ≠ ∅``) and no isolated
    subset (the adjacency graph is connected; the printed second condition is garbled, its
    explanation "no isolated subsets of nominal trim points" is what is tested).

    Parameters
    ----------
    adj : sequence of sequence of int
        :func:`adjacency`.

    Returns
    -------
    bool

    Examples
    --------
    >>> dense_web([[1], [0, 2], [1]]), dense_web([[1], [0], [3], [2]])
    (True, False)
    """
    from scipy.sparse.csgraph import connected_components

    if len(adj) == 0 or any(len(a) == 0 for a in adj):
        return False
    n_comp, _ = connected_components(adjacency_graph(adj), directed=False)
    return bool(n_comp == 1)


def overlap_point(
    y_j: ArrayLike, y_k: ArrayLike, gamma_j: float, gamma_k: float, mu: float
) -> Array:
    """An intermediate trim ``ρ_λ ∈ T(χ̄_j) ∩ T(χ̄_k)`` (Step 11): the middle of the overlap on
    the segment between the centres.

    On the segment the overlap is the stretch ``[d − γ_k, γ_j]`` of ``J_T``-distance from
    ``ȳ_j`` (``d = J_T(ȳ_k, χ̄_j)``); its middle is the point deepest inside both areas along
    the segment. For the thesis's two points it is ``(2.5, 1.5)`` whenever ``γ_j = γ_k``, the
    ``ρ_1`` of §6.5.3.1.

    Parameters
    ----------
    y_j, y_k : array_like, shape (2,)
        Centres.
    gamma_j, gamma_k : float
        Radii ``γ*``.
    mu : float
        Weight of ``J_T``.

    Returns
    -------
    ndarray, shape (2,)

    Raises
    ------
    ValueError
        If the areas do not overlap.

    Examples
    --------
    >>> overlap_point([1.0, 0.0], [4.0, 3.0], 3.0, 3.0, 0.3).tolist()
    [2.5, 1.5]
    """
    a = np.asarray(y_j, dtype=float)
    b = np.asarray(y_k, dtype=float)
    d = float(j_t(b, a, mu))
    if d > gamma_j + gamma_k:
        raise ValueError("the two target areas do not overlap")
    if d == 0.0:
        return a.copy()
    s = 0.5 * ((d - gamma_k) + gamma_j)
    s = min(max(s, 0.0), d)
    return a + (s / d) * (b - a)
