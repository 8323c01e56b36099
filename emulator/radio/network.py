"""Event-driven model of one IEEE 802.15.4 network (2.4 GHz O-QPSK, 250 kbit/s).

One :class:`RadioNetwork` models one radio channel shared by its nodes; the thesis uses two
(sensors → controller and controller → actuators, §3.2.6), i.e. two instances.

Time-stepping contract (for the co-simulation engine)
-----------------------------------------------------
The network owns a private event queue and a clock ``now_s``. The engine interleaves it with its
own fixed-step events like this, deterministically::

    net.send(t_s, "crane", "ground", frame_bytes)   # t_s >= net.now_s; queued at the MAC of src
    for d in net.advance(t_next_s):                  # runs every radio event with time <= t_next_s
        handle(d.t_s, d.dst, d.payload)              # deliveries in time order, d.t_s <= t_next_s

``advance`` never runs an event later than its argument, so a frame sent at ``t`` after the
engine called ``advance(t)`` is handled exactly as if it had been queued before. Events at equal
times run in the order they were scheduled. :meth:`RadioNetwork.next_event_time` gives the time
of the next radio event for engines that prefer to jump from event to event.

MAC (IEEE 802.15.4-2006 §7.5.1.4, unslotted CSMA-CA, non-beacon mode)
---------------------------------------------------------------------
Each node has a FIFO queue; a frame waits while the previous one is in CSMA-CA, waiting for its
ACK, or in the interframe spacing (IFS, §7.5.1.3) that follows it: SIFS (12 symbols, 192 µs) if
the previous MPDU was at most aMaxSIFSFrameSize = 18 B long, else LIFS (40 symbols, 640 µs),
counted from the end of its ACK, or of the frame itself when no ACK was requested (``send(...,
ack_request=False)``) or none came (the ACK wait already exceeds LIFS then). The next frame's
CSMA-CA starts when the IFS is over, as in ns-3's ``m_ifsEvent``.
Per attempt: NB = 0, BE = macMinBE; wait ``U{0 .. 2^BE - 1}`` backoff periods; CCA over
8 symbols (busy if any other transmission overlapping the CCA window arrives above
``cca_threshold_dbm``, or the node itself is transmitting); busy → NB += 1,
BE = min(BE + 1, macMaxBE), channel-access failure after macMaxCSMABackoffs + 1 busy CCAs (the
frame is dropped, as the standard reports CHANNEL_ACCESS_FAILURE without retrying); idle →
turnaround (12 symbols), then the frame is on the air for ``(6 + PSDU) · 8 / 250 kbit/s``. If the
destination decodes it, it answers after a turnaround with an 11-byte ACK (on the air, so it can
collide and be sensed). The sender waits up to macAckWaitDuration (54 symbols = 0.864 ms) after
its last bit; without a decoded ACK it retries, repeating the whole CSMA-CA, at most
macMaxFrameRetries times. The receiver delivers a frame once (duplicates from lost ACKs are
counted and rejected by sequence number).

Reception: one frame at a time per receiver (preamble lock)
-----------------------------------------------------------
At the first bit of every 802.15.4 transmission (data or ACK), each other node that is listening
locks on it if it arrives above the sensitivity and the node is not already locked on a frame
still on the air. A node does not listen from the instant it decides to transmit (CCA idle, or
the decision to ACK) to one turnaround after its own last bit (TX-to-RX switch); deciding to
transmit drops its lock. A receiver decodes only the frame it is locked on; every other frame
overlapping it is interference to its SINR (a frame that started while the receiver was locked
elsewhere is lost as ``not_locked``, as ns-3 drops a frame that arrives while it is receiving),
so two overlapping frames never both reach the same receiver and it never sends two overlapping
ACKs. Equal start times lock on the transmission scheduled first. Capture by a stronger late
frame is off by default (``capture_threshold_db = inf``); with a finite threshold, a frame that
arrives at least that much stronger than the locked one takes the lock over (the first is then
``not_locked``): a re-synchronisation on a later preamble, which some transceivers do and the
standard does not require. Interferer bursts (:meth:`RadioNetwork.add_interferer`) are never
locked on.

A locked frame is then lost if the receiver itself transmitted during it (half duplex), with the
PER over the whole PPDU (SHR + PHR + PSDU, see :mod:`emulator.radio.phy`) integrated chunk by
chunk: the interference changes at every start and end of an overlapping transmission, and each
chunk's bits see the BER of its own SINR, ``PER = 1 - prod (1 - BER_i)^(bits_i)`` (the ns-3
approach). When enabled, the Gilbert-Elliott chain of the link (data frames only, stepped per
transmission) and the time-based channel of the network (every frame, ACKs included: lost with
``ge_time_loss_bad`` if it overlaps a bad period) add burst losses. Propagation delay (0.1 µs at
30 m) is neglected. A node can receive while it is in backoff; conflicts between its own CSMA-CA
and the ACKs it must send are not arbitrated (its own transmission makes its CCA busy).

Adding a node from outside
--------------------------
Everything a node needs is public: :meth:`RadioNetwork.add_node` (position, power),
:meth:`RadioNetwork.send` (any 802.15.4 source and destination, with or without ACK request),
:meth:`RadioNetwork.add_interferer` (non-802.15.4 bursts), :meth:`RadioNetwork.advance` and the
per-frame :attr:`RadioNetwork.traces`. A frame sent by such a node goes through the same
CSMA-CA, IFS, lock and SINR rules as every other frame.

Randomness
----------
``numpy.random.SeedSequence(rng_seed)`` is split into independent streams for backoffs, channel
losses, interferers, jitter and the time-based channel's timeline, so enabling one feature does
not change the draws of another.
Same seed, same calls → same trace, bit for bit.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from heapq import heappop, heappush
from itertools import chain, pairwise
from typing import cast

import numpy as np

from emulator.radio.impairments import GilbertElliott, TimeGilbertElliott
from emulator.radio.params import RadioParams
from emulator.radio.phy import (
    ber_oqpsk,
    dbm_to_mw,
    noise_floor_dbm,
    packet_error_rate,
    path_loss_db,
)
from emulator.radio.trace import Delivery, FrameTrace, trace_to_array

__all__ = ["RadioNetwork"]

# Event kinds (ints: cheap to compare; ties are broken by the insertion counter, never by kind).
_EV_ENQUEUE = 0
_EV_CCA = 1
_EV_TX_END = 2
_EV_ACK_END = 3
_EV_TIMEOUT = 4
_EV_DELIVER = 5
_EV_INTERFERER = 6
_EV_RX_START = 7
_EV_IFS_END = 8

_RNG_BATCH = 4096
# Fixed-step engines compute times as i * step or t + step, which differ by a few ulps: a send
# up to 1 ns (1/16000 of a symbol) before ``now_s`` is taken as sent at ``now_s``.
_TIME_EPS_S = 1e-9
_N_STREAMS = 5  # mac, channel, interferer, jitter, time-based channel (spawned by index)


def _uniforms(seed: np.random.SeedSequence) -> Callable[[], float]:
    """Uniform [0, 1) draws from a numpy Generator, fetched in batches (scalar draws are slow).

    The draws are the batches' values in order; the returned callable is the ``__next__`` of a
    chained iterator over them, so a draw costs no Python-level call (the radio draws two to
    three per frame).
    """
    rng = np.random.Generator(np.random.PCG64(seed))

    def batches() -> Iterator[list[float]]:
        while True:
            yield rng.random(_RNG_BATCH).tolist()

    return chain.from_iterable(batches()).__next__


class _Tx:
    """One transmission on the channel (data frame, ACK or interferer burst)."""

    __slots__ = ("locked", "src", "t_end", "t_start")

    def __init__(self, src: int, t_start: float, t_end: float) -> None:
        self.src = src
        self.t_start = t_start
        self.t_end = t_end
        self.locked: set[int] = set()  # indices of the nodes whose receiver is locked on it


class _Node:
    __slots__ = (
        "attempt",
        "be",
        "burst_s",
        "deaf_until",
        "duty_cycle",
        "frame",
        "ifs_until",
        "index",
        "interferer",
        "name",
        "nb",
        "position_m",
        "queue",
        "reaction_s",
        "rx_lock",
        "t_off_s",
        "t_on_s",
        "tx_power_dbm",
        "victims",
    )

    def __init__(
        self, name: str, index: int, position_m: tuple[float, float], tx_power_dbm: float
    ) -> None:
        self.name = name
        self.index = index
        self.position_m = position_m
        self.tx_power_dbm = tx_power_dbm
        self.interferer = False
        self.duty_cycle = 0.0
        self.burst_s = 0.0
        self.queue: deque[FrameTrace] = deque()
        self.frame: FrameTrace | None = None
        self.nb = 0
        self.be = 0
        self.attempt = 0
        self.deaf_until = -math.inf  # not listening before this time (own TX + turnaround)
        self.ifs_until = -math.inf  # no CSMA-CA before this time (IFS after the last frame)
        self.rx_lock: _Tx | None = None  # frame the receiver is locked on
        self.t_on_s = -math.inf  # interferer / jammer: active in [t_on_s, t_off_s)
        self.t_off_s = math.inf
        self.reaction_s = 0.0  # reactive jammer: delay from a frame's first bit to its burst
        self.victims: frozenset[int] | None = None  # reactive jammer: senders it reacts to


class RadioNetwork:
    """One 802.15.4 channel with its nodes, MAC queues and per-frame traces.

    Parameters
    ----------
    params : RadioParams
        PHY/MAC/link-budget parameters (e.g. :func:`~emulator.radio.params.load_radio_params`).
    rng_seed : int
        Seed of every random draw of this network.

    Examples
    --------
    >>> from emulator.radio.params import load_radio_params
    >>> net = RadioNetwork(load_radio_params(), rng_seed=1)
    >>> net.add_node("crane", 0.0)
    >>> net.add_node("ground", 10.0)
    >>> fid = net.send(0.0, "crane", "ground", b"x" * 20)
    >>> [d.frame_id for d in net.advance(0.01)]
    [0]
    """

    def __init__(self, params: RadioParams, rng_seed: int) -> None:
        self.params = params
        streams = np.random.SeedSequence(rng_seed).spawn(_N_STREAMS)
        self._u_mac, self._u_chan, self._u_intf, self._u_jit, self._u_tge = (
            _uniforms(s) for s in streams
        )
        self._nodes: list[_Node] = []
        self._by_name: dict[str, _Node] = {}
        self._events: list[tuple[float, int, int, int, object]] = []
        self._seq = 0
        self._now = 0.0
        self._started = False
        self._traces: list[FrameTrace] = []
        self._out: list[Delivery] = []
        self._payloads: list[bytes] = []
        self._dst_index: list[int] = []  # per frame id: index of its destination node
        self._txs: deque[_Tx] = deque()
        self._max_dur = 0.0
        self._rx_dbm: list[list[float]] = []
        self._rx_mw: list[list[float]] = []
        self._noise_mw = float(dbm_to_mw(noise_floor_dbm(params)))
        self._cca_mw = float(dbm_to_mw(params.cca_threshold_dbm))
        self._per_cache: dict[tuple[int, int, int], float] = {}
        self._psdu_of: dict[int, int] = {}  # payload length -> params.psdu_bytes(length)
        self._ge: dict[tuple[int, int], GilbertElliott] = {}
        self._ge_on = params.ge_p_good_to_bad > 0.0 or params.ge_loss_good > 0.0
        self._tge: TimeGilbertElliott | None = None  # created at start (needs the start time)
        self._reactive: list[_Node] = []  # reactive jammers (add_reactive_jammer)

    # ------------------------------------------------------------------ set-up
    def add_node(
        self,
        name: str,
        position_m: float | Sequence[float],
        tx_power_dbm: float | None = None,
    ) -> None:
        """Add an 802.15.4 node (must precede the first :meth:`send` / :meth:`advance`).

        Parameters
        ----------
        name : str
            Unique node name.
        position_m : float or (float, float)
            Position on a line, or in a plane, m.
        tx_power_dbm : float, optional
            Transmit power; default ``params.tx_power_dbm``.
        """
        if self._started:
            raise RuntimeError("nodes must be added before the network starts")
        if name in self._by_name:
            raise ValueError(f"duplicate node name {name!r}")
        scalar = np.isscalar(position_m)
        pos = (
            (float(cast(float, position_m)), 0.0)
            if scalar
            else tuple(cast(Sequence[float], position_m))
        )
        if len(pos) != 2:
            raise ValueError("position_m must be a float or an (x, y) pair")
        power = self.params.tx_power_dbm if tx_power_dbm is None else float(tx_power_dbm)
        node = _Node(name, len(self._nodes), (float(pos[0]), float(pos[1])), power)
        self._nodes.append(node)
        self._by_name[name] = node

    def add_interferer(
        self,
        name: str,
        position_m: float | Sequence[float],
        duty_cycle: float,
        burst_s: float,
        tx_power_dbm: float | None = None,
        *,
        t_on_s: float = -math.inf,
        t_off_s: float = math.inf,
    ) -> None:
        """Add a non-802.15.4 interferer: bursts of ``burst_s``, exponential idle gaps.

        The idle gaps have mean ``burst_s (1 - d) / d`` so that the long-run fraction of time on
        the air is ``d = duty_cycle``; the process starts in its stationary state. The interferer
        does not sense the channel and does not receive. A CCA window of length ``w`` that
        starts at a random time is busy with probability ``d + (1 - d)(1 - exp(-w / gap))``
        (if the burst arrives above the CCA threshold).

        Parameters
        ----------
        name : str
        position_m : float or (float, float)
        duty_cycle : float
            In (0, 1].
        burst_s : float
            Burst length, s (> 0).
        tx_power_dbm : float, optional
            Default ``params.tx_power_dbm``.
        t_on_s, t_off_s : float, optional
            Active only in ``[t_on_s, t_off_s)`` (a jammer switched on and off; default always):
            the first burst starts at ``t_on_s`` (or in the stationary state if the network
            starts later), the last one is cut at ``t_off_s``. ``duty_cycle = 1`` is a
            continuous jammer.
        """
        if not 0.0 < duty_cycle <= 1.0 or burst_s <= 0.0:
            raise ValueError("need 0 < duty_cycle <= 1 and burst_s > 0")
        if not t_on_s < t_off_s:
            raise ValueError("need t_on_s < t_off_s")
        self.add_node(name, position_m, tx_power_dbm)
        node = self._by_name[name]
        node.interferer = True
        node.duty_cycle = float(duty_cycle)
        node.burst_s = float(burst_s)
        node.t_on_s, node.t_off_s = float(t_on_s), float(t_off_s)

    def add_reactive_jammer(
        self,
        name: str,
        position_m: float | Sequence[float],
        t_on_s: float,
        t_off_s: float,
        *,
        reaction_s: float = 128e-6,
        victims: Sequence[str] | None = None,
        tx_power_dbm: float | None = None,
    ) -> None:
        """Add a reactive jammer: it senses the first bit of a frame and covers the rest of it.

        From ``reaction_s`` after the first bit of every 802.15.4 transmission (data or ACK)
        that a node in ``victims`` starts while the jammer is active (``[t_on_s, t_off_s)``),
        the jammer sends a non-802.15.4 burst until that transmission's last bit (the frame
        then sees it as interference, chunk by chunk, in its SINR). It does not sense the
        channel, is never locked on, and its own bursts do not trigger it. Sensing is assumed
        perfect (every frame of a victim, whatever the distance): an upper bound on what such a
        jammer achieves.

        Parameters
        ----------
        name : str
        position_m : float or (float, float)
        t_on_s, t_off_s : float
            Active interval, s.
        reaction_s : float
            From the frame's first bit to the burst, s (default 128 µs: the 4-symbol preamble
            plus 4 symbols of decision).
        victims : sequence of str, optional
            Senders it reacts to (default: every 802.15.4 node).
        tx_power_dbm : float, optional
            Default ``params.tx_power_dbm``.
        """
        if not t_on_s < t_off_s or reaction_s < 0.0:
            raise ValueError("need t_on_s < t_off_s and reaction_s >= 0")
        self.add_node(name, position_m, tx_power_dbm)
        node = self._by_name[name]
        node.interferer = True
        node.t_on_s, node.t_off_s = float(t_on_s), float(t_off_s)
        node.reaction_s = float(reaction_s)
        if victims is not None:
            try:
                node.victims = frozenset(self._by_name[v].index for v in victims)
            except KeyError as exc:
                raise ValueError(f"unknown victim node {exc.args[0]!r}") from None
        self._reactive.append(node)

    # ------------------------------------------------------------------ public API
    @property
    def now_s(self) -> float:
        """Time up to which the network has been advanced, s."""
        return self._now

    @property
    def node_names(self) -> list[str]:
        """Names of all nodes (802.15.4 nodes and interferers), in insertion order."""
        return [n.name for n in self._nodes]

    @property
    def traces(self) -> list[FrameTrace]:
        """Trace of every frame sent so far, indexed by frame id (live objects)."""
        return self._traces

    def trace_array(self) -> np.ndarray:
        """The traces as a structured array (:func:`~emulator.radio.trace.trace_to_array`)."""
        return trace_to_array(self._traces)

    def distance_m(self, a: str, b: str) -> float:
        """Distance between two nodes, m.

        Parameters
        ----------
        a, b : str
            Node names (:meth:`add_node`).

        Returns
        -------
        float
            Euclidean distance of their positions, in m.

        Raises
        ------
        KeyError
            If a name is not a node of the network.
        """
        pa, pb = self._by_name[a].position_m, self._by_name[b].position_m
        return math.hypot(pa[0] - pb[0], pa[1] - pb[1])

    def send(
        self, t_s: float, src: str, dst: str, payload: bytes, *, ack_request: bool = True
    ) -> int:
        """Queue ``payload`` at the MAC of ``src`` at time ``t_s``, for ``dst``.

        Parameters
        ----------
        t_s : float
            Enqueue time, ``>= now_s`` (up to 1 ns earlier is rounded up to ``now_s``).
        src, dst : str
            Names of two different 802.15.4 nodes.
        payload : bytes
            MAC payload, at most ``params.max_payload_bytes``.
        ack_request : bool
            Ask for an ACK (default, with retries); ``False`` sends once, without ACK or retry,
            and the IFS follows the frame itself.

        Returns
        -------
        int
            Frame id (index into :attr:`traces`, carried by the :class:`Delivery`).

        Raises
        ------
        ValueError
            On a time in the past, unknown nodes, an interferer as end point, or a payload too
            long for one frame.
        """
        if t_s < self._now - _TIME_EPS_S:
            raise ValueError(f"cannot send at {t_s} s: network already advanced to {self._now} s")
        t_s = max(float(t_s), self._now)
        try:
            s, d = self._by_name[src], self._by_name[dst]
        except KeyError as exc:
            raise ValueError(f"unknown node {exc.args[0]!r}") from None
        if s is d or s.interferer or d.interferer:
            raise ValueError("src and dst must be two different 802.15.4 nodes")
        psdu = self._psdu_of.get(len(payload))
        if psdu is None:  # (raises for a payload too long for one frame)
            psdu = self._psdu_of[len(payload)] = self.params.psdu_bytes(len(payload))
        if not self._started:
            self._start()
        frame = FrameTrace(len(self._traces), src, dst, len(payload), psdu, t_s, bool(ack_request))
        self._traces.append(frame)
        self._payloads.append(bytes(payload))
        self._dst_index.append(d.index)
        self._seq += 1  # = self._push(...), inlined on the per-frame path
        heappush(self._events, (t_s, self._seq, _EV_ENQUEUE, s.index, frame))
        return frame.frame_id

    def next_event_time(self) -> float:
        """Time of the next pending radio event (``inf`` if none)."""
        self._start()
        return self._events[0][0] if self._events else math.inf

    def advance(self, until_t_s: float) -> list[Delivery]:
        """Run every event with time ``<= until_t_s``; return the deliveries, in time order.

        ``advance(math.inf)`` drains a network without interferers (refused with one). Cost:
        linear in the number of events (three to four per transmission attempt).

        Parameters
        ----------
        until_t_s : float
            Simulation time to run to, in s (not before the current time).

        Returns
        -------
        list of Delivery
            Frames delivered since the previous call, up to ``until_t_s``, in time order.

        Raises
        ------
        ValueError
            If ``until_t_s`` is earlier than the current time, or infinite with an interferer.
        """
        if until_t_s < self._now:
            raise ValueError(f"cannot advance back to {until_t_s} s from {self._now} s")
        if math.isinf(until_t_s) and any(
            n.interferer and n.duty_cycle > 0.0 and math.isinf(n.t_off_s) for n in self._nodes
        ):
            raise ValueError("an interferer never stops: advance to a finite time")
        if not self._started:
            self._start()
        events = self._events
        if events and events[0][0] <= until_t_s:
            handlers, nodes = self._handlers, self._nodes
            while events and events[0][0] <= until_t_s:
                t, _, kind, node, obj = heappop(events)
                self._now = t
                handlers[kind](nodes[node], t, obj)
        self._now = until_t_s
        out, self._out = self._out, []
        return out

    # ------------------------------------------------------------------ internals: set-up
    def _start(self) -> None:
        if self._started:
            return
        self._started = True
        # Derived timings read by every event handler, fetched once (the parameters are frozen).
        p = self.params
        self._turnaround_s = p.turnaround_s
        self._cca_s = p.cca_s
        self._backoff_s = p.backoff_period_s
        self._ack_wait_s = p.ack_wait_s
        self._ack_airtime_s = p.ack_airtime_s
        self._ack_psdu_bytes = p.ack_psdu_bytes
        self._airtime_s: dict[int, float] = {}  # PSDU length -> p.frame_airtime_s(length)
        self._ifs_of: dict[int, float] = {}  # PSDU length -> p.ifs_s(length)
        self._min_be = p.mac_min_be
        self._handlers = (
            self._on_enqueue,
            self._on_cca,
            self._on_tx_end,
            self._on_ack_end,
            self._on_timeout,
            self._on_deliver,
            self._on_interferer,
            self._on_rx_start,
            self._on_ifs_end,
        )
        self._sensitivity_dbm = p.sensitivity_dbm
        self._capture_db = p.capture_threshold_db
        if p.ge_time_mean_good_s > 0.0:
            self._tge = TimeGilbertElliott(
                p.ge_time_mean_good_s,
                p.ge_time_mean_bad_s,
                p.ge_time_loss_good,
                p.ge_time_loss_bad,
                self._u_tge,
                t0_s=self._now,
            )
        n = len(self._nodes)
        self._rx_dbm = [[-math.inf] * n for _ in range(n)]
        self._rx_mw = [[0.0] * n for _ in range(n)]
        for a in self._nodes:
            for b in self._nodes:
                if a is not b:
                    loss = float(path_loss_db(self.distance_m(a.name, b.name), self.params))
                    self._rx_dbm[a.index][b.index] = a.tx_power_dbm - loss
                    self._rx_mw[a.index][b.index] = float(dbm_to_mw(a.tx_power_dbm - loss))
        for node in self._nodes:
            if node.interferer and node.duty_cycle > 0.0:
                self._start_interferer(node)

    def _push(self, t: float, kind: int, node: int, obj: object) -> None:
        self._seq += 1
        heappush(self._events, (t, self._seq, kind, node, obj))

    # ------------------------------------------------------------------ internals: channel
    def _register(self, src: int, t_start: float, t_end: float, lockable: bool = True) -> _Tx:
        """Put a transmission on the channel; receivers may lock on it at ``t_start``."""
        tx = _Tx(src, t_start, t_end)
        if t_end - t_start > self._max_dur:
            self._max_dur = t_end - t_start
        txs = self._txs
        horizon = self._now - 2.0 * self._max_dur - self._turnaround_s
        while txs and txs[0].t_end < horizon:
            txs.popleft()
        txs.append(tx)
        if self._tge is not None:
            self._tge.forget_before(horizon)
        if lockable:
            self._seq += 1  # = self._push(...), inlined on the per-frame path
            heappush(self._events, (t_start, self._seq, _EV_RX_START, src, tx))
        return tx

    def _on_rx_start(self, node: _Node, t: float, tx: object) -> None:
        """First bit of ``tx`` (sent by ``node``): every listening, unlocked node locks on it."""
        assert isinstance(tx, _Tx)
        for jam in self._reactive:
            if jam.t_on_s <= t < jam.t_off_s and (jam.victims is None or node.index in jam.victims):
                start = t + jam.reaction_s
                if start < tx.t_end:
                    self._register(jam.index, start, tx.t_end, lockable=False)
        rx_dbm, sens = self._rx_dbm[node.index], self._sensitivity_dbm
        for other in self._nodes:
            if other is node or other.interferer or other.deaf_until > t:
                continue
            p_dbm = rx_dbm[other.index]
            if p_dbm < sens:
                continue
            cur = other.rx_lock
            if cur is not None and cur.t_end > t:
                if p_dbm - self._rx_dbm[cur.src][other.index] < self._capture_db:
                    continue  # busy with an earlier frame: this one is interference
                cur.locked.discard(other.index)  # captured by the stronger late frame
            other.rx_lock = tx
            tx.locked.add(other.index)

    def _stop_listening(self, node: _Node, until_t: float) -> None:
        """``node`` decided to transmit: deaf until ``until_t``, its current lock dropped."""
        node.deaf_until = until_t
        if node.rx_lock is not None:
            node.rx_lock.locked.discard(node.index)
            node.rx_lock = None

    # Overlap scans: the transmissions with ``t_start < b`` and ``t_end > a`` are found by walking
    # the registered ones from the latest back to ``t_start < a - max duration - turnaround``
    # (none earlier can still overlap, as ``a >= now - max duration``). The scan is written out
    # in both users (no intermediate list: they run three times per frame).
    def _cca_busy(self, node: int, a: float, b: float) -> bool:
        """True if any transmission overlapping ``[a, b]`` is ``node``'s own or above CCA."""
        rx, cca = self._rx_mw, self._cca_mw
        stop = a - self._max_dur - self._turnaround_s
        for tx in reversed(self._txs):
            if tx.t_start < stop:
                break
            if tx.t_start < b and tx.t_end > a and (tx.src == node or rx[tx.src][node] >= cca):
                return True
        return False

    def _receive(self, tx: _Tx, dst: int, psdu_bytes: int, data: bool) -> str:
        """Outcome (one of RX_OUTCOMES) of ``tx`` at ``dst``; draws the random losses."""
        src = tx.src
        a, b = tx.t_start, tx.t_end
        u_per = self._u_chan()
        burst_lost = False
        if data and self._ge_on:
            burst_lost = self._ge_link(src, dst).step(self._u_chan(), self._u_chan())
        if self._tge is not None:
            burst_lost = self._tge.frame_lost(a, b, self._u_chan()) or burst_lost
        if self._rx_dbm[src][dst] < self._sensitivity_dbm:
            return "below_sensitivity"
        # The transmissions overlapping tx, latest first.
        overlapping: list[_Tx] = []
        stop = a - self._max_dur - self._turnaround_s
        for other in reversed(self._txs):
            if other.t_start < stop:
                break
            if other is tx or not (other.t_start < b and other.t_end > a):
                continue
            if other.src == dst:
                return "half_duplex"
            overlapping.append(other)
        if dst not in tx.locked:
            return "not_locked"
        if not overlapping:
            key = (src, dst, psdu_bytes)
            per = self._per_cache.get(key)
            if per is None:
                sinr = self._rx_mw[src][dst] / self._noise_mw
                ppdu_bytes = self.params.shr_phr_bytes + psdu_bytes
                per = float(packet_error_rate(ber_oqpsk(sinr, self.params), ppdu_bytes))
                self._per_cache[key] = per
        else:
            per = self._per_chunked(tx, dst, overlapping)
        if u_per < per:
            return "bit_errors"
        if burst_lost:
            return "burst_loss"
        return "ok"

    def _per_chunked(self, tx: _Tx, dst: int, overlapping: list[_Tx]) -> float:
        """PER of ``tx`` at ``dst`` over its PPDU, the interference constant within each chunk.

        The chunks are the pieces of ``[t_start, t_end]`` between the starts and ends of the
        overlapping transmissions; chunk ``i`` carries ``bit_rate * duration_i`` bits at
        ``SINR_i = S / (N + sum of the powers on the air during it)``.
        """
        a, b = tx.t_start, tx.t_end
        cuts = {a, b}
        for o in overlapping:
            if a < o.t_start < b:
                cuts.add(o.t_start)
            if a < o.t_end < b:
                cuts.add(o.t_end)
        rx = self._rx_mw
        sinr, bits = [], []
        for lo, hi in pairwise(sorted(cuts)):
            i_mw = sum(rx[o.src][dst] for o in overlapping if o.t_start < hi and o.t_end > lo)
            sinr.append(rx[tx.src][dst] / (self._noise_mw + i_mw))
            bits.append((hi - lo) * self.params.bit_rate_bps)
        ber = ber_oqpsk(np.array(sinr), self.params)
        return float(-np.expm1(np.dot(np.array(bits), np.log1p(-ber))))

    def _ge_link(self, src: int, dst: int) -> GilbertElliott:
        ge = self._ge.get((src, dst))
        if ge is None:
            p = self.params
            ge = GilbertElliott(
                p.ge_p_good_to_bad, p.ge_p_bad_to_good, p.ge_loss_good, p.ge_loss_bad
            )
            ge.start_stationary(self._u_chan())
            self._ge[(src, dst)] = ge
        return ge

    # ------------------------------------------------------------------ internals: MAC
    def _on_enqueue(self, node: _Node, t: float, frame: object) -> None:
        assert isinstance(frame, FrameTrace)
        node.queue.append(frame)
        if node.frame is None:
            if t >= node.ifs_until:
                self._next_frame(node, t)
            elif len(node.queue) == 1:  # first frame waiting for the IFS: wake it at its end
                self._push(node.ifs_until, _EV_IFS_END, node.index, None)

    def _on_ifs_end(self, node: _Node, t: float, _: object) -> None:
        if node.frame is None:
            self._next_frame(node, t)

    def _next_frame(self, node: _Node, t: float) -> None:
        if not node.queue:
            return
        frame = node.queue.popleft()
        frame.t_mac_start_s = t
        node.frame = frame
        node.attempt = 0
        node.nb = 0  # = self._begin_csma(node, t), inlined on the per-frame path
        node.be = self._min_be
        self._backoff(node, t)

    def _begin_csma(self, node: _Node, t: float) -> None:
        node.nb = 0
        node.be = self.params.mac_min_be
        self._backoff(node, t)

    def _backoff(self, node: _Node, t: float) -> None:
        frame = node.frame
        assert frame is not None
        units = int(self._u_mac() * (1 << node.be))
        frame.backoff_units.append(units)
        frame.backoff_exponents.append(node.be)
        self._seq += 1  # = self._push(...), inlined on the per-frame path
        heappush(
            self._events,
            (t + units * self._backoff_s + self._cca_s, self._seq, _EV_CCA, node.index, None),
        )

    def _on_cca(self, node: _Node, t: float, _: object) -> None:
        frame = node.frame
        assert frame is not None
        busy = self._cca_busy(node.index, t - self._cca_s, t)
        frame.t_cca_s.append(t)
        frame.cca_busy.append(busy)
        if busy:
            p = self.params
            node.nb += 1
            node.be = min(node.be + 1, p.mac_max_be)
            if node.nb > p.mac_max_csma_backoffs:
                frame.mac_status = "channel_access_failure"
                self._finish(node, t)
            else:
                self._backoff(node, t)
            return
        t_start = t + self._turnaround_s
        airtime = self._airtime_s.get(frame.psdu_bytes)
        if airtime is None:
            airtime = self._airtime_s[frame.psdu_bytes] = self.params.frame_airtime_s(
                frame.psdu_bytes
            )
        tx = self._register(node.index, t_start, t_start + airtime)
        self._stop_listening(node, tx.t_end + self._turnaround_s)
        frame.t_tx_start_s.append(t_start)
        self._seq += 1  # = self._push(...), inlined on the per-frame path
        heappush(self._events, (tx.t_end, self._seq, _EV_TX_END, node.index, tx))

    def _on_tx_end(self, node: _Node, t: float, tx: object) -> None:
        assert isinstance(tx, _Tx)
        frame = node.frame
        assert frame is not None
        dst = self._dst_index[frame.frame_id]
        outcome = self._receive(tx, dst, frame.psdu_bytes, data=True)
        frame.t_tx_end_s.append(t)
        frame.rx_outcome.append(outcome)
        if not frame.ack_request:
            if outcome == "ok":
                self._deliver(frame, t)
            frame.ack_outcome.append("not_requested")
            frame.mac_status = "sent"
            self._finish(node, t)
            return
        deadline = t + self._ack_wait_s
        if outcome != "ok":
            frame.ack_outcome.append("no_ack")
            self._push(deadline, _EV_TIMEOUT, node.index, None)
            return
        self._deliver(frame, t)
        ack_start = t + self._turnaround_s
        ack = self._register(dst, ack_start, ack_start + self._ack_airtime_s)
        self._stop_listening(self._nodes[dst], ack.t_end + self._turnaround_s)
        if ack.t_end <= deadline:
            self._seq += 1  # = self._push(...), inlined on the per-frame path
            heappush(self._events, (ack.t_end, self._seq, _EV_ACK_END, node.index, ack))
        else:  # parameters where the ACK cannot arrive within macAckWaitDuration
            frame.ack_outcome.append("ack_lost")
            self._push(deadline, _EV_TIMEOUT, node.index, None)

    def _on_ack_end(self, node: _Node, t: float, ack: object) -> None:
        assert isinstance(ack, _Tx)
        frame = node.frame
        assert frame is not None
        if self._receive(ack, node.index, self._ack_psdu_bytes, data=False) == "ok":
            frame.ack_outcome.append("acked")
            frame.mac_status = "acked"
            self._finish(node, t)
            return
        frame.ack_outcome.append("ack_lost")
        self._push(frame.t_tx_end_s[-1] + self._ack_wait_s, _EV_TIMEOUT, node.index, None)

    def _on_timeout(self, node: _Node, t: float, _: object) -> None:
        frame = node.frame
        assert frame is not None
        node.attempt += 1
        if node.attempt > self.params.max_frame_retries:
            frame.mac_status = "no_ack"
            self._finish(node, t)
        else:
            self._begin_csma(node, t)

    def _finish(self, node: _Node, t: float) -> None:
        frame = node.frame
        assert frame is not None
        frame.t_done_s = t
        node.frame = None
        if frame.t_tx_end_s:
            # IFS after the last frame of the exchange on the air: the ACK (ends now) if one
            # was received, else the data frame itself.
            last_end = t if frame.mac_status == "acked" else frame.t_tx_end_s[-1]
            ifs = self._ifs_of.get(frame.psdu_bytes)
            if ifs is None:
                ifs = self._ifs_of[frame.psdu_bytes] = self.params.ifs_s(frame.psdu_bytes)
            ifs_until = last_end + ifs
            if ifs_until > t:
                # An IFS-end event exists exactly while a frame waits (pushed here or by the
                # first enqueue during the IFS): no event per frame on an idle queue.
                node.ifs_until = ifs_until
                if node.queue:
                    self._push(ifs_until, _EV_IFS_END, node.index, None)
                return
        self._next_frame(node, t)

    def _deliver(self, frame: FrameTrace, t: float) -> None:
        if frame.delivered:
            frame.n_duplicates += 1
            return
        jitter = self.params.jitter_max_s
        if jitter > 0.0:
            t += self._u_jit() * jitter
            frame.t_delivery_s = t
            self._push(t, _EV_DELIVER, self._dst_index[frame.frame_id], frame)
            return
        frame.t_delivery_s = t
        # = self._on_deliver(destination, t, frame), inlined on the per-frame path
        fid = frame.frame_id
        self._out.append(Delivery(t, frame.src, frame.dst, self._payloads[fid], fid))

    def _on_deliver(self, node: _Node, t: float, frame: object) -> None:
        assert isinstance(frame, FrameTrace)
        payload = self._payloads[frame.frame_id]
        self._out.append(Delivery(t, frame.src, frame.dst, payload, frame.frame_id))

    # ------------------------------------------------------------------ internals: interferers
    def _gap_mean_s(self, node: _Node) -> float:
        return node.burst_s * (1.0 - node.duty_cycle) / node.duty_cycle

    def _start_interferer(self, node: _Node) -> None:
        t = self._now
        if t >= node.t_off_s:  # switched off before the network started
            return
        if node.t_on_s > t:  # switched on later: its first burst starts then
            self._push(node.t_on_s, _EV_INTERFERER, node.index, None)
            return
        if self._u_intf() < node.duty_cycle:  # stationary start: inside a burst
            residual = self._u_intf() * node.burst_s
            self._register(node.index, t, min(t + residual, node.t_off_s), lockable=False)
            t_next = t + residual + self._exp_gap(node)
        else:
            t_next = t + self._exp_gap(node)
        if t_next < node.t_off_s:
            self._push(t_next, _EV_INTERFERER, node.index, None)

    def _exp_gap(self, node: _Node) -> float:
        return -self._gap_mean_s(node) * math.log1p(-self._u_intf())

    def _on_interferer(self, node: _Node, t: float, _: object) -> None:
        self._register(node.index, t, min(t + node.burst_s, node.t_off_s), lockable=False)
        t_next = t + node.burst_s + self._exp_gap(node)
        if t_next < node.t_off_s:
            self._push(t_next, _EV_INTERFERER, node.index, None)
