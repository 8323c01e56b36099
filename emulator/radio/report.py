"""Figures of the thesis radio link (§3.2.11) in this model: ``python -m emulator.radio.report``.

Prints one JSON object: the range implied by the link budget, airtimes, and the delivery delay
of a periodic stream (one frame every T_s / r_p = 5 ms, §3.2.8 and §3.2.11) for the thesis's
126 B packets and for the product's 30 B MAVLink payloads, with the standard CSMA-CA
(macMinBE = 3) and with TrueTime's macMinBE = 0.
"""

from __future__ import annotations

import json

import numpy as np

from emulator.radio.network import RadioNetwork
from emulator.radio.params import RadioParams, load_radio_params
from emulator.radio.phy import max_range_m, noise_floor_dbm, rx_power_dbm

__all__ = ["main", "stream_delays", "thesis_link_figures"]

T_S = 0.01  # base clock period T_s of thesis §3.2.11
R_P = 2  # sub-period ratio r_p of thesis §3.2.11
DURATION_S = 20.0
DISTANCE_M = 20.0


def stream_delays(
    params: RadioParams,
    payload_bytes: int,
    period_s: float = T_S / R_P,
    duration_s: float = DURATION_S,
    distance_m: float = DISTANCE_M,
    seed: int = 0,
) -> dict[str, float]:
    """Delay statistics of a periodic stream on one link.

    Parameters
    ----------
    params : RadioParams
        Network parameters.
    payload_bytes : int
        MAC payload of every frame.
    period_s, duration_s, distance_m : float
        Frame period, stream length, link distance.
    seed : int
        RNG seed.

    Returns
    -------
    dict
        ``delivered_by_end_fraction`` (frames still queued at the end count as not delivered),
        ``delay_mean_s``, ``delay_p99_s``, ``delay_max_s``,
        ``last_frame_delay_s`` (grows with time when the MAC cannot keep up) and
        ``service_min_s`` (CCA + turnaround + airtime + ACK exchange, no backoff) and ``ifs_s``
        (the LIFS or SIFS after the ACK, before the next frame's CSMA-CA: a saturated queue
        needs at least ``service_min_s + ifs_s`` per frame).
    """
    net = RadioNetwork(params, rng_seed=seed)
    net.add_node("src", 0.0)
    net.add_node("dst", distance_m)
    n = round(duration_s / period_s)
    for k in range(n):
        net.send(k * period_s, "src", "dst", bytes(payload_bytes))
    net.advance(duration_s)
    arr = net.trace_array()
    done = arr["delivered"]
    delay = arr["delay_s"][done]
    psdu = params.psdu_bytes(payload_bytes)
    service_min = (
        params.cca_s
        + params.turnaround_s
        + params.frame_airtime_s(psdu)
        + params.turnaround_s
        + params.ack_airtime_s
    )
    return {
        "payload_bytes": payload_bytes,
        "psdu_bytes": psdu,
        "frames": n,
        "delivered_by_end_fraction": float(done.mean()),
        "delay_mean_s": float(delay.mean()),
        "delay_p99_s": float(np.percentile(delay, 99)),
        "delay_max_s": float(delay.max()),
        "last_frame_delay_s": float(delay[-1]),
        "service_min_s": service_min,
        "ifs_s": params.ifs_s(psdu),
    }


def thesis_link_figures(seed: int = 0) -> dict[str, object]:
    """All figures printed by :func:`main` (see the module docstring).

    Parameters
    ----------
    seed : int
        ``rng_seed`` of every simulated stream's :class:`~emulator.radio.network.RadioNetwork`
        (back-off and channel draws).

    Returns
    -------
    dict
        ``range_m``, ``rx_power_at_20m_dbm``, ``noise_floor_dbm``, airtimes (s), the frame
        period (s), ``distance_m`` and ``streams``: :func:`stream_delays` for both CSMA-CA
        settings and both payload sizes.
    """
    p = load_radio_params()
    packet_payload = p.packet_bytes - p.mac_overhead_bytes  # 126 B PSDU
    streams = {}
    for label, params in (("standard_minBE3", p), ("truetime_minBE0", p.truetime_compatible())):
        for payload in (30, packet_payload):
            key = f"{label}_payload{payload}"
            streams[key] = stream_delays(params, payload, seed=seed)
    return {
        "range_m": max_range_m(p),
        "rx_power_at_20m_dbm": float(rx_power_dbm(DISTANCE_M, p)),
        "noise_floor_dbm": noise_floor_dbm(p),
        "airtime_126B_s": p.frame_airtime_s(p.packet_bytes),
        "airtime_41B_s": p.frame_airtime_s(p.psdu_bytes(30)),
        "ack_exchange_s": p.turnaround_s + p.ack_airtime_s,
        "frame_period_s": T_S / R_P,
        "distance_m": DISTANCE_M,
        "streams": streams,
    }


def main() -> None:
    """Print :func:`thesis_link_figures` as one JSON object."""
    print(json.dumps(thesis_link_figures()))


if __name__ == "__main__":
    main()
