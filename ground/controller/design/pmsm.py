"""PMSM controller design checks of ch. 2: inner bilinear loop (2.2), §2.3.1 test, outer PI.

Everything is derived from the plant (``get_plant("pmsm")``): its linear model ``(A, B, Q, C)``
at the trim, and the Jacobians of its inner controller (2.2) with respect to the delayed state
and the inner command (central differences; exact up to rounding since (2.2) is bilinear).
The inner closed loop (2.4) is then

    δx' = A1 δx(t) + A3 δx(t − 2τ) + B2 δw(t − τ),   A1 = A,  A3 = B G_x,  B2 = B G_w.

Outer PI (2.6): ``δW_q = (f_p + f_i/s)(δR − z δΩ)``, ``δW_d = 0``. With the integrator state
delayed by τ, ``χ̃(t) = χ(t − τ)`` (``χ̃' = δr(t − τ) − δω(t − 2τ)``), the loop is a DDE with the
single delay ``θ = 2τ``:

    [δx; χ̃]' = [[A1, f_i b_q], [0, 0]] [δx; χ̃] + [[A3 − f_p b_q C, 0], [−C, 0]] [δx; χ̃](t − 2τ)

(``b_q`` the second column of B2, ``C = [0 0 1]``), consistent with (2.7) being a polynomial in
``z²``. Delay margins are reported for the one-way delay ``τ = θ/2`` (§2.4's "maximum delay").
Regional stability (roots left of ``Re s = λ``, λ = −1 in §2.4) uses
:func:`ground.controller.delay_margin.regional_delay_margin`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ground.controller.delay_independent import (
    DelayIndependentResult,
    delay_independent_stability,
)
from ground.controller.delay_margin import (
    crossings_kronecker,
    delay_margin_spectral,
    regional_delay_margin,
)

__all__ = ["InnerLoop", "PMSMDesign"]

Array = NDArray[np.float64]

#: Relative step of the central differences on the (bilinear) inner controller.
_FD_REL_STEP = 1e-3


@dataclass(frozen=True)
class InnerLoop:
    """Linear approximant (2.4) of the inner loop: ``A1, A3, B2, D1``.

    ``δx' = A1 δx(t) + A3 δx(t − 2τ) + B2 δw(t − τ)`` (module docstring), plus ``D1 δξ`` for the
    load torque.

    Parameters
    ----------
    A1 : ndarray, shape (3, 3)
        Plant matrix ``A`` at the trim.
    A3 : ndarray, shape (3, 3)
        ``B G_x``: the inner controller's action on the round-trip delayed state.
    B2 : ndarray, shape (3, 2)
        ``B G_w``: the inner command ``[w_d, w_q]``'s action.
    D1 : ndarray, shape (3, 1)
        Disturbance matrix ``Q`` of the plant model (load torque ``T_L``, N m).
    """

    A1: Array
    A3: Array
    B2: Array
    D1: Array


class PMSMDesign:
    """Ch. 2 design checks for one parameter set.

    Parameters
    ----------
    psi_r : float, optional
        Permanent-magnet flux (N m/A) replacing the packaged value (0.9 as printed; READING.md
        suggests 0.031).

    Examples
    --------
    >>> d = PMSMDesign(psi_r=0.031)
    >>> d.delay_independent(20.0, 20.0).stable
    True
    """

    def __init__(self, psi_r: float | None = None) -> None:
        from plants.params import load_params
        from plants.pmsm import PMSM

        params = load_params("pmsm")
        if psi_r is not None:
            params = params.replace(psi_r=psi_r)
        self.plant = PMSM(params)
        self.psi_r = float(params["psi_r"])
        self.op = self.plant.trim()
        self.model = self.plant.linearize(self.op)

    # ------------------------------------------------------------------ inner loop (2.2)–(2.4)
    def _controller_jacobians(self, lambda1: float, lambda2: float) -> tuple[Array, Array]:
        x0 = self.op.x
        w0 = self.op.x[:2]  # w̄_d = ī_d, w̄_q = ī_q (§2.4)

        def u(x: Array, w: Array) -> Array:
            return self.plant.inner_controller(x, w, lambda1, lambda2)

        def jac(fun: Any, v0: Array) -> Array:
            h = _FD_REL_STEP * np.maximum(1.0, np.abs(v0))
            cols = []
            for i in range(v0.size):
                e = np.zeros_like(v0)
                e[i] = h[i]
                cols.append((fun(v0 + e) - fun(v0 - e)) / (2.0 * h[i]))
            return np.stack(cols, axis=-1)

        G_x = jac(lambda x: u(x, w0), x0)
        G_w = jac(lambda w: u(x0, w), w0)
        return G_x, G_w

    def inner_loop(self, lambda1: float, lambda2: float) -> InnerLoop:
        """``(A1, A3, B2, D1)`` of (2.4) from the plant model and the controller (2.2).

        Parameters
        ----------
        lambda1, lambda2 : float
            λ1, λ2 of eq. 2.2 (1/s).
        """
        G_x, G_w = self._controller_jacobians(lambda1, lambda2)
        B = self.model.B
        return InnerLoop(self.model.A, B @ G_x, B @ G_w, self.model.Q)

    def delay_independent(self, lambda1: float, lambda2: float) -> DelayIndependentResult:
        """Conditions (a)–(c) of §2.3.1 for the inner loop (delay ``2τ``).

        Parameters
        ----------
        lambda1, lambda2 : float
            λ1, λ2 of eq. 2.2 (1/s).
        """
        il = self.inner_loop(lambda1, lambda2)
        return delay_independent_stability(il.A1, il.A3)

    def delay_independent_region(
        self,
        lambda1: Array,
        lambda2: Array,
        progress: Callable[[int], None] | None = None,
    ) -> NDArray[np.bool_]:
        """Fig. 2.2(a): where (a)–(c) hold on the grid ``lambda1 × lambda2`` (shape (n1, n2)).

        Parameters
        ----------
        lambda1 : ndarray, shape (n1,)
            Values of λ1 of eq. 2.2 (1/s).
        lambda2 : ndarray, shape (n2,)
            Values of λ2 of eq. 2.2 (1/s).
        progress : callable, optional
            Called with the number of grid points done after each point (progress lines).

        Returns
        -------
        ndarray of bool, shape (n1, n2)
            The delay-independent test of §2.3.1 (:meth:`delay_independent`) at each point.
        """
        out = np.zeros((len(lambda1), len(lambda2)), dtype=bool)
        for i, l1 in enumerate(lambda1):
            for j, l2 in enumerate(lambda2):
                out[i, j] = self.delay_independent(float(l1), float(l2)).stable
                if progress is not None:
                    progress(i * len(lambda2) + j + 1)
        return out

    # ------------------------------------------------------------------ outer PI (2.6)
    def outer_loop(
        self, lambda1: float, lambda2: float, f_p: float, f_i: float
    ) -> tuple[Array, Array]:
        """``(A0, A_θ)`` of the outer closed loop with the single delay ``θ = 2τ`` (4 states).

        Parameters
        ----------
        lambda1, lambda2 : float
            λ1, λ2 of eq. 2.2 (1/s).
        f_p, f_i : float
            PI gains of eq. 2.6.
        """
        il = self.inner_loop(lambda1, lambda2)
        C = self.model.C
        b_q = il.B2[:, 1:2]
        A0 = np.block([[il.A1, f_i * b_q], [np.zeros((1, 3)), np.zeros((1, 1))]])
        A_theta = np.block([[il.A3 - f_p * b_q @ C, np.zeros((3, 1))], [-C, np.zeros((1, 1))]])
        return A0, A_theta

    def outer_margins(
        self,
        lambda1: float,
        lambda2: float,
        f_p: float,
        f_i: float,
        lam: float = -1.0,
        tau_upper_s: float = 1.0,
    ) -> dict[str, Any]:
        """Outer-loop delay margins (one-way τ, s): ``Re s < 0`` by two methods, ``Re s < λ``.

        Parameters
        ----------
        lambda1, lambda2 : float
            λ1, λ2 of eq. 2.2 (1/s).
        f_p, f_i : float
            PI gains of eq. 2.6.
        lam : float
            Regional abscissa λ.
        tau_upper_s : float
            Search interval of the one-way delay.

        Returns
        -------
        dict
            ``delay_margin_s`` (Kronecker), ``delay_margin_spectral_s``,
            ``regional_margin_s`` (λ), ``regional_frozen_check_s`` (frozen Kronecker check of the
            regional crossing, one-way), ``lam``.
        """
        A0, A1 = self.outer_loop(lambda1, lambda2, f_p, f_i)
        theta_upper = 2.0 * tau_upper_s
        if np.linalg.eigvals(A0 + A1).real.max() >= 0.0:
            kron = 0.0
        else:
            cr = crossings_kronecker(A0, A1)
            kron = cr[0].tau_s if cr else float("inf")
        spec = delay_margin_spectral(A0, A1, theta_upper)
        reg = regional_delay_margin(A0, A1, lam, theta_upper)
        return {
            "delay_margin_s": kron / 2.0,
            "delay_margin_spectral_s": spec / 2.0,
            "regional_margin_s": reg.tau_s / 2.0,
            "regional_frozen_check_s": (
                None if reg.frozen_check_s is None else reg.frozen_check_s / 2.0
            ),
            "lam": lam,
        }

    def analyze(
        self,
        lambda1: float = 20.0,
        lambda2: float = 20.0,
        f_p: float = 2.0,
        f_i: float = 6.0,
        tau_s: float = 0.03,
        lam: float = -1.0,
    ) -> dict[str, Any]:
        """All ch. 2 checks for one set of gains, as a JSON-ready dict.

        Parameters
        ----------
        lambda1, lambda2 : float
            λ1, λ2 of eq. 2.2 (1/s).
        f_p, f_i : float
            PI gains of eq. 2.6.
        tau_s : float
            One-way delay τ (s) for the reported rightmost roots (§2.4: 0.03 s).
        lam : float
            Regional abscissa λ (§2.4: −1).
        """
        from ground.controller.dde import RetardedDDE

        di = self.delay_independent(lambda1, lambda2)
        margins = self.outer_margins(lambda1, lambda2, f_p, f_i, lam)
        A0, A1 = self.outer_loop(lambda1, lambda2, f_p, f_i)
        roots = RetardedDDE(A0, [(A1, 2.0 * tau_s)]).rightmost_roots(6)
        return {
            "plant": "pmsm",
            "psi_r": self.psi_r,
            "lambda1": lambda1,
            "lambda2": lambda2,
            "f_p": f_p,
            "f_i": f_i,
            "tau_s": tau_s,
            "delay_independent_inner": di.to_json(),
            **margins,
            "rightmost_roots": [[float(r.real), float(r.imag)] for r in roots],
        }
