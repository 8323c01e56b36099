"""Tower crane (thesis ch. 3): static K of eq. 3.17 and the decoupling G of eqs. 3.15b/3.18.

Procedure (§3.2.10–3.2.11):

1. Linearize the crane with its PIDs at the §3.2.2 operating point (plant library).
2. Delays from the protocol: ``τ = 3·(n_s+1)·T_s`` per direction (READING.md), i.e.
   ``τ_1 = 0.18 s`` (5 measurements, sensors → controller) and ``τ_2 = 0.12 s``
   (3 commands, controller → PIDs). In ch. 3 the *actuation* delay is ``τ_2`` (eq. 3.9).
3. ``h_i = z_2 (1 + Σ α_j s^j)/Π_{j=1}^{7}(ζ_j s + 1)`` (eq. 3.16). The ``α_j`` cancel the
   transmission zeros of ``C (sI − A)^{-1} B`` that lie on or right of the imaginary axis (they
   would be poles of ``G``). For our linearization these are two undamped pairs; the resulting
   ``α`` agree with the printed ones read in reverse index order (see ``design_data/crane.toml``).
4. ``G = [G̃ + z_1 z_2 Ĝ]/Ḡ`` (eq. 3.18) from :func:`ground.controller.decoupling.design_decoupling`.

The analysis reports the delay margin of ``ẋ = A x + B K L x(t − τ_1 − τ_2)`` with the cyclic
slew angle ``q_1`` removed (a zero eigenvalue no feedback through ψ can move; it is invisible in
``y``), and the verdict at the design delay of
:func:`ground.controller.stability.stability_verdict` (root count and certified spectrum; the
loop is unstable at τ = 0 and stable in windows of the delay).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["alpha_from_zeros", "design", "design_delays_s", "stable_delay_windows"]

Array = NDArray[np.float64]


def design_delays_s(data: Mapping[str, Any]) -> tuple[float, float]:
    """``(τ_1, τ_2) = 3(n_s+1)T_s`` for the measurement and command links (§3.2.8–3.2.9).

    Parameters
    ----------
    data : mapping
        Design data with ``delay_cycles``, ``T_s``, ``n_s_measurements``, ``n_s_commands``.
    """
    c, ts = float(data["delay_cycles"]), float(data["T_s"])
    return (
        c * (float(data["n_s_measurements"]) + 1.0) * ts,
        c * (float(data["n_s_commands"]) + 1.0) * ts,
    )


def alpha_from_zeros(zeros: NDArray[np.complex128], margin: float) -> Array:
    """``α_1 … α_J`` with ``1 + Σ α_j s^j = Π (1 − s/z)`` over zeros with ``Re z ≥ −margin``.

    Complex zeros enter with their conjugates (so the coefficients are real); real parts within
    ``margin`` of zero are set to zero. Zeros at
    ``s = 0`` cannot be cancelled this way (``h_i(0)`` must stay 1) and raise ``ValueError``.

    Parameters
    ----------
    zeros : ndarray of complex
        Transmission zeros (rad/s).
    margin : float
        Zeros with ``Re z ≥ −margin`` are selected, in rad/s.

    Returns
    -------
    ndarray, shape (J,)
        ``α_1 … α_J`` (real), ascending powers of ``s``.

    Raises
    ------
    ValueError
        If a selected zero is at ``s = 0``, or the selection is not closed under conjugation.
    """
    sel = zeros[zeros.real >= -margin].astype(complex)
    # Zeros within the margin of the axis are taken as on it (undamped payload modes whose
    # real parts are round-off, ~1e-12): this keeps the odd α_j exactly zero.
    sel = np.where(np.abs(sel.real) <= margin, 1j * sel.imag, sel)
    if np.any(np.abs(sel) < 1e-9):
        raise ValueError("a transmission zero at s = 0 cannot be cancelled by eq. 3.16")
    poly = np.ones(1, dtype=complex)
    for z in sel:
        poly = np.polymul(poly, [-1.0 / z, 1.0])
    if np.max(np.abs(poly.imag), initial=0.0) > 1e-8 * np.max(np.abs(poly)):
        raise ValueError("selected zeros are not closed under conjugation")
    asc = poly.real[::-1]  # ascending powers, asc[0] = 1
    return asc[1:]


def design(
    tau1_s: float | None = None,
    tau2_s: float | None = None,
    trim: Mapping[str, float] | None = None,
    seed: int | None = None,
    rate_hz: float | None = None,
    alpha: str = "zeros",
) -> tuple[Any, dict[str, Any]]:
    """Design the crane controller and return ``(ControllerFile, summary)``.

    Parameters
    ----------
    tau1_s, tau2_s : float, optional
        Measurement and actuation delays; default from the protocol (see module docstring).
    trim : mapping, optional
        Options of the crane's ``trim`` (default §3.2.2 operating point).
    seed : int, optional
        Unused (the crane design is deterministic); recorded for uniformity.
    rate_hz : float, optional
        Controller tick rate (default ``design_data/crane.toml``).
    alpha : {"zeros", "printed"}
        ``α_j`` from our model's zeros (default) or as printed (index order as printed).

    Returns
    -------
    (ControllerFile, dict)
    """
    from ground.controller.controller_file import from_design, load_design_data
    from ground.controller.decoupling import (
        DelayedPlant,
        closed_loop_response,
        crane_shape,
        design_decoupling,
        zero_dynamics_eigenvalues,
    )
    from ground.controller.delay_margin import delay_margin, spectral_abscissa
    from ground.controller.stability import non_cyclic_states, stability_verdict
    from plants.registry import get_plant

    data = load_design_data("crane")
    d1, d2 = design_delays_s(data)
    tau1 = d1 if tau1_s is None else float(tau1_s)
    tau2 = d2 if tau2_s is None else float(tau2_s)
    plant_model = get_plant("crane")
    op = plant_model.trim(**dict(trim or {}))
    lm = plant_model.linearize(op)
    K = np.asarray(data["K"], dtype=float)
    plant = DelayedPlant(lm.A, lm.B, lm.C, lm.L, tau1, tau2, Q=lm.Q, actuation="tau2")
    keep = non_cyclic_states(lm.A, lm.L, lm.C)
    # Zeros of the model without the cyclic coordinate: the latter is a decoupling zero at
    # s = 0 (uncontrollable and unobservable) that never appears in G.
    zeros = zero_dynamics_eigenvalues(lm.A[np.ix_(keep, keep)], lm.B[keep], lm.C[:, keep])
    if alpha == "zeros":
        alpha_v = alpha_from_zeros(zeros, float(data["zero_cancel_margin"]))
    elif alpha == "printed":
        alpha_v = np.asarray(data["alpha_printed"], dtype=float)
    else:
        raise ValueError("alpha must be 'zeros' or 'printed'")
    shape = crane_shape(data["zeta_s"], alpha_v)
    dz = design_decoupling(plant, K, [shape] * lm.C.shape[0])

    # Analysis: decoupling residual on a grid, stability with the cyclic coordinate removed.
    w = np.logspace(-3, 2, 200)
    H = closed_loop_response(plant, K, dz.evaluate(w), w)
    hd = dz.h_response(w)
    p = lm.C.shape[0]
    off = H.copy()
    off[:, range(p), range(p)] = 0.0
    A0 = lm.A[np.ix_(keep, keep)]
    A1 = (lm.B @ K @ lm.L)[np.ix_(keep, keep)]
    margin = delay_margin(A0, A1)
    verdict = stability_verdict(
        lm.A, lm.B @ K @ lm.L, tau1 + tau2, lm.C, float(data["window_tau_max_s"])
    )
    achieved = {
        "J": None,
        "delay_margin_s": margin,
        "spectral_abscissa_at_0": spectral_abscissa(A0, A1, 0.0),
        "spectral_abscissa_at_design_delay": verdict.spectral_abscissa,
        "stable_at_design_delay": verdict.stable,
        "stable_delay_windows_s": verdict.windows_s,
        "stability": verdict.to_json(),
        "decoupling_offdiag_rel": float(np.abs(off).max() / np.abs(hd).max()),
        "decoupling_diag_abs_err": float(np.abs(H[:, range(p), range(p)] - hd).max()),
        "G_poles_max_real": float(dz.poles().real.max()),
        "G_order": int(dz.A_w.shape[0]),
    }
    printed = np.asarray(data["alpha_printed"], dtype=float)
    inputs = {
        "K_source": "eq. 3.17 (printed)",
        "alpha_source": alpha,
        "alpha": alpha_v.tolist(),
        "alpha_printed": printed.tolist(),
        "transmission_zeros": [[z.real, z.imag] for z in np.sort_complex(zeros)],
        "seed": seed,
        "removed_cyclic_states": [
            plant_model.state_names[i] for i in range(lm.A.shape[0]) if i not in keep
        ],
    }
    rate = float(data["rate_hz"]) if rate_hz is None else float(rate_hz)
    cf = from_design(dz, "crane", rate, op.to_json(), inputs, achieved)
    summary = {
        "plant": "crane",
        "tau1_s": tau1,
        "tau2_s": tau2,
        **achieved,
        "alpha": alpha_v.tolist(),
    }
    return cf, summary


def stable_delay_windows(A0: Array, A1: Array, tau_max_s: float) -> list[list[float]]:
    """Intervals of the loop delay ``τ ∈ [0, tau_max_s]`` in which ``ẋ = A0 x + A1 x(t − τ)`` is
    stable, by the root count of :func:`ground.controller.stability.stability_verdict` (the
    imaginary-axis crossings with their directions).

    A crossing at frequency ω recurs at every ``τ₀ + k·2π/ω`` (the same root pair reaches the
    axis again one period later), so every recurrence below ``tau_max`` is an edge: with only
    the first ones a piece could hold a whole stability switch and its midpoint would decide
    for both sides (a loop with a second window after an unstable stretch lost that window).

    Parameters
    ----------
    A0, A1 : ndarray, shape (n, n)
        Undelayed and delayed system matrices.
    tau_max_s : float
        Upper end of the delay range searched, in s.

    Returns
    -------
    list of [float, float]
        Disjoint stable intervals ``[lo, hi]`` in s, increasing (adjacent pieces merged).
    """
    from ground.controller.stability import stability_verdict

    return stability_verdict(A0, A1, 0.0, window_max_s=tau_max_s).windows_s
