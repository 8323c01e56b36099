"""Gains of the three pre-installed approximate PID controllers from the λ formulas (§3.2.1).

Each PID is designed for one isolated subsystem: the arm velocity loop for the inertia
``J1 + lc²·m1`` (characteristic polynomial ``p1(s) = s³ + λ21 s² + λ11 s + λ01``), the trolley
position loop for ``m2`` and the cable-length loop for ``m5`` (``p_i(s) = s⁴ + λ3i s³ + … + λ0i``).
With the PID ``u/e = f_P + f_I/s + f_D γ s/(s + γ)`` these are exactly the closed-loop
polynomials of the isolated subsystems, which :func:`subsystem_polynomials` lets the tests check
independently of the printed formulas.  In the coupled crane the poles move (READING.md).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

__all__ = ["pid_gains", "subsystem_polynomials"]


def pid_gains(params: Mapping[str, float]) -> dict[str, float]:
    """PID gains ``fP_i, fI_i, fD_i, gamma_i`` (i = 1, 2, 3) from the λ's, §3.2.1.

    Parameters
    ----------
    params : Mapping
        Crane parameters (``J1``, ``lc``, ``m1``, ``m2``, ``m5`` and ``lambda_j_i``).

    Returns
    -------
    dict
        Keys ``fP1, fI1, fD1, gamma1, fP2, …, gamma3``.

    Examples
    --------
    >>> from plants.params import load_params
    >>> round(pid_gains(load_params("crane"))["fP1"], 2)
    431.01
    """
    lam = {key: params[key] for key in params if key.startswith("lambda_")}
    inertia = (params["J1"] + params["lc"] ** 2 * params["m1"], params["m2"], params["m5"])
    l0, l1, l2 = (lam[f"lambda_{j}_1"] for j in range(3))
    gains = {
        "fP1": inertia[0] * (l1 * l2 - l0) / l2**2,
        "fI1": inertia[0] * l0 / l2,
        "fD1": inertia[0] * (l0 - l1 * l2) / l2**3,
        "gamma1": l2,
    }
    for i in (2, 3):
        l0, l1, l2, l3 = (lam[f"lambda_{j}_{i}"] for j in range(4))
        m = inertia[i - 1]
        gains[f"fP{i}"] = m * (l1 * l3 - l0) / l3**2
        gains[f"fI{i}"] = m * l0 / l3
        gains[f"fD{i}"] = m * (l0 + l3 * (l2 * l3 - l1)) / l3**3
        gains[f"gamma{i}"] = l3
    return gains


def subsystem_polynomials(
    params: Mapping[str, float], gains: Mapping[str, float]
) -> list[NDArray[np.float64]]:
    """Monic closed-loop characteristic polynomials of the isolated PID loops.

    Loop 1 is ``J s·v = C(s)(w − v)`` (velocity), loops 2, 3 are ``m s²·q = C(s)(w − q)``, with
    ``C(s) = [(f_P + γ f_D) s² + (γ f_P + f_I) s + γ f_I] / (s (s + γ))``.

    Parameters
    ----------
    params : Mapping
        Crane parameters (``J1``, ``lc``, ``m1``, ``m2``, ``m5``; SI units).
    gains : Mapping
        PID gains ``fP_i, fI_i, fD_i, gamma_i`` (i = 1, 2, 3), e.g. from :func:`pid_gains`.

    Returns
    -------
    list of ndarray
        Coefficients, highest power first (``numpy.polyval`` order), for loops 1, 2, 3.

    Examples
    --------
    >>> from plants.params import load_params
    >>> p = load_params("crane")
    >>> [len(c) for c in subsystem_polynomials(p, pid_gains(p))]  # degrees 3, 4, 4
    [4, 5, 5]
    """
    inertia = (params["J1"] + params["lc"] ** 2 * params["m1"], params["m2"], params["m5"])
    out = []
    for i, m in enumerate(inertia, start=1):
        fp, fi, fd, gam = (gains[f"{k}{i}"] for k in ("fP", "fI", "fD", "gamma"))
        num = np.array([fp + gam * fd, gam * fp + fi, gam * fi])
        plant_den = np.array([m, 0.0]) if i == 1 else np.array([m, 0.0, 0.0])
        # plant denominator × PID denominator s(s + γ) + PID numerator
        char = np.polyadd(np.polymul(plant_den, [1.0, gam, 0.0]), num)
        out.append(char / char[0])
    return out
