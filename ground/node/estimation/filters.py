"""Kalman filter on the cycle model and unscented filter on the nonlinear plant (filterpy).

Both filters take one measurement cycle at a time: a prediction over the cycle with the actuator
values the plant applied during it (:class:`~ground.node.estimation.inputs.AppliedInputs`), then
a measurement update with the rows that arrived (none: pure prediction). They are filterpy's:
the Kalman filter uses its functional ``predict`` / ``update`` (the equations of
:class:`~filterpy.kalman.KalmanFilter`, Joseph-form update), which accept a measurement with
any number of rows; the unscented filter is :class:`~filterpy.kalman.UnscentedKalmanFilter`.
Our own code is only the initialization from a measurement and the batched propagation of the
UKF's sigma points (filterpy calls ``fx`` once per point: 13 RK4 integrations of 14 ticks in
Python per cycle, where one batched integration costs about a tenth).

The UKF's propagation of a cycle (about 5 ms under load, more than one 5 ms tick) can run ahead
of the release, one tick at a time (:meth:`CycleFilter.stage_tick`): the inputs of the next cycle
are known to the ground before its release (they are the ground's own commands), so the live
station spreads the integration over the cycle's ticks, after each tick's frame is written, and
the release tick only finishes what is left. The result is the same as the prediction at once.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any

import numpy as np
from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter
from filterpy.kalman import predict as kf_predict
from filterpy.kalman import update as kf_update
from numpy.typing import ArrayLike, NDArray

from ground.node.estimation.model import CycleModel

__all__ = ["CycleFilter", "KfFilter", "UkfFilter"]

Array = NDArray[np.float64]
Rows = NDArray[np.intp]


class CycleFilter(ABC):
    """One filter step per measurement cycle; the public calls the estimator stage makes.

    Parameters
    ----------
    model : CycleModel
        Cycle discretization and noise covariances.
    x_bar, psi_bar : array_like
        Operating point of the state and of the measured signals.
    """

    def __init__(self, model: CycleModel, x_bar: ArrayLike, psi_bar: ArrayLike) -> None:
        self._m = model
        self._x_bar = np.asarray(x_bar, dtype=float).copy()
        self._psi_bar = np.asarray(psi_bar, dtype=float).copy()
        self._nis = float("nan")

    def init(self, psi: Array) -> None:
        """Start from a complete measurement: least-squares state, covariance from ``R``
        (unmeasured directions: the process noise of ten cycles).

        Parameters
        ----------
        psi : ndarray
            Measured signals, absolute.
        """
        m = self._m
        Lp = np.linalg.pinv(m.L)
        P = Lp @ np.diag(m.R) @ Lp.T + 10.0 * m.Qc
        dx = Lp @ (np.asarray(psi, dtype=float) - self._psi_bar)
        self._set(dx, 0.5 * (P + P.T) + 1e-12 * np.eye(P.shape[0]))
        self._nis = float("nan")

    def predict(self, u_applied: Array) -> None:
        """Predict over one cycle.

        Parameters
        ----------
        u_applied : ndarray, shape (n_sub, n_u)
            Actuator values of the cycle's ticks, absolute, oldest first.
        """
        self._predict(np.asarray(u_applied, dtype=float))
        self._nis = float("nan")

    def update(self, psi: Array, rows: Rows) -> None:
        """Measurement update with the rows that arrived.

        Parameters
        ----------
        psi : ndarray
            Measured signals, absolute (only ``rows`` are read).
        rows : ndarray of int
            Indices of the signals that arrived (non-empty).
        """
        z = np.asarray(psi, dtype=float)[rows]
        self._nis = self._update(z, np.diag(self._m.R[rows]), rows)

    @property
    def stages(self) -> bool:
        """Whether the filter propagates ahead of the release (:meth:`stage_tick`)."""
        return False

    @property
    def staged_ticks(self) -> int | None:
        """Ticks propagated ahead (None: not started or not staging)."""
        return None

    def stage_tick(self, u: Array | None) -> None:
        """Propagate one more tick ahead of the next prediction (a no-op for this filter).

        Parameters
        ----------
        u : ndarray or None
            Applied actuator values of the next tick (absolute); None to start.
        """
        return None  # a hook: a filter that cannot stage does nothing

    @property
    def nis(self) -> float:
        """Normalized innovation squared of the last update (NaN after a pure prediction)."""
        return self._nis

    @property
    @abstractmethod
    def psi(self) -> Array:
        """Filtered measured signals (absolute) at the current sampling instant."""

    @property
    @abstractmethod
    def x(self) -> Array:
        """State estimate (absolute)."""

    @property
    @abstractmethod
    def P(self) -> Array:
        """State-error covariance."""

    @abstractmethod
    def _set(self, dx: Array, P: Array) -> None: ...

    @abstractmethod
    def _predict(self, u: Array) -> None: ...

    @abstractmethod
    def _update(self, z: Array, R: Array, rows: Rows) -> float: ...


class KfFilter(CycleFilter):
    """Kalman filter on the linear approximant at the trim (filterpy's ``predict`` and
    ``update``, the functional forms of ``KalmanFilter``: they take a measurement of any number
    of rows, the object form only its fixed ``dim_z``; the update is the Joseph form).

    Parameters
    ----------
    model : CycleModel
        Cycle discretization, noise covariances.
    x_bar, u_bar, psi_bar : array_like
        Operating point (the filter runs in deviations from it).
    """

    def __init__(
        self, model: CycleModel, x_bar: ArrayLike, u_bar: ArrayLike, psi_bar: ArrayLike
    ) -> None:
        super().__init__(model, x_bar, psi_bar)
        n_x = model.Phi.shape[0]
        self._u_bar = np.asarray(u_bar, dtype=float).copy()
        self._dx = np.zeros(n_x)
        self._P = np.eye(n_x)

    def _set(self, dx: Array, P: Array) -> None:
        self._dx, self._P = dx, P

    def _predict(self, u: Array) -> None:
        m = self._m
        du = (u - self._u_bar).reshape(-1)
        self._dx, self._P = kf_predict(self._dx, self._P, F=m.Phi, Q=m.Qc, u=du, B=m.Gamma)

    def _update(self, z: Array, R: Array, rows: Rows) -> float:
        dz = z - self._psi_bar[rows]
        dx, P, y, _, S, _ = kf_update(self._dx, self._P, dz, R, self._m.L[rows], return_all=True)
        self._dx, self._P = dx, 0.5 * (P + P.T)
        return float(y @ np.linalg.solve(S, y))

    @property
    def psi(self) -> Array:
        """Filtered measured signals (absolute)."""
        return self._psi_bar + self._m.L @ self._dx

    @property
    def x(self) -> Array:
        """State estimate (absolute)."""
        return self._x_bar + self._dx

    @property
    def P(self) -> Array:
        """State-error covariance."""
        return self._P


class _BatchedUkf(UnscentedKalmanFilter):
    """filterpy's UKF with the sigma points propagated in one batched call of ``fx``."""

    def compute_process_sigmas(self, dt: float, fx: Any = None, **fx_args: Any) -> None:
        if fx is None:
            fx = self.fx
        sigmas = self.points_fn.sigma_points(self.x, self.P)
        self.sigmas_f = np.asarray(fx(sigmas, dt, **fx_args), dtype=float)


class UkfFilter(CycleFilter):
    """Unscented filter on the nonlinear plant (filterpy ``UnscentedKalmanFilter``).

    The process model integrates the plant's ``f(x, u, ξ̄)`` by classical RK4 over each tick
    with that tick's applied actuator value (``rk4_per_tick`` steps per tick); the disturbance
    is at its operating value and its spread enters as the additive ``Q_c`` of the cycle model.

    Parameters
    ----------
    model : CycleModel
        Noise covariances, ticks per cycle and tick period.
    f : callable
        ``f(x, u, xi) -> dx/dt`` batched over a leading axis (``Plant.f``).
    measured : callable
        ``measured(x) -> psi`` batched (``Plant.measured``).
    x_bar, u_bar, xi_bar, psi_bar : array_like
        Operating point (initial state reference, disturbance value).
    rk4_per_tick : int
        RK4 steps per tick (>= 1).
    alpha, beta, kappa : float
        Merwe scaled sigma points (filterpy's parameters).
    """

    def __init__(
        self,
        model: CycleModel,
        f: Callable[..., Array],
        measured: Callable[[Array], Array],
        x_bar: ArrayLike,
        u_bar: ArrayLike,
        xi_bar: ArrayLike,
        psi_bar: ArrayLike,
        rk4_per_tick: int = 1,
        alpha: float = 0.5,
        beta: float = 2.0,
        kappa: float = 0.0,
    ) -> None:
        super().__init__(model, x_bar, psi_bar)
        self._f = f
        self._h = measured
        self._xi_bar = np.asarray(xi_bar, dtype=float).copy()
        n_x, n_psi = model.Phi.shape[0], model.L.shape[0]
        self._n_rk = max(int(rk4_per_tick), 1)
        points = MerweScaledSigmaPoints(n_x, alpha=alpha, beta=beta, kappa=kappa)
        dt_cycle = model.n_sub * model.sub_s
        self._ukf = _BatchedUkf(n_x, n_psi, dt_cycle, self._hx, self._fx, points)
        self._ukf.Q = model.Qc
        self._ukf.x = self._x_bar.copy()
        self._ukf.P = np.eye(n_x)
        self._staged: Array | None = None  # sigma points propagated ahead (stage_tick)
        self._staged_u: list[Array] = []

    def _hx(self, x: Array, rows: Rows | None = None) -> Array:
        psi = np.asarray(self._h(x), dtype=float)
        return psi if rows is None else psi[rows]

    def _tick(self, x: Array, u: Array) -> Array:
        """One tick of RK4 with the tick's actuator value (batched over the sigma points)."""
        f, xi = self._f, self._xi_bar
        h = self._m.sub_s / self._n_rk
        for _ in range(self._n_rk):
            k1 = f(x, u, xi)
            k2 = f(x + 0.5 * h * k1, u, xi)
            k3 = f(x + 0.5 * h * k2, u, xi)
            k4 = f(x + h * k3, u, xi)
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x

    def _fx(self, x: Array, dt: float, u_applied: Array) -> Array:
        x = np.array(x, dtype=float)
        for u in u_applied:
            x = self._tick(x, u)
        return x

    # -- the next cycle's propagation, tick by tick, between the ground node's ticks ----------
    @property
    def stages(self) -> bool:
        """The propagation can run ahead of the release (:meth:`stage_tick`)."""
        return True

    @property
    def staged_ticks(self) -> int | None:
        """Ticks propagated ahead since the last step (None: not started)."""
        return None if self._staged is None else len(self._staged_u)

    def stage_tick(self, u: Array | None) -> None:
        """Propagate the current sigma points by one more tick ahead of the next prediction.

        The first call (``u`` None) draws the sigma points of the current estimate; each next
        one integrates one tick with that tick's applied value. :meth:`predict` then only
        integrates the ticks not yet staged: the result is the same, the work is spread over
        the cycle's ticks (the live station calls this after a tick's frame is written).

        Parameters
        ----------
        u : ndarray or None
            Applied actuator values of the next tick (absolute); None to start.
        """
        if u is None or self._staged is None:
            ukf = self._ukf
            self._staged = np.array(ukf.points_fn.sigma_points(ukf.x, ukf.P), dtype=float)
            self._staged_u = []
            if u is None:
                return
        self._staged = self._tick(self._staged, u)
        self._staged_u.append(np.array(u, dtype=float))

    def _set(self, dx: Array, P: Array) -> None:
        self._ukf.x = self._x_bar + dx
        self._ukf.P = P
        self._staged = None

    def _predict(self, u: Array) -> None:
        staged, done = self._staged, self._staged_u
        self._staged = None
        n = len(done)
        if (
            staged is not None
            and n <= len(u)
            and all(np.array_equal(a, b) for a, b in zip(done, u[:n], strict=False))
        ):
            rest = self._fx(staged, 0.0, u[n:])
            self._ukf.predict(fx=lambda sigmas, dt: rest)
            return
        self._ukf.predict(u_applied=u)  # each tick's value broadcasts over the sigma points

    def _update(self, z: Array, R: Array, rows: Rows) -> float:
        ukf = self._ukf
        ukf.update(z, R=R, rows=rows)
        ukf.P = 0.5 * (ukf.P + ukf.P.T)
        self._staged = None
        return float(ukf.y @ ukf.SI @ ukf.y)

    @property
    def psi(self) -> Array:
        """Filtered measured signals (absolute)."""
        return np.asarray(self._h(self._ukf.x), dtype=float)

    @property
    def x(self) -> Array:
        """State estimate (absolute)."""
        return np.asarray(self._ukf.x, dtype=float).copy()

    @property
    def P(self) -> Array:
        """State-error covariance."""
        return np.asarray(self._ukf.P)
