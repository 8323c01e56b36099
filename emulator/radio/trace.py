"""Per-frame traces of the radio MAC, and their export to numpy / CSV.

A :class:`FrameTrace` is created when a frame is queued at its source MAC and filled as the
frame goes through CSMA-CA, transmissions, ACKs and delivery. Times are simulation seconds.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = [
    "ACK_OUTCOMES",
    "MAC_STATUSES",
    "RX_OUTCOMES",
    "TRACE_DTYPE",
    "Delivery",
    "FrameTrace",
    "trace_to_array",
    "trace_to_csv",
]

#: Outcome of one transmission at the receiver. ``not_locked``: the receiver was locked on
#: another frame when this one began (or lost its lock to a stronger late frame, if capture is
#: enabled), so this one was only interference.
RX_OUTCOMES = ("ok", "below_sensitivity", "half_duplex", "not_locked", "bit_errors", "burst_loss")
#: Outcome of one attempt at the sender (``not_requested``: a frame sent without ACK request).
ACK_OUTCOMES = ("acked", "no_ack", "ack_lost", "not_requested")
#: Final MAC status of a frame (``sent``: transmitted once without ACK request).
MAC_STATUSES = ("pending", "acked", "no_ack", "channel_access_failure", "sent")


@dataclass(frozen=True, slots=True)
class Delivery:
    """A frame handed to the destination's upper layer.

    Attributes
    ----------
    t_s : float
        Delivery time (end of the frame's last bit, plus any added jitter), s.
    src, dst : str
        Source and destination node names.
    payload : bytes
        The payload given to :meth:`RadioNetwork.send`.
    frame_id : int
        Id returned by :meth:`RadioNetwork.send`.
    """

    t_s: float
    src: str
    dst: str
    payload: bytes
    frame_id: int


@dataclass(slots=True)
class FrameTrace:
    """Life of one frame at the MAC (queued, CSMA-CA, attempts, ACKs, delivery).

    Attributes
    ----------
    frame_id : int
    src, dst : str
    payload_bytes, psdu_bytes : int
    t_enqueue_s : float
        Time :meth:`RadioNetwork.send` queued it.
    ack_request : bool
        Whether the frame asks for an ACK (and is retried without one).
    t_mac_start_s : float
        Time it left the queue and CSMA-CA started (``nan`` while queued): at the earliest one
        interframe spacing after the previous frame's exchange.
    backoff_units, backoff_exponents : list[int]
        Every random backoff drawn (in aUnitBackoffPeriod) and the BE it was drawn with.
    t_cca_s, cca_busy : list
        End time and outcome (``True`` = busy) of every CCA.
    t_tx_start_s, t_tx_end_s, rx_outcome, ack_outcome : list
        Per transmission attempt: times, outcome at the receiver (:data:`RX_OUTCOMES`),
        outcome at the sender (:data:`ACK_OUTCOMES`).
    mac_status : str
        One of :data:`MAC_STATUSES`.
    t_done_s : float
        Time the MAC released the frame (ACK received, last timeout, access failure, or the
        end of a frame sent without ACK request); the next frame waits the IFS after it.
    t_delivery_s : float
        Time of delivery at the destination (``nan`` if never delivered).
    n_duplicates : int
        Retransmissions received again after delivery (rejected by sequence number).
    """

    frame_id: int
    src: str
    dst: str
    payload_bytes: int
    psdu_bytes: int
    t_enqueue_s: float
    ack_request: bool = True
    t_mac_start_s: float = math.nan
    backoff_units: list[int] = field(default_factory=list)
    backoff_exponents: list[int] = field(default_factory=list)
    t_cca_s: list[float] = field(default_factory=list)
    cca_busy: list[bool] = field(default_factory=list)
    t_tx_start_s: list[float] = field(default_factory=list)
    t_tx_end_s: list[float] = field(default_factory=list)
    rx_outcome: list[str] = field(default_factory=list)
    ack_outcome: list[str] = field(default_factory=list)
    mac_status: str = "pending"
    t_done_s: float = math.nan
    t_delivery_s: float = math.nan
    n_duplicates: int = 0

    @property
    def delivered(self) -> bool:
        """``True`` once the destination received the frame."""
        return not math.isnan(self.t_delivery_s)

    @property
    def n_attempts(self) -> int:
        """Number of transmissions of the frame."""
        return len(self.t_tx_start_s)

    @property
    def delay_s(self) -> float:
        """Delivery time minus enqueue time (``nan`` if not delivered)."""
        return self.t_delivery_s - self.t_enqueue_s


TRACE_DTYPE = np.dtype(
    [
        ("frame_id", "i8"),
        ("src", "U32"),
        ("dst", "U32"),
        ("payload_bytes", "i4"),
        ("psdu_bytes", "i4"),
        ("t_enqueue_s", "f8"),
        ("ack_request", "?"),
        ("t_mac_start_s", "f8"),
        ("t_first_tx_s", "f8"),
        ("t_last_tx_end_s", "f8"),
        ("n_attempts", "i4"),
        ("n_cca", "i4"),
        ("n_cca_busy", "i4"),
        ("n_backoff_units", "i4"),
        ("mac_status", "U24"),
        ("delivered", "?"),
        ("t_delivery_s", "f8"),
        ("delay_s", "f8"),
        ("t_done_s", "f8"),
        ("n_duplicates", "i4"),
    ]
)


def trace_to_array(traces: Sequence[FrameTrace]) -> np.ndarray:
    """One row per frame in a structured array of dtype :data:`TRACE_DTYPE`.

    Parameters
    ----------
    traces : sequence of FrameTrace
        The frames, in the order of the rows.

    Returns
    -------
    numpy.ndarray
        Structured array of shape ``(len(traces),)``; per-attempt lists are summarised (first
        transmission start, last transmission end, counts, total backoff units).

    Examples
    --------
    >>> tr = FrameTrace(frame_id=0, src="a", dst="b", payload_bytes=30, psdu_bytes=41,
    ...                 t_enqueue_s=0.0)
    >>> row = trace_to_array([tr])[0]
    >>> str(row["mac_status"]), bool(row["delivered"]), int(row["n_attempts"])
    ('pending', False, 0)
    """
    out = np.zeros(len(traces), dtype=TRACE_DTYPE)
    for i, tr in enumerate(traces):
        out[i] = (
            tr.frame_id,
            tr.src,
            tr.dst,
            tr.payload_bytes,
            tr.psdu_bytes,
            tr.t_enqueue_s,
            tr.ack_request,
            tr.t_mac_start_s,
            tr.t_tx_start_s[0] if tr.t_tx_start_s else math.nan,
            tr.t_tx_end_s[-1] if tr.t_tx_end_s else math.nan,
            tr.n_attempts,
            len(tr.cca_busy),
            sum(tr.cca_busy),
            sum(tr.backoff_units),
            tr.mac_status,
            tr.delivered,
            tr.t_delivery_s,
            tr.delay_s,
            tr.t_done_s,
            tr.n_duplicates,
        )
    return out


def trace_to_csv(traces: Iterable[FrameTrace], path: Path) -> None:
    """Write the traces as CSV: the :data:`TRACE_DTYPE` columns plus per-attempt lists.

    List columns (``t_tx_start_s``, ``rx_outcome``, ``ack_outcome``, ``cca_busy``,
    ``backoff_units``) are ``;``-separated inside one cell.

    Parameters
    ----------
    traces : iterable of FrameTrace
        The frames, one CSV row each after the header row.
    path : pathlib.Path
        File to write (overwritten).
    """
    traces = list(traces)
    arr = trace_to_array(traces)
    names = list(TRACE_DTYPE.names or ())
    extra = ["t_tx_start_s", "rx_outcome", "ack_outcome", "cca_busy", "backoff_units"]
    with Path(path).open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(names + extra)
        for row, tr in zip(arr, traces, strict=True):
            lists = [
                ";".join(f"{t:.9f}" for t in tr.t_tx_start_s),
                ";".join(tr.rx_outcome),
                ";".join(tr.ack_outcome),
                ";".join("1" if b else "0" for b in tr.cca_busy),
                ";".join(str(b) for b in tr.backoff_units),
            ]
            writer.writerow([row[n].item() for n in names] + lists)
