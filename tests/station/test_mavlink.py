"""MAVLink telemetry of the station (ground/station/mavlink_out.py) received by a pymavlink
udpin client written here: HEARTBEAT at 1 Hz with the plant's MAV_TYPE and the link state,
SYS_STATUS, NAMED_VALUE_FLOAT per signal with the telemetry's values, STATUSTEXT per event;
and `--mavlink` option checks."""

from __future__ import annotations

import socket
import time

import pytest

from ground.station.mavlink_out import parse_udpout

# pymavlink's mavutil (the whole common dialect) is imported inside the test, not at
# collection, as zenoh in test_bus.py.

MEASURED = ["theta_rad", "vx_m_s", "vz_m_s", "q_rad_s", "omega_f_rad_s", "omega_r_rad_s"]
COMMANDS = ["V_f_V", "V_r_V"]


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _telemetry(t: float, link: str = "up") -> dict:
    return {"t_s": t, "y": [0.01, 1.0 + t, 0.5 * t, 0.0, 181.3, 181.4], "u": [6.03, 6.04],
            "link": link, "incomplete_up": 1, "complete": 99, "rejected": 3,
            "stopped": False}  # fmt: skip


def test_udpin_client_sees_heartbeat_values_and_statustext() -> None:
    from pymavlink import mavutil

    from ground.station.mavlink_out import MavlinkOut

    port = _free_udp_port()
    client = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect="common")
    out = MavlinkOut(f"udpout:127.0.0.1:{port}", "quadrotor", MEASURED, COMMANDS, 1, 1, 10.0)
    try:
        for k in range(22):  # 1.5 s of 70 ms cycles
            out.telemetry(_telemetry(0.07 * k))
        out.event({"t_s": 1.5, "event": "link_lost", "message": "no complete cycle for 3 cycles"})
        got: dict[str, list] = {}
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline:
            msg = client.recv_match(blocking=True, timeout=0.5)
            if msg is None:
                break
            got.setdefault(msg.get_type(), []).append(msg)
    finally:
        out.close()
        client.close()
    beats = got["HEARTBEAT"]
    assert len(beats) == 2  # t = 0 and t = 1.05 s: 1 Hz
    assert beats[0].type == mavutil.mavlink.MAV_TYPE_QUADROTOR
    assert beats[0].system_status == mavutil.mavlink.MAV_STATE_ACTIVE
    assert beats[0].get_srcSystem() == 1
    status = got["SYS_STATUS"][0]
    assert status.drop_rate_comm == 100 and status.errors_comm == 3  # 1 of 100 cycles: 1 %
    values = got["NAMED_VALUE_FLOAT"]
    names = {v.name for v in values}
    assert names == {"theta_rad", "vx_m_s", "vz_m_s", "q_rad_s", "omega_f_ra", "omega_r_ra",
                     "V_f_V", "V_r_V"}  # fmt: skip
    # 10 Hz from 14.3 Hz telemetry: every second cycle, 11 sets in 1.5 s
    assert len(values) == 8 * 11
    vx = [v for v in values if v.name == "vx_m_s"]
    assert vx[1].value == pytest.approx(1.0 + 0.14, rel=1e-6)
    assert vx[1].time_boot_ms == 140
    text = got["STATUSTEXT"][0]
    assert text.severity == mavutil.mavlink.MAV_SEVERITY_WARNING
    assert text.text.startswith("wnc link_lost: no complete cycle")


def test_parse_udpout() -> None:
    assert parse_udpout("udpout:localhost:14550") == "udpout:localhost:14550"
    for bad in ("udpin:127.0.0.1:14550", "udpout:127.0.0.1", "udpout::14550", "udpout:h:70000"):
        with pytest.raises(ValueError, match="udpout:HOST:PORT"):
            parse_udpout(bad)
