"""I/O decoupling with a static multi-delay feedback and a dynamic delayed precompensator.

Loop (thesis eqs. 3.9–3.12, 4.2–4.6, 5.4–5.7, 6.4–6.7), with ``z_u`` the delay of the commands
at the actuators and ``z_ψ`` the delay of the measurements at the controller::

    ẋ = A x + B u(t − τ_u) + Q ξ,   y = C x,   ψ = L x(t − τ_ψ),
    U(s) = K Ψ(s) + G(s, z_1, z_2) Ω(s)
    ⇒ Y = z_u C (sI − A − z_u z_ψ B K L)^{-1} B G Ω + C (sI − A − z_u z_ψ B K L)^{-1} Q Ξ.

The decoupling precompensator (eqs. 3.15b, 5.10, 6.10–6.11; square case) is

    G = [I − z_u z_ψ K L (sI − A)^{-1} B] · [z_u C (sI − A)^{-1} B]^{-1} · diag(h_i),

and for more inputs than outputs (eq. 4.11, the redundant robot) the inverse is taken of the
completed matrix ``Ĥ = [z_u C (sI−A)^{-1} B; Λ]`` with constant completion rows ``Λ``
(``H†_j = λ_j``) and ``N = 0``. With ``h_i = z_u·h̃_i`` the ``z_u^{-1}`` of the inverse cancels
(index of realizability of ``H_B^{-1}`` is ``−τ_u``, §3.2.10), so
``G = W(s) − z_u z_ψ K L Φ(s) B W(s)``
with ``W = [C Φ B; Λ]^{-1} [diag h̃_i; 0]`` and ``Φ = (sI − A)^{-1}``.

Numerics. ``W`` is not formed from polynomial coefficients (degree ~45 for the 16-state crane,
hopeless in floating point) but realized directly in state space through the relative-degree
(Falb–Wolovich) structure of ``(A, B, C)``: with ``r_i`` the relative degree of output ``i`` and the
decoupling matrix ``D* = [C_i A^{r_i−1} B; Λ]`` (invertible ⇔ this design exists), the signal
``v = W ω`` is the input that makes a copy of the plant follow ``C x = h̃ ω`` exactly; its state
is ``[ξ; η]`` (the states of the ``h̃_i`` and the plant's zero dynamics ``η``). The plant copy's
state ``x`` is an algebraic function of ``[ξ; η]``, so ``K L Φ B W ω = K L x`` needs no extra
states. Poles of ``G``: the poles of the ``h̃_i`` and the transmission zeros of the completed plant
(reported by :meth:`DecouplingDesign.poles`; unstable zeros make ``G`` unstable, which eq. 3.16's
``α_j`` are meant to cancel).

The design is checked independently by :func:`closed_loop_response` (direct complex solves of the
loop at each frequency) and by the pointwise formula :func:`precompensator_formula_response`.

Examples
--------
>>> import numpy as np
>>> from ground.controller.decoupling import DelayedPlant, lag_shape, design_decoupling
>>> A = np.array([[0.0, 1.0], [-2.0, -3.0]])
>>> B = np.array([[0.0], [1.0]]); C = np.array([[1.0, 0.0]])
>>> plant = DelayedPlant(A, B, C, L=np.eye(2), tau1_s=0.1, tau2_s=0.2)
>>> d = design_decoupling(plant, K=np.zeros((1, 2)), shapes=[lag_shape([0.5, 0.6, 0.7])])
>>> d.relative_degrees.tolist()
[2]
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal, cast

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from ground.controller.delay_rational import DelayRationalMatrix, Exponents, stack_rows

if TYPE_CHECKING:  # python-control is imported lazily: it costs seconds to import
    import control

__all__ = [
    "H_SHAPE_EQUATIONS",
    "DecouplingDesign",
    "DelayedPlant",
    "HShape",
    "closed_loop_response",
    "crane_shape",
    "design_decoupling",
    "disturbance_response",
    "h_shape",
    "lag_shape",
    "minimal_realization",
    "precompensator_delay_rational",
    "precompensator_formula_response",
    "relative_degree_structure",
    "state_response",
    "transmission_zeros",
    "zero_dynamics_eigenvalues",
]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]

#: Relative threshold for deciding that ``C_i A^k B`` is zero (relative degree).
RELDEG_TOL = 1e-10
#: Cancelled modes of ``G`` with ``Re λ ≥ −CANCEL_MARGIN`` are removed from its realization.
CANCEL_MARGIN = 1e-6
#: Largest accepted condition number of the decoupling matrix ``D*``.
MAX_COND_DSTAR = 1e12


@dataclass(frozen=True)
class DelayedPlant:
    """Linear plant with constant actuation and measurement delays.

    Parameters
    ----------
    A, B, C, L : array_like
        ``ẋ = A x + B u(t − τ_u)``, ``y = C x``, ``ψ = L x(t − τ_ψ)``.
    Q : array_like, optional
        Disturbance matrix (thesis Q, J or D), ``n × n_ξ``.
    tau1_s, tau2_s : float
        The thesis's two delays in seconds (basis of the delay exponents ``(k_1, k_2)``).
    actuation : {"tau1", "tau2"}
        Which of the two is the command→actuator delay ``τ_u``. Chapters 4–6 use ``"tau1"``;
        chapter 3 (crane) calls the actuation delay τ_2 (eq. 3.9), so it uses ``"tau2"``.
    """

    A: Array
    B: Array
    C: Array
    L: Array
    tau1_s: float
    tau2_s: float
    Q: Array | None = None
    actuation: Literal["tau1", "tau2"] = "tau1"

    def __post_init__(self) -> None:
        for name in ("A", "B", "C", "L"):
            object.__setattr__(
                self, name, np.atleast_2d(np.asarray(getattr(self, name), dtype=float))
            )
        if self.Q is not None:
            object.__setattr__(self, "Q", np.atleast_2d(np.asarray(self.Q, dtype=float)))
        n = self.A.shape[0]
        if (
            self.A.shape != (n, n)
            or self.B.shape[0] != n
            or self.C.shape[1] != n
            or self.L.shape[1] != n
        ):
            raise ValueError(
                f"inconsistent shapes A{self.A.shape} B{self.B.shape} "
                f"C{self.C.shape} L{self.L.shape}"
            )
        if self.actuation not in ("tau1", "tau2"):
            raise ValueError("actuation must be 'tau1' or 'tau2'")
        if self.tau1_s < 0 or self.tau2_s < 0:
            raise ValueError("delays must be non-negative")

    @property
    def basis_s(self) -> tuple[float, float]:
        """``(τ_1, τ_2)``."""
        return (float(self.tau1_s), float(self.tau2_s))

    @property
    def exp_u(self) -> Exponents:
        """Exponent tuple of ``z_u``."""
        return (1, 0) if self.actuation == "tau1" else (0, 1)

    @property
    def exp_psi(self) -> Exponents:
        """Exponent tuple of ``z_ψ``."""
        return (0, 1) if self.actuation == "tau1" else (1, 0)

    @property
    def tau_u_s(self) -> float:
        """Command → actuator delay."""
        return self.tau1_s if self.actuation == "tau1" else self.tau2_s

    @property
    def tau_psi_s(self) -> float:
        """Sensor → controller delay."""
        return self.tau2_s if self.actuation == "tau1" else self.tau1_s


@dataclass(frozen=True)
class HShape:
    """A desired diagonal element ``h_i = z_u · num(s)/den(s)`` (delay-free part ``h̃_i``).

    Attributes
    ----------
    num, den : ndarray
        Polynomials, highest power first.
    equation : str
        Thesis equation of the shape (``"3.16"``, ``"4.12"``, ``"6.12"``).
    params : dict
        The parameters it was built from (for the controller file).
    """

    num: Array
    den: Array
    equation: str
    params: Mapping[str, Any] = field(default_factory=dict)

    @property
    def relative_degree(self) -> int:
        """``deg den − deg num``."""
        return int(np.trim_zeros(self.den, "f").size - np.trim_zeros(self.num, "f").size)

    def to_json(self) -> dict[str, Any]:
        """Plain-JSON description."""
        return {
            "equation": self.equation,
            "params": dict(self.params),
            "num": self.num.tolist(),
            "den": self.den.tolist(),
        }


def lag_shape(T_s: Sequence[float], equation: str = "4.12") -> HShape:
    """``h_i = z_u / Π_j (T_j s + 1)`` — eqs. 4.12 (three lags), 5.3.1 and 6.12 (five lags).

    Parameters
    ----------
    T_s : sequence of float
        Positive time constants in seconds.
    equation : str
        Which thesis equation this instance stands for.
    """
    T = [float(t) for t in T_s]
    if not T or min(T) <= 0:
        raise ValueError("lag time constants must be positive")
    den: NDArray[Any] = np.ones(1)
    for t in T:
        den = np.polymul(den, [t, 1.0])
    return HShape(np.ones(1), den, equation, {"T_s": T})


def crane_shape(zeta_s: Sequence[float], alpha: Sequence[float] | Array) -> HShape:
    """``h_i = z_u (1 + Σ_j α_j s^j) / Π_j (ζ_j s + 1)`` — eq. 3.16.

    Parameters
    ----------
    zeta_s : sequence of float
        Positive ``ζ_{i,j}`` (seconds).
    alpha : sequence of float
        ``α_1 … α_J`` (coefficient of ``s^j`` has unit ``s^j``).
    """
    z = [float(t) for t in zeta_s]
    if not z or min(z) <= 0:
        raise ValueError("zeta must be positive")
    den: NDArray[Any] = np.ones(1)
    for t in z:
        den = np.polymul(den, [t, 1.0])
    num = np.concatenate([np.asarray(alpha, dtype=float)[::-1], [1.0]])
    num = np.trim_zeros(num, "f")
    return HShape(num, den, "3.16", {"zeta_s": z, "alpha": [float(a) for a in alpha]})


#: The thesis's choices of the diagonal elements h_i, by equation number.
H_SHAPE_EQUATIONS = ("3.16", "4.12", "5.3.1", "6.12")


def h_shape(equation: str, **params: Any) -> HShape:
    """Select a thesis shape of ``h_i`` by equation number.

    Parameters
    ----------
    equation : {"3.16", "4.12", "5.3.1", "6.12"}
        ``"3.16"``: :func:`crane_shape` (``zeta_s``, ``alpha``); the others: :func:`lag_shape`
        (``T_s``).
    **params
        The shape's parameters.

    Returns
    -------
    HShape

    Examples
    --------
    >>> h_shape("6.12", T_s=[0.3, 0.4]).den.tolist()
    [0.12, 0.7, 1.0]
    """
    if equation == "3.16":
        return crane_shape(params["zeta_s"], params.get("alpha", ()))
    if equation in ("4.12", "5.3.1", "6.12"):
        return lag_shape(params["T_s"], equation)
    raise ValueError(f"unknown h_i shape eq. {equation!r}; known: {', '.join(H_SHAPE_EQUATIONS)}")


def relative_degree_structure(
    A: Array, B: Array, C: Array
) -> tuple[NDArray[np.int_], Array, Array]:
    """Relative degrees ``r_i``, decoupling rows ``C_i A^{r_i−1} B`` and ``C_i A^{r_i}``.

    ``r_i`` is the smallest ``r ≥ 1`` with ``‖C_i A^{r−1} B‖ > RELDEG_TOL·‖C_i‖·‖A‖^{r−1}·‖B‖``.

    Parameters
    ----------
    A : ndarray, shape (n, n)
    B : ndarray, shape (n, m)
    C : ndarray, shape (p, n)
        State-space matrices of the plant.

    Returns
    -------
    r : ndarray of int, shape (p,)
        Relative degree of each output.
    dstar : ndarray, shape (p, m)
        Decoupling matrix ``D*``, rows ``C_i A^{r_i−1} B``.
    cstar : ndarray, shape (p, n)
        Rows ``C_i A^{r_i}`` (``C*``).

    Raises
    ------
    ValueError
        If an output is not reachable from the inputs (``C_i A^k B = 0`` for all ``k < n``).
    """
    n = A.shape[0]
    r = np.zeros(C.shape[0], dtype=int)
    dstar = np.zeros((C.shape[0], B.shape[1]))
    cstar = np.zeros((C.shape[0], n))
    na = max(float(np.linalg.norm(A, 2)), 1.0)
    nb = np.linalg.norm(B, 2)
    for i in range(C.shape[0]):
        row = C[i].copy()
        for k in range(n):
            g = row @ B
            if np.linalg.norm(g) > RELDEG_TOL * np.linalg.norm(C[i]) * na**k * nb:
                r[i], dstar[i], cstar[i] = k + 1, g, row @ A
                break
            row = row @ A
        else:
            raise ValueError(f"output {i} does not depend on the inputs (C_i A^k B = 0 for all k)")
    return r, dstar, cstar


def _companion(
    num: Array, den: Array, max_power: int
) -> tuple[Array, Array, list[tuple[Array, float]]]:
    """Controller-canonical realization of ``num/den`` and output maps of ``s^k num/den``.

    States ``ξ_j = s^j v`` with ``den(s) v = ω``; returns ``(A_h, B_h, outs)`` where ``outs[k]``
    is ``(c_k, d_k)`` with ``s^k·num/den·ω = c_k ξ + d_k ω`` for ``k = 0 … max_power``.
    """
    den = np.trim_zeros(np.asarray(den, float), "f")
    num = np.trim_zeros(np.asarray(num, float), "f")
    lead = den[0]
    d = den / lead
    nn = num / lead
    N = d.size - 1
    Ah = np.zeros((N, N))
    Ah[:-1, 1:] = np.eye(N - 1)
    Ah[-1, :] = -d[::-1][:-1]  # ξ̇_{N-1} = −Σ_j d_{N-j} ξ_j + ω
    Bh = np.zeros((N, 1))
    Bh[-1, 0] = 1.0
    outs = []
    for k in range(max_power + 1):
        poly = np.concatenate([nn, np.zeros(k)])  # s^k num
        coeffs = poly[::-1]  # ascending powers of s
        if coeffs.size - 1 > N:
            raise ValueError("s^k·h̃ is improper: h̃ is not realizable enough")
        c = np.zeros(N)
        dk = 0.0
        for power, a in enumerate(coeffs):
            if power < N:
                c[power] += a
            else:  # s^N v = −Σ d ξ + ω
                c += a * Ah[-1, :]
                dk += a
        outs.append((c, dk))
    return Ah, Bh, outs


@dataclass(frozen=True)
class DecouplingDesign:
    """Result of :func:`design_decoupling`.

    ``G(s) = Σ_k z^{k} (C_k (sI − A_w)^{-1} B_w + D_k)`` over the exponent tuples in ``outputs``.

    Attributes
    ----------
    plant : DelayedPlant
    K : ndarray
        Static feedback ``m × q``.
    shapes : tuple of HShape
    completion : ndarray or None
        Completion rows ``Λ`` (eq. 4.11), ``(m − p) × m``.
    A_w, B_w : ndarray
        Shared state of the precompensator's rational parts.
    outputs : dict
        Exponent tuple → ``(C_k, D_k)``.
    relative_degrees : ndarray
        ``r_i`` per performance output.
    dstar_cond : float
        Condition number of the decoupling matrix ``D*``.
    """

    plant: DelayedPlant
    K: Array
    shapes: tuple[HShape, ...]
    completion: Array | None
    A_w: Array
    B_w: Array
    outputs: Mapping[Exponents, tuple[Array, Array]]
    relative_degrees: NDArray[np.int_]
    dstar_cond: float

    # -- frequency responses ----------------------------------------------------------------
    def evaluate(self, omega_rad_s: ArrayLike) -> CArray:
        """``G(jω)`` from the state-space parts, shape ``(n_w, m, p)``.

        Parameters
        ----------
        omega_rad_s : array_like
            Frequencies ω (rad/s).
        """
        w = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
        tau = np.asarray(self.plant.basis_s)
        nw = self.A_w.shape[0]
        out = np.zeros((w.size, self._m, self._p), dtype=complex)
        eye = np.eye(nw)
        for idx, wk in enumerate(w):
            X = (
                np.linalg.solve(1j * wk * eye - self.A_w, self.B_w)
                if nw
                else np.zeros((0, self._p))
            )
            for k, (Ck, Dk) in self.outputs.items():
                out[idx] += np.exp(-1j * wk * float(np.dot(k, tau))) * (Ck @ X + Dk)
        return out

    @property
    def _m(self) -> int:
        return self.plant.B.shape[1]

    @property
    def _p(self) -> int:
        return self.plant.C.shape[0]

    def h_response(self, omega_rad_s: ArrayLike) -> CArray:
        """The designed diagonal ``h_i(jω)`` (including ``z_u``), shape ``(n_w, p)``.

        Parameters
        ----------
        omega_rad_s : array_like
            Frequencies ω (rad/s).
        """
        w = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
        s = 1j * w
        zu = np.exp(-s * self.plant.tau_u_s)
        return np.stack(
            [zu * np.polyval(h.num, s) / np.polyval(h.den, s) for h in self.shapes], axis=1
        )

    def poles(self) -> NDArray[np.complex128]:
        """Poles of the precompensator's rational parts (eigenvalues of ``A_w``)."""
        poles = np.linalg.eigvals(self.A_w) if self.A_w.size else np.zeros(0, complex)
        return cast(NDArray[np.complex128], poles)

    def parts(self) -> dict[Exponents, control.StateSpace]:
        """``G = Σ_k z^k G_k(s)`` with each ``G_k`` a python-control state-space system."""
        import control

        return {k: control.ss(self.A_w, self.B_w, Ck, Dk) for k, (Ck, Dk) in self.outputs.items()}

    def as_delay_rational(self) -> DelayRationalMatrix:
        """``G`` as a :class:`DelayRationalMatrix` (coefficients; fine for small systems)."""
        acc = None
        for k, (Ck, Dk) in self.outputs.items():
            part = DelayRationalMatrix.from_state_space(
                self.A_w, self.B_w, Ck, Dk, self.plant.basis_s, k
            )
            acc = part if acc is None else acc + part
        assert acc is not None
        return acc.simplify()

    def realizability(self) -> dict[str, Any]:
        """Index-of-realizability bookkeeping of §3.2.10 (delays in seconds)."""
        return {
            "relative_degrees": self.relative_degrees.tolist(),
            "h_relative_degrees": [h.relative_degree for h in self.shapes],
            "h_delay_index_s": self.plant.tau_u_s,
            "HB_inverse_delay_index_s": -self.plant.tau_u_s,
            "G_max_prediction_s": max(
                0.0, -min(float(np.dot(k, self.plant.basis_s)) for k in self.outputs)
            ),
            "dstar_condition_number": self.dstar_cond,
            "G_stable": bool(np.all(self.poles().real < 0)),
        }


def design_decoupling(
    plant: DelayedPlant,
    K: ArrayLike,
    shapes: Sequence[HShape],
    completion: ArrayLike | None = None,
) -> DecouplingDesign:
    """I/O decoupling precompensator ``G`` for a static ``K`` (eqs. 3.15, 4.11, 5.10, 6.10).

    Parameters
    ----------
    plant : DelayedPlant
        Linear delayed plant.
    K : array_like
        Static feedback ``m × q`` (q = number of measured signals). Arbitrary (eq. 3.15a); it
        only enters ``G`` through the ``z_u z_ψ K L Φ B`` term.
    shapes : sequence of HShape
        One desired diagonal element per performance output, each ``h_i = z_u·h̃_i``.
    completion : array_like, optional
        Completion rows ``Λ`` (``(m − p) × m``) when there are more inputs than performance
        outputs (eq. 4.11 with ``H†_j = λ_j``, ``N = 0``). Required iff ``m > p``.

    Returns
    -------
    DecouplingDesign

    Raises
    ------
    ValueError
        Wrong shapes; ``h̃_i`` not realizable enough (its relative degree must be at least the
        relative degree ``r_i`` of output ``i``, i.e. the index of realizability condition of
        §3.2.10); singular decoupling matrix (no decoupling of this form exists).
    """
    A, B, C, L = plant.A, plant.B, plant.C, plant.L
    n, m = B.shape
    p = C.shape[0]
    K = np.atleast_2d(np.asarray(K, dtype=float))
    if K.shape != (m, L.shape[0]):
        raise ValueError(f"K must be {m}×{L.shape[0]}, got {K.shape}")
    if len(shapes) != p:
        raise ValueError(f"need one h_i per performance output ({p}), got {len(shapes)}")
    if m < p:
        raise ValueError(f"fewer inputs ({m}) than performance outputs ({p}): no I/O decoupling")
    if m > p:
        if completion is None:
            raise ValueError(f"{m} inputs > {p} outputs: completion rows Λ (eq. 4.11) are required")
        Lam = np.atleast_2d(np.asarray(completion, dtype=float))
        if Lam.shape != (m - p, m):
            raise ValueError(f"completion must be {(m - p)}×{m}, got {Lam.shape}")
    else:
        Lam = np.zeros((0, m))
        if completion is not None and np.asarray(completion).size:
            raise ValueError("completion rows only apply when m > p")

    r, dstar_c, cstar_c = relative_degree_structure(A, B, C)
    for i, (h, ri) in enumerate(zip(shapes, r, strict=True)):
        if h.relative_degree < ri:
            raise ValueError(
                f"h_{i + 1} (eq. {h.equation}) has relative degree {h.relative_degree} "
                f"< r_{i + 1} = {ri}: "
                "the precompensator would not be proper (index of realizability, §3.2.10)"
            )
    Dstar = np.vstack([dstar_c, Lam])
    Cstar = np.vstack([cstar_c, np.zeros((m - p, n))])
    cond = float(np.linalg.cond(Dstar))
    if not np.isfinite(cond) or cond > MAX_COND_DSTAR:
        raise ValueError(
            f"decoupling matrix D* is singular (cond = {cond:.3g}): no decoupling of this form"
        )
    Dinv = np.linalg.inv(Dstar)

    # h̃ realizations and the maps ζ_{i,k} = s^k h̃_i ω_i, e_i = s^{r_i} h̃_i ω_i.
    blocks = [_companion(h.num, h.den, int(ri)) for h, ri in zip(shapes, r, strict=True)]
    nh = sum(b[0].shape[0] for b in blocks)
    Ah = scipy.linalg.block_diag(*[b[0] for b in blocks]) if nh else np.zeros((0, 0))
    Bh = np.zeros((nh, p))
    Xi = []  # rows C_i A^k
    Zxi = []  # ζ rows in terms of ξ
    E_xi = np.zeros((m, nh))
    E_om = np.zeros((m, p))
    off = 0
    for i, (Ahi, Bhi, outs) in enumerate(blocks):
        Ni = Ahi.shape[0]
        Bh[off : off + Ni, i] = Bhi[:, 0]
        row = C[i].copy()
        for k in range(int(r[i])):
            Xi.append(row.copy())
            z = np.zeros(nh)
            c, dk = outs[k]
            if abs(dk) > 0:
                raise ValueError("internal: s^k h̃ with k < r_i must be strictly proper")
            z[off : off + Ni] = c
            Zxi.append(z)
            row = row @ A
        c, dk = outs[int(r[i])]
        E_xi[i, off : off + Ni] = c
        E_om[i, i] = dk
        off += Ni
    Xi_m = np.array(Xi).reshape(-1, n)
    Zxi_m = np.array(Zxi).reshape(-1, nh)
    Neta = scipy.linalg.null_space(Xi_m).T if Xi_m.shape[0] < n else np.zeros((0, n))
    if Xi_m.shape[0] > n:
        raise ValueError("sum of relative degrees exceeds the state dimension")
    T = np.vstack([Xi_m, Neta])
    Minv = np.linalg.inv(T)
    Mz, Me = Minv[:, : Xi_m.shape[0]], Minv[:, Xi_m.shape[0] :]
    ne = Neta.shape[0]
    # x = X_w w with w = [ξ; η]
    X_w = np.hstack([Mz @ Zxi_m, Me])
    # v = D*^{-1}(e − C* x)
    V_w = Dinv @ (np.hstack([E_xi, np.zeros((m, ne))]) - Cstar @ X_w)
    V_om = Dinv @ E_om
    A_w = np.zeros((nh + ne, nh + ne))
    A_w[:nh, :nh] = Ah
    A_w[nh:, :] = Neta @ (A @ X_w + B @ V_w)
    B_w = np.vstack([Bh, Neta @ B @ V_om])
    k0 = (0, 0)
    k1 = tuple(a + b for a, b in zip(plant.exp_u, plant.exp_psi, strict=True))
    outputs = {k0: (V_w, V_om), k1: (-K @ L @ X_w, np.zeros((m, p)))}
    A_w, B_w, Cs = minimal_realization(
        A_w, B_w, [c for c, _ in outputs.values()], real_min=-CANCEL_MARGIN
    )
    outputs = {k: (c, d) for (k, (_, d)), c in zip(outputs.items(), Cs, strict=True)}
    return DecouplingDesign(
        plant, K, tuple(shapes), Lam if m > p else None, A_w, B_w, outputs, r, cond
    )


def _remove_uncontrollable(
    A: Array, B: Array, Cs: list[Array], tol: float, real_min: float
) -> tuple[Array, Array, list[Array]]:
    """Drop modes ``λ`` with ``vᴴ[λI − A, B] = 0`` (PBH), one eigenvalue at a time.

    The subspace ``{x : vᴴ x = 0}`` is A-invariant and contains ``B``; the state starts at 0
    and never leaves it, so restricting to it changes no response.
    """
    while A.shape[0]:
        n = A.shape[0]
        found = None
        for lam in np.linalg.eigvals(A):
            if lam.imag < 0 or lam.real < real_min:
                continue
            M = np.hstack([lam * np.eye(n) - A, B.astype(complex)])
            U, sv, _ = np.linalg.svd(M)
            null = U[:, sv < tol * sv[0]]
            if null.shape[1]:
                found = null
                break
        if found is None:
            break
        R = np.vstack([found.real.T, found.imag.T])
        basis = scipy.linalg.null_space(R, rcond=1e-9)
        if basis.shape[1] >= n:
            break
        A, B, Cs = basis.T @ A @ basis, basis.T @ B, [c @ basis for c in Cs]
    return A, B, Cs


def minimal_realization(
    A: Array, B: Array, Cs: Sequence[Array], tol: float = 1e-10, real_min: float = -np.inf
) -> tuple[Array, Array, list[Array]]:
    """Remove uncontrollable, then unobservable modes (PBH test per eigenvalue).

    Hand-written because python-control's ``minreal`` for state space needs slycot, which is not
    a project dependency. Several output maps share the state and are reduced together. A mode
    is removed when the smallest singular value of ``[λI − A, B]`` (resp. ``[λI − A; C]``) is
    below ``tol`` times its largest one: exact pole–zero cancellations (such as the zero dynamics
    that
    the ``α_j`` of eq. 3.16 cancel) go, near-cancellations stay.

    Parameters
    ----------
    A, B : ndarray
    Cs : sequence of ndarray
        Output maps (each ``k × n``).
    tol : float
        Relative singular-value threshold.
    real_min : float
        Only modes with ``Re λ ≥ real_min`` are candidates (the decoupling design removes only
        marginal or unstable cancelled modes: a well-damped mode that is merely *nearly*
        uncontrollable is harmless, and removing it would cost accuracy).

    Returns
    -------
    (A_r, B_r, Cs_r)
    """
    if A.shape[0] == 0:
        return A, B, list(Cs)
    A1, B1, C1 = _remove_uncontrollable(A, B, list(Cs), tol, real_min)
    sizes = [c.shape[0] for c in C1]
    # Dual problem: unobservable modes of (A1, C) are uncontrollable modes of (A1ᵀ, Cᵀ).
    At, Ct, (Bt,) = _remove_uncontrollable(A1.T, np.vstack(C1).T, [B1.T], tol, real_min)
    A2, Call, B2 = At.T, Ct.T, Bt.T
    out, off = [], 0
    for k in sizes:
        out.append(Call[off : off + k])
        off += k
    return A2, B2, out


def _loop_solve(plant: DelayedPlant, K: Array, omega: Array, rhs: Array) -> CArray:
    tau = np.asarray(plant.basis_s)
    zl = np.exp(-1j * omega * float(np.dot(np.add(plant.exp_u, plant.exp_psi), tau)))
    n = plant.A.shape[0]
    out: list[CArray] = []
    for wk, z in zip(omega, zl, strict=True):
        M = 1j * wk * np.eye(n) - plant.A - z * plant.B @ K @ plant.L
        out.append(np.linalg.solve(M, rhs if rhs.ndim == 2 else rhs[len(out)]))
    return np.array(out)


def closed_loop_response(
    plant: DelayedPlant, K: ArrayLike, G_jw: CArray, omega_rad_s: ArrayLike
) -> CArray:
    """``H_Ω(jω) = z_u C (jωI − A − z_u z_ψ B K L)^{-1} B G(jω)`` by direct solves, ``(n_w, p, p)``.

    Independent of how ``G`` was built: ``G_jw`` is any ``(n_w, m, p)`` array of its values.

    Parameters
    ----------
    plant : DelayedPlant
        The delayed linear plant.
    K : array_like
        Static feedback ``m × q``.
    G_jw : ndarray
        ``G(jω)`` on the same frequencies, ``(n_w, m, p)``.
    omega_rad_s : array_like
        Frequencies ω (rad/s).
    """
    return np.einsum("pn,wnk->wpk", plant.C, state_response(plant, K, G_jw, omega_rad_s))


def disturbance_response(plant: DelayedPlant, K: ArrayLike, omega_rad_s: ArrayLike) -> CArray:
    """``H_Ξ(jω) = C (jωI − A − z_u z_ψ B K L)^{-1} Q`` (eqs. 4.6b, 5.7c, 6.7c).

    Parameters
    ----------
    plant : DelayedPlant
        The delayed linear plant.
    K : array_like
        Static feedback ``m × q``.
    omega_rad_s : array_like
        Frequencies ω (rad/s).

    Returns
    -------
    ndarray, shape ``(n_w, p, n_ξ)``
    """
    if plant.Q is None:
        raise ValueError("plant has no disturbance matrix Q")
    w = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
    X = _loop_solve(plant, np.atleast_2d(np.asarray(K, float)), w, plant.Q)
    return np.einsum("pn,wnk->wpk", plant.C, X)


def precompensator_formula_response(
    plant: DelayedPlant,
    K: ArrayLike,
    shapes: Sequence[HShape],
    omega_rad_s: ArrayLike,
    completion: ArrayLike | None = None,
) -> CArray:
    """Pointwise ``G(jω) = [I − z K L Φ B] Ĥ^{-1} [diag h; 0]`` with complex matrix inverses.

    The independent numeric check of :func:`design_decoupling` (eqs. 3.15b, 4.11, 6.11).

    Parameters
    ----------
    plant : DelayedPlant
        The delayed linear plant.
    K : array_like
        Static feedback ``m × q``.
    shapes : sequence of HShape
        Desired diagonal elements ``h_i``.
    omega_rad_s : array_like
        Frequencies ω (rad/s).
    completion : array_like, optional
        Completion rows ``Λ`` (eq. 4.11) when ``m > p``.

    Returns
    -------
    ndarray, shape ``(n_w, m, p)``
    """
    w = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
    K = np.atleast_2d(np.asarray(K, dtype=float))
    A, B, C, L = plant.A, plant.B, plant.C, plant.L
    n, m = B.shape
    p = C.shape[0]
    Lam = np.zeros((0, m)) if completion is None else np.atleast_2d(np.asarray(completion, float))
    tau = np.asarray(plant.basis_s)
    out = np.zeros((w.size, m, p), dtype=complex)
    for i, wk in enumerate(w):
        s = 1j * wk
        zu = np.exp(-s * plant.tau_u_s)
        z = np.exp(-s * float(np.dot(np.add(plant.exp_u, plant.exp_psi), tau)))
        PhiB = np.linalg.solve(s * np.eye(n) - A, B)
        Hhat = np.vstack([zu * C @ PhiB, Lam])
        h = np.array([zu * np.polyval(sh.num, s) / np.polyval(sh.den, s) for sh in shapes])
        rhs = np.vstack([np.diag(h), np.zeros((m - p, p))])
        out[i] = (np.eye(m) - z * K @ L @ PhiB) @ np.linalg.solve(Hhat, rhs)
    return out


def precompensator_delay_rational(
    plant: DelayedPlant, K: ArrayLike, shapes: Sequence[HShape], completion: ArrayLike | None = None
) -> DelayRationalMatrix:
    """The same formula with :class:`DelayRationalMatrix` algebra (small systems only).

    Builds ``L_B = L Φ B``, ``H_B = z_u C Φ B``, ``Ĥ`` (completed), inverts it, multiplies and
    simplifies, so that ``z_u^{-1}·z_u`` cancels and realizability can be read off.

    Parameters
    ----------
    plant : DelayedPlant
        The delayed linear plant.
    K : array_like
        Static feedback ``m × q``.
    shapes : sequence of HShape
        Desired diagonal elements ``h_i``.
    completion : array_like, optional
        Completion rows ``Λ`` (eq. 4.11) when ``m > p``.

    Returns
    -------
    DelayRationalMatrix
    """
    K = np.atleast_2d(np.asarray(K, dtype=float))
    A, B, C, L = plant.A, plant.B, plant.C, plant.L
    m = B.shape[1]
    p = C.shape[0]
    basis = plant.basis_s
    kz = tuple(a + b for a, b in zip(plant.exp_u, plant.exp_psi, strict=True))
    LB = DelayRationalMatrix.from_state_space(A, B, K @ L, None, basis, kz)  # z K L Φ B
    HB = DelayRationalMatrix.from_state_space(A, B, C, None, basis, plant.exp_u)
    if m == p:
        Hhat = HB
    elif completion is None:
        raise ValueError(f"{m} inputs, {p} outputs: completion rows are needed (eq. 4.11)")
    else:
        Hhat = stack_rows([HB, DelayRationalMatrix.constant(completion, basis)])
    h = [DelayRationalMatrix.scalar({plant.exp_u: sh.num}, sh.den, basis) for sh in shapes]
    H = DelayRationalMatrix.diag(h)
    if m > p:
        H = stack_rows([H, DelayRationalMatrix.constant(np.zeros((m - p, p)), basis)])
    return ((DelayRationalMatrix.identity(m, basis) - LB) @ (Hhat.inv() @ H)).simplify()


def transmission_zeros(
    A: ArrayLike, B: ArrayLike, C: ArrayLike, D: ArrayLike | None = None
) -> CArray:
    """Finite invariant zeros: generalized eigenvalues of the Rosenbrock pencil (square systems).

    ``det [[sI − A, −B], [C, D]] = 0``; an independent check of the zero dynamics that the
    decoupling precompensator inherits as poles.

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
    C : array_like, shape (p, n)
        State-space matrices (``p = m``).
    D : array_like, shape (p, m), optional
        Feedthrough (default zero).

    Returns
    -------
    ndarray of complex
        The finite zeros; eigenvalues of the pencil at infinity, or beyond
        ``1e4 (1 + ‖A‖₂)`` in magnitude, are dropped.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    C = np.asarray(C, dtype=float).reshape(-1, A.shape[0])
    D = np.zeros((C.shape[0], B.shape[1])) if D is None else np.atleast_2d(np.asarray(D, float))
    n = A.shape[0]
    M = np.block([[A, B], [C, D]])
    N = scipy.linalg.block_diag(np.eye(n), np.zeros_like(D))
    ev = scipy.linalg.eigvals(M, N)
    # Infinite eigenvalues of the singular pencil come out as inf or as huge finite numbers.
    big = 1e4 * (1.0 + np.linalg.norm(A, 2))
    return ev[np.isfinite(ev) & (np.abs(ev) < big)]


def state_response(
    plant: DelayedPlant, K: ArrayLike, G_jw: CArray, omega_rad_s: ArrayLike
) -> CArray:
    """``H_x(jω) = z_u (jωI − A − z B K L)^{-1} B G(jω)``: commands → states, ``(n_w, n, p)``.

    At ``ω = 0`` this is the steady-state gain used by the balanced allotment (eq. 4.10).

    Parameters
    ----------
    plant : DelayedPlant
        The delayed linear plant.
    K : array_like
        Static feedback ``m × q``.
    G_jw : ndarray
        ``G(jω)`` on the same frequencies, ``(n_w, m, p)``.
    omega_rad_s : array_like
        Frequencies ω (rad/s).
    """
    w = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
    zu = np.exp(-1j * w * plant.tau_u_s)
    rhs = np.einsum("nm,wmp->wnp", plant.B, G_jw)
    return zu[:, None, None] * _loop_solve(plant, np.atleast_2d(np.asarray(K, float)), w, rhs)


def zero_dynamics_eigenvalues(A: ArrayLike, B: ArrayLike, C: ArrayLike) -> CArray:
    """Eigenvalues of the zero dynamics ``N_η (A − B D*^{-1} C*) M_η`` of a square plant.

    For a plant with invertible decoupling matrix these are its finite transmission zeros (the
    poles that ``G`` inherits); computed from the relative-degree structure, which avoids the
    spurious huge eigenvalues of the singular Rosenbrock pencil (:func:`transmission_zeros`).

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
    C : array_like, shape (m, n)
        State-space matrices of a square plant with invertible decoupling matrix ``D*``.

    Returns
    -------
    ndarray of complex, shape (n − Σ r_i,)

    Raises
    ------
    ValueError
        If an output does not depend on the inputs (:func:`relative_degree_structure`).
    numpy.linalg.LinAlgError
        If ``D*`` is singular.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    C = np.asarray(C, dtype=float).reshape(-1, A.shape[0])
    r, dstar, cstar = relative_degree_structure(A, B, C)
    rows = []
    for i in range(C.shape[0]):
        row = C[i].copy()
        for _ in range(int(r[i])):
            rows.append(row.copy())
            row = row @ A
    Xi = np.array(rows)
    Neta = scipy.linalg.null_space(Xi).T
    Me = np.linalg.inv(np.vstack([Xi, Neta]))[:, Xi.shape[0] :]
    Az = Neta @ (A - B @ np.linalg.solve(dstar, cstar)) @ Me
    return np.linalg.eigvals(Az)
