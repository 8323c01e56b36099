"""Supervision of the measurement link (plant → station): lock, loss, recovery, rejections.

The station learns about the link only from what the C receiver releases and counts
(:mod:`ground.protocol.core`): a *complete* release is a cycle whose every value slot arrived.
The link is *lost* when no complete cycle was released for ``loss_cycles`` cycles (the plant-side
firmware goes to its safe values after ``safe_after_cycles`` command cycles without a complete
one, the same rule in the other direction); it *recovers* at the next complete release. Counters
that only grow (rejected frames, resynchronizations, incomplete cycles) raise an event when they
move, at most once per ``event_interval_s`` each, so that a radio sending garbage produces a
steady trickle of events rather than one per byte.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

__all__ = ["LinkState", "LinkSupervisor", "rejected_frames"]

#: Decoder and receiver counters that count frames or bytes the station threw away.
_REJECT_KEYS = (
    "dec_bad_crc",
    "dec_bad_length",
    "dec_unknown_id",
    "dec_slot_out_of_range",
    "dec_bad_incompat",
    "dec_bad_signature",
    "bad_slot",
    "wrong_link",
)


def rejected_frames(counters: dict[str, int]) -> int:
    """Frames the decoder or receiver rejected, from :meth:`GroundNode.counters`.

    Parameters
    ----------
    counters : dict
        Receiver counters and decoder counters (``dec_`` prefix).

    Returns
    -------
    int
        Sum of the rejection counters (bad CRC, length, id, slot, incompatible flags,
        signature, wrong link id).

    Examples
    --------
    >>> rejected_frames({"dec_bad_crc": 2, "bad_slot": 1, "released": 9})
    3
    """
    return sum(int(counters.get(k, 0)) for k in _REJECT_KEYS)


@dataclass
class LinkState:
    """What the supervisor knows at an instant (JSON-able through :meth:`to_json`).

    Attributes
    ----------
    state : str
        ``"waiting"`` (no complete cycle yet), ``"up"`` or ``"lost"``.
    complete, incomplete : int
        Released cycles with all values / with a missing value.
    resyncs, rejected : int
        Receiver re-locks; rejected frames (:func:`rejected_frames`).
    discarded_bytes : int
        Bytes outside any frame (the decoder hunting for a start byte).
    losses : int
        Link-loss events so far.
    """

    state: str = "waiting"
    complete: int = 0
    incomplete: int = 0
    resyncs: int = 0
    rejected: int = 0
    discarded_bytes: int = 0
    losses: int = 0

    def to_json(self) -> dict[str, Any]:
        """Plain dictionary."""
        return dict(self.__dict__)


@dataclass
class LinkSupervisor:
    """Link-quality state machine (see module docstring).

    Parameters
    ----------
    cycle_s : float
        Measurement-link cycle ``(n_s+1)·T_s``, s.
    loss_cycles : int
        Cycles without a complete release that make a link loss (>= 1).
    start_grace_s : float
        Time after the start within which the first complete cycle is expected, s.
    event_interval_s : float
        Shortest interval between two events of the same counter, s.
    link : LinkState
        The state (starts ``waiting``).
    """

    cycle_s: float
    loss_cycles: int
    start_grace_s: float
    event_interval_s: float = 1.0
    link: LinkState = field(default_factory=LinkState)
    _last_complete_s: float = field(default=-math.inf, init=False, repr=False)
    _warned_not_up: bool = field(default=False, init=False, repr=False)
    _last_event_s: dict[str, float] = field(default_factory=dict, init=False, repr=False)
    _reported: dict[str, int] = field(default_factory=dict, init=False, repr=False)

    def on_release(self, t_s: float, complete: bool) -> list[dict[str, Any]]:
        """A cycle was released at ``t_s``; return the events it causes.

        Parameters
        ----------
        t_s : float
            Station time of the release, s.
        complete : bool
            Every value slot of the cycle arrived.

        Returns
        -------
        list of dict
            ``link_up`` (first complete cycle) or ``link_recovered`` (after a loss).
        """
        if not complete:
            self.link.incomplete += 1
            return []
        self.link.complete += 1
        self._last_complete_s = t_s
        if self.link.state == "up":
            return []
        kind = "link_recovered" if self.link.state == "lost" else "link_up"
        self.link.state = "up"
        return [_event(t_s, kind, "measurement link up: complete cycles arrive")]

    def check(self, t_s: float) -> list[dict[str, Any]]:
        """Time-driven checks at ``t_s`` (call every tick): loss, and no link at start.

        Parameters
        ----------
        t_s : float
            Station time, s.

        Returns
        -------
        list of dict
            ``link_lost`` or ``link_not_up`` events.
        """
        limit = self.loss_cycles * self.cycle_s
        if self.link.state == "up" and t_s - self._last_complete_s > limit:
            self.link.state = "lost"
            self.link.losses += 1
            return [
                _event(
                    t_s,
                    "link_lost",
                    f"no complete measurement cycle for {self.loss_cycles} cycles "
                    f"({limit * 1e3:.0f} ms): commands are computed on held values",
                )
            ]
        if self.link.state == "waiting" and not self._warned_not_up and t_s > self.start_grace_s:
            self._warned_not_up = True
            return [
                _event(
                    t_s,
                    "link_not_up",
                    f"no complete measurement cycle within {self.start_grace_s:.1f} s of the "
                    "start: is the plant side running and the radio connected?",
                )
            ]
        return []

    def on_counters(self, t_s: float, counters: dict[str, int]) -> list[dict[str, Any]]:
        """Receiver and decoder counters read at ``t_s``; events for those that moved.

        Parameters
        ----------
        t_s : float
            Station time, s.
        counters : dict
            :meth:`ground.node.ground_node.GroundNode.counters`.

        Returns
        -------
        list of dict
            ``rejected_frames``, ``resync`` or ``incomplete_cycles`` events (rate-limited).
        """
        link = self.link
        link.rejected = rejected_frames(counters)
        link.resyncs = int(counters.get("resyncs", 0))
        link.discarded_bytes = int(counters.get("dec_bytes_discarded", 0))
        out = []
        for key, value, what in (
            ("rejected_frames", link.rejected, "frames rejected (bad CRC, length, id or slot)"),
            ("resync", link.resyncs, "receiver re-locks on the transmitter's cycle"),
            ("incomplete_cycles", link.incomplete, "cycles released with a missing value"),
            ("discarded_bytes", link.discarded_bytes, "bytes outside any frame (garbage)"),
        ):
            before = self._reported.get(key, 0)
            if value > before and t_s - self._last_event_s.get(key, -math.inf) >= (
                self.event_interval_s
            ):
                self._reported[key] = value
                self._last_event_s[key] = t_s
                out.append(_event(t_s, key, f"{value} {what} so far (+{value - before})"))
        return out


def _event(t_s: float, kind: str, message: str) -> dict[str, Any]:
    return {"t_s": round(t_s, 6), "event": kind, "message": message}
