"""PHY closed forms: airtime, path loss/range, O-QPSK BER against an independent integral, PER."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate, special

from emulator.radio.params import load_radio_params
from emulator.radio.phy import (
    ber_oqpsk,
    link_per,
    max_range_m,
    noise_floor_dbm,
    packet_error_rate,
    path_loss_db,
    rx_power_dbm,
)

P = load_radio_params()


@pytest.mark.parametrize("psdu", [5, 30, 41, 51, 126, 127])
def test_airtime_closed_form(psdu: int) -> None:
    # (6 + N) bytes * 8 bit / 250 kbit/s, and independently 2 symbols per byte * 16 µs.
    assert P.frame_airtime_s(psdu) == pytest.approx((6 + psdu) * 8 / 250e3, rel=1e-12)
    assert P.frame_airtime_s(psdu) == pytest.approx((6 + psdu) * 2 * 16e-6, rel=1e-12)


def test_thesis_packet_airtime() -> None:
    # 126 B packets of thesis §3.2.11: (6 + 126) * 32 µs = 4.224 ms, ACK 11 B = 352 µs.
    assert P.frame_airtime_s(P.packet_bytes) == pytest.approx(4.224e-3, rel=1e-12)
    assert P.ack_airtime_s == pytest.approx(352e-6, rel=1e-12)


def test_path_loss_is_truetime_law_and_range() -> None:
    # TrueTime 2.0 c_pathloss: P_rx = P_tx / (d + 1)^n  (in mW).
    d = np.array([0.0, 1.0, 9.0, 33.0])
    p_rx_mw = 1.0 / (d + 1.0) ** 5.5
    assert np.allclose(rx_power_dbm(d, P), 10 * np.log10(p_rx_mw), rtol=0, atol=1e-12)
    # TrueTime's own printout of the reach: pow(P_tx / threshold, 1 / n) - 1 (P in W).
    reach = (1e-3 / 10 ** (-85 / 10) * 1e3) ** (1 / 5.5) - 1.0
    assert max_range_m(P) == pytest.approx(reach, rel=1e-12)
    assert float(rx_power_dbm(max_range_m(P), P)) == pytest.approx(-85.0, abs=1e-9)
    with pytest.raises(ValueError):
        path_loss_db(-1.0, P)


def test_noise_floor() -> None:
    # -174 dBm/Hz + 10 log10(2 MHz) + 5 dB = -105.99 dBm.
    assert noise_floor_dbm(P) == pytest.approx(-174 + 10 * np.log10(2e6) + 5, abs=1e-12)


def _ber_by_integration(sinr: float) -> float:
    """Non-coherent 16-ary orthogonal detection at Es/N0 = 20 SINR, by numerical integration.

    P_correct = ∫ r exp(-(r^2 + a^2)/2) I0(a r) (1 - exp(-r^2/2))^15 dr with a^2 = 2 Es/N0
    (Proakis, Digital Communications, non-coherent orthogonal signalling); BER = 8/15 P_symbol.
    This is the derivation behind the Annex E.4.1.8 closed form, evaluated another way.
    """
    a = np.sqrt(2 * 20 * sinr)

    def f(r: float) -> float:
        return r * np.exp(-((r - a) ** 2) / 2) * special.i0e(a * r) * (-np.expm1(-r * r / 2)) ** 15

    pc, _ = integrate.quad(f, 0, a + 40, limit=200, epsabs=1e-14, epsrel=1e-12)
    return 8 / 15 * (1 - pc)


@pytest.mark.parametrize("sinr_db", [-10.0, -5.0, -3.0, 0.0, 2.0])
def test_ber_matches_independent_integral(sinr_db: float) -> None:
    sinr = 10 ** (sinr_db / 10)
    ref = _ber_by_integration(sinr)
    assert float(ber_oqpsk(sinr, P)) == pytest.approx(ref, rel=1e-6, abs=1e-13)


def test_ber_limits_and_monotonicity() -> None:
    assert float(ber_oqpsk(0.0, P)) == pytest.approx(0.5, abs=1e-12)  # no signal: coin toss
    s = np.logspace(-3, 1.5, 400)
    ber = ber_oqpsk(s, P)
    assert np.all(np.diff(ber) <= 0)
    assert np.all((ber >= 0) & (ber <= 0.5))


def test_per_formula() -> None:
    ber = np.array([0.0, 1e-6, 1e-4, 1e-2])
    assert np.allclose(packet_error_rate(ber, 41), 1 - (1 - ber) ** (8 * 41), rtol=1e-12)


@pytest.mark.parametrize("psdu", [16, 41, 127])
@pytest.mark.parametrize("noise_figure_db", [5.0, 25.0])
def test_per_monotone_in_distance(psdu: int, noise_figure_db: float) -> None:
    p = P.replace(noise_figure_db=noise_figure_db, sensitivity_dbm=-150.0)
    d = np.linspace(0.0, 200.0, 8001)
    per = link_per(d, psdu, p)
    assert np.all(np.diff(per) >= 0)
    assert per[0] < 1e-9 and per[-1] > 1 - 1e-9
    # With the sensitivity threshold, the PER is 1 beyond the range and unchanged inside it.
    q = P.replace(noise_figure_db=noise_figure_db)
    per_q = link_per(d, psdu, q)
    assert np.all(np.diff(per_q) >= 0)
    inside = d <= max_range_m(q) - 1e-9
    assert np.all(per_q[~inside] == 1.0)
    assert np.allclose(
        per_q[inside], link_per(d[inside], psdu, p.replace(noise_figure_db=noise_figure_db))
    )


def test_default_link_is_error_free_inside_range() -> None:
    # With the §3.2.11 link budget the SNR at the -85 dBm threshold is 21 dB, so the PER is a
    # step at the 34.1 m range rather than a gradual curve (measured, not assumed).
    assert float(link_per(max_range_m(P) - 0.01, 127, P)) < 1e-12
    assert float(link_per(max_range_m(P) + 0.01, 127, P)) == 1.0


@pytest.mark.parametrize("snr_db", [-2.5, -2.0, -1.5, -1.0, -0.5])
def test_simulated_per_is_over_the_ppdu(snr_db: float) -> None:
    # One link at the distance where S / N = snr_db (sensitivity cut removed), no retries:
    # the fraction of 41 B PSDU frames lost to bit errors is 1 - (1 - BER)^(8 (6 + 41)), the
    # PER over the whole PPDU (preamble, SFD and length byte included), with the BER from the
    # independent integral. The PSDU-only prediction 1 - (1 - BER)^(8 * 41) lies more than the
    # band plus 3 of its own standard deviations away at every one of these SNRs (checked
    # below), so a PSDU-only model fails this test.
    from emulator.radio import RadioNetwork

    p = P.replace(sensitivity_dbm=-150.0, max_frame_retries=0)
    rx_dbm = noise_floor_dbm(p) + snr_db
    d_m = 10 ** ((p.tx_power_dbm - rx_dbm) / (10 * p.path_loss_exponent)) - 1.0
    assert float(rx_power_dbm(d_m, p)) == pytest.approx(rx_dbm, abs=1e-9)
    ber = _ber_by_integration(10 ** (snr_db / 10))
    per_ppdu = 1 - (1 - ber) ** (8 * (6 + 41))
    per_psdu = 1 - (1 - ber) ** (8 * 41)
    net = RadioNetwork(p, rng_seed=int(100 * -snr_db))
    net.add_node("a", 0.0)
    net.add_node("b", d_m)
    n = 30_000
    for k in range(n):
        net.send(k * 0.005, "a", "b", bytes(30))
    net.advance(n * 0.005 + 0.1)
    lost = sum(tr.rx_outcome[0] == "bit_errors" for tr in net.traces) / n
    band = 4.5 * np.sqrt(per_ppdu * (1 - per_ppdu) / n)
    assert abs(lost - per_ppdu) < band, (lost, per_ppdu)
    sd_psdu = np.sqrt(per_psdu * (1 - per_psdu) / n)
    assert abs(per_psdu - per_ppdu) > band + 3 * sd_psdu  # a PSDU-only model fails here
