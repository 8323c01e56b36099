"""Link budget and bit/packet errors of the 2.4 GHz O-QPSK PHY of IEEE 802.15.4.

All functions accept numpy arrays (vectorised) as well as scalars.

- Path loss: log-distance ``PL(d) = PL0 + 10 n log10((d + d_off) / d0)``; with the default
  ``PL0 = 0 dB, d0 = d_off = 1 m`` this is TrueTime 2.0's ``P_tx / (d + 1)^n``.
- Noise floor: ``N = kT0 [dBm/Hz] + 10 log10(B) + NF``.
- BER of the 2450 MHz O-QPSK/DSSS PHY, IEEE Std 802.15.4-2006 Annex E.4.1.8::

      BER = (8/15) (1/16) sum_{k=2}^{16} (-1)^k C(16, k) exp(20 SINR (1/k - 1))

  (the symbol error rate of non-coherent 16-ary orthogonal signalling at Es/N0 = 20 SINR,
  times 8/15 to turn 4-bit symbol errors into bit errors).
- PER over the whole PPDU (SHR + PHR + PSDU): ``1 - (1 - BER)^(8 (6 + N))``. The receiver must
  detect the preamble, the SFD and the length byte before it can decode the PSDU (IEEE
  802.15.4-2006 §6.3; ns-3 LR-WPAN integrates its PER over the whole PPDU too), so those 6 bytes
  are exposed to the same bit errors as the PSDU.
"""

from __future__ import annotations

from math import comb

import numpy as np
from numpy.typing import ArrayLike, NDArray

from emulator.radio.params import RadioParams

__all__ = [
    "ber_oqpsk",
    "db_to_linear",
    "dbm_to_mw",
    "link_per",
    "max_range_m",
    "mw_to_dbm",
    "noise_floor_dbm",
    "packet_error_rate",
    "path_loss_db",
    "rx_power_dbm",
]

# Constants of the BER formula itself (IEEE 802.15.4-2006 Annex E.4.1.8): 16 orthogonal
# symbols of 4 bits; 8/15 = (M/2)/(M-1) converts symbol to bit errors for M = 16.
_M_SYMBOLS = 16
_BITS_TO_SYMBOL = (_M_SYMBOLS // 2) / (_M_SYMBOLS - 1)
_K = np.arange(2, _M_SYMBOLS + 1, dtype=float)
_COEF = np.array([(-1.0) ** k * comb(_M_SYMBOLS, int(k)) for k in _K]) / _M_SYMBOLS
_BITS_PER_BYTE = 8
_DB_PER_DECADE = 10.0


def db_to_linear(x_db: ArrayLike) -> NDArray[np.float64]:
    """Power ratio from decibels.

    Parameters
    ----------
    x_db : array_like
        Ratio in dB.

    Returns
    -------
    numpy.ndarray
        Linear power ratio ``10^(x_db/10)``.

    Examples
    --------
    >>> float(db_to_linear(20.0))
    100.0
    """
    return np.power(10.0, np.asarray(x_db, dtype=float) / _DB_PER_DECADE)


def dbm_to_mw(p_dbm: ArrayLike) -> NDArray[np.float64]:
    """Power in mW from dBm.

    Parameters
    ----------
    p_dbm : array_like
        Power in dBm.

    Returns
    -------
    numpy.ndarray
        Power in mW.

    Examples
    --------
    >>> float(dbm_to_mw(0.0))
    1.0
    """
    return db_to_linear(p_dbm)


def mw_to_dbm(p_mw: ArrayLike) -> NDArray[np.float64]:
    """Power in dBm from mW (``-inf`` for 0).

    Parameters
    ----------
    p_mw : array_like
        Power in mW, >= 0.

    Returns
    -------
    numpy.ndarray
        Power in dBm.

    Examples
    --------
    >>> float(mw_to_dbm(10.0)), float(mw_to_dbm(0.0))
    (10.0, -inf)
    """
    with np.errstate(divide="ignore"):
        return _DB_PER_DECADE * np.log10(np.asarray(p_mw, dtype=float))


def path_loss_db(distance_m: ArrayLike, params: RadioParams) -> NDArray[np.float64]:
    """Log-distance path loss ``PL0 + 10 n log10((d + d_off) / d0)``, dB.

    Parameters
    ----------
    distance_m : array_like
        Transmitter-receiver distance, m (>= 0).
    params : RadioParams
        Uses ``path_loss_exponent``, ``reference_loss_db``, ``reference_distance_m``,
        ``distance_offset_m``.
    """
    d = np.asarray(distance_m, dtype=float)
    if np.any(d < 0.0):
        raise ValueError("distance must be >= 0")
    ratio = (d + params.distance_offset_m) / params.reference_distance_m
    return params.reference_loss_db + _DB_PER_DECADE * params.path_loss_exponent * np.log10(ratio)


def rx_power_dbm(
    distance_m: ArrayLike, params: RadioParams, tx_power_dbm: float | None = None
) -> NDArray[np.float64]:
    """Received power at ``distance_m``, dBm (``tx_power_dbm`` defaults to the parameter).

    Parameters
    ----------
    distance_m : array_like
        Transmitter-receiver distance, m (>= 0).
    params : RadioParams
        Path-loss parameters (:func:`path_loss_db`) and ``tx_power_dbm``.
    tx_power_dbm : float, optional
        Transmit power, dBm; ``None`` uses ``params.tx_power_dbm``.

    Returns
    -------
    numpy.ndarray
        ``P_tx − PL(d)``, dBm.

    Raises
    ------
    ValueError
        If a distance is negative.
    """
    p_tx = params.tx_power_dbm if tx_power_dbm is None else tx_power_dbm
    return p_tx - path_loss_db(distance_m, params)


def noise_floor_dbm(params: RadioParams) -> float:
    """Thermal noise plus noise figure over the channel bandwidth, dBm.

    Parameters
    ----------
    params : RadioParams
        Uses ``thermal_noise_dbm_hz``, ``bandwidth_hz`` and ``noise_figure_db``.

    Returns
    -------
    float
        ``kT0 + 10 log10(B) + NF``, dBm.
    """
    return float(
        params.thermal_noise_dbm_hz
        + _DB_PER_DECADE * np.log10(params.bandwidth_hz)
        + params.noise_figure_db
    )


def ber_oqpsk(sinr: ArrayLike, params: RadioParams) -> NDArray[np.float64]:
    """Bit error rate of the 2450 MHz O-QPSK PHY (IEEE 802.15.4-2006 Annex E.4.1.8).

    Parameters
    ----------
    sinr : array_like
        Signal to interference-plus-noise ratio, linear (not dB), >= 0.
    params : RadioParams
        Uses ``ber_sinr_gain`` (20 in the standard).

    Returns
    -------
    numpy.ndarray
        BER in ``[0, 0.5]``; the alternating sum cancels to ~1e-13 at high SINR, which is
        clipped at 0.

    Examples
    --------
    >>> from emulator.radio.params import load_radio_params
    >>> float(ber_oqpsk(0.0, load_radio_params()))
    0.5
    """
    s = np.asarray(sinr, dtype=float)
    expo = np.exp(params.ber_sinr_gain * s[..., None] * (1.0 / _K - 1.0))
    ber = _BITS_TO_SYMBOL * np.sum(_COEF * expo, axis=-1)
    return np.clip(ber, 0.0, 0.5)


def packet_error_rate(ber: ArrayLike, n_bytes: ArrayLike) -> NDArray[np.float64]:
    """``1 - (1 - BER)^(8 n)`` for independent bit errors over ``n`` bytes.

    Parameters
    ----------
    ber : array_like
        Bit error rate in ``[0, 1)``.
    n_bytes : array_like
        Bytes exposed to bit errors (a PPDU: ``shr_phr_bytes`` + PSDU, see :func:`link_per`).

    Returns
    -------
    numpy.ndarray
        Packet error rate in ``[0, 1]`` (computed with ``log1p``/``expm1`` for small BER).

    Examples
    --------
    >>> float(packet_error_rate(0.5, 1))  # 1 - 2^-8
    0.99609375
    """
    b = np.asarray(ber, dtype=float)
    n_bits = _BITS_PER_BYTE * np.asarray(n_bytes, dtype=float)
    return -np.expm1(n_bits * np.log1p(-b))


def link_per(
    distance_m: ArrayLike,
    psdu_bytes: int,
    params: RadioParams,
    interference_mw: ArrayLike = 0.0,
) -> NDArray[np.float64]:
    """PER of a frame at ``distance_m``: 1 below the sensitivity, else from the SINR.

    The bit errors are counted over the whole PPDU (``shr_phr_bytes + psdu_bytes``, see the
    module docstring), with a constant interference over the frame.

    Parameters
    ----------
    distance_m : array_like
        Distance, m.
    psdu_bytes : int
        PSDU length, bytes (the PHY header is added here).
    params : RadioParams
        Link budget and BER parameters.
    interference_mw : array_like, optional
        Interference power at the receiver, mW, added to the noise floor.

    Returns
    -------
    numpy.ndarray
        Packet error rate in ``[0, 1]``.
    """
    p_rx = rx_power_dbm(distance_m, params)
    noise_mw = dbm_to_mw(noise_floor_dbm(params)) + np.asarray(interference_mw, dtype=float)
    sinr = dbm_to_mw(p_rx) / noise_mw
    per = packet_error_rate(ber_oqpsk(sinr, params), params.shr_phr_bytes + psdu_bytes)
    return np.where(p_rx < params.sensitivity_dbm, 1.0, per)


def max_range_m(params: RadioParams) -> float:
    """Distance at which the received power equals the sensitivity (TrueTime's "signal reach").

    Parameters
    ----------
    params : RadioParams
        Uses ``tx_power_dbm``, ``sensitivity_dbm`` and the path-loss parameters.

    Returns
    -------
    float
        Range in m (inverse of :func:`path_loss_db` at ``P_tx − sensitivity``).
    """
    budget_db = params.tx_power_dbm - params.sensitivity_dbm - params.reference_loss_db
    ratio = 10.0 ** (budget_db / (_DB_PER_DECADE * params.path_loss_exponent))
    return float(params.reference_distance_m * ratio - params.distance_offset_m)
