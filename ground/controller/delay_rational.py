"""Delay-rational transfer matrices: entries ``Σ_k z^k · n_k(s) / d(s)``.

The thesis's controllers (eqs. 3.11, 3.15, 4.11, 5.10, 6.10–6.11) are rational in ``s`` with
coefficients that are polynomials (or Laurent polynomials) in the delay operators
``z_j = exp(-s·τ_j)``. An entry is stored as a mapping from an integer exponent tuple
``k = (k_1, …, k_q)`` (over the delay basis ``(τ_1, …, τ_q)``, negative powers allowed) to a
numerator polynomial ``n_k(s)``, over one denominator ``d(s)``:

    e(s) = Σ_k  exp(-s · Σ_j k_j τ_j) · n_k(s) / d(s).

Polynomials are 1-D float arrays, highest power first (the ``numpy.polyval`` and python-control
convention). Products of opposite powers cancel by construction (exponents add:
``z1^{-1}·z1 = z1^0``), so :meth:`DelayRationalMatrix.max_prediction_s` decides realizability on
the simplified form: a term with a negative net delay ``Σ k_j τ_j < 0`` asks for prediction and is
not realizable.

Why hand-written: python-control has no multi-delay (quasi-polynomial) transfer functions (its
``pade`` only approximates a delay); this module keeps the delays exact and hands the delay-free
parts back as python-control :class:`~control.TransferFunction` objects (:meth:`parts`).

This coefficient representation is meant for small systems and for reporting (controller files).
For the 16-state crane the numerically robust route is the state-space one of
:mod:`ground.controller.decoupling`; both are checked against each other in the tests.

Examples
--------
>>> import numpy as np
>>> from ground.controller.delay_rational import DelayRationalMatrix
>>> basis = (0.12, 0.21)
>>> h = DelayRationalMatrix.scalar({(1, 0): [1.0]}, [1.0, 1.0], basis)   # z1/(s+1)
>>> g = DelayRationalMatrix.scalar({(-1, 0): [1.0, 1.0]}, [1.0], basis)  # z1^{-1}(s+1)
>>> (h @ g).simplify().max_prediction_s()
0.0
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:  # python-control is imported lazily: it costs seconds to import
    import control

__all__ = ["DelayRationalEntry", "DelayRationalMatrix", "Exponents", "stack_rows"]

Exponents = tuple[int, ...]
Array = NDArray[np.float64]


def _padd(a: Any, b: Any) -> Array:
    """``np.polyadd`` typed (numpy's stub says ``floating``; the coefficients are float64)."""
    return cast(Array, np.polyadd(a, b))


def _pmul(a: Any, b: Any) -> Array:
    """``np.polymul`` typed (as :func:`_padd`)."""
    return cast(Array, np.polymul(a, b))


#: Relative size below which a coefficient is treated as zero by :meth:`simplify`.
DEFAULT_ZERO_TOL = 1e-10
#: Relative size of a leading coefficient taken as round-off (a few ulps of the largest).
LEAD_TOL = 1e-14


def _poly(p: ArrayLike) -> Array:
    """Return ``p`` as a 1-D float array with leading zeros removed (``[0.]`` for zero)."""
    a = np.atleast_1d(np.asarray(p, dtype=float)).ravel()
    nz = np.flatnonzero(a)
    return a[nz[0] :] if nz.size else np.zeros(1)


def _is_zero(p: Array) -> bool:
    return not np.any(p)


def _degree(p: Array) -> int:
    """Degree of a trimmed polynomial; ``-1`` for the zero polynomial."""
    return -1 if _is_zero(p) else p.size - 1


@dataclass(frozen=True)
class DelayRationalEntry:
    """One scalar entry ``Σ_k z^k n_k(s) / d(s)``.

    Attributes
    ----------
    terms : dict
        Exponent tuple → numerator polynomial (highest power first). Absent exponent = zero.
    den : ndarray
        Common denominator polynomial (not zero).
    """

    terms: Mapping[Exponents, Array]
    den: Array = field(default_factory=lambda: np.ones(1))

    @staticmethod
    def make(
        terms: Mapping[tuple[int, ...], ArrayLike], den: ArrayLike = (1.0,)
    ) -> DelayRationalEntry:
        """Build an entry from plain sequences, dropping zero numerators."""
        d = _poly(den)
        if _is_zero(d):
            raise ZeroDivisionError("denominator polynomial is zero")
        out: dict[Exponents, Array] = {}
        for k, n in terms.items():
            p = _poly(n)
            key = tuple(int(v) for v in k)
            if key in out:
                p = _padd(out[key], p)
            if not _is_zero(p):
                out[key] = _poly(p)
            else:
                out.pop(key, None)
        return DelayRationalEntry(out, d)

    # -- algebra -----------------------------------------------------------------------------
    def __add__(self, other: DelayRationalEntry) -> DelayRationalEntry:
        if self.den.shape == other.den.shape and np.array_equal(self.den, other.den):
            terms = {k: v.copy() for k, v in self.terms.items()}
            for k, v in other.terms.items():
                terms[k] = _padd(terms[k], v) if k in terms else v
            return DelayRationalEntry.make(terms, self.den)
        terms = {k: _pmul(v, other.den) for k, v in self.terms.items()}
        for k, v in other.terms.items():
            w = _pmul(v, self.den)
            terms[k] = _padd(terms[k], w) if k in terms else w
        return DelayRationalEntry.make(terms, _pmul(self.den, other.den))

    def __neg__(self) -> DelayRationalEntry:
        return DelayRationalEntry({k: -v for k, v in self.terms.items()}, self.den)

    def __mul__(self, other: DelayRationalEntry | float) -> DelayRationalEntry:
        if not isinstance(other, DelayRationalEntry):
            return DelayRationalEntry.make(
                {k: v * float(other) for k, v in self.terms.items()}, self.den
            )
        terms: dict[Exponents, Array] = {}
        for k1, v1 in self.terms.items():
            for k2, v2 in other.terms.items():
                k = tuple(a + b for a, b in zip(k1, k2, strict=True))
                w = _pmul(v1, v2)
                terms[k] = _padd(terms[k], w) if k in terms else w
        return DelayRationalEntry.make(terms, _pmul(self.den, other.den))

    def is_zero(self) -> bool:
        """True if no term is left."""
        return not self.terms

    def inverse(self) -> DelayRationalEntry:
        """Inverse of a single-term entry ``z^k n/d → z^{-k} d/n``.

        Raises
        ------
        ValueError
            If the entry has several delay terms (its inverse is not delay-rational) or is zero.
        """
        if len(self.terms) != 1:
            raise ValueError(
                f"entry with {len(self.terms)} delay terms has no delay-rational inverse "
                "(need exactly one term, i.e. an invertible delay-free part)"
            )
        ((k, n),) = self.terms.items()
        return DelayRationalEntry.make({tuple(-v for v in k): self.den}, n)

    # -- evaluation and structure ------------------------------------------------------------
    def evaluate(
        self, s: NDArray[np.complex128], basis_s: Sequence[float]
    ) -> NDArray[np.complex128]:
        """Exact value at the complex points ``s`` (delays as exponentials, no approximation).

        Parameters
        ----------
        s : ndarray of complex
            Evaluation points.
        basis_s : sequence of float
            Delays ``(τ_1, …)`` the exponent tuples refer to.
        """
        tau = np.asarray(basis_s, dtype=float)
        num = np.zeros_like(s, dtype=complex)
        for k, n in self.terms.items():
            num += np.exp(-s * float(np.dot(k, tau))) * np.polyval(n, s)
        return num / np.polyval(self.den, s)

    def relative_degree(self) -> float:
        """``deg d − max_k deg n_k`` (``inf`` for the zero entry); ≥ 0 means proper."""
        if not self.terms:
            return float("inf")
        return float(_degree(self.den) - max(_degree(n) for n in self.terms.values()))

    def net_delays_s(self, basis_s: Sequence[float]) -> list[float]:
        """Net delay ``Σ k_j τ_j`` of each term (negative = prediction).

        Parameters
        ----------
        basis_s : sequence of float
            Delays ``(τ_1, …)`` the exponent tuples refer to.
        """
        tau = np.asarray(basis_s, dtype=float)
        return [float(np.dot(k, tau)) for k in self.terms]

    def simplify(self, tol: float = DEFAULT_ZERO_TOL, cancel: bool = True) -> DelayRationalEntry:
        """Drop negligible terms and round-off leading coefficients; cancel common roots.

        Coefficients are compared after the change of variable ``s = σ t`` with ``σ`` the typical
        root magnitude of ``d`` (so that a wide spread of root magnitudes is not mistaken for
        round-off). A term is dropped when its largest scaled coefficient is below ``tol`` times
        the largest scaled denominator coefficient (an entry that is pure round-off, such as an
        off-diagonal of ``M·M^{-1}``, vanishes). Leading scaled coefficients below ``tol`` times
        the largest one of their polynomial are removed (round-off must not lower the relative
        degree). A root
        ``r`` of ``d`` is cancelled when every numerator vanishes there
        (``|n_k(r)| ≤ 1e3·tol·Σ|n_k,i|·max(1,|r|)^deg``); complex roots go as real quadratic
        factors. The denominator is made monic.

        Parameters
        ----------
        tol : float
            Relative tolerance for negligible terms and for common roots (dimensionless).
        cancel : bool
            Cancel roots of the denominator common to every numerator.

        Returns
        -------
        DelayRationalEntry
            A new entry; this one is unchanged.
        """
        if not self.terms:
            return DelayRationalEntry({}, np.ones(1))
        sigma = 1.0
        den = _trim_leading(self.den, LEAD_TOL, sigma)
        dscale = float(np.max(_scaled_abs(den, sigma)))
        terms = {}
        for k, n in self.terms.items():
            if float(np.max(_scaled_abs(n, sigma))) > tol * dscale:
                terms[k] = _trim_leading(n, LEAD_TOL, sigma)
        if cancel and terms:
            den, terms = _cancel_common_roots(den, terms, tol)
        lead = den[0]
        return DelayRationalEntry.make({k: v / lead for k, v in terms.items()}, den / lead)


def _root_clusters(roots: NDArray[np.inexact[Any]]) -> list[tuple[complex, int]]:
    """Group roots closer than ``1e-2·max(1,|r|)``: a multiple root comes out of ``np.roots``
    as a cluster (a real one often as complex pairs) whose centroid is accurate. Returns
    ``(centroid, size)`` for real clusters and for complex clusters in the upper half plane
    (their conjugates are implied), largest first."""
    left = [complex(r) for r in roots]
    out: list[tuple[complex, int]] = []
    while left:
        r0 = left.pop(0)
        group = [r0] + [r for r in left if abs(r - r0) < 1e-2 * max(1.0, abs(r0))]
        for r in group[1:]:
            left.remove(r)
        c = complex(np.mean(group))
        if abs(c.imag) <= 1e-6 * max(1.0, abs(c)):
            out.append((complex(c.real, 0.0), len(group)))
        elif c.imag > 0:
            out.append((c, len(group)))
    return sorted(out, key=lambda t: -t[1])


def _scaled_abs(p: Array, sigma: float) -> Array:
    """``|p_k| σ^k`` (coefficient of ``s^k``): coefficients of ``p(σ t)``, comparable in size."""
    powers = np.arange(p.size - 1, -1, -1, dtype=float)
    return np.abs(p) * sigma**powers


def _trim_leading(p: Array, tol: float, sigma: float = 1.0) -> Array:
    """Remove leading coefficients below ``tol`` times the largest, compared on ``p(σ t)``."""
    p = _poly(p)
    sc = _scaled_abs(p, sigma)
    big = tol * float(np.max(sc))
    i = 0
    while i < p.size - 1 and sc[i] <= big:
        i += 1
    return p[i:]


def _cancel_common_roots(
    den: Array, terms: dict[Exponents, Array], tol: float
) -> tuple[Array, dict[Exponents, Array]]:
    """Remove roots of ``den`` shared by all numerators (see :meth:`DelayRationalEntry.simplify`).

    Each candidate factor is accepted only if the division remainders are negligible and the
    entry's value at a few probe points is unchanged to ``1e-8`` relative: roots of repeated
    factors are computed inaccurately, and a wrong cancellation must never change the entry.
    """
    probes = np.array([0.37 + 0.11j, 1.3j, -0.7 + 2.9j, 11.0j])

    def value(d: Array, ts: dict[Exponents, Array]) -> NDArray[np.complex128]:
        return np.array(
            [[np.polyval(n, s) / np.polyval(d, s) for s in probes] for n in ts.values()]
        )

    ref = value(den, terms)
    changed = True
    while changed and _degree(den) > 0:
        changed = False
        for c, mult in _root_clusters(np.roots(den)):
            base = (
                np.array([1.0, -c.real])
                if c.imag == 0.0
                else np.array([1.0, -2 * c.real, abs(c) ** 2])
            )
            for k in range(mult, 0, -1):
                factor = np.ones(1)
                for _ in range(k):
                    factor = _pmul(factor, base)
                if any(_degree(n) < factor.size - 1 for n in terms.values()):
                    continue
                new_den = _poly(np.polydiv(den, factor)[0])
                new_terms = {kk: _poly(np.polydiv(n, factor)[0]) for kk, n in terms.items()}
                val = value(new_den, new_terms)
                err = np.abs(val - ref)
                if np.all(err <= 1e-8 * np.abs(ref) + 1e-12 * np.max(np.abs(ref))):
                    den, terms = new_den, new_terms
                    changed = True
                    break
            if changed:
                break
    return den, terms


class DelayRationalMatrix:
    """A ``p × m`` matrix of :class:`DelayRationalEntry` over one delay basis.

    Parameters
    ----------
    entries : sequence of sequences of DelayRationalEntry
        Row-major entries.
    basis_s : sequence of float
        The delays ``(τ_1, …, τ_q)`` in seconds that the exponent tuples refer to.
    """

    def __init__(self, entries: Sequence[Sequence[DelayRationalEntry]], basis_s: Sequence[float]):
        self.basis_s = tuple(float(t) for t in basis_s)
        self.entries = [list(row) for row in entries]
        if not self.entries or any(len(r) != len(self.entries[0]) for r in self.entries):
            raise ValueError("entries must be a non-empty rectangular list of lists")

    # -- constructors ------------------------------------------------------------------------
    @classmethod
    def scalar(
        cls, terms: Mapping[tuple[int, ...], ArrayLike], den: ArrayLike, basis_s: Sequence[float]
    ) -> DelayRationalMatrix:
        """A ``1 × 1`` matrix ``Σ_k z^k n_k / d``."""
        return cls([[DelayRationalEntry.make(terms, den)]], basis_s)

    @classmethod
    def constant(
        cls, M: ArrayLike, basis_s: Sequence[float], exponents: Sequence[int] | None = None
    ):
        """Constant matrix ``z^k · M`` (``k`` = zeros by default)."""
        M = np.atleast_2d(np.asarray(M, dtype=float))
        k = tuple(exponents) if exponents is not None else (0,) * len(basis_s)
        return cls([[DelayRationalEntry.make({k: [v]}) for v in row] for row in M], basis_s)

    @classmethod
    def identity(cls, n: int, basis_s: Sequence[float]) -> DelayRationalMatrix:
        """``n × n`` identity."""
        return cls.constant(np.eye(n), basis_s)

    @classmethod
    def diag(cls, items: Sequence[DelayRationalMatrix]) -> DelayRationalMatrix:
        """Diagonal matrix of ``1 × 1`` matrices (all on the same basis)."""
        basis = items[0].basis_s
        n = len(items)
        zero = DelayRationalEntry({}, np.ones(1))
        rows = [[items[i].entries[0][0] if i == j else zero for j in range(n)] for i in range(n)]
        return cls(rows, basis)

    @classmethod
    def from_state_space(
        cls,
        A: ArrayLike,
        B: ArrayLike,
        C: ArrayLike,
        D: ArrayLike | None,
        basis_s: Sequence[float],
        exponents: Sequence[int] | None = None,
    ) -> DelayRationalMatrix:
        """``z^k (C (sI − A)^{-1} B + D)`` with every entry over ``det(sI − A)``.

        Numerators come from the identity ``c·adj(sI−A)·b = det(sI−A) − det(sI−A−b·c)``
        per entry (one ``np.poly`` per entry), so all entries share the denominator exactly.
        """
        A = np.atleast_2d(np.asarray(A, dtype=float))
        B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
        C = np.asarray(C, dtype=float).reshape(-1, A.shape[0])
        D = np.zeros((C.shape[0], B.shape[1])) if D is None else np.atleast_2d(np.asarray(D, float))
        k = tuple(exponents) if exponents is not None else (0,) * len(basis_s)
        a = np.poly(A) if A.size else np.ones(1)
        rows = []
        for i in range(C.shape[0]):
            row = []
            for j in range(B.shape[1]):
                num = np.polysub(a, np.poly(A + np.outer(B[:, j], C[i]))) if A.size else np.zeros(1)
                num = _padd(num, D[i, j] * a)
                row.append(DelayRationalEntry.make({k: num}, a))
            rows.append(row)
        return cls(rows, basis_s)

    # -- shape and algebra -------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        """``(p, m)``."""
        return len(self.entries), len(self.entries[0])

    def _check(self, other: DelayRationalMatrix) -> None:
        if not np.allclose(self.basis_s, other.basis_s, rtol=0.0, atol=1e-15):
            raise ValueError(f"delay bases differ: {self.basis_s} vs {other.basis_s}")

    def __add__(self, other: DelayRationalMatrix) -> DelayRationalMatrix:
        self._check(other)
        if self.shape != other.shape:
            raise ValueError(f"shape mismatch {self.shape} + {other.shape}")
        rows = [
            [a + b for a, b in zip(ra, rb, strict=True)]
            for ra, rb in zip(self.entries, other.entries, strict=True)
        ]
        return DelayRationalMatrix(rows, self.basis_s)

    def __neg__(self) -> DelayRationalMatrix:
        return DelayRationalMatrix([[-e for e in row] for row in self.entries], self.basis_s)

    def __sub__(self, other: DelayRationalMatrix) -> DelayRationalMatrix:
        return self + (-other)

    def __mul__(self, c: float) -> DelayRationalMatrix:
        return DelayRationalMatrix(
            [[e * float(c) for e in row] for row in self.entries], self.basis_s
        )

    __rmul__ = __mul__

    def __matmul__(self, other: DelayRationalMatrix) -> DelayRationalMatrix:
        self._check(other)
        p, n = self.shape
        n2, m = other.shape
        if n != n2:
            raise ValueError(f"shape mismatch {self.shape} @ {other.shape}")
        rows = []
        for i in range(p):
            row = []
            for j in range(m):
                acc = DelayRationalEntry({}, np.ones(1))
                for k in range(n):
                    a, b = self.entries[i][k], other.entries[k][j]
                    if a.is_zero() or b.is_zero():
                        continue
                    acc = acc + a * b
                row.append(acc)
            rows.append(row)
        return DelayRationalMatrix(rows, self.basis_s)

    def delayed(self, exponents: Sequence[int]) -> DelayRationalMatrix:
        """Multiply every entry by ``z^k`` (exponents may be negative).

        Parameters
        ----------
        exponents : sequence of int
            ``k = (k_1, …)``, one exponent per delay of ``basis_s``.

        Returns
        -------
        DelayRationalMatrix
        """
        k = tuple(int(v) for v in exponents)
        return self @ DelayRationalMatrix.constant(np.eye(self.shape[1]), self.basis_s, k)

    def det(self) -> DelayRationalEntry:
        """Determinant by cofactor expansion (sizes up to ~4; cost grows as n!)."""
        p, m = self.shape
        if p != m:
            raise ValueError("determinant of a non-square matrix")
        return _det([row[:] for row in self.entries])

    def inv(self) -> DelayRationalMatrix:
        """Inverse ``adj(M)/det(M)`` when ``det(M)`` is a single delay term times a rational.

        This covers the thesis's inverses (``[z C (sI−A)^{-1} B]^{-1}`` and the completed
        ``Ĥ^{-1}`` of eq. 4.11), whose delay-free parts are invertible rational matrices.

        Raises
        ------
        ValueError
            If the matrix is not square or its determinant has several delay terms.
        ZeroDivisionError
            If the determinant is identically zero.
        """
        p, m = self.shape
        if p != m:
            raise ValueError("inverse of a non-square matrix")
        d = self.det().simplify(cancel=False)
        if d.is_zero():
            raise ZeroDivisionError("matrix is singular (determinant is identically zero)")
        dinv = d.inverse()
        rows = []
        for i in range(p):
            row = []
            for j in range(p):
                minor = [
                    [self.entries[r][c] for c in range(p) if c != i] for r in range(p) if r != j
                ]
                cof = (
                    _det(minor)
                    if minor
                    else DelayRationalEntry.make({(0,) * len(self.basis_s): [1.0]})
                )
                if (i + j) % 2:
                    cof = -cof
                row.append(cof * dinv)
            rows.append(row)
        return DelayRationalMatrix(rows, self.basis_s)

    def simplify(self, tol: float = DEFAULT_ZERO_TOL, cancel: bool = True) -> DelayRationalMatrix:
        """Entry-wise :meth:`DelayRationalEntry.simplify`.

        Parameters
        ----------
        tol : float
            Relative size below which terms and leading coefficients count as round-off.
        cancel : bool
            Also cancel common numerator/denominator roots (value-checked).
        """
        return DelayRationalMatrix(
            [[e.simplify(tol, cancel) for e in row] for row in self.entries], self.basis_s
        )

    # -- evaluation --------------------------------------------------------------------------
    def evaluate(self, omega_rad_s: ArrayLike) -> NDArray[np.complex128]:
        """Exact frequency response on ``s = jω``, shape ``(n_w, p, m)``.

        Parameters
        ----------
        omega_rad_s : array_like
            Frequencies ω (rad/s).
        """
        s = 1j * np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
        return self.evaluate_s(s)

    def evaluate_s(self, s: ArrayLike) -> NDArray[np.complex128]:
        """Value at arbitrary complex points ``s``, shape ``(n_s, p, m)``.

        Parameters
        ----------
        s : complex or array_like of complex
            Points in the complex plane (flattened to ``n_s`` points).

        Returns
        -------
        ndarray of complex, shape (n_s, p, m)
        """
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        p, m = self.shape
        out = np.zeros((s.size, p, m), dtype=complex)
        for i in range(p):
            for j in range(m):
                if not self.entries[i][j].is_zero():
                    out[:, i, j] = self.entries[i][j].evaluate(s, self.basis_s)
        return out

    # -- structure ---------------------------------------------------------------------------
    def exponents(self) -> list[Exponents]:
        """Sorted list of the delay exponent tuples that occur."""
        ks = {k for row in self.entries for e in row for k in e.terms}
        return sorted(ks)

    def max_prediction_s(self) -> float:
        """Largest prediction ``max(0, −Σ k_j τ_j)`` over all terms; ``0`` = causal delays."""
        worst = 0.0
        for row in self.entries:
            for e in row:
                for d in e.net_delays_s(self.basis_s):
                    worst = max(worst, -d)
        return worst

    def column_delay_index_s(self) -> Array:
        """Index of realizability of each column (thesis §3.2.10): min net delay of its terms.

        Negative values mean the column needs that much prediction; ``+inf`` for a zero column.
        """
        p, m = self.shape
        out = np.full(m, np.inf)
        for j in range(m):
            for i in range(p):
                for d in self.entries[i][j].net_delays_s(self.basis_s):
                    out[j] = min(out[j], d)
        return out

    def relative_degrees(self) -> Array:
        """Per-entry relative degree (``inf`` for zero entries); all ≥ 0 ⇔ proper."""
        return np.array([[e.relative_degree() for e in row] for row in self.entries])

    def is_realizable(self, tol_s: float = 1e-12) -> bool:
        """Causal (no prediction beyond ``tol_s``) and proper in every delay-free part.

        Parameters
        ----------
        tol_s : float
            Largest prediction accepted as round-off, in s (:meth:`max_prediction_s`).

        Returns
        -------
        bool
        """
        return self.max_prediction_s() <= tol_s and bool(np.all(self.relative_degrees() >= 0))

    def parts(self) -> dict[Exponents, control.TransferFunction]:
        """Delay-free parts: ``M = Σ_k z^k M_k(s)`` with each ``M_k`` a python-control TF."""
        import control

        p, m = self.shape
        out = {}
        for k in self.exponents():
            num = [
                [list(self.entries[i][j].terms.get(k, np.zeros(1))) for j in range(m)]
                for i in range(p)
            ]
            den = [[list(self.entries[i][j].den) for j in range(m)] for i in range(p)]
            out[k] = control.tf(num, den)
        return out

    def to_json(self) -> dict:
        """Coefficient arrays per entry: ``{"basis_s", "entries": [[{"den", "terms"}]]}``."""
        return {
            "basis_s": list(self.basis_s),
            "entries": [
                [
                    {
                        "den": e.den.tolist(),
                        "terms": [
                            {"exponents": list(k), "num": n.tolist()}
                            for k, n in sorted(e.terms.items())
                        ],
                    }
                    for e in row
                ]
                for row in self.entries
            ],
        }

    @classmethod
    def from_json(cls, data: Mapping) -> DelayRationalMatrix:
        """Inverse of :meth:`to_json`."""
        rows = [
            [
                DelayRationalEntry.make(
                    {tuple(t["exponents"]): t["num"] for t in e["terms"]}, e["den"]
                )
                for e in row
            ]
            for row in data["entries"]
        ]
        return cls(rows, data["basis_s"])

    def __repr__(self) -> str:
        return (
            f"DelayRationalMatrix(shape={self.shape}, exponents={self.exponents()}, "
            f"basis_s={self.basis_s})"
        )


def _det(M: list[list[DelayRationalEntry]]) -> DelayRationalEntry:
    n = len(M)
    if n == 1:
        return M[0][0]
    acc: DelayRationalEntry | None = None
    for j in range(n):
        a = M[0][j]
        if a.is_zero():
            continue
        minor = [row[:j] + row[j + 1 :] for row in M[1:]]
        term = a * _det(minor)
        if j % 2:
            term = -term
        acc = term if acc is None else acc + term
    return acc if acc is not None else DelayRationalEntry({}, np.ones(1))


def stack_rows(blocks: Iterable[DelayRationalMatrix]) -> DelayRationalMatrix:
    """Stack matrices vertically (same basis and column count).

    Parameters
    ----------
    blocks : iterable of DelayRationalMatrix
        Blocks, top to bottom.
    """
    blocks = list(blocks)
    rows = [row for b in blocks for row in b.entries]
    return DelayRationalMatrix(rows, blocks[0].basis_s)
