"""Permanent magnet synchronous motor in the d–q frame (thesis ch. 2, eq. 2.1; data §2.4).

State ``x = [i_d, i_q, ω]`` (A, A, rad/s), input ``u = [u_d, u_q]`` (V, applied after the network
delay τ, eq. 2.1), disturbance ``ξ = [T_L]`` (load torque, N m), performance output ``y = [ω]``
(``C = [0 0 1]``, eq. 2.5) and measured output ``ψ = x`` (the inner controller (2.2) uses all
three, delayed by τ).

Besides the plant itself, this module gives the pieces of §2.3.1 that are pure model algebra:
the bilinear inner controller (2.2), the inner closed loop (2.3) as a function of current and
delayed states, and its linear approximant (2.4) ``(A_1, A_3, B_2, D_1)``.

Examples
--------
>>> from plants.pmsm import PMSM
>>> op = PMSM().trim()
>>> round(float(op.x[2]), 3)  # ω̄ = n_p ψ_r ī_q / β with ψ_r = 0.9 as printed
555.556
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from plants.base import LinearModel, OperatingPoint
from plants.params import ParameterSet, load_params

__all__ = ["PMSM"]

Array = NDArray[np.float64]


class PMSM:
    """PMSM of eq. 2.1, vectorized over a batch axis.

    Parameters
    ----------
    params : ParameterSet, optional
        Parameters; defaults to ``plants/data/pmsm.toml`` (§2.4, ψ_r = 0.9 as printed).
        For the ψ_r study: ``PMSM(load_params("pmsm").replace(psi_r=0.031))``.

    Attributes
    ----------
    trim_options : dict
        CLI flag -> ``{"param", "unit", "default", "help"}``: the keyword arguments of
        :meth:`trim`, read generically by ``wnc plant trim``.
    delays_s : tuple of float
        ``(τ, τ)``: the same network delay on commands and measurements (§2.2, §2.4).
    """

    name = "pmsm"
    description = "Permanent magnet synchronous motor, d-q frame (thesis ch. 2, eq. 2.1)"
    chapter = "2"
    state_names = ("i_d_A", "i_q_A", "omega_rad_s")
    input_names = ("u_d_V", "u_q_V")
    disturbance_names = ("T_L_Nm",)
    output_names = ("omega_rad_s",)
    measured_names = state_names

    def __init__(self, params: ParameterSet | None = None) -> None:
        self._p = params if params is not None else load_params("pmsm")
        p = self._p
        self.trim_options: dict[str, dict[str, object]] = {
            "id": {
                "param": "id_a",
                "unit": "A",
                "default": p["id_nominal"],
                "help": "direct current ī_d = w̄_d (§2.4)",
            },
            "iq": {
                "param": "iq_a",
                "unit": "A",
                "default": p["iq_nominal"],
                "help": "quadrature current ī_q = w̄_q (§2.4)",
            },
            "load-torque": {
                "param": "load_torque_nm",
                "unit": "N m",
                "default": p["load_torque_nominal"],
                "help": "constant load torque T̄_L",
            },
        }
        self.delays_s = (p["tau"], p["tau"])

    @property
    def params(self) -> ParameterSet:
        """The plant's parameters (§2.4)."""
        return self._p

    # --- model ----------------------------------------------------------------------------
    def f(self, x: ArrayLike, u: ArrayLike, xi: ArrayLike) -> Array:
        """State derivative of eq. 2.1 (``u`` is the already-delayed voltage), batched.

        Parameters
        ----------
        x : array_like, shape (..., 3)
        u : array_like, shape (..., 2)
        xi : array_like, shape (..., 1)
            Leading axes broadcast against each other.

        Returns
        -------
        ndarray, shape (..., 3)
        """
        p = self._p
        x, u, xi = (np.asarray(a, dtype=float) for a in (x, u, xi))
        i_d, i_q, w = x[..., 0], x[..., 1], x[..., 2]
        rows = (
            -p["R_l"] / p["L"] * i_d + w * i_q + u[..., 0] / p["L"],
            -p["R_l"] / p["L"] * i_q - w * i_d - p["psi_r"] / p["L"] * w + u[..., 1] / p["L"],
            (p["n_p"] * p["psi_r"] * i_q - p["beta"] * w - xi[..., 0]) / p["J"],
        )
        return np.stack(np.broadcast_arrays(*rows), axis=-1)

    def outputs(self, x: ArrayLike) -> Array:
        """Performance output ``y = [ω]`` (``C = [0 0 1]``, eq. 2.5), batched.

        Parameters
        ----------
        x : array_like, shape (3,) or (batch, 3)
            State ``[i_d (A), i_q (A), ω (rad/s)]``.

        Returns
        -------
        ndarray, shape (1,) or (batch, 1)
            ``ω`` in rad/s.
        """
        return np.asarray(x, dtype=float)[..., 2:3]

    def measured(self, x: ArrayLike) -> Array:
        """Measured outputs ``ψ = x`` (before the network delay), batched.

        Parameters
        ----------
        x : array_like, shape (3,) or (batch, 3)
            State ``[i_d (A), i_q (A), ω (rad/s)]``.

        Returns
        -------
        ndarray, same shape as ``x``
            A copy of ``x``.
        """
        return np.array(x, dtype=float, copy=True)

    # --- operating points -------------------------------------------------------------------
    def trim(
        self,
        id_a: float | None = None,
        iq_a: float | None = None,
        load_torque_nm: float | None = None,
    ) -> OperatingPoint:
        """Equilibrium of eq. 2.1 at given currents and load torque.

        ``ω̄ = (n_p ψ_r ī_q − T̄_L)/β`` (eq. 2.1c = 0, the value §2.4 and READING.md use),
        ``ū_d = R_l ī_d − L ω̄ ī_q`` and ``ū_q = R_l ī_q + (L ī_d + ψ_r) ω̄`` (eq. 2.1a,b = 0).

        Parameters
        ----------
        id_a, iq_a : float, optional
            Stator currents (A); default ī_d = 0.5 A, ī_q = 10 A (§2.4).
        load_torque_nm : float, optional
            Load torque T̄_L (N m); default 0.

        Returns
        -------
        OperatingPoint
        """
        p = self._p
        i_d = p["id_nominal"] if id_a is None else float(id_a)
        i_q = p["iq_nominal"] if iq_a is None else float(iq_a)
        t_l = p["load_torque_nominal"] if load_torque_nm is None else float(load_torque_nm)
        w = (p["n_p"] * p["psi_r"] * i_q - t_l) / p["beta"]
        u_d = p["R_l"] * i_d - p["L"] * w * i_q
        u_q = p["R_l"] * i_q + (p["L"] * i_d + p["psi_r"]) * w
        x = np.array([i_d, i_q, w])
        return OperatingPoint(
            x=x,
            u=np.array([u_d, u_q]),
            xi=np.array([t_l]),
            y=self.outputs(x),
            psi=self.measured(x),
            label=f"id={i_d:g} A, iq={i_q:g} A, T_L={t_l:g} N m",
            options={"id_a": i_d, "iq_a": i_q, "load_torque_nm": t_l},
        )

    # --- linear approximant -----------------------------------------------------------------
    def jacobians(self, x: ArrayLike, u: ArrayLike, xi: ArrayLike) -> tuple[Array, Array, Array]:
        """Analytic ``(∂f/∂x, ∂f/∂u, ∂f/∂ξ)`` of eq. 2.1 at any point.

        At a trim ``∂f/∂x`` is the ``A_1`` of eq. 2.4 (the part of (2.3) that is not delayed).

        Parameters
        ----------
        x : array_like, shape (3,)
        u, xi : array_like
            Unused (f is affine in u and ξ).

        Returns
        -------
        A : ndarray, shape (3, 3)
        B : ndarray, shape (3, 2)
        Q : ndarray, shape (3, 1)
            ``[0, 0, −1/J]ᵀ`` for ξ = T_L (the thesis's D_1 = [0, 0, 1/J]ᵀ means ξ = −T_L).
        """
        p = self._p
        i_d, i_q, w = np.asarray(x, dtype=float)
        r_over_l = p["R_l"] / p["L"]
        A = np.array(
            [
                [-r_over_l, w, i_q],
                [-w, -r_over_l, -(i_d + p["psi_r"] / p["L"])],
                [0.0, p["n_p"] * p["psi_r"] / p["J"], -p["beta"] / p["J"]],
            ]
        )
        B = np.array([[1.0 / p["L"], 0.0], [0.0, 1.0 / p["L"]], [0.0, 0.0]])
        Q = np.array([[0.0], [0.0], [-1.0 / p["J"]]])
        return A, B, Q

    def linearize(self, op: OperatingPoint) -> LinearModel:
        """Open-loop linear approximant of eq. 2.1 ``(A, B, Q, C, L)`` around ``op``.

        The command delay τ (``delays_s``) is not part of the matrices: the simulator applies it.

        Parameters
        ----------
        op : OperatingPoint

        Returns
        -------
        LinearModel
            ``C = [0 0 1]`` (eq. 2.5), ``L = I_3``.
        """
        A, B, Q = self.jacobians(op.x, op.u, op.xi)
        return LinearModel(A=A, B=B, Q=Q, C=np.array([[0.0, 0.0, 1.0]]), L=np.eye(3), op=op)

    # --- §2.3.1: the bilinear inner loop ----------------------------------------------------
    def inner_controller(
        self, x_delayed: ArrayLike, w: ArrayLike, lambda1: float, lambda2: float
    ) -> Array:
        """Bilinear inner-loop voltages of eq. 2.2 from measurements delayed by τ, batched.

        Parameters
        ----------
        x_delayed : array_like, shape (..., 3)
            ``x(t − τ)`` as received by the controller.
        w : array_like, shape (..., 2)
            Inner commands ``[w_d, w_q]`` (A).
        lambda1, lambda2 : float
            Free parameters λ_1, λ_2 of eq. 2.2 (1/s).

        Returns
        -------
        ndarray, shape (..., 2)
            ``[u_d, u_q]`` (V), to be applied after another delay τ.
        """
        p = self._p
        x, w = np.asarray(x_delayed, dtype=float), np.asarray(w, dtype=float)
        i_d, i_q, om = x[..., 0], x[..., 1], x[..., 2]
        u_d = (p["R_l"] - p["L"] * lambda1) * i_d + p["L"] * (lambda1 * w[..., 0] - i_q * om)
        u_q = (
            (p["R_l"] - p["L"] * lambda2) * i_q
            + (p["psi_r"] + p["L"] * i_d) * om
            + p["L"] * lambda2 * w[..., 1]
        )
        return np.stack(np.broadcast_arrays(u_d, u_q), axis=-1)

    def inner_loop_f(
        self,
        x: ArrayLike,
        x_2tau: ArrayLike,
        w_tau: ArrayLike,
        xi: ArrayLike,
        lambda1: float,
        lambda2: float,
    ) -> Array:
        """Right-hand side of the inner closed loop, eq. 2.3, batched.

        Parameters
        ----------
        x, x_2tau : array_like, shape (..., 3)
            ``x(t)`` and ``x(t − 2τ)``.
        w_tau : array_like, shape (..., 2)
            ``w(t − τ)``.
        xi : array_like, shape (..., 1)
            ``T_L(t)``.
        lambda1, lambda2 : float
            λ_1, λ_2 of eq. 2.2.

        Returns
        -------
        ndarray, shape (..., 3)
        """
        p = self._p
        x, xd = np.asarray(x, dtype=float), np.asarray(x_2tau, dtype=float)
        w, xi = np.asarray(w_tau, dtype=float), np.asarray(xi, dtype=float)
        r_over_l, psi_over_l = p["R_l"] / p["L"], p["psi_r"] / p["L"]
        rows = (
            -r_over_l * x[..., 0]
            + (r_over_l - lambda1) * xd[..., 0]
            + x[..., 1] * x[..., 2]
            - xd[..., 1] * xd[..., 2]
            + lambda1 * w[..., 0],
            -r_over_l * x[..., 1]
            + (r_over_l - lambda2) * xd[..., 1]
            - (psi_over_l + x[..., 0]) * x[..., 2]
            + (psi_over_l + xd[..., 0]) * xd[..., 2]
            + lambda2 * w[..., 1],
            (p["n_p"] * p["psi_r"] * x[..., 1] - p["beta"] * x[..., 2] - xi[..., 0]) / p["J"],
        )
        return np.stack(np.broadcast_arrays(*rows), axis=-1)

    def inner_loop_linearization(
        self, op: OperatingPoint, lambda1: float, lambda2: float
    ) -> tuple[Array, Array, Array, Array]:
        """Linear approximant (2.4) of the inner loop (2.3) around ``op``.

        ``δẋ = A_1 δx(t) + A_3 δx(t − 2τ) + B_2 δw(t − τ) + D_1 δξ``.

        Parameters
        ----------
        op : OperatingPoint
            From :meth:`trim` (``ī_d = w̄_d``, ``ī_q = w̄_q`` as in §2.4).
        lambda1, lambda2 : float
            λ_1, λ_2 of eq. 2.2.

        Returns
        -------
        A1, A3 : ndarray, shape (3, 3)
        B2 : ndarray, shape (3, 2)
        D1 : ndarray, shape (3, 1)
            For ξ = T_L: ``[0, 0, −1/J]ᵀ`` (the thesis prints ``+1/J``, i.e. ξ = −T_L).
        """
        p = self._p
        i_d, i_q, w = op.x
        r_over_l, psi_over_l = p["R_l"] / p["L"], p["psi_r"] / p["L"]
        A1, _, D1 = self.jacobians(op.x, op.u, op.xi)
        A3 = np.array(
            [
                [r_over_l - lambda1, -w, -i_q],
                [w, r_over_l - lambda2, psi_over_l + i_d],
                [0.0, 0.0, 0.0],
            ]
        )
        B2 = np.array([[lambda1, 0.0], [0.0, lambda2], [0.0, 0.0]])
        return A1, A3, B2, D1
