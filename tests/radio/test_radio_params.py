"""Radio parameter file: provenance, standard constants, TrueTime-compatible variant."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from emulator.radio.params import DEFAULT_FILE, RadioParams, load_radio_params


def test_every_field_has_value_unit_and_source() -> None:
    p = load_radio_params()
    fields = {f.name for f in dataclasses.fields(RadioParams)} - {"sources", "units"}
    assert set(p.sources) == fields
    assert set(p.units) == fields
    assert all(p.sources[name].strip() for name in fields)


def test_thesis_truetime_set_is_the_default() -> None:
    # Reference values: thesis §3.2.11 (TrueTime network parameters).
    p = load_radio_params()
    assert p.bit_rate_bps == 250e3
    assert p.truetime_min_frame_bytes == 30
    assert p.tx_power_dbm == 0.0
    assert p.sensitivity_dbm == -85.0
    assert p.path_loss_exponent == 5.5
    assert p.max_frame_retries == 3
    assert p.packet_bytes == 126
    assert p.ack_wait_s == pytest.approx(8.64e-4, rel=1e-12)  # thesis ACK timeout


def test_ack_wait_duration_is_composed_as_in_the_standard() -> None:
    # IEEE 802.15.4-2006 Table 86: macAckWaitDuration = aUnitBackoffPeriod + aTurnaroundTime
    # + phySHRDuration + ceil(6 * phySymbolsPerOctet); SHR = 5 bytes, 2 symbols per byte.
    p = load_radio_params()
    bits_per_symbol = p.bit_rate_bps * p.symbol_s
    assert bits_per_symbol == pytest.approx(4.0)  # O-QPSK 2450 MHz: 4 bits per symbol
    symbols_per_octet = round(8 / bits_per_symbol)
    shr_symbols = (p.shr_phr_bytes - 1) * symbols_per_octet  # SHR = 5 of the 6 bytes
    composed = p.unit_backoff_symbols + p.turnaround_symbols + shr_symbols + 6 * symbols_per_octet
    assert composed == p.ack_wait_symbols == 54


def test_standard_csma_defaults_and_truetime_variant() -> None:
    p = load_radio_params()
    # IEEE 802.15.4-2006 Table 86 defaults.
    assert (p.mac_min_be, p.mac_max_be, p.mac_max_csma_backoffs) == (3, 5, 4)
    tt = p.truetime_compatible()
    assert tt.mac_min_be == 0  # TrueTime 2.0 ttnetwork: #define macMinBE 0
    assert (tt.mac_max_be, tt.mac_max_csma_backoffs) == (5, 4)
    # TrueTime's 30 B minimum frame pads the PSDU in its profile only (thesis §3.2.11).
    assert (p.min_frame_bytes, tt.min_frame_bytes) == (0, 30)
    # IEEE 802.15.4-2006 Table 85/86: LIFS 40 / SIFS 12 symbols, aMaxSIFSFrameSize 18 B.
    assert (p.lifs_symbols, p.sifs_symbols, p.max_sifs_frame_bytes) == (40, 12, 18)
    assert (tt.lifs_symbols, tt.sifs_symbols) == (40, 12)
    assert p.ifs_s(18) == pytest.approx(192e-6) and p.ifs_s(19) == pytest.approx(640e-6)
    assert p.mac_min_be == 3  # copy, not mutation


def test_overrides_and_validation(tmp_path: Path) -> None:
    p = load_radio_params(noise_figure_db=7.0, mac_min_be=2)
    assert p.noise_figure_db == 7.0 and p.mac_min_be == 2
    assert p.sources["noise_figure_db"] == "set by caller"
    with pytest.raises(ValueError, match="unknown"):
        load_radio_params(not_a_parameter=1.0)
    with pytest.raises(ValueError, match="mac_min_be"):
        load_radio_params(mac_min_be=6)
    bad = tmp_path / "bad.toml"
    text = DEFAULT_FILE.read_text().replace('source = "thesis §3.2.11 (transmit power 0 dBm)"', "")
    bad.write_text(text)
    with pytest.raises(ValueError, match="tx_power_dbm"):
        load_radio_params(bad)


def test_psdu_padding_and_limits() -> None:
    p = load_radio_params()
    assert p.psdu_bytes(5) == 16  # standard: MHR + MFR 11 B + payload, no padding
    assert p.truetime_compatible().psdu_bytes(5) == 30  # padded to the TrueTime minimum
    assert p.truetime_compatible().psdu_bytes(19) == p.psdu_bytes(19) == 30
    assert p.psdu_bytes(30) == 41
    assert p.psdu_bytes(p.max_payload_bytes) == 127
    with pytest.raises(ValueError, match="does not fit"):
        p.psdu_bytes(p.max_payload_bytes + 1)
