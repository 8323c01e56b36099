"""The engine's RK4 step in C for plants whose right-hand side is C (``_rk4.c``, cffi).

A plant offers its C right-hand side with a method ``c_rhs()`` returning ``(address, params)``:
the address of a C function ``int f(const double *x, const double *u, const double *xi,
const double *p, double *xdot)`` (0 on success) and the parameter vector ``p`` it reads
(e.g. :meth:`plants.crane.model.Crane.c_rhs`), or ``None``. The step is the engine's numpy RK4
operation by operation (no fused multiply-add), so both give the same bits
(``tests/cosim/test_c_rk4.py``); on a nonzero code of ``f`` the engine redoes the step in Python
(the plant's own fallback, e.g. the crane's numpy path where the C Cholesky refuses a state).

The quadrotor's model (:mod:`plants.quadrotor`) has no C form in the plant library; its eq. 6.1
is written in C here (``_quadrotor_rhs.c``, the operations of ``Quadrotor._f_point`` in their
order, equal bit for bit) and used for :class:`~plants.quadrotor.Quadrotor` itself, with the
parameters read from the plant (:data:`QUADROTOR_PARAMS`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from plants.base import Plant

__all__ = ["QUADROTOR_PARAMS", "CRk4", "c_rk4_for"]

#: Parameters of ``wncs_quadrotor_xdot`` in its order (``_rk4.h``), then √2.
QUADROTOR_PARAMS = ("K_l", "m_q", "a_0", "b", "a_1", "a_2", "k_dtx", "k_dtz", "g", "d", "k_ay",
                    "J_qy")  # fmt: skip


@dataclass(frozen=True)
class CRk4:
    """What the engine's loop needs to call ``wncs_rk4_step`` directly.

    Parameters
    ----------
    ffi : cffi.FFI
        The extension's FFI (``from_buffer`` of the loop's arrays).
    step : callable
        ``wncs_rk4_step(f, p, n_x, x, u, xi, n_xi, dt)``.
    rhs : cdata
        The plant's right-hand side as a ``wncs_rhs_fn``.
    params : cdata
        Its parameter vector (kept alive by ``keepalive``).
    keepalive : object
        The plant's parameter array behind ``params``.
    """

    ffi: Any
    step: Any
    rhs: Any
    params: Any
    keepalive: Any


def c_rk4_for(plant: Plant, n_x: int) -> CRk4 | None:
    """The C step for ``plant``, or ``None`` (no ``c_rhs``, not built, or too many states).

    Parameters
    ----------
    plant : Plant
        The co-simulated plant.
    n_x : int
        Its state dimension.

    Returns
    -------
    CRk4 or None
    """
    from plants.quadrotor import Quadrotor

    try:
        from emulator.cosim._rk4_c import ffi, lib
    except ImportError:  # built by `make build`; the Python RK4 serves without it
        return None
    hook = getattr(plant, "c_rhs", None)
    spec = hook() if callable(hook) else None
    if spec is None and type(plant) is Quadrotor:
        consts = [float(plant.params[k]) for k in QUADROTOR_PARAMS] + [float(np.sqrt(2.0))]
        spec = (int(ffi.cast("uintptr_t", ffi.addressof(lib, "wncs_quadrotor_xdot"))), consts)
    if spec is None or not 0 < n_x <= lib.WNCS_RK4_MAX_STATES:
        return None
    address, params = spec
    p = np.ascontiguousarray(params, dtype=float)
    return CRk4(
        ffi=ffi,
        step=lib.wncs_rk4_step,
        rhs=ffi.cast("wncs_rhs_fn", int(address)),
        params=ffi.from_buffer("double[]", p),
        keepalive=p,
    )
