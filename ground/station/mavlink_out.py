"""MAVLink telemetry for ground control software (``--mavlink udpout:HOST:PORT``), common
dialect only, so that MAVProxy or QGroundControl show the plant without the WNC dialect.

* ``HEARTBEAT`` at 1 Hz: ``MAV_TYPE_QUADROTOR`` for the quadrotor, ``MAV_TYPE_GENERIC`` for the
  other plants; ``system_status`` ``ACTIVE`` while the measurement link is up, ``CRITICAL`` after
  a link loss, ``STANDBY`` before the first complete cycle and after a stop;
* ``SYS_STATUS`` at 1 Hz: ``drop_rate_comm`` = incomplete / released measurement cycles (in
  1/100 %), ``errors_comm`` = rejected frames;
* ``NAMED_VALUE_FLOAT`` per measured signal and command at ``rate_hz`` (names cut to MAVLink's
  10 characters; ``y<i>`` / ``u<i>`` for all if two cut names would collide);
* ``STATUSTEXT`` for every event (``wnc <event>: <message>``, cut to 50 characters).
"""

from __future__ import annotations

from typing import Any

__all__ = ["MavlinkOut", "parse_udpout", "value_names"]

_NAME_LEN = 10
_TEXT_LEN = 50


def value_names(measured: list[str], commands: list[str]) -> list[str]:
    """NAMED_VALUE_FLOAT names: the signal names cut to 10 characters, unique.

    Parameters
    ----------
    measured, commands : list of str
        Signal names of the node description.

    Returns
    -------
    list of str
        One name per measured signal, then per command.

    Examples
    --------
    >>> value_names(["omega_f_rad_s", "omega_r_rad_s"], ["V_f_V"])
    ['omega_f_ra', 'omega_r_ra', 'V_f_V']
    >>> value_names(["speed_left_m_s", "speed_left_x"], ["V"])
    ['y0', 'y1', 'u0']
    """
    short = [n[:_NAME_LEN] for n in measured + commands]
    if len(set(short)) == len(short):
        return short
    return [f"y{i}" for i in range(len(measured))] + [f"u{j}" for j in range(len(commands))]


def parse_udpout(spec: str) -> str:
    """Check ``udpout:HOST:PORT``; return it, or raise ValueError with one sentence.

    Parameters
    ----------
    spec : str
        The ``--mavlink`` option.

    Returns
    -------
    str
        ``spec``.

    Examples
    --------
    >>> parse_udpout("udpout:127.0.0.1:14550")
    'udpout:127.0.0.1:14550'
    """
    scheme, _, rest = spec.partition(":")
    host, _, port = rest.rpartition(":")
    if scheme != "udpout" or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"--mavlink must be udpout:HOST:PORT with a port 1-65535, got {spec!r}")
    return spec


class MavlinkOut:
    """An :class:`~ground.station.loop.Output` sending common-dialect MAVLink over UDP.

    Parameters
    ----------
    spec : str
        ``udpout:HOST:PORT``.
    plant : str
        Plant name (sets the MAV_TYPE).
    measured, commands : list of str
        Signal names.
    sysid, compid : int
        MAVLink system and component id of the station's messages (the node description's).
    rate_hz : float
        Rate of the NAMED_VALUE_FLOAT messages.
    """

    def __init__(
        self,
        spec: str,
        plant: str,
        measured: list[str],
        commands: list[str],
        sysid: int,
        compid: int,
        rate_hz: float = 10.0,
    ) -> None:
        from pymavlink import mavutil  # type: ignore[import-untyped]  # (no stubs, no py.typed)

        self._mavutil = mavutil
        self._conn: Any = mavutil.mavlink_connection(
            parse_udpout(spec), source_system=sysid, source_component=compid, dialect="common"
        )
        m = self._conn.mav
        self._m = m
        self._type = (
            mavutil.mavlink.MAV_TYPE_QUADROTOR
            if plant == "quadrotor"
            else mavutil.mavlink.MAV_TYPE_GENERIC
        )
        self._names = [n.encode() for n in value_names(measured, commands)]
        self._n_y = len(measured)
        self._period_s = 1.0 / rate_hz
        self._next_values_s = 0.0
        self._next_beat_s = 0.0
        self._released = 0

    def _state(self, msg: dict[str, Any]) -> int:
        ml = self._mavutil.mavlink
        if msg.get("stopped") or msg.get("link") == "waiting":
            return int(ml.MAV_STATE_STANDBY)
        return int(ml.MAV_STATE_ACTIVE if msg.get("link") == "up" else ml.MAV_STATE_CRITICAL)

    def telemetry(self, msg: dict[str, Any]) -> None:
        """HEARTBEAT and SYS_STATUS when due (1 Hz), NAMED_VALUE_FLOATs at ``rate_hz``.

        Parameters
        ----------
        msg : dict
            The station's telemetry message.
        """
        t = float(msg["t_s"])
        m, ml = self._m, self._mavutil.mavlink
        if t >= self._next_beat_s:
            self._next_beat_s = t + 1.0
            m.heartbeat_send(self._type, ml.MAV_AUTOPILOT_GENERIC, 0, 0, self._state(msg))
            inc = int(msg.get("incomplete_up") or 0)
            done = int(msg.get("complete") or 0) + inc
            drop = min(10_000, round(10_000 * inc / done)) if done else 0
            m.sys_status_send(0, 0, 0, 0, 0, -1, -1, drop, int(msg.get("rejected") or 0),
                              0, 0, 0, 0)  # fmt: skip
        if t >= self._next_values_s:
            self._next_values_s = t + self._period_s
            boot_ms = int(t * 1e3) & 0xFFFFFFFF
            for name, v in zip(self._names, [*msg["y"], *msg["u"]], strict=True):
                m.named_value_float_send(boot_ms, name, float(v))

    def event(self, msg: dict[str, Any]) -> None:
        """One STATUSTEXT per event.

        Parameters
        ----------
        msg : dict
            The event.
        """
        ml = self._mavutil.mavlink
        severity = {
            "link_lost": ml.MAV_SEVERITY_WARNING,
            "link_not_up": ml.MAV_SEVERITY_WARNING,
            "port_closed": ml.MAV_SEVERITY_ERROR,
            "late_ticks": ml.MAV_SEVERITY_NOTICE,
            "stop": ml.MAV_SEVERITY_NOTICE,
        }.get(msg["event"], ml.MAV_SEVERITY_INFO)
        text = f"wnc {msg['event']}: {msg['message']}"[:_TEXT_LEN]
        self._m.statustext_send(severity, text.encode())

    def close(self) -> None:
        """Close the UDP socket (idempotent)."""
        if self._conn is not None:
            self._conn.close()
            self._conn = None
