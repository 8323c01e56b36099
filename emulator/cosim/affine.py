"""The linear approximant in absolute coordinates, so it can sit in the same loop as the plant.

The nodes exchange absolute signals (ψ, commands saturated to their ranges), so the linear
closed loop of the thesis (e.g. eq. 5.4 with 5.6) is co-simulated with

    ẋ = f̄ + A (x − x̄) + B (u − ū) + Q (ξ − ξ̄),   y = ȳ + C (x − x̄),   ψ = ψ̄ + L (x − x̄),

where ``f̄ = f(x̄, ū, ξ̄)`` (zero at a trim, ``ẋ1 = ω`` for the rotating crane).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from plants.base import LinearModel, OperatingPoint, Plant

__all__ = ["AffinePlant"]

Array = NDArray[np.float64]


class AffinePlant:
    """Linear approximant ``lm`` of ``plant`` around ``lm.op`` in absolute coordinates.

    Parameters
    ----------
    plant : Plant
        The nonlinear plant (names, and ``f̄``).
    lm : LinearModel
        Its linearization.
    """

    def __init__(self, plant: Plant, lm: LinearModel) -> None:
        op = lm.op
        self.name = f"{plant.name}-linear"
        self.state_names = plant.state_names
        self.input_names = plant.input_names
        self.disturbance_names = plant.disturbance_names
        self.output_names = plant.output_names
        self.measured_names = plant.measured_names
        self._op = op
        self._lm = lm
        self._At, self._Bt, self._Qt = lm.A.T.copy(), lm.B.T.copy(), lm.Q.T.copy()
        self._Ct, self._Lt = lm.C.T.copy(), lm.L.T.copy()
        self._f0 = np.asarray(plant.f(op.x, op.u, op.xi), dtype=float)
        self._fc = self._f0 - op.x @ self._At - op.u @ self._Bt - op.xi @ self._Qt

    @property
    def params(self) -> Mapping[str, float]:
        """No parameters of its own."""
        return {}

    def f(self, x: ArrayLike, u: ArrayLike, xi: ArrayLike) -> Array:
        """State derivative ``f̄ + A δx + B δu + Q δξ`` (batched).

        Parameters
        ----------
        x : array_like, shape (n_x,) or (batch, n_x)
            Absolute state (SI units).
        u : array_like, shape (n_u,) or (batch, n_u)
            Absolute input.
        xi : array_like, shape (n_xi,) or (batch, n_xi)
            Absolute disturbance.

        Returns
        -------
        ndarray, shape (n_x,) or (batch, n_x)
            ``dx/dt``.
        """
        dx = self._fc + np.asarray(x) @ self._At + np.asarray(u) @ self._Bt
        return dx + np.asarray(xi) @ self._Qt

    def outputs(self, x: ArrayLike) -> Array:
        """Performance outputs ``ȳ + C δx`` (batched).

        Parameters
        ----------
        x : array_like, shape (n_x,) or (batch, n_x)
            Absolute state.

        Returns
        -------
        ndarray, shape (n_y,) or (batch, n_y)
        """
        return self._op.y + (np.asarray(x) - self._op.x) @ self._Ct

    def measured(self, x: ArrayLike) -> Array:
        """Measured outputs ``ψ̄ + L δx`` (batched).

        Parameters
        ----------
        x : array_like, shape (n_x,) or (batch, n_x)
            Absolute state.

        Returns
        -------
        ndarray, shape (n_psi,) or (batch, n_psi)
        """
        return self._op.psi + (np.asarray(x) - self._op.x) @ self._Lt

    def trim(self, **options: float) -> OperatingPoint:
        """The operating point of the linearization.

        Parameters
        ----------
        **options : float
            Ignored: the approximant has exactly one operating point, ``lm.op``.

        Returns
        -------
        OperatingPoint
        """
        return self._op

    def jacobians(self, x: ArrayLike, u: ArrayLike, xi: ArrayLike) -> tuple[Array, Array, Array]:
        """``(A, B, Q)`` everywhere (copies; the model is linear).

        Parameters
        ----------
        x, u, xi : array_like
            The point; ignored, the Jacobians are constant.

        Returns
        -------
        (A, B, Q) : tuple of ndarray
        """
        return self._lm.A.copy(), self._lm.B.copy(), self._lm.Q.copy()

    def linearize(self, op: OperatingPoint) -> LinearModel:
        """The model itself.

        Parameters
        ----------
        op : OperatingPoint
            Ignored: the approximant is its own linearization at every point.

        Returns
        -------
        LinearModel
            The ``lm`` passed to the constructor (not a copy).
        """
        return self._lm
