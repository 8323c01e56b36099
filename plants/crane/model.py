"""Tower crane with three pre-installed approximate PIDs (thesis ch. 3, §3.2.1–3.2.2).

The model ``E(x) ẋ = f(x, w, xi)`` (eq. 3.1) is derived in :mod:`.derive` and evaluated by the
committed numpy code in :mod:`._generated`; this module wraps it in the :class:`Plant` protocol.

State ``x = (q1..q5, q̇1..q̇5, χ11, χ12, χ21, χ22, χ31, χ32)``: arm angle, trolley radius, the two
cable angles, cable length, their rates, and the PID internal states.  Input ``u = w``: the PID
commands (arm velocity, trolley position, cable length).  Disturbance ``xi``: generalized forces
added to the three actuator efforts (not in the thesis; zero reproduces it).

Operating point (§3.2.2): the arm turns at constant velocity ω, so ``x̄1(t) = ωt + q1,0`` grows
linearly and ``f(x̄, w̄, 0) = (ω, 0, …, 0)`` rather than 0.  ``q1`` is a cyclic coordinate: it does
not enter ``E`` or ``f`` (the PID of the arm regulates the velocity ``x6``), so the linear
approximant around the motion is time-invariant, its first column is zero, and ``δx1`` is the
deviation from ``ωt + q1,0``.  :attr:`OperatingPoint.x` holds the state at ``t = 0``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import cast

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from plants.base import LinearModel, OperatingPoint
from plants.crane import _generated as gen
from plants.crane.gains import pid_gains
from plants.params import ParameterSet, load_params

__all__ = ["Crane"]

Array = NDArray[np.float64]

# Indices into the state vector (0-based): q, q̇ and the integrator states χ_i1 of the PIDs.
_Q4, _Q1D = 3, 5
_PID_ROWS = (5, 6, 9)  # momentum rows of q1, q2, q5 (where the PID efforts act)
_CHI1 = (10, 12, 14)  # χ11, χ21, χ31
# Relative residual of f at the computed trim above which trim() refuses the point.
_TRIM_RTOL = 1e-9


def _batch(a: Array, n: int) -> tuple[Array, bool]:
    a = np.asarray(a, dtype=float)
    single = a.ndim == 1
    a2 = a[None, :] if single else a
    if a2.shape[-1] != n:
        raise ValueError(f"expected last axis of length {n}, got shape {a.shape}")
    return a2, single


def _c_rhs(p: Mapping[str, float]) -> Callable[[Array, Array, Array], Array | None] | None:
    """``(x, w, xi) -> ẋ`` of one state by ``plants.crane._crane_c``; ``None`` if not built.

    The function returns ``None`` for batched arguments and where the C code refuses the state
    (``M(q)`` not positive definite, or not finite): the numpy path then answers as before.
    """
    try:
        from plants.crane._crane_c import ffi, lib
    except ImportError:  # the extension is built by `make build`; numpy serves without it
        return None
    names: list[str] = []
    while (name := lib.crane_param_name(len(names))) != ffi.NULL:
        names.append(ffi.string(name).decode())
    pvec = np.array([p[n] for n in names], dtype=float)
    p_c = ffi.from_buffer("double[]", pvec)
    buf = ffi.from_buffer
    xdot_fn = lib.crane_xdot

    def xdot(x: Array, w: Array, xi: Array) -> Array | None:
        if np.ndim(x) != 1 or np.ndim(w) != 1 or np.ndim(xi) != 1:
            return None
        xa = np.ascontiguousarray(x, dtype=float)
        wa = np.ascontiguousarray(w, dtype=float)
        xia = np.ascontiguousarray(xi, dtype=float)
        if xa.shape != (16,) or wa.shape != (3,) or xia.shape != (3,):
            return None
        out = np.empty(16)
        rc = xdot_fn(
            buf("double[]", xa),
            buf("double[]", wa),
            buf("double[]", xia),
            p_c,
            buf("double[]", out, require_writable=True),
        )
        return out if rc == 0 else None

    xdot.keepalive = (pvec, p_c)  # type: ignore[attr-defined]
    # For a caller that integrates in C (the co-simulation engine's RK4, Crane.c_rhs).
    address = int(ffi.cast("uintptr_t", ffi.addressof(lib, "crane_xdot")))
    xdot.c_function = (address, pvec)  # type: ignore[attr-defined]
    return xdot


def _selection(L: Array) -> Array | None:
    """Column of the single 1 in each row of ``L`` if ``ψ = L x`` only picks states, else None."""
    rows = [np.flatnonzero(row) for row in L]
    if all(r.size == 1 and L[i, r[0]] == 1.0 for i, r in enumerate(rows)):
        return np.array([r[0] for r in rows])
    return None


class Crane:
    """Tower crane plant, thesis eq. 3.1, implementing :class:`~plants.base.Plant`.

    Parameters
    ----------
    params : ParameterSet, optional
        Defaults to ``data/crane.toml``.  The PID gains are computed from it by
        :func:`~plants.crane.gains.pid_gains`.

    Examples
    --------
    >>> crane = Crane()
    >>> op = crane.trim()
    >>> round(float(op.x[3]), 8)
    -0.00125918
    >>> crane.linearize(op).A.shape
    (16, 16)
    """

    name = "crane"
    description = "Tower crane with three approximate PIDs (thesis ch. 3, eq. 3.1)"
    chapter = "3"
    state_names = (
        "q1_rad", "q2_m", "q3_rad", "q4_rad", "q5_m",
        "q1dot_rad_s", "q2dot_m_s", "q3dot_rad_s", "q4dot_rad_s", "q5dot_m_s",
        "chi11", "chi12", "chi21", "chi22", "chi31", "chi32",
    )  # fmt: skip
    input_names = ("w1_rad_s", "w2_m", "w3_m")
    disturbance_names = ("xi1_N_m", "xi2_N", "xi3_N")
    output_names = ("y1_rad_s", "y2_m", "y3_m")
    measured_names = ("psi1_m", "psi2_m", "psi3_rad_s", "psi4_m_s", "psi5_m_s")

    def __init__(self, params: ParameterSet | None = None) -> None:
        self._params = params if params is not None else load_params("crane")
        self.gains = pid_gains(self._params)
        self._p: dict[str, float] = {**dict(self._params), **self.gains}
        self._c = _c_rhs(self._p)
        self._psi_index = _selection(gen.measured_jacobian(np.zeros((1, 16)), self._p)[0])
        p = self._params
        #: CLI flag -> {"param", "unit", "default", "help"} (read by ``wnc plant trim``).
        self.trim_options: dict[str, dict[str, object]] = {
            "omega": {
                "param": "omega_rad_s",
                "unit": "rad/s",
                "default": p["omega_nominal"],
                "help": "arm velocity ω = w̄1 (§3.2.2)",
            },
            "x2": {
                "param": "x2_m",
                "unit": "m",
                "default": p["x2_nominal"],
                "help": "trolley position x2* = w̄2",
            },
            "x5": {
                "param": "x5_m",
                "unit": "m",
                "default": p["x5_nominal"],
                "help": "cable length x5* = w̄3",
            },
            "q10": {
                "param": "q10_rad",
                "unit": "rad",
                "default": p["q10"],
                "help": "arm angle at t = 0",
            },
        }

    @property
    def uses_c(self) -> bool:
        """Whether single states are evaluated by the C right-hand side (built by make build)."""
        return self._c is not None

    def c_rhs(self) -> tuple[int, Array] | None:
        """The C right-hand side for a caller that integrates in C, or ``None`` if not built.

        Returns
        -------
        tuple of (int, ndarray) or None
            Address of ``crane_xdot`` (``plants/crane/_rhs.c``: ``int f(x[16], w[3], xi[3], p,
            xdot[16])``, 0 or -1 where :meth:`f` falls back to numpy) and the parameter vector
            ``p`` it reads (keep it alive while the address is used), as the co-simulation
            engine's C RK4 takes them (:mod:`emulator.cosim.c_rk4`).
        """
        if self._c is None:
            return None
        return cast(tuple[int, Array], self._c.c_function)  # type: ignore[attr-defined]

    @property
    def params(self) -> Mapping[str, float]:
        """Parameters of ``data/crane.toml`` (a :class:`ParameterSet`)."""
        return self._params

    # -- model ---------------------------------------------------------------------------
    def f(self, x: Array, u: Array, xi: Array) -> Array:
        """``ẋ = E(x)⁻¹ f(x, w, xi)`` (eq. 3.1), batched over a leading axis.

        One state at a time (the co-simulation's RK4) goes through the generated C code
        (:attr:`uses_c`; equal to the numpy path to 1e-12, tests/plants/test_crane_c.py): numpy's
        per-call overhead on 16-vectors was most of the crane co-simulation's time.

        Parameters
        ----------
        x : ndarray, shape (16,) or (B, 16)
        u : ndarray, shape (3,) or (B, 3)
            PID commands ``w``.
        xi : ndarray, shape (3,) or (B, 3)

        Returns
        -------
        ndarray, same leading shape as ``x``
        """
        if self._c is not None:
            xdot_c = self._c(x, u, xi)
            if xdot_c is not None:
                return xdot_c
        xb, single = _batch(x, 16)
        wb = np.broadcast_to(_batch(u, 3)[0], (xb.shape[0], 3))
        xib = np.broadcast_to(_batch(xi, 3)[0], (xb.shape[0], 3))
        rhs = gen.forcing(xb, wb, xib, self._p)
        xdot = np.linalg.solve(gen.mass_matrix(xb, self._p), rhs[..., None])[..., 0]
        return cast(Array, xdot[0] if single else xdot)

    def outputs(self, x: Array) -> Array:
        """Performance outputs ``y = r(x)`` (§3.2.1): payload yaw rate, radius, height.

        Parameters
        ----------
        x : array_like, shape (..., 16)
            Crane states; any number of leading axes, e.g. (scenario, time, 16).

        Returns
        -------
        ndarray, shape (..., 3)
            ``[y_1 (rad/s), y_2 (m), y_3 (m)]``.
        """
        x = np.asarray(x, dtype=float)
        y = gen.outputs(x.reshape(-1, 16), self._p)
        return y.reshape(*x.shape[:-1], 3)

    def measured(self, x: Array) -> Array:
        """Measured outputs ``ψ = L x`` (§3.2.1): ``x2, x5, x6, x7, x10`` (any leading axes).

        Parameters
        ----------
        x : array_like, shape (..., 16)
            Crane states.

        Returns
        -------
        ndarray, shape (..., 5)
            ``ψ`` in the order of ``measured_names`` (SI units).
        """
        x = np.asarray(x, dtype=float)
        if x.ndim == 1 and self._psi_index is not None and x.shape == (16,):
            # ψ = L x picks states: indexing one state is the same numbers without the generated
            # function's batch set-up (the co-simulation calls this every 5 ms step).
            return x[self._psi_index]
        psi = gen.measured(x.reshape(-1, 16), self._p)
        return psi.reshape(*x.shape[:-1], 5)

    def jacobians(self, x: Array, u: Array, xi: Array) -> tuple[Array, Array, Array]:
        """Analytic ``(∂ẋ/∂x, ∂ẋ/∂w, ∂ẋ/∂xi)`` of ``ẋ = E⁻¹ f`` (eq. 3.4).

        Differentiating ``E(x) ẋ = f`` gives ``∂ẋ/∂x = E⁻¹ (∂f/∂x − ∂E/∂x · ẋ)``; both terms
        come from the symbolic derivation (:mod:`._generated`).

        Parameters
        ----------
        x : ndarray, shape (16,) or (B, 16)
        u : ndarray, shape (3,) or (B, 3)
        xi : ndarray, shape (3,) or (B, 3)

        Returns
        -------
        (A, B, Q) : tuple of ndarray
            Shapes (16, 16), (16, 3), (16, 3), with a leading batch axis if ``x`` has one.
        """
        xb, single = _batch(x, 16)
        n = xb.shape[0]
        wb = np.broadcast_to(_batch(u, 3)[0], (n, 3))
        xib = np.broadcast_to(_batch(xi, 3)[0], (n, 3))
        E = gen.mass_matrix(xb, self._p)
        xdot = np.linalg.solve(E, gen.forcing(xb, wb, xib, self._p)[..., None])[..., 0]
        dfdx = gen.forcing_jacobian_x(xb, wb, xib, self._p)
        dE_xdot = gen.mass_matrix_directional(xb, cast(Array, xdot), self._p)
        A = np.linalg.solve(E, dfdx - dE_xdot)
        B = np.linalg.solve(E, gen.forcing_jacobian_w(xb, wb, xib, self._p))
        Q = np.linalg.solve(E, gen.forcing_jacobian_xi(xb, wb, xib, self._p))
        out = (A[0], B[0], Q[0]) if single else (A, B, Q)
        return cast(tuple[Array, Array, Array], out)

    # -- operating point -----------------------------------------------------------------
    def trim(
        self,
        omega_rad_s: float | None = None,
        x2_m: float | None = None,
        x5_m: float | None = None,
        q10_rad: float | None = None,
        **options: float,
    ) -> OperatingPoint:
        """Constant-arm-velocity operating point of §3.2.2.

        ``w̄ = (ω, x2*, x5*)``, ``q̇ = (ω, 0, 0, 0, 0)``, ``q3 = 0``; ``x̄4`` solves the payload
        swing equation (eq. 3.2, here the ``q4`` row of the model solved by Brent's method) and
        the PID integrators ``χ_i1`` hold the efforts that keep the motion (exact: the printed
        ``x̄13``, ``x̄15`` of §3.2.2 drop small terms).

        Parameters
        ----------
        omega_rad_s, x2_m, x5_m, q10_rad : float, optional
            Arm velocity, trolley position, cable length, initial arm angle; defaults from
            ``data/crane.toml`` (``omega_nominal``, ``x2_nominal``, ``x5_nominal``, ``q10``).
        **options
            Rejected (named for the :class:`Plant` protocol).

        Returns
        -------
        OperatingPoint
            ``x`` at ``t = 0``; ``f(x, u, 0) = (ω, 0, …, 0)`` along the motion.

        Raises
        ------
        TypeError
            On an unknown option.
        ValueError
            If no trim exists (residual of ``f`` above tolerance).
        """
        if options:
            raise TypeError(f"unknown trim options for the crane: {sorted(options)}")
        p = self._params
        omega = p["omega_nominal"] if omega_rad_s is None else float(omega_rad_s)
        x2 = p["x2_nominal"] if x2_m is None else float(x2_m)
        x5 = p["x5_nominal"] if x5_m is None else float(x5_m)
        q10 = p["q10"] if q10_rad is None else float(q10_rad)
        if not (x5 > 0.0 and x2 >= 0.0):
            raise ValueError(f"need cable length x5 > 0 and trolley radius x2 >= 0, got {x5}, {x2}")
        w = np.array([omega, x2, x5])
        xi = np.zeros(3)
        x = np.zeros(16)
        x[[0, 1, 4, _Q1D]] = q10, x2, x5, omega

        def swing(q4: float) -> float:
            xs = x.copy()
            xs[_Q4] = q4
            return float(gen.forcing(xs[None], w[None], xi[None], self._p)[0, 8])

        half_pi = 0.5 * np.pi * (1.0 - 1e-9)
        x[_Q4] = brentq(swing, -half_pi, half_pi, xtol=1e-15, rtol=4 * np.finfo(float).eps)
        residual = gen.forcing(x[None], w[None], xi[None], self._p)[0]
        for row, chi, i in zip(_PID_ROWS, _CHI1, (1, 2, 3), strict=True):
            effort = -residual[row]  # the PID integrator must supply this generalized force
            x[chi] = effort / (self.gains[f"fI{i}"] * self.gains[f"gamma{i}"]) + 0.0  # no -0.0
        xdot = self.f(x, w, xi)
        expected = np.zeros(16)
        expected[0] = omega
        scale = max(1.0, abs(omega), abs(x2), abs(x5))
        if not np.allclose(xdot, expected, rtol=0.0, atol=_TRIM_RTOL * scale):
            raise ValueError(f"no constant-velocity trim for omega={omega}, x2={x2}, x5={x5}")
        return OperatingPoint(
            x=x,
            u=w,
            xi=xi,
            y=self.outputs(x),
            psi=self.measured(x),
            label=f"omega={omega:.6g} rad/s, x2*={x2:.6g} m, x5*={x5:.6g} m (x1 = omega t + q10)",
            options={"omega_rad_s": omega, "x2_m": x2, "x5_m": x5, "q10_rad": q10},
        )

    def linearize(self, op: OperatingPoint) -> LinearModel:
        """Linear approximant (3.3)–(3.4) around the constant-velocity motion ``op``.

        ``A, B`` from :meth:`jacobians` (analytic), ``C = ∂r/∂x``, ``L``.  ``A[:, 0] = 0``
        because ``q1`` is cyclic; ``δx1`` is measured from ``ωt + q1,0``.

        Parameters
        ----------
        op : OperatingPoint
            From :meth:`trim`.

        Returns
        -------
        LinearModel
            ``A = Ẽ⁻¹Ã``, ``B = Ẽ⁻¹B̃`` of §3.2.2, ``Q`` for ``xi``, ``C``, ``L``.
        """
        A, B, Q = self.jacobians(op.x, op.u, op.xi)
        xb = op.x[None]
        C = gen.outputs_jacobian(xb, self._p)[0]
        L = gen.measured_jacobian(xb, self._p)[0]
        return LinearModel(A=A, B=B, Q=Q, C=C, L=L, op=op)
