"""The station on a zenoh bus (eclipse-zenoh): telemetry and events out, commands in, the node's
description on request.

Key expressions, ``<node>`` the station's ``--name``:

* ``wnc/<node>/telemetry`` — one JSON object per measurement cycle (the fields of
  :meth:`ground.station.loop.Station._telemetry`, strict JSON);
* ``wnc/<node>/events`` — one JSON object per event (link loss/recovery, late ticks, stop ...);
* ``wnc/<node>/command`` — subscribed: ``{"omega": [...]}`` sets the external command (in the
  controller's units, one value per channel), ``{"stop": true}`` drives the commands to the
  node's safe values and holds them, ``{"trim": [vx, vz]}`` asks the switching supervisor for a
  new trim (m/s; :mod:`ground.station.switching`); anything else is rejected with a
  ``bad_command`` event;
* ``wnc/<node>/config`` — a queryable answering the node description and controller summary.

Peer mode by default with explicit endpoints (``--zenoh-listen tcp/127.0.0.1:7447``,
``--zenoh-connect ...``) and multicast scouting off, so that tests and several stations on one
host only meet whom they are told to; a ``zenohd`` router is needed only to span many hosts.
"""

from __future__ import annotations

import json
import math
from collections import deque
from typing import Any

__all__ = ["ZenohBus", "check_command", "open_session"]


def check_command(data: bytes, n_omega: int) -> dict[str, Any]:
    """Parse a command message; a malformed one becomes ``{"invalid": sentence}``.

    Parameters
    ----------
    data : bytes
        The payload (JSON).
    n_omega : int
        Number of external command channels.

    Returns
    -------
    dict
        ``{"omega": [floats]}``, ``{"trim": [vx, vz]}``, ``{"stop": True}`` or
        ``{"invalid": str}``.

    Examples
    --------
    >>> check_command(b'{"omega": [0.5, 0.1]}', 2)
    {'omega': [0.5, 0.1]}
    >>> check_command(b'{"omega": [1]}', 2)["invalid"]
    'omega must be a list of 2 finite numbers'
    >>> check_command(b'{"trim": [1.5, 0.5]}', 2)
    {'trim': [1.5, 0.5]}
    """
    try:
        msg = json.loads(data)
    except (ValueError, UnicodeDecodeError):
        return {"invalid": "a command must be a JSON object"}
    if not isinstance(msg, dict):
        return {"invalid": "a command must be a JSON object"}
    if msg.get("stop") is True and len(msg) == 1:
        return {"stop": True}
    for key, n in (("omega", n_omega), ("trim", 2)):
        vals: Any = msg.get(key)
        if len(msg) == 1 and _finite_list(vals, n):
            return {key: [float(v) for v in vals]}
        if key in msg:
            unit = " (vx, vz in m/s)" if key == "trim" else ""
            return {"invalid": f"{key} must be a list of {n} finite numbers{unit}"}
    return {"invalid": 'a command is {"omega": [...]}, {"trim": [vx, vz]} or {"stop": true}'}


def _finite_list(vals: Any, n: int) -> bool:
    return (
        isinstance(vals, list)
        and len(vals) == n
        and all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
            for v in vals
        )
    )


def open_session(listen: list[str], connect: list[str]) -> Any:
    """A zenoh peer session with these endpoints and no multicast scouting.

    Parameters
    ----------
    listen, connect : list of str
        Endpoints such as ``tcp/127.0.0.1:7447``.

    Returns
    -------
    zenoh.Session

    Raises
    ------
    ValueError
        If zenoh refuses the configuration or an endpoint (one sentence).
    """
    import zenoh

    conf = zenoh.Config()
    try:
        conf.insert_json5("mode", json.dumps("peer"))
        conf.insert_json5("scouting/multicast/enabled", "false")
        conf.insert_json5("listen/endpoints", json.dumps(list(listen)))
        conf.insert_json5("connect/endpoints", json.dumps(list(connect)))
        return zenoh.open(conf)
    except zenoh.ZError as exc:
        raise ValueError(f"zenoh refused the endpoints {listen + connect}: {exc}") from None


class ZenohBus:
    """An :class:`~ground.station.loop.Output` on zenoh, with the command subscriber and the
    config queryable (module docstring).

    Parameters
    ----------
    session : zenoh.Session
        An open session (:func:`open_session`).
    node_name : str
        ``<node>`` of the key expressions.
    config : dict
        What ``wnc/<node>/config`` answers (JSON-able).
    commands : deque
        Where accepted commands go (the station loop takes them after a tick).
    n_omega : int
        Number of external command channels.
    """

    def __init__(
        self,
        session: Any,
        node_name: str,
        config: dict[str, Any],
        commands: deque[dict[str, Any]],
        n_omega: int,
    ) -> None:
        self._session = session
        base = f"wnc/{node_name}"
        self._telemetry = session.declare_publisher(f"{base}/telemetry")
        self._events = session.declare_publisher(f"{base}/events")
        self._config = json.dumps(config, allow_nan=False)
        self._commands = commands
        self._n_omega = n_omega

        def on_command(sample: Any) -> None:
            commands.append(check_command(sample.payload.to_bytes(), n_omega))

        def on_query(query: Any) -> None:
            query.reply(f"{base}/config", self._config)

        self._sub = session.declare_subscriber(f"{base}/command", on_command)
        self._queryable = session.declare_queryable(f"{base}/config", on_query)

    def telemetry(self, msg: dict[str, Any]) -> None:
        """Publish one telemetry message.

        Parameters
        ----------
        msg : dict
            Strict-JSON-able telemetry.
        """
        self._telemetry.put(json.dumps(msg, allow_nan=False))

    def event(self, msg: dict[str, Any]) -> None:
        """Publish one event.

        Parameters
        ----------
        msg : dict
            The event.
        """
        self._events.put(json.dumps(msg, allow_nan=False))

    def close(self) -> None:
        """Undeclare everything and close the session (idempotent)."""
        if self._session is None:
            return
        for entity in (self._sub, self._queryable, self._telemetry, self._events):
            entity.undeclare()
        self._session.close()
        self._session = None
