"""Longitudinal quadrotor (thesis ch. 5–6): nonlinear model eq. 6.1, trims §6.2, Jacobians eq. 6.3.

State ``x = [θ, v_x, v_z, q, ω_f, ω_r]`` (rad, m/s, m/s, rad/s, rad/s, rad/s), input
``u = [V_f, V_r]`` (V), disturbance ``ξ = [v_ax, v_az]`` (ambient-air velocity, m/s), performance
output ``y = [v_x, v_z]`` and measured output ``ψ = x`` (all states are measurable, §6.2).

The model of ch. 5 (eq. 5.1) is the same function; its trims (horizontal cruise, §5.2) are the
special case ``v_z = 0`` of the trims of §6.2.

Examples
--------
>>> from plants.quadrotor import Quadrotor
>>> op = Quadrotor().trim(vx_m_s=2.5, vz_m_s=1.5)
>>> round(float(op.u[0]), 4)
6.0931
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from plants.base import LinearModel, OperatingPoint
from plants.params import ParameterSet, load_params

__all__ = ["Quadrotor"]

Array = NDArray[np.float64]

_SQRT2 = np.sqrt(2.0)


class Quadrotor:
    """Longitudinal quadrotor of eq. 6.1 (identical to eq. 5.1), vectorized over a batch axis.

    Parameters
    ----------
    params : ParameterSet, optional
        Parameters; defaults to ``plants/data/quadrotor.toml`` (§6.4.2).

    Attributes
    ----------
    trim_options : dict
        CLI flag -> ``{"param", "unit", "default", "help"}``: the keyword arguments of
        :meth:`trim`, read generically by ``wnc plant trim``.
    delays_s : tuple of float
        ``(τ_1, τ_2)``: command and measurement delays of §6.4.2 (applied by the simulator).
    """

    name = "quadrotor"
    description = "Quadrotor, longitudinal motion (thesis ch. 5-6, eq. 6.1, trims §6.2)"
    chapter = "5-6"
    state_names = ("theta_rad", "vx_m_s", "vz_m_s", "q_rad_s", "omega_f_rad_s", "omega_r_rad_s")
    input_names = ("V_f_V", "V_r_V")
    disturbance_names = ("v_ax_m_s", "v_az_m_s")
    output_names = ("vx_m_s", "vz_m_s")
    measured_names = state_names

    def __init__(self, params: ParameterSet | None = None) -> None:
        self._p = params if params is not None else load_params("quadrotor")
        p = self._p
        self.trim_options: dict[str, dict[str, object]] = {
            "vx": {
                "param": "vx_m_s",
                "unit": "m/s",
                "default": p["vx_nominal"],
                "help": "horizontal velocity ȳ_1 = x̄_2* (§6.2)",
            },
            "vz": {
                "param": "vz_m_s",
                "unit": "m/s",
                "default": p["vz_nominal"],
                "help": "vertical velocity ȳ_2 = x̄_3* (§6.2), positive up",
            },
        }
        self.delays_s = (p["tau_1"], p["tau_2"])
        # The constants of eq. 6.1 as floats for the unbatched fast path (the set is immutable).
        self._f_consts = tuple(
            float(p[k])
            for k in (
                "K_l",
                "m_q",
                "a_0",
                "b",
                "a_1",
                "a_2",
                "k_dtx",
                "k_dtz",
                "g",
                "d",
                "k_ay",
                "J_qy",
            )
        )

    @property
    def params(self) -> ParameterSet:
        """The plant's parameters (§6.4.2)."""
        return self._p

    # --- model ----------------------------------------------------------------------------
    def f(self, x: ArrayLike, u: ArrayLike, xi: ArrayLike) -> Array:
        """State derivative of eq. 6.1 (= eq. 5.1), batched over leading axes.

        Parameters
        ----------
        x : array_like, shape (..., 6)
        u : array_like, shape (..., 2)
        xi : array_like, shape (..., 2)
            Leading axes broadcast against each other.

        Returns
        -------
        ndarray, shape (..., 6)
        """
        x, u, xi = (np.asarray(a, dtype=float) for a in (x, u, xi))
        if x.ndim == 1 and u.ndim == 1 and xi.ndim == 1:
            return self._f_point(x, u, xi)
        p = self._p
        th, vx, vz, q, wf, wr = (x[..., i] for i in range(6))
        lift = 2.0 * p["K_l"] * (wf**2 + wr**2)
        rows = (
            q,
            (np.sin(th) * lift - (vx - xi[..., 0]) * p["k_dtx"]) / p["m_q"],
            (np.cos(th) * lift - (vz - xi[..., 1]) * p["k_dtz"] - p["g"] * p["m_q"]) / p["m_q"],
            (_SQRT2 * p["d"] * p["K_l"] * (wr**2 - wf**2) - q * p["k_ay"]) / p["J_qy"],
            -p["a_0"] + p["b"] * u[..., 0] - p["a_1"] * wf - p["a_2"] * wf**2,
            -p["a_0"] + p["b"] * u[..., 1] - p["a_1"] * wr - p["a_2"] * wr**2,
        )
        return np.stack(np.broadcast_arrays(*rows), axis=-1)

    def _f_point(self, x: Array, u: Array, xi: Array) -> Array:
        # The same eq. 6.1 on Python floats for one unbatched point: numpy's per-call overhead on
        # 6-element arrays (about 20 us) dominates the closed-loop co-simulation, which calls f
        # four times per RK4 step; this form costs about 3 us. Same operations in the same order,
        # so both forms agree bit for bit (test_batch_evaluation_equals_loop).
        k_l, m_q, a_0, b, a_1, a_2, k_dtx, k_dtz, g, d, k_ay, j_qy = self._f_consts
        th, vx, vz, q, wf, wr = x.tolist()
        u0, u1 = u.tolist()
        xi0, xi1 = xi.tolist()
        lift = 2.0 * k_l * (wf * wf + wr * wr)
        return np.array(
            (
                q,
                (math.sin(th) * lift - (vx - xi0) * k_dtx) / m_q,
                (math.cos(th) * lift - (vz - xi1) * k_dtz - g * m_q) / m_q,
                (_SQRT2 * d * k_l * (wr * wr - wf * wf) - q * k_ay) / j_qy,
                -a_0 + b * u0 - a_1 * wf - a_2 * (wf * wf),
                -a_0 + b * u1 - a_1 * wr - a_2 * (wr * wr),
            )
        )

    def outputs(self, x: ArrayLike) -> Array:
        """Performance outputs ``y = C x = [v_x, v_z]`` (eq. 6.1b), batched.

        Parameters
        ----------
        x : array_like, shape (6,) or (batch, 6)
            State ``[θ (rad), v_x, v_z (m/s), q, ω_f, ω_r (rad/s)]``.

        Returns
        -------
        ndarray, shape (2,) or (batch, 2)
            ``[v_x, v_z]`` in m/s.
        """
        return np.asarray(x, dtype=float)[..., [1, 2]]

    def measured(self, x: ArrayLike) -> Array:
        """Measured outputs ``ψ = x`` (all states measurable, §6.2), batched.

        Parameters
        ----------
        x : array_like, shape (6,) or (batch, 6)
            State.

        Returns
        -------
        ndarray, same shape as ``x``
            A copy of ``x``.
        """
        return np.array(x, dtype=float, copy=True)

    # --- operating points -------------------------------------------------------------------
    def trim(self, vx_m_s: float | None = None, vz_m_s: float | None = None) -> OperatingPoint:
        """Climbing/descending trim at constant velocity, closed forms of §6.2.

        ``ā = v̄_x k_dt,x / (v̄_z k_dt,z + g m_q)``, ``θ̄ = atan(ā)``,
        ``ω̄_f = ω̄_r = ½ (ā²+1)^{1/4} [(v̄_z k_dt,z + g m_q)/K_l]^{1/2}``,
        ``ū_1 = ū_2 = {2 a_1 r [K_l F]^{1/2} + a_2 r² F + 4 a_0 K_l} / (4 b K_l)``
        with ``r = (ā²+1)^{1/4}``, ``F = v̄_z k_dt,z + g m_q``, and ``ξ̄ = 0``.
        The tests check ``f(x̄, ū, 0) = 0`` independently.

        Parameters
        ----------
        vx_m_s, vz_m_s : float, optional
            Horizontal and vertical velocity (m/s); default the nominal (1, 0) of §6.4.2.

        Returns
        -------
        OperatingPoint

        Raises
        ------
        ValueError
            If ``v̄_z k_dt,z + g m_q <= 0``: no thrust can hold such a fast descent.
        """
        p = self._p
        vx = p["vx_nominal"] if vx_m_s is None else float(vx_m_s)
        vz = p["vz_nominal"] if vz_m_s is None else float(vz_m_s)
        vertical_force = vz * p["k_dtz"] + p["g"] * p["m_q"]
        if vertical_force <= 0.0:
            raise ValueError(
                f"no trim for vz = {vz} m/s: drag k_dt,z·vz + g·m_q = {vertical_force} N <= 0"
            )
        a_bar = vx * p["k_dtx"] / vertical_force
        root = (a_bar**2 + 1.0) ** 0.25
        u_bar = (
            2.0 * p["a_1"] * root * np.sqrt(p["K_l"] * vertical_force)
            + p["a_2"] * root**2 * vertical_force
            + 4.0 * p["a_0"] * p["K_l"]
        ) / (4.0 * p["b"] * p["K_l"])
        omega = 0.5 * root * np.sqrt(vertical_force / p["K_l"])
        x = np.array([np.arctan(a_bar), vx, vz, 0.0, omega, omega])
        u = np.array([u_bar, u_bar])
        xi = np.zeros(2)
        return OperatingPoint(
            x=x,
            u=u,
            xi=xi,
            y=self.outputs(x),
            psi=self.measured(x),
            label=f"vx={vx:g} m/s, vz={vz:g} m/s",
            options={"vx_m_s": vx, "vz_m_s": vz},
        )

    # --- linear approximant -----------------------------------------------------------------
    def jacobians(self, x: ArrayLike, u: ArrayLike, xi: ArrayLike) -> tuple[Array, Array, Array]:
        """Analytic ``(∂f/∂x, ∂f/∂u, ∂f/∂ξ)`` of eq. 6.1 at any point (eq. 6.3).

        At a trim these reduce to the element formulas printed below eq. 6.3 (and, for
        ``v_z = 0``, below eq. 5.3, where ``a_{2,1} = g``).

        Parameters
        ----------
        x : array_like, shape (6,)
        u : array_like, shape (2,)
            Unused (f is affine in u) but part of the interface.
        xi : array_like, shape (2,)
            Unused (f is affine in ξ).

        Returns
        -------
        A : ndarray, shape (6, 6)
        B : ndarray, shape (6, 2)
        Q : ndarray, shape (6, 2)
        """
        p = self._p
        th, _vx, _vz, _q, wf, wr = np.asarray(x, dtype=float)
        s, c = np.sin(th), np.cos(th)
        m, K = p["m_q"], p["K_l"]
        lift = 2.0 * K * (wf**2 + wr**2)
        A = np.zeros((6, 6))
        A[0, 3] = 1.0
        A[1, 0] = c * lift / m
        A[1, 1] = -p["k_dtx"] / m
        A[1, 4] = 4.0 * s * K * wf / m
        A[1, 5] = 4.0 * s * K * wr / m
        A[2, 0] = -s * lift / m
        A[2, 2] = -p["k_dtz"] / m
        A[2, 4] = 4.0 * c * K * wf / m
        A[2, 5] = 4.0 * c * K * wr / m
        A[3, 3] = -p["k_ay"] / p["J_qy"]
        A[3, 4] = -2.0 * _SQRT2 * p["d"] * K * wf / p["J_qy"]
        A[3, 5] = 2.0 * _SQRT2 * p["d"] * K * wr / p["J_qy"]
        A[4, 4] = -p["a_1"] - 2.0 * p["a_2"] * wf
        A[5, 5] = -p["a_1"] - 2.0 * p["a_2"] * wr
        B = np.zeros((6, 2))
        B[4, 0] = B[5, 1] = p["b"]
        Q = np.zeros((6, 2))
        Q[1, 0] = p["k_dtx"] / m
        Q[2, 1] = p["k_dtz"] / m
        return A, B, Q

    def linearize(self, op: OperatingPoint) -> LinearModel:
        """Linear approximant (eq. 6.2) ``(A, B, Q, C, L)`` around ``op``.

        Parameters
        ----------
        op : OperatingPoint
            Usually from :meth:`trim`.

        Returns
        -------
        LinearModel
            ``C`` selects ``v_x, v_z`` (``c_{1,2} = c_{2,3} = 1``), ``L = I_6``.
        """
        A, B, Q = self.jacobians(op.x, op.u, op.xi)
        C = np.zeros((2, 6))
        C[0, 1] = C[1, 2] = 1.0
        return LinearModel(A=A, B=B, Q=Q, C=C, L=np.eye(6), op=op)
