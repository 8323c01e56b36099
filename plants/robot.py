"""Planar redundant Cartesian robot (thesis ch. 4, eq. 4.1–4.2), from its Euler–Lagrange model.

Three prismatic joints move the end effector in the horizontal ``x_0``–``z_0`` plane (gravity is
perpendicular to it, §4.2): ``q_1`` carries links 1–3 along ``z_0``, ``q_2`` carries links 2–3
along ``x_0`` and ``q_3`` moves link 3 along ``z_0`` relative to link 2, so the end effector is at
``(x_0, z_0) = (q_2, q_1 + q_3)``; ``q_1`` and ``q_3`` are redundant. The kinetic energy
``½ m_1 q̇_1² + ½ m_2 (q̇_1² + q̇_2²) + ½ m_3 ((q̇_1 + q̇_3)² + q̇_2²)`` with joint dampings ``c_i``
and an end-effector force ``ξ = [f_x, f_z]`` (generalized force ``J_eᵀ ξ``) gives

    M q̈ = r − diag(c) q̇ + J_eᵀ ξ,   M = [[m_1+m_2+m_3, 0, m_3], [0, m_2+m_3, 0], [m_3, 0, m_3]],

which is linear: its Jacobians are the matrices A, B, J printed below eq. 4.1 — with
``a_{4,4} = −c_1/(m_1+m_2)`` (the thesis lost the minus sign, see READING.md).

State ``x = [q_1, q_2, q_3, q̇_1, q̇_2, q̇_3]`` (m, m/s), input ``u = r`` (actuator forces, N),
disturbance ``ξ = [f_x, f_z]`` (N), performance output ``y = [q_2, q_1 + q_3]`` (m) and measured
output ``ψ = x`` (eq. 4.2c; the delay τ_2 is applied by the simulator).

Examples
--------
>>> from plants.robot import PlanarRobot
>>> op = PlanarRobot().trim(x_m=0.2, z_m=0.25)
>>> op.x[:3].tolist()
[0.125, 0.2, 0.125]
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from plants.base import LinearModel, OperatingPoint
from plants.params import ParameterSet, load_params

__all__ = ["PlanarRobot"]

Array = NDArray[np.float64]

# End-effector kinematics (x_0, z_0) = E q with E constant (Cartesian robot): J_e = E.
_E = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 1.0]])


class PlanarRobot:
    """Planar 3-DOF redundant Cartesian robot of eq. 4.1, vectorized over a batch axis.

    Parameters
    ----------
    params : ParameterSet, optional
        Parameters; defaults to ``plants/data/robot.toml`` (§4.4).

    Attributes
    ----------
    trim_options : dict
        CLI flag -> ``{"param", "unit", "default", "help"}``: the keyword arguments of
        :meth:`trim`, read generically by ``wnc plant trim``.
    delays_s : tuple of float
        ``(τ_1, τ_2)`` of §4.4 (applied by the simulator).
    """

    name = "robot"
    description = "Planar redundant Cartesian robot, 3 DOF (thesis ch. 4, eq. 4.1-4.2)"
    chapter = "4"
    state_names = ("q1_m", "q2_m", "q3_m", "q1dot_m_s", "q2dot_m_s", "q3dot_m_s")
    input_names = ("r1_N", "r2_N", "r3_N")
    disturbance_names = ("fx_N", "fz_N")
    output_names = ("x0_m", "z0_m")
    measured_names = state_names

    def __init__(self, params: ParameterSet | None = None) -> None:
        self._p = params if params is not None else load_params("robot")
        p = self._p
        m1, m2, m3 = p["m1"], p["m2"], p["m3"]
        mass = np.array([[m1 + m2 + m3, 0.0, m3], [0.0, m2 + m3, 0.0], [m3, 0.0, m3]])
        self._mass_inv = np.linalg.inv(mass)
        self._damping = np.array([p["c1"], p["c2"], p["c3"]])
        self.trim_options: dict[str, dict[str, object]] = {
            "x": {
                "param": "x_m",
                "unit": "m",
                "default": p["x_nominal"],
                "help": "end-effector x_0 coordinate ȳ_1 = q̄_2",
            },
            "z": {
                "param": "z_m",
                "unit": "m",
                "default": p["z_nominal"],
                "help": "end-effector z_0 coordinate ȳ_2 = q̄_1 + q̄_3",
            },
            "q1-share": {
                "param": "q1_share",
                "unit": "1",
                "default": p["q1_share"],
                "help": "fraction of z_0 carried by q_1 (0.5: balanced allotment, §4.3.4)",
            },
        }
        self.delays_s = (p["tau_1"], p["tau_2"])

    @property
    def params(self) -> ParameterSet:
        """The plant's parameters (§4.4)."""
        return self._p

    # --- model ----------------------------------------------------------------------------
    def f(self, x: ArrayLike, u: ArrayLike, xi: ArrayLike) -> Array:
        """State derivative ``[q̇, M⁻¹ (r − diag(c) q̇ + J_eᵀ ξ)]`` (eq. 4.1a), batched.

        Parameters
        ----------
        x : array_like, shape (..., 6)
        u : array_like, shape (..., 3)
        xi : array_like, shape (..., 2)
            Leading axes broadcast against each other.

        Returns
        -------
        ndarray, shape (..., 6)
        """
        x, u, xi = (np.asarray(a, dtype=float) for a in (x, u, xi))
        qdot = x[..., 3:]
        force = u - self._damping * qdot + xi @ _E
        qddot = force @ self._mass_inv.T
        qdot, qddot = np.broadcast_arrays(qdot, qddot)
        return np.concatenate([qdot, qddot], axis=-1)

    def outputs(self, x: ArrayLike) -> Array:
        """Performance outputs ``y = [q_2, q_1 + q_3]`` (eq. 4.1b, C is 2×6), batched.

        Parameters
        ----------
        x : array_like, shape (6,) or (batch, 6)
            State ``[q_1, q_2, q_3 (m), q̇_1, q̇_2, q̇_3 (m/s)]``.

        Returns
        -------
        ndarray, shape (2,) or (batch, 2)
            End-effector position ``[x_0, z_0]`` in m.
        """
        return np.asarray(x, dtype=float)[..., :3] @ _E.T

    def measured(self, x: ArrayLike) -> Array:
        """Measured outputs ``ψ = x`` (eq. 4.2c before its delay), batched.

        Parameters
        ----------
        x : array_like, shape (6,) or (batch, 6)
            State ``[q_1, q_2, q_3 (m), q̇_1, q̇_2, q̇_3 (m/s)]``.

        Returns
        -------
        ndarray, same shape as ``x``
            A copy of ``x``.
        """
        return np.array(x, dtype=float, copy=True)

    # --- operating points -------------------------------------------------------------------
    def trim(
        self, x_m: float | None = None, z_m: float | None = None, q1_share: float | None = None
    ) -> OperatingPoint:
        """Rest at an end-effector position: ``q̇ = 0, r = 0, ξ = 0`` (no gravity in the plane).

        Parameters
        ----------
        x_m, z_m : float, optional
            End-effector coordinates (m); default the start of the first scenario of §4.4.
        q1_share : float, optional
            ``q̄_1 = q1_share · z``, ``q̄_3 = (1 − q1_share) · z``; default 0.5 (§4.3.4).

        Returns
        -------
        OperatingPoint
        """
        p = self._p
        xe = p["x_nominal"] if x_m is None else float(x_m)
        ze = p["z_nominal"] if z_m is None else float(z_m)
        share = p["q1_share"] if q1_share is None else float(q1_share)
        x = np.array([share * ze, xe, (1.0 - share) * ze, 0.0, 0.0, 0.0])
        return OperatingPoint(
            x=x,
            u=np.zeros(3),
            xi=np.zeros(2),
            y=self.outputs(x),
            psi=self.measured(x),
            label=f"x0={xe:g} m, z0={ze:g} m, q1 share {share:g}",
            options={"x_m": xe, "z_m": ze, "q1_share": share},
        )

    # --- linear approximant -----------------------------------------------------------------
    def jacobians(self, x: ArrayLike, u: ArrayLike, xi: ArrayLike) -> tuple[Array, Array, Array]:
        """The matrices A, B, J printed below eq. 4.1 (constant: the model is linear).

        Closed forms of the thesis with ``a_{4,4} = −c_1/(m_1+m_2)`` (sign restored; the
        Euler–Lagrange model in :meth:`f` gives it, and with ``+`` the open loop would be
        unstable). They are checked against finite differences of :meth:`f` in the tests.

        Parameters
        ----------
        x, u, xi : array_like
            The point (unused: A, B, J do not depend on it).

        Returns
        -------
        A : ndarray, shape (6, 6)
        B : ndarray, shape (6, 3)
        J : ndarray, shape (6, 2)
        """
        p = self._p
        m1, m2, m3, c1, c2, c3 = (p[k] for k in ("m1", "m2", "m3", "c1", "c2", "c3"))
        m12, m23, m123 = m1 + m2, m2 + m3, m1 + m2 + m3
        A = np.zeros((6, 6))
        A[0, 3] = A[1, 4] = A[2, 5] = 1.0
        A[3, 3] = -c1 / m12
        A[3, 5] = c3 / m12
        A[4, 4] = -c2 / m23
        A[5, 3] = -A[3, 3]
        A[5, 5] = -c3 * m123 / (m12 * m3)
        B = np.zeros((6, 3))
        B[3, 0] = 1.0 / m12
        B[3, 2] = B[5, 0] = -B[3, 0]
        B[4, 1] = 1.0 / m23
        B[5, 2] = m123 / (m12 * m3)
        J = np.zeros((6, 2))
        J[4, 0] = B[4, 1]
        J[5, 1] = 1.0 / m3
        return A, B, J

    def linearize(self, op: OperatingPoint) -> LinearModel:
        """Linear model (eq. 4.1) ``(A, B, Q = J, C, L = I_6)`` around ``op``.

        Parameters
        ----------
        op : OperatingPoint

        Returns
        -------
        LinearModel
        """
        A, B, J = self.jacobians(op.x, op.u, op.xi)
        C = np.zeros((2, 6))
        C[:, :3] = _E
        return LinearModel(A=A, B=B, Q=J, C=C, L=np.eye(6), op=op)
