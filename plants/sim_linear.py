"""A plant given by state-space matrices: simulate a linear approximant like any other plant.

``x' = A x + B u + Q ξ``, ``y = C x``, ``ψ = L x`` (the notation of
:class:`~plants.base.LinearModel`). Built from a :class:`LinearModel` it simulates the
deviation model ``δx`` around the model's operating point, so the linear and the nonlinear plant
run through the same simulator (and the tests use it as the delay-free reference system).

Examples
--------
>>> import numpy as np
>>> p = LinearPlant(A=[[0.0]], B=[[1.0]])
>>> p.f(np.zeros((2, 1)), np.array([[1.0], [2.0]]), np.zeros((2, 0))).tolist()
[[1.0], [2.0]]
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from plants.base import LinearModel, OperatingPoint

__all__ = ["LinearPlant"]

Array = NDArray[np.float64]


class LinearPlant:
    """Linear time-invariant plant implementing the :class:`~plants.base.Plant` protocol.

    Parameters
    ----------
    A, B : array_like
        ``(n_x, n_x)`` and ``(n_x, n_u)``.
    Q : array_like, optional
        ``(n_x, n_xi)`` disturbance matrix (default: no disturbance).
    C, L : array_like, optional
        Performance ``(n_y, n_x)`` and measured ``(n_psi, n_x)`` output matrices (default: the
        identity, all states).
    name : str
        Name reported by the plant.
    """

    def __init__(
        self,
        A: ArrayLike,
        B: ArrayLike,
        Q: ArrayLike | None = None,
        C: ArrayLike | None = None,
        L: ArrayLike | None = None,
        name: str = "linear",
    ) -> None:
        self.A = np.atleast_2d(np.asarray(A, dtype=float))
        n_x = self.A.shape[0]
        self.B = np.asarray(B, dtype=float).reshape(n_x, -1)
        self.Q = np.zeros((n_x, 0)) if Q is None else np.asarray(Q, dtype=float).reshape(n_x, -1)
        self.C = np.eye(n_x) if C is None else np.asarray(C, dtype=float).reshape(-1, n_x)
        self.L = np.eye(n_x) if L is None else np.asarray(L, dtype=float).reshape(-1, n_x)
        self.name = name
        self.state_names = tuple(f"x{i + 1}" for i in range(n_x))
        self.input_names = tuple(f"u{i + 1}" for i in range(self.B.shape[1]))
        self.disturbance_names = tuple(f"xi{i + 1}" for i in range(self.Q.shape[1]))
        self.output_names = tuple(f"y{i + 1}" for i in range(self.C.shape[0]))
        self.measured_names = tuple(f"psi{i + 1}" for i in range(self.L.shape[0]))

    @classmethod
    def from_model(cls, model: LinearModel, name: str = "linearized") -> LinearPlant:
        """The deviation model ``δx`` of a :class:`LinearModel` (state, input, outputs: δ).

        Parameters
        ----------
        model : LinearModel
            The linearization; its operating point is not kept (the plant works in deviations).
        name : str
            Name reported by the plant.

        Returns
        -------
        LinearPlant
        """
        return cls(model.A, model.B, model.Q, model.C, model.L, name=name)

    @property
    def params(self) -> Mapping[str, float]:
        """No physical parameters: the matrices are the model."""
        return {}

    def f(self, x: ArrayLike, u: ArrayLike, xi: ArrayLike) -> Array:
        """``A x + B u + Q ξ``, batched over a leading axis.

        Parameters
        ----------
        x : array_like, shape (n_x,) or (batch, n_x)
            State.
        u : array_like, shape (n_u,) or (batch, n_u)
            Input.
        xi : array_like, shape (n_xi,) or (batch, n_xi)
            Disturbance (ignored when the plant has none).

        Returns
        -------
        ndarray, shape (n_x,) or (batch, n_x)
            ``dx/dt``.
        """
        x, u, xi = (np.asarray(v, dtype=float) for v in (x, u, xi))
        dx = x @ self.A.T + u @ self.B.T
        return dx + xi @ self.Q.T if self.Q.shape[1] else dx

    def outputs(self, x: ArrayLike) -> Array:
        """``C x``, batched.

        Parameters
        ----------
        x : array_like, shape (n_x,) or (batch, n_x)
            State.

        Returns
        -------
        ndarray, shape (n_y,) or (batch, n_y)
        """
        return np.asarray(x, dtype=float) @ self.C.T

    def measured(self, x: ArrayLike) -> Array:
        """``L x``, batched.

        Parameters
        ----------
        x : array_like, shape (n_x,) or (batch, n_x)
            State.

        Returns
        -------
        ndarray, shape (n_psi,) or (batch, n_psi)
        """
        return np.asarray(x, dtype=float) @ self.L.T

    def trim(self, **options: float) -> OperatingPoint:
        """The origin (zero input and disturbance), the only trim without options.

        Parameters
        ----------
        **options : float
            Must be empty.

        Returns
        -------
        OperatingPoint
            All zeros, labelled ``"origin"``.

        Raises
        ------
        TypeError
            If any option is given.
        """
        if options:
            raise TypeError(f"LinearPlant.trim takes no options, got {sorted(options)}")
        x = np.zeros(self.A.shape[0])
        return OperatingPoint(
            x=x,
            u=np.zeros(self.B.shape[1]),
            xi=np.zeros(self.Q.shape[1]),
            y=self.C @ x,
            psi=self.L @ x,
            label="origin",
        )

    def jacobians(self, x: ArrayLike, u: ArrayLike, xi: ArrayLike) -> tuple[Array, Array, Array]:
        """``(A, B, Q)`` everywhere (copies).

        Parameters
        ----------
        x, u, xi : array_like
            The point; ignored, the Jacobians are constant.

        Returns
        -------
        (A, B, Q) : tuple of ndarray
        """
        return self.A.copy(), self.B.copy(), self.Q.copy()

    def linearize(self, op: OperatingPoint) -> LinearModel:
        """The plant itself.

        Parameters
        ----------
        op : OperatingPoint
            Attached to the returned model as is (the matrices do not depend on it).

        Returns
        -------
        LinearModel
            ``(A, B, Q, C, L)`` of this plant (not copies) with ``op``.
        """
        return LinearModel(self.A, self.B, self.Q, self.C, self.L, op)
