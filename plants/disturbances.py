"""Seeded, batched disturbance generators for the thesis scenarios.

Every generator returns a :class:`SampledSignal`: samples on a uniform time grid, shape
``(batch, n_t, n_channels)``, callable as ``signal(t) -> (batch, n_channels)`` so that it plugs
into the simulator's ``xi_fn``. All randomness comes from one ``numpy.random.Generator``.

* :func:`random_bounded_levels` — uniform random levels in ``[−bound, bound]`` held for a period
  (random discrete-time generator + ZOH): the end-effector forces of §4.4 and the fast random load
  torque of §2.4.
* :func:`filtered_random_bounded` — the same levels through the 3rd-order filter
  ``H_f(s) = 1/((T_1 s+1)(T_2 s+1)(T_3 s+1))`` of §5.4 (ambient-air velocities of ch. 5). H_f has a
  positive impulse response and unit DC gain, so the output keeps the bound.
* :func:`dryden_longitudinal` — Dryden continuous turbulence, horizontal ``u_g`` and vertical
  ``w_g`` components, for §6.4.2. Forms of **MIL-F-8785C** (§3.7.2.2, "Dryden form", and the
  low-altitude scales and intensities of §3.7.2.3, as recalled; the same forms appear in
  MIL-HDBK-1797): one-sided spectra in ``ω = ΩV`` (rad/s), ``∫_0^∞ Φ dω = σ²``,

      Φ_u(ω) = σ_u² (2 L_u/(π V)) / (1 + (L_u ω/V)²)
      Φ_w(ω) = σ_w² (L_w/(π V)) (1 + 3 (L_w ω/V)²) / (1 + (L_w ω/V)²)²,

  realized as the shaping filters ``H_u = σ_u √(2L_u/(πV)) / (1 + (L_u/V) s)`` and
  ``H_w = σ_w √(L_w/(πV)) (1 + √3 (L_w/V) s) / (1 + (L_w/V) s)²`` (|H|² = Φ) driven by white
  noise of two-sided intensity π, sampled exactly (Van Loan discretization) and started in the
  stationary distribution.
* Scenario helpers (:func:`quadrotor_random_air`, :func:`quadrotor_dryden`,
  :func:`robot_random_forces`, :func:`pmsm_random_load`) read their numbers from the plant's
  parameter file.

Examples
--------
>>> import numpy as np
>>> from plants.disturbances import random_bounded_levels
>>> sig = random_bounded_levels(0, bound=0.1, hold_s=0.1, duration_s=1.0, dt_s=0.01, batch=4)
>>> sig.values.shape, bool(np.abs(sig.values).max() <= 0.1)
((4, 101, 1), True)
>>> sig(0.5).shape
(4, 1)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal, cast

import numpy as np
import scipy.linalg
import scipy.signal
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "SampledSignal",
    "dryden_filters",
    "dryden_longitudinal",
    "dryden_low_altitude",
    "dryden_psd",
    "filtered_random_bounded",
    "pmsm_random_load",
    "quadrotor_dryden",
    "quadrotor_random_air",
    "random_bounded_levels",
    "robot_random_forces",
]

Array = NDArray[np.float64]
Seed = int | np.random.Generator | None

# MIL-F-8785C low-altitude model (h < 1000 ft), formulas in feet: L_w = h,
# L_u = h / (0.177 + 0.000823 h)^1.2, σ_w = 0.1 W_20, σ_u = σ_w / (0.177 + 0.000823 h)^0.4.
_FT_M = 0.3048  # m per ft (exact, international foot)
_LOW_ALT_A = 0.177
_LOW_ALT_B_PER_FT = 0.000823
_LOW_ALT_L_EXP = 1.2
_LOW_ALT_SIGMA_EXP = 0.4
_SIGMA_W_PER_W20 = 0.1
# Tolerance for "t is on the grid" when indexing samples (relative to dt).
_GRID_EPS = 1e-9


@dataclass(frozen=True)
class SampledSignal:
    """A batched signal sampled on ``t_k = k·dt_s``, ``k = 0 … n_t−1``.

    Attributes
    ----------
    dt_s : float
        Sample period (s).
    values : ndarray, shape (batch, n_t, n_channels)
    interpolation : {"zoh", "linear"}
        How :meth:`__call__` evaluates between samples: hold the last sample (piecewise-constant
        signals) or interpolate linearly (filtered, continuous signals). Beyond the last sample
        the last value is held.
    """

    dt_s: float
    values: Array
    interpolation: Literal["zoh", "linear"] = "linear"

    @property
    def t_s(self) -> Array:
        """Sample times (s), shape ``(n_t,)``."""
        return cast(Array, self.dt_s * np.arange(self.values.shape[1]))

    def __call__(self, t_s: float) -> Array:
        """Value at time ``t_s`` (s), shape ``(batch, n_channels)``."""
        n_t = self.values.shape[1]
        pos = max(float(t_s), 0.0) / self.dt_s
        k = min(int(np.floor(pos + _GRID_EPS)), n_t - 1)
        if self.interpolation == "zoh" or k == n_t - 1:
            return self.values[:, k, :]
        frac = min(max(pos - k, 0.0), 1.0)
        return (1.0 - frac) * self.values[:, k, :] + frac * self.values[:, k + 1, :]

    def scaled(self, gains: ArrayLike) -> SampledSignal:
        """Copy with each channel multiplied by ``gains`` (the multipliers g̃_i of §6.4.2).

        Parameters
        ----------
        gains : array_like, shape (n_channels,)
            One multiplier per channel (broadcast against ``values``).

        Returns
        -------
        SampledSignal
            Same period and interpolation, scaled values.
        """
        g = np.asarray(gains, dtype=float)
        return SampledSignal(self.dt_s, self.values * g, self.interpolation)


def _n_samples(duration_s: float, dt_s: float) -> int:
    if dt_s <= 0 or duration_s < 0:
        raise ValueError(f"need dt_s > 0 and duration_s >= 0, got {dt_s}, {duration_s}")
    return int(np.floor(duration_s / dt_s + _GRID_EPS)) + 1


def random_bounded_levels(
    seed: Seed,
    bound: float | Sequence[float],
    hold_s: float,
    duration_s: float,
    dt_s: float,
    batch: int = 1,
    n_channels: int | None = None,
) -> SampledSignal:
    """Uniform random levels in ``[−bound, bound]``, each held for ``hold_s`` (ZOH).

    Parameters
    ----------
    seed : int or numpy.random.Generator
    bound : float or sequence of float
        Per-channel bound; ``|value| <= bound`` everywhere.
    hold_s : float
        Period of the random discrete-time generator; must be a multiple of ``dt_s``.
    duration_s, dt_s : float
        Length of the grid and its step (s).
    batch : int
        Number of independent scenarios (leading axis).
    n_channels : int, optional
        Number of channels; default ``len(bound)`` (1 for a scalar bound).

    Returns
    -------
    SampledSignal
        With ``interpolation="zoh"``.

    Raises
    ------
    ValueError
        If ``hold_s`` is not a positive multiple of ``dt_s``.
    """
    rng = np.random.default_rng(seed)
    b = np.atleast_1d(np.asarray(bound, dtype=float))
    n_ch = b.size if n_channels is None else n_channels
    b = np.broadcast_to(b, (n_ch,))
    ratio = hold_s / dt_s
    per_level = round(ratio)
    if per_level < 1 or abs(ratio - per_level) > 1e-6 * ratio:
        raise ValueError(f"hold_s = {hold_s} s must be a positive multiple of dt_s = {dt_s} s")
    n_t = _n_samples(duration_s, dt_s)
    n_levels = -(-n_t // per_level)
    levels = rng.uniform(-1.0, 1.0, size=(batch, n_levels, n_ch)) * b
    values = np.repeat(levels, per_level, axis=1)[:, :n_t, :]
    return SampledSignal(dt_s, values, "zoh")


def filtered_random_bounded(
    seed: Seed,
    bound: float | Sequence[float],
    hold_s: float,
    time_constants_s: Sequence[float],
    duration_s: float,
    dt_s: float,
    batch: int = 1,
    n_channels: int | None = None,
) -> SampledSignal:
    """Random levels (ZOH) through ``H_f(s) = Π 1/(T_i s + 1)`` (§5.4), from rest.

    The levels are piecewise constant on the grid, so the zero-order-hold discretization of H_f
    (python-control ``c2d``) gives the exact samples of the continuous output.

    Parameters
    ----------
    seed, bound, hold_s, duration_s, dt_s, batch, n_channels
        As in :func:`random_bounded_levels`.
    time_constants_s : sequence of float
        ``T_i`` of H_f (s); §5.4: 0.002, 0.003, 0.004.

    Returns
    -------
    SampledSignal
        With ``interpolation="linear"``; ``|value| <= bound`` (positive impulse response, DC 1).
    """
    import control  # heavy import kept local

    levels = random_bounded_levels(seed, bound, hold_s, duration_s, dt_s, batch, n_channels)
    h_f = control.tf([1.0], [1.0])
    for tc in time_constants_s:
        h_f = h_f * control.tf([1.0], [float(tc), 1.0])
    num, den = control.tfdata(control.c2d(h_f, dt_s, method="zoh"))
    a = np.ravel(den[0][0])
    # python-control gives positive powers of z; lfilter wants powers of z⁻¹: left-pad b so
    # that the strictly proper H(z) keeps its one-sample delay.
    b = np.ravel(num[0][0])
    b = np.concatenate([np.zeros(a.size - b.size), b])
    values = scipy.signal.lfilter(b, a, levels.values, axis=1)
    return SampledSignal(dt_s, values, "linear")


def dryden_low_altitude(altitude_m: float, w20_m_s: float) -> dict[str, float]:
    """Low-altitude Dryden scales and intensities of MIL-F-8785C (h < 1000 ft), in SI units.

    Parameters
    ----------
    altitude_m : float
        Height above ground ``h`` (m), ``0 < h < 304.8`` m.
    w20_m_s : float
        Wind speed at 20 ft, ``W_20`` (m/s) (light 15 kt, moderate 30 kt, severe 45 kt).

    Returns
    -------
    dict
        ``sigma_u_m_s``, ``sigma_w_m_s``, ``L_u_m``, ``L_w_m``.

    Raises
    ------
    ValueError
        If the altitude is outside the low-altitude model's range.
    """
    h_ft = altitude_m / _FT_M
    if not 0.0 < h_ft < 1000.0:
        raise ValueError(f"low-altitude Dryden model needs 0 < h < 1000 ft, got {altitude_m} m")
    k = _LOW_ALT_A + _LOW_ALT_B_PER_FT * h_ft
    sigma_w = _SIGMA_W_PER_W20 * w20_m_s
    return {
        "sigma_u_m_s": sigma_w / k**_LOW_ALT_SIGMA_EXP,
        "sigma_w_m_s": sigma_w,
        "L_u_m": altitude_m / k**_LOW_ALT_L_EXP,
        "L_w_m": altitude_m,
    }


def dryden_filters(
    sigma_u_m_s: float, sigma_w_m_s: float, L_u_m: float, L_w_m: float, airspeed_m_s: float
) -> tuple[object, object]:
    """Dryden shaping filters ``(H_u, H_w)`` as python-control transfer functions (MIL-F-8785C).

    ``|H(jω)|² = Φ(ω)`` (one-sided spectra of the module docstring); drive them with white noise
    of two-sided intensity π to obtain variances σ_u², σ_w².

    Parameters
    ----------
    sigma_u_m_s, sigma_w_m_s : float
        Turbulence intensities (m/s).
    L_u_m, L_w_m : float
        Scale lengths (m).
    airspeed_m_s : float
        Speed V through the frozen turbulence field (m/s), > 0.

    Returns
    -------
    (control.TransferFunction, control.TransferFunction)
    """
    import control  # heavy import kept local

    if airspeed_m_s <= 0:
        raise ValueError(f"Dryden filters need airspeed > 0, got {airspeed_m_s} m/s")
    tu, tw = L_u_m / airspeed_m_s, L_w_m / airspeed_m_s
    h_u = control.tf([sigma_u_m_s * np.sqrt(2.0 * tu / np.pi)], [tu, 1.0])
    k_w = sigma_w_m_s * np.sqrt(tw / np.pi)
    h_w = control.tf([k_w * np.sqrt(3.0) * tw, k_w], [tw * tw, 2.0 * tw, 1.0])
    return h_u, h_w


def dryden_psd(
    omega_rad_s: ArrayLike,
    sigma_u_m_s: float,
    sigma_w_m_s: float,
    L_u_m: float,
    L_w_m: float,
    airspeed_m_s: float,
) -> tuple[Array, Array]:
    """One-sided Dryden spectra ``(Φ_u(ω), Φ_w(ω))`` of MIL-F-8785C in (m/s)²/(rad/s).

    Parameters
    ----------
    omega_rad_s : array_like
        Temporal frequencies ω = ΩV (rad/s).
    sigma_u_m_s, sigma_w_m_s, L_u_m, L_w_m, airspeed_m_s : float
        As in :func:`dryden_filters`.

    Returns
    -------
    (ndarray, ndarray)
    """
    w = np.asarray(omega_rad_s, dtype=float)
    tu, tw = L_u_m / airspeed_m_s, L_w_m / airspeed_m_s
    phi_u = sigma_u_m_s**2 * (2.0 * tu / np.pi) / (1.0 + (tu * w) ** 2)
    xw = (tw * w) ** 2
    phi_w = sigma_w_m_s**2 * (tw / np.pi) * (1.0 + 3.0 * xw) / (1.0 + xw) ** 2
    return phi_u, phi_w


def _shaping_state_space(
    filters: Sequence[object], noise_intensity: float
) -> tuple[Array, Array, Array]:
    """Block-diagonal (A, B, C) of strictly proper SISO filters, B scaled for the intensity."""
    import control  # heavy import kept local

    blocks = [control.ss(h) for h in filters]
    A = scipy.linalg.block_diag(*[np.asarray(s.A) for s in blocks])
    B = scipy.linalg.block_diag(*[np.asarray(s.B) for s in blocks]) * np.sqrt(noise_intensity)
    C = scipy.linalg.block_diag(*[np.asarray(s.C) for s in blocks])
    if any(np.any(np.asarray(s.D) != 0) for s in blocks):
        raise ValueError("shaping filters must be strictly proper")
    return A, B, C


def _van_loan(A: Array, B: Array, dt_s: float) -> tuple[Array, Array]:
    """Exact discretization of ``ẋ = A x + B w`` (w unit white noise): ``(A_d, Q_d)``.

    Van Loan (1978): ``expm([[−A, B Bᵀ], [0, Aᵀ]] dt) = [[·, G], [0, A_dᵀ]]``, ``Q_d = A_d G``.
    """
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -A
    M[:n, n:] = B @ B.T
    M[n:, n:] = A.T
    F = scipy.linalg.expm(M * dt_s)
    A_d = F[n:, n:].T
    Q_d = A_d @ F[:n, n:]
    return A_d, 0.5 * (Q_d + Q_d.T)


def _psd_sqrt(S: Array) -> Array:
    """A factor ``F`` with ``F Fᵀ = S`` for a symmetric positive semi-definite ``S``."""
    vals, vecs = np.linalg.eigh(S)
    return vecs * np.sqrt(np.clip(vals, 0.0, None))


def dryden_longitudinal(
    seed: Seed,
    sigma_u_m_s: float,
    sigma_w_m_s: float,
    L_u_m: float,
    L_w_m: float,
    airspeed_m_s: float,
    duration_s: float,
    dt_s: float,
    batch: int = 1,
) -> SampledSignal:
    """Stationary Dryden turbulence ``[u_g, w_g]`` (MIL-F-8785C forms), exact samples.

    The shaping filters of :func:`dryden_filters` are discretized exactly for white-noise input
    (Van Loan), so the samples have exactly the Dryden covariance at the grid times; the initial
    state is drawn from the stationary distribution (continuous Lyapunov equation).

    Parameters
    ----------
    seed : int or numpy.random.Generator
    sigma_u_m_s, sigma_w_m_s, L_u_m, L_w_m, airspeed_m_s : float
        As in :func:`dryden_filters`.
    duration_s, dt_s : float
        Grid length and step (s).
    batch : int
        Number of independent scenarios.

    Returns
    -------
    SampledSignal
        Channels ``[u_g, w_g]`` (m/s), ``interpolation="linear"``. For the quadrotor they are
        ``ξ = [v_ax, v_az]`` (the sign convention of w_g is immaterial: zero-mean, symmetric).
    """
    rng = np.random.default_rng(seed)
    filters = dryden_filters(sigma_u_m_s, sigma_w_m_s, L_u_m, L_w_m, airspeed_m_s)
    A, B, C = _shaping_state_space(filters, noise_intensity=np.pi)
    P = scipy.linalg.solve_continuous_lyapunov(A, -B @ B.T)
    A_d, Q_d = _van_loan(A, B, dt_s)
    n_t, n_s = _n_samples(duration_s, dt_s), A.shape[0]
    p_f, q_f = _psd_sqrt(0.5 * (P + P.T)), _psd_sqrt(Q_d)
    state = rng.standard_normal((batch, n_s)) @ p_f.T
    noise = rng.standard_normal((n_t, batch, n_s)) @ q_f.T
    out = np.empty((batch, n_t, C.shape[0]))
    # A hand-written recursion: scipy/python-control simulate deterministic inputs, not the
    # exactly discretized process noise (its covariance Q_d is not of the form B_d B_dᵀ for a
    # sampled input).
    for k in range(n_t):
        out[:, k, :] = state @ C.T
        state = state @ A_d.T + noise[k]
    return SampledSignal(dt_s, out, "linear")


# --- scenario helpers: numbers from the plant parameter files ---------------------------------
def quadrotor_random_air(
    params: Mapping[str, float], seed: Seed, duration_s: float, dt_s: float, batch: int = 1
) -> SampledSignal:
    """Ambient-air velocities of §5.4: random levels, ``|ξ_i| <= β_i``, ZOH, then H_f(s).

    Parameters
    ----------
    params : Mapping
        Quadrotor parameters (``xi_bound``, ``xi_hold``, ``hf_T1..3``).
    seed, duration_s, dt_s, batch
        As in :func:`random_bounded_levels`.

    Returns
    -------
    SampledSignal
        Two channels ``[v_ax, v_az]`` (m/s).
    """
    return filtered_random_bounded(
        seed,
        [params["xi_bound"]] * 2,
        params["xi_hold"],
        [params["hf_T1"], params["hf_T2"], params["hf_T3"]],
        duration_s,
        dt_s,
        batch,
    )


def quadrotor_dryden(
    params: Mapping[str, float],
    seed: Seed,
    duration_s: float,
    dt_s: float,
    batch: int = 1,
    gains: Sequence[float] = (1.0, 1.0),
) -> SampledSignal:
    """Dryden turbulence for §6.4.2: ``ξ_i = g̃_i ξ̃_i`` with the low-altitude MIL-F-8785C model.

    Parameters
    ----------
    params : Mapping
        Quadrotor parameters (``dryden_altitude``, ``dryden_w20``, ``dryden_airspeed``).
    seed, duration_s, dt_s, batch
        As in :func:`dryden_longitudinal`.
    gains : sequence of float
        The multipliers ``g̃_1, g̃_2`` of §6.4.2 (the thesis sweeps them over [0, 10]).

    Returns
    -------
    SampledSignal
        Two channels ``[v_ax, v_az]`` (m/s).
    """
    scales = dryden_low_altitude(params["dryden_altitude"], params["dryden_w20"])
    sig = dryden_longitudinal(
        seed,
        **scales,
        airspeed_m_s=params["dryden_airspeed"],
        duration_s=duration_s,
        dt_s=dt_s,
        batch=batch,
    )
    return sig.scaled(gains)


def robot_random_forces(
    params: Mapping[str, float], seed: Seed, duration_s: float, dt_s: float, batch: int = 1
) -> SampledSignal:
    """End-effector forces of §4.4: random, ``|f_x|, |f_z| <= 0.1 N`` (levels held, ZOH).

    Parameters
    ----------
    params : Mapping
        Robot parameters (``force_bound``, ``force_hold``).
    seed, duration_s, dt_s, batch
        As in :func:`random_bounded_levels`.

    Returns
    -------
    SampledSignal
        Two channels ``[f_x, f_z]`` (N).
    """
    return random_bounded_levels(
        seed, [params["force_bound"]] * 2, params["force_hold"], duration_s, dt_s, batch
    )


def pmsm_random_load(
    params: Mapping[str, float], seed: Seed, duration_s: float, dt_s: float, batch: int = 1
) -> SampledSignal:
    """Random, fast-varying load torque of §2.4 (Fig. 2.3 missing: bound and period chosen).

    Parameters
    ----------
    params : Mapping
        PMSM parameters (``load_torque_bound``, ``load_torque_hold``).
    seed, duration_s, dt_s, batch
        As in :func:`random_bounded_levels`.

    Returns
    -------
    SampledSignal
        One channel ``[T_L]`` (N m).
    """
    return random_bounded_levels(
        seed, params["load_torque_bound"], params["load_torque_hold"], duration_s, dt_s, batch
    )
