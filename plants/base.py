"""The one interface every plant implements, and the data it returns.

The delay simulator, the controller design and the co-simulation only ever talk to a plant
through :class:`Plant`; there are no plant-specific branches downstream. All functions are
vectorized over a leading batch axis: ``x`` of shape ``(n_x,)`` or ``(batch, n_x)``.

Naming follows the thesis: ``x`` state, ``u`` actuatable input (for the crane: the PID commands
``w``), ``xi`` disturbance, ``y`` performance outputs, ``psi`` measured outputs. The linear
approximant around an operating point is

    d/dt δx = A δx + B δu + Q δxi,   δy = C δx,   δψ = L δx .
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

__all__ = ["LinearModel", "OperatingPoint", "Plant", "finite_difference_jacobians"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class OperatingPoint:
    """A trim point: ``f(x, u, xi) = 0`` (or a constant-velocity motion, see the plant's docs).

    Attributes
    ----------
    x, u, xi : ndarray
        State, input and disturbance at the operating point (SI units).
    y, psi : ndarray
        Performance and measured outputs there.
    label : str
        Human-readable description, e.g. ``"vx=2.5 m/s, vz=1.5 m/s"``.
    options : dict
        The options the trim was computed from (``{"vx_m_s": 2.5, "vz_m_s": 1.5}``).
    """

    x: Array
    u: Array
    xi: Array
    y: Array
    psi: Array
    label: str = ""
    options: Mapping[str, float] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """Plain-JSON form (arrays as lists) used by ``wnc plant trim --json``."""
        return {
            "x": self.x.tolist(),
            "u": self.u.tolist(),
            "xi": self.xi.tolist(),
            "y": self.y.tolist(),
            "psi": self.psi.tolist(),
            "label": self.label,
            "options": dict(self.options),
        }


@dataclass(frozen=True)
class LinearModel:
    """Linear approximant ``(A, B, Q, C, L)`` of a plant around an operating point.

    ``Q`` is the disturbance matrix (the thesis writes Q, J or D depending on the chapter).

    Attributes
    ----------
    A : ndarray, shape (n_x, n_x)
        ``∂f/∂x``.
    B : ndarray, shape (n_x, n_u)
        ``∂f/∂u``.
    Q : ndarray, shape (n_x, n_xi)
        ``∂f/∂xi``.
    C : ndarray, shape (n_y, n_x)
        Performance outputs ``δy = C δx``.
    L : ndarray, shape (n_psi, n_x)
        Measured outputs ``δψ = L δx``.
    op : OperatingPoint
        The point the model was linearized at.
    """

    A: Array
    B: Array
    Q: Array
    C: Array
    L: Array
    op: OperatingPoint

    def to_json(self) -> dict[str, Any]:
        """Plain-JSON form used by ``wnc plant linearize --json``."""
        return {
            "A": self.A.tolist(),
            "B": self.B.tolist(),
            "Q": self.Q.tolist(),
            "C": self.C.tolist(),
            "L": self.L.tolist(),
            "operating_point": self.op.to_json(),
        }


@runtime_checkable
class Plant(Protocol):
    """What every plant model provides (see module docstring for shapes and names)."""

    # read-only members (properties): a plant's names are fixed tuples of its own length
    @property
    def name(self) -> str:
        """Registry name."""
        ...

    @property
    def state_names(self) -> tuple[str, ...]:
        """State names (SI units in the names)."""
        ...

    @property
    def input_names(self) -> tuple[str, ...]:
        """Input names."""
        ...

    @property
    def disturbance_names(self) -> tuple[str, ...]:
        """Disturbance names."""
        ...

    @property
    def output_names(self) -> tuple[str, ...]:
        """Performance output names."""
        ...

    @property
    def measured_names(self) -> tuple[str, ...]:
        """Measured output names (the order of ``firmware/config/<plant>.toml``)."""
        ...

    @property
    def params(self) -> Mapping[str, float]:
        """The plant's parameters (a :class:`~plants.params.ParameterSet`)."""
        ...

    def f(self, x: Array, u: Array, xi: Array) -> Array:
        """State derivative ``dx/dt``, batched over a leading axis.

        Parameters
        ----------
        x : ndarray, shape (n_x,) or (batch, n_x)
            State (SI units, order of ``state_names``).
        u : ndarray, shape (n_u,) or (batch, n_u)
            Input (order of ``input_names``).
        xi : ndarray, shape (n_xi,) or (batch, n_xi)
            Disturbance (order of ``disturbance_names``).

        Returns
        -------
        ndarray, shape (n_x,) or (batch, n_x)
        """
        ...

    def outputs(self, x: Array) -> Array:
        """Performance outputs ``y(x)``, batched.

        Parameters
        ----------
        x : ndarray, shape (n_x,) or (batch, n_x)
            State.

        Returns
        -------
        ndarray, shape (n_y,) or (batch, n_y)
        """
        ...

    def measured(self, x: Array) -> Array:
        """Measured outputs ``psi(x)``, batched.

        Parameters
        ----------
        x : ndarray, shape (n_x,) or (batch, n_x)
            State.

        Returns
        -------
        ndarray, shape (n_psi,) or (batch, n_psi)
        """
        ...

    @property
    def trim(self) -> Callable[..., OperatingPoint]:
        """``trim(**options) -> OperatingPoint``: the operating point for the plant-specific
        options (e.g. ``vx_m_s``, ``vz_m_s``; SI units with the unit in the name, each plant's
        own keywords, see its ``trim``)."""
        ...

    def jacobians(self, x: Array, u: Array, xi: Array) -> tuple[Array, Array, Array]:
        """Analytic ``(∂f/∂x, ∂f/∂u, ∂f/∂xi)`` at one point (unbatched).

        Parameters
        ----------
        x, u, xi : ndarray
            State, input and disturbance of the point, shapes ``(n_x,)``, ``(n_u,)``,
            ``(n_xi,)``.

        Returns
        -------
        (A, B, Q) : tuple of ndarray
            Shapes ``(n_x, n_x)``, ``(n_x, n_u)``, ``(n_x, n_xi)``.
        """
        ...

    def linearize(self, op: OperatingPoint) -> LinearModel:
        """Linear approximant around ``op`` from the analytic Jacobians.

        Parameters
        ----------
        op : OperatingPoint
            The point, usually from :meth:`trim`.

        Returns
        -------
        LinearModel
        """
        ...


def finite_difference_jacobians(
    plant: Plant, x: Array, u: Array, xi: Array, rel_step: float = 1e-6
) -> tuple[Array, Array, Array]:
    """Central-difference Jacobians of ``plant.f``: the independent check of ``jacobians``.

    The perturbation of each coordinate is ``rel_step * max(1, |v_i|)``, so that large and
    small coordinates get comparable relative precision (truncation error O(h²)).

    Parameters
    ----------
    plant : Plant
        The plant whose ``f`` is differentiated (must accept a batch).
    x, u, xi : ndarray
        The point (unbatched).
    rel_step : float
        Relative step (dimensionless).

    Returns
    -------
    (A, B, Q) : tuple of ndarray
    """

    def jac(which: int) -> Array:
        args = [np.asarray(a, dtype=float) for a in (x, u, xi)]
        v = args[which]
        h = rel_step * np.maximum(1.0, np.abs(v))
        n = v.size
        # Build a batch of 2n perturbed points and evaluate f once (plants are vectorized).
        batch = [np.repeat(a[None, :], 2 * n, axis=0) for a in args]
        idx = np.arange(n)
        batch[which][idx, idx] += h
        batch[which][n + idx, idx] -= h
        fx = plant.f(*batch)
        return ((fx[:n] - fx[n:]) / (2.0 * h[:, None])).T

    return jac(0), jac(1), jac(2)
