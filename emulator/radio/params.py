"""Radio parameters: one frozen dataclass loaded from ``data/truetime_default.toml``.

The file keeps one table per parameter with ``value``, ``unit``, ``source`` and an optional
``note`` (same format as the plant files, see :mod:`plants.params`). The dataclass adds
the derived timings (backoff period, ACK wait, airtimes) so that every number used by the MAC is
computed from the constants of the file, never typed in code.

TrueTime compatibility
----------------------
The thesis (§3.2.11) simulated its networks with TrueTime 2.0, whose 802.15.4 MAC hard-codes
``macMinBE = 0``: the first clear-channel assessment (CCA) happens without any random backoff,
whereas IEEE 802.15.4-2006 starts every CSMA-CA with ``BE = macMinBE = 3`` (a uniform wait of 0 to
7 backoff periods of 320 µs). :meth:`RadioParams.truetime_compatible` returns the parameter set
with TrueTime's ``macMinBE`` and TrueTime's padding of every PSDU to 30 B (thesis §3.2.11); the
default stays the standard: 3/5/4 and no padding. Other TrueTime 2.0 behaviours
that this model does **not** copy (documented, not emulated): its CCA looks back 12 symbols
(SIFS) instead of sensing for 8 symbols, it transmits without turnaround, it does not put the ACK
frame on the air (the sender learns the outcome at the end of its own frame), a retry after an
ACK timeout has no new backoff, its busy-channel backoff is drawn from ``[0, 2^BE]`` (one more
value than the standard ``[0, 2^BE - 1]``), and its bit errors use a BPSK/Gaussian approximation
with an "error coding threshold" instead of the O-QPSK formula of the standard. Both profiles
keep the standard's interframe spacing (LIFS/SIFS) and the receiver's preamble lock.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

__all__ = ["DATA_DIR", "DEFAULT_FILE", "RadioParams", "load_radio_params"]

DATA_DIR = Path(__file__).resolve().parent / "data"
DEFAULT_FILE = DATA_DIR / "truetime_default.toml"

_INT_FIELDS = frozenset(
    {
        "shr_phr_bytes",
        "max_psdu_bytes",
        "turnaround_symbols",
        "cca_symbols",
        "mac_overhead_bytes",
        "mac_security_bytes",
        "ack_frame_bytes",
        "unit_backoff_symbols",
        "ack_wait_symbols",
        "max_frame_retries",
        "mac_min_be",
        "mac_max_be",
        "mac_max_csma_backoffs",
        "truetime_mac_min_be",
        "lifs_symbols",
        "sifs_symbols",
        "max_sifs_frame_bytes",
        "min_frame_bytes",
        "truetime_min_frame_bytes",
        "packet_bytes",
    }
)


@dataclass(frozen=True)
class RadioParams:
    """Parameters of one IEEE 802.15.4 network (PHY, MAC, link budget, impairments).

    Every field is documented with its source in ``data/truetime_default.toml``; the text of
    that file is kept in :attr:`sources` and :attr:`units`.

    Attributes
    ----------
    bit_rate_bps, symbol_s : float
        PHY bit rate and symbol duration.
    shr_phr_bytes, max_psdu_bytes : int
        Synchronisation + PHY header length and aMaxPHYPacketSize.
    turnaround_symbols, cca_symbols : int
        aTurnaroundTime and CCA duration.
    mac_overhead_bytes, ack_frame_bytes : int
        MAC header + FCS of a data frame; whole ACK frame including the PHY header.
    mac_security_bytes : int
        Auxiliary security header + MIC added to every data frame by 802.15.4 link-layer
        security (AES-CCM*); 0 when off.
    unit_backoff_symbols, ack_wait_symbols : int
        aUnitBackoffPeriod and macAckWaitDuration.
    max_frame_retries, mac_min_be, mac_max_be, mac_max_csma_backoffs : int
        macMaxFrameRetries, macMinBE, macMaxBE, macMaxCSMABackoffs.
    truetime_mac_min_be : int
        TrueTime 2.0's hard-coded macMinBE (see :meth:`truetime_compatible`).
    lifs_symbols, sifs_symbols, max_sifs_frame_bytes : int
        macMinLIFSPeriod, macMinSIFSPeriod and aMaxSIFSFrameSize (see :meth:`ifs_s`).
    min_frame_bytes, truetime_min_frame_bytes, packet_bytes : int
        Minimum PSDU (padding; 0 in the standard profile), TrueTime's 30 B minimum (used by
        :meth:`truetime_compatible`) and the thesis's packet size.
    tx_power_dbm, sensitivity_dbm, cca_threshold_dbm : float
        Transmit power, receiver threshold, energy-detection CCA threshold.
    capture_threshold_db : float
        A frame arriving while the receiver is locked on another replaces it when it is at least
        this much stronger; ``inf`` (default) disables capture.
    path_loss_exponent, reference_distance_m, reference_loss_db, distance_offset_m : float
        Log-distance path loss ``PL0 + 10 n log10((d + d_off) / d0)``.
    thermal_noise_dbm_hz, bandwidth_hz, noise_figure_db : float
        Receiver noise floor ``N = kT0 + 10 log10(B) + NF``.
    ber_sinr_gain : float
        The factor 20 of the O-QPSK BER formula (IEEE 802.15.4-2006 Annex E.4.1.8).
    ge_p_good_to_bad, ge_p_bad_to_good, ge_loss_good, ge_loss_bad : float
        Gilbert-Elliott burst loss (per data transmission); ``ge_p_good_to_bad = 0`` disables it.
    ge_time_mean_good_s, ge_time_mean_bad_s, ge_time_loss_good, ge_time_loss_bad : float
        Time-based Gilbert-Elliott channel (one state per network, every frame on the air);
        ``ge_time_mean_good_s = 0`` disables it.
    jitter_max_s : float
        Added receive-side delay, uniform on ``[0, jitter_max_s]``.
    sources, units : Mapping[str, str]
        Provenance and unit of each field, from the TOML file.
    """

    bit_rate_bps: float
    symbol_s: float
    shr_phr_bytes: int
    max_psdu_bytes: int
    turnaround_symbols: int
    cca_symbols: int
    mac_overhead_bytes: int
    mac_security_bytes: int
    ack_frame_bytes: int
    unit_backoff_symbols: int
    ack_wait_symbols: int
    max_frame_retries: int
    mac_min_be: int
    mac_max_be: int
    mac_max_csma_backoffs: int
    truetime_mac_min_be: int
    lifs_symbols: int
    sifs_symbols: int
    max_sifs_frame_bytes: int
    min_frame_bytes: int
    truetime_min_frame_bytes: int
    packet_bytes: int
    tx_power_dbm: float
    sensitivity_dbm: float
    cca_threshold_dbm: float
    capture_threshold_db: float
    path_loss_exponent: float
    reference_distance_m: float
    reference_loss_db: float
    distance_offset_m: float
    thermal_noise_dbm_hz: float
    bandwidth_hz: float
    noise_figure_db: float
    ber_sinr_gain: float
    ge_p_good_to_bad: float
    ge_p_bad_to_good: float
    ge_loss_good: float
    ge_loss_bad: float
    ge_time_mean_good_s: float
    ge_time_mean_bad_s: float
    ge_time_loss_good: float
    ge_time_loss_bad: float
    jitter_max_s: float
    sources: Mapping[str, str] = field(default_factory=dict, compare=False, repr=False)
    units: Mapping[str, str] = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        if not 0 <= self.mac_min_be <= self.mac_max_be:
            raise ValueError("need 0 <= mac_min_be <= mac_max_be")
        if self.max_frame_retries < 0 or self.mac_max_csma_backoffs < 0:
            raise ValueError("retry and backoff limits must be >= 0")
        for name in (
            "ge_p_good_to_bad",
            "ge_p_bad_to_good",
            "ge_loss_good",
            "ge_loss_bad",
            "ge_time_loss_good",
            "ge_time_loss_bad",
        ):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{name} must be a probability")
        if self.jitter_max_s < 0.0:
            raise ValueError("jitter_max_s must be >= 0")
        if not (self.ge_time_mean_good_s >= 0.0 and self.ge_time_mean_bad_s >= 0.0):
            raise ValueError("ge_time_mean_good_s and ge_time_mean_bad_s must be >= 0")
        if self.ge_time_mean_good_s > 0.0 and not 0.0 < self.ge_time_mean_bad_s < math.inf:
            raise ValueError("the time-based channel needs 0 < ge_time_mean_bad_s < inf")
        if not self.capture_threshold_db >= 0.0:
            raise ValueError("capture_threshold_db must be >= 0 (inf disables capture)")
        if min(self.lifs_symbols, self.sifs_symbols, self.max_sifs_frame_bytes) < 0:
            raise ValueError("interframe spacings and aMaxSIFSFrameSize must be >= 0")
        if self.mac_security_bytes < 0:
            raise ValueError("mac_security_bytes must be >= 0")
        if self.bit_rate_bps <= 0.0 or self.symbol_s <= 0.0:
            raise ValueError("bit rate and symbol time must be > 0")

    # ---------------------------------------------------------------- derived timings
    @cached_property
    def byte_s(self) -> float:
        """Airtime of one byte, s (8 bits at :attr:`bit_rate_bps`)."""
        return 8.0 / self.bit_rate_bps

    @cached_property
    def backoff_period_s(self) -> float:
        """aUnitBackoffPeriod in seconds (20 symbols = 320 µs)."""
        return self.unit_backoff_symbols * self.symbol_s

    @cached_property
    def turnaround_s(self) -> float:
        """aTurnaroundTime in seconds (12 symbols = 192 µs)."""
        return self.turnaround_symbols * self.symbol_s

    @cached_property
    def cca_s(self) -> float:
        """CCA duration in seconds (8 symbols = 128 µs)."""
        return self.cca_symbols * self.symbol_s

    @cached_property
    def ack_wait_s(self) -> float:
        """macAckWaitDuration in seconds (54 symbols = 0.864 ms)."""
        return self.ack_wait_symbols * self.symbol_s

    @cached_property
    def ack_airtime_s(self) -> float:
        """Airtime of an ACK frame including its PHY header (11 B = 352 µs)."""
        return self.ack_frame_bytes * self.byte_s

    @cached_property
    def ack_psdu_bytes(self) -> int:
        """PSDU length of an ACK (its MPDU), the bytes exposed to bit errors."""
        return self.ack_frame_bytes - self.shr_phr_bytes

    @cached_property
    def lifs_s(self) -> float:
        """macMinLIFSPeriod in seconds (40 symbols = 640 µs)."""
        return self.lifs_symbols * self.symbol_s

    @cached_property
    def sifs_s(self) -> float:
        """macMinSIFSPeriod in seconds (12 symbols = 192 µs)."""
        return self.sifs_symbols * self.symbol_s

    def ifs_s(self, psdu_bytes: int) -> float:
        """Interframe spacing after a frame whose MPDU (= PSDU) is ``psdu_bytes`` long.

        IEEE 802.15.4-2006 §7.5.1.3: SIFS if the MPDU is at most aMaxSIFSFrameSize (18 B), LIFS
        otherwise; the spacing follows the ACK when one was requested, else the frame itself.

        Parameters
        ----------
        psdu_bytes : int
            PSDU length of the data frame, bytes.

        Returns
        -------
        float
            :attr:`sifs_s` or :attr:`lifs_s`, s.

        Examples
        --------
        >>> p = load_radio_params()
        >>> round(p.ifs_s(18) * 1e6), round(p.ifs_s(19) * 1e6)
        (192, 640)
        """
        return self.sifs_s if psdu_bytes <= self.max_sifs_frame_bytes else self.lifs_s

    @cached_property
    def max_payload_bytes(self) -> int:
        """Largest payload that fits a data frame (aMaxPHYPacketSize - MAC overhead)."""
        return self.max_psdu_bytes - self.mac_overhead_bytes - self.mac_security_bytes

    def psdu_bytes(self, payload_bytes: int) -> int:
        """PSDU length of a data frame carrying ``payload_bytes`` (padded to the minimum).

        Parameters
        ----------
        payload_bytes : int
            MAC payload, in bytes (0 … ``max_payload_bytes``).

        Returns
        -------
        int
            ``max(mac_overhead_bytes + mac_security_bytes + payload_bytes, min_frame_bytes)``,
            in bytes (``mac_security_bytes``: the auxiliary security header and MIC of 802.15.4
            link-layer security, 0 when it is off).

        Raises
        ------
        ValueError
            If the payload does not fit one frame.
        """
        if payload_bytes < 0 or payload_bytes > self.max_payload_bytes:
            raise ValueError(
                f"payload of {payload_bytes} B does not fit a frame"
                f" (max {self.max_payload_bytes} B)"
            )
        overhead = self.mac_overhead_bytes + self.mac_security_bytes
        return max(overhead + payload_bytes, self.min_frame_bytes)

    def frame_airtime_s(self, psdu_bytes: int) -> float:
        """Airtime of a PPDU with a PSDU of ``psdu_bytes``: ``(SHR+PHR + N) * 8 / rate``.

        Parameters
        ----------
        psdu_bytes : int
            PSDU length ``N``, in bytes (:meth:`psdu_bytes`).

        Returns
        -------
        float
            Airtime, in s.

        Examples
        --------
        >>> p = load_radio_params()
        >>> round(p.frame_airtime_s(p.psdu_bytes(30)) * 1e3, 3)  # 30 B MAVLink payload, ms
        1.504
        >>> p.psdu_bytes(5), p.truetime_compatible().psdu_bytes(5)  # padding: TrueTime only
        (16, 30)
        """
        return (self.shr_phr_bytes + psdu_bytes) * self.byte_s

    def min_frame_delay_s(self, psdu_bytes: int) -> float:
        """Smallest one-way delay of a data frame: CCA + turnaround + its PPDU, no backoff.

        A receiver of the transmission scheme locks on the smallest delay of its link's frames
        (``wnc_rx.h``: the documented constant ``d_floor``), which is this value for the
        shortest frame of the link.

        Parameters
        ----------
        psdu_bytes : int
            PSDU length of the frame, in bytes (:meth:`psdu_bytes`).

        Returns
        -------
        float
            Delay from the send request to the end of the frame on air, in s.

        Examples
        --------
        >>> p = load_radio_params()
        >>> round(p.min_frame_delay_s(p.psdu_bytes(30)) * 1e6)  # 128 + 192 + 1504 µs
        1824
        """
        return self.cca_s + self.turnaround_s + self.frame_airtime_s(psdu_bytes)

    # ---------------------------------------------------------------- variants
    def replace(self, **changes: float | int) -> RadioParams:
        """Return a copy with some fields replaced (integers where the field is an integer).

        Parameters
        ----------
        **changes : float or int
            New values by field name, in the field's unit (converted to ``int`` for the integer
            fields, to ``float`` otherwise).

        Returns
        -------
        RadioParams
            A new, validated instance; this one is unchanged.

        Raises
        ------
        TypeError
            If a name is not a field.
        ValueError
            If the new values fail the validation of the constructor.

        Examples
        --------
        >>> p = load_radio_params()
        >>> tt = p.replace(mac_min_be=0, min_frame_bytes=30)
        >>> tt.mac_min_be, tt == p.truetime_compatible()
        (0, True)
        """
        fixed: dict[str, Any] = {
            k: int(v) if k in _INT_FIELDS else float(v) for k, v in changes.items()
        }
        return dataclasses.replace(self, **fixed)

    def truetime_compatible(self) -> RadioParams:
        """Copy with TrueTime 2.0's ``macMinBE`` (no backoff before the first CCA) and padding.

        Returns
        -------
        RadioParams
            ``mac_min_be = truetime_mac_min_be`` (0) and ``min_frame_bytes =
            truetime_min_frame_bytes`` (30 B, thesis §3.2.11); everything else unchanged.
        """
        return dataclasses.replace(
            self,
            mac_min_be=self.truetime_mac_min_be,
            min_frame_bytes=self.truetime_min_frame_bytes,
        )


def load_radio_params(path: Path | None = None, **overrides: float | int) -> RadioParams:
    """Load a radio parameter file (default: the thesis's TrueTime set) into :class:`RadioParams`.

    Parameters
    ----------
    path : pathlib.Path, optional
        TOML file with one table per field (``value``, ``unit``, ``source``); default
        :data:`DEFAULT_FILE`.
    **overrides
        Field values replacing those of the file (recorded as "set by caller").

    Returns
    -------
    RadioParams

    Raises
    ------
    ValueError
        If an entry lacks ``value``, ``unit`` or ``source``, a field is missing or unknown.

    Examples
    --------
    >>> p = load_radio_params()
    >>> round(p.ack_wait_s * 1e3, 3)
    0.864
    >>> load_radio_params(mac_min_be=0).mac_min_be
    0
    """
    path = path or DEFAULT_FILE
    with path.open("rb") as fh:
        raw = tomllib.load(fh)
    names = {f.name for f in dataclasses.fields(RadioParams)} - {"sources", "units"}
    values: dict[str, float | int] = {}
    sources: dict[str, str] = {}
    units: dict[str, str] = {}
    for name, entry in raw.items():
        if name not in names:
            raise ValueError(f"{path}: unknown radio parameter {name!r}")
        if not isinstance(entry, dict) or {"value", "unit", "source"} - entry.keys():
            raise ValueError(f"{path}: parameter {name!r} needs a table with value/unit/source")
        value = entry["value"]
        values[name] = int(value) if name in _INT_FIELDS else float(value)
        sources[name] = str(entry["source"])
        units[name] = str(entry["unit"])
    for name, value in overrides.items():
        if name not in names:
            raise ValueError(f"unknown radio parameter {name!r}")
        values[name] = int(value) if name in _INT_FIELDS else float(value)
        sources[name] = "set by caller"
    missing = names - values.keys()
    if missing:
        raise ValueError(f"{path}: missing radio parameters {sorted(missing)}")
    return RadioParams(**values, sources=sources, units=units)  # type: ignore[arg-type]
