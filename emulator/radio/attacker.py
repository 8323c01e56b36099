"""An attacker on one emulated 802.15.4 channel: injection, replay, jamming (issue 12).

:class:`AttackedChannel` wraps a :class:`~emulator.radio.network.RadioNetwork` and offers the same
interface to the co-simulation engine (``send``, ``advance``, ``now_s``, the rest passed through),
so the engine does not know it is there. The attacker is one more node of the network
(``"attacker"``), and everything it transmits goes through the same CSMA-CA, preamble-lock and
SINR rules as the legitimate frames:

* ``inject``: forged frames. The attacker eavesdrops every frame of the victim link (captured
  when the victim hands it to its MAC: an eavesdropper that never misses, an upper bound) and
  hands each to ``forge(payload, t_s)``, which returns frames to send and when; this module
  knows no frame format (the WNC forger is :mod:`emulator.cosim.attack`).
* ``replay``: every captured frame is sent again, byte for byte, ``replay_delay_s`` later.
* ``jam``: a continuous jammer (back-to-back bursts, never sensing the channel) for the attack
  window; ``jam-reactive``: a reactive jammer that covers every frame of the victim's sender
  from ``reaction_s`` after its first bit (:meth:`RadioNetwork.add_reactive_jammer`).

Frames the attacker sends are sent once, without an ACK request (a spoofer does not wait for
ACKs). Only what falls in the attack window ``[start_s, stop_s)`` (timeline seconds) is sent.

802.15.4 link-layer security (``link_security``, the radio modules' AES-CCM* with a network key
the attacker does not have): the victim's radio then discards every frame of the attacker
before it reaches the node's UART: a forged frame fails its MIC, a replayed one carries a frame
counter the radio has seen (802.15.4-2006 §7.5.8.2.3). The attacker's frames still occupy the
channel, and jamming is unaffected. The MIC and the auxiliary security header are charged in the
airtime (``RadioParams.mac_security_bytes``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from emulator.radio.network import RadioNetwork
from emulator.radio.trace import Delivery

__all__ = ["ATTACKER_NODE", "ATTACK_KINDS", "AttackSpec", "AttackedChannel", "parse_attack"]

#: Kinds of attack (the ``--attack`` values of ``wnc sim``).
ATTACK_KINDS = ("inject", "replay", "jam", "jam-reactive")
#: Name of the attacker's node in the network.
ATTACKER_NODE = "attacker"

#: A forger: (captured payload, its send instant [s]) -> frames to send as (instant [s], payload).
Forger = Callable[[bytes, float], Sequence[tuple[float, bytes]]]


@dataclass(frozen=True)
class AttackSpec:
    """What the attacker does and when.

    Parameters
    ----------
    kind : str
        One of :data:`ATTACK_KINDS`.
    start_s, stop_s : float
        Attack window, in s since the plant's release (``wnc sim`` times); ``stop_s`` may be
        ``inf``.
    every : int
        ``inject`` and ``replay`` act on every ``every``-th captured frame only (1: all; a
        higher value is a quieter attacker that takes less of the channel).
    """

    kind: str
    start_s: float = 0.0
    stop_s: float = math.inf
    every: int = 1

    def __post_init__(self) -> None:
        if self.kind not in ATTACK_KINDS:
            raise ValueError(f"attack kind must be one of {', '.join(ATTACK_KINDS)}")
        if not (math.isfinite(self.start_s) and self.start_s >= 0.0):
            raise ValueError("attack START must be a number of seconds >= 0")
        if not self.stop_s > self.start_s:
            raise ValueError("attack STOP must be later than START")
        if not (isinstance(self.every, int) and 1 <= self.every <= 1000):
            raise ValueError("attack EVERY must be an integer 1..1000")


def parse_attack(text: str) -> AttackSpec:
    """Parse ``KIND[:START[:STOP[:EVERY]]]`` (seconds since the release; default the whole run).

    Parameters
    ----------
    text : str
        E.g. ``"inject"``, ``"replay:1"``, ``"jam:2:4"``, ``"jam-reactive:0.5:1.5"``,
        ``"inject:1:inf:6"`` (every sixth captured frame).

    Returns
    -------
    AttackSpec

    Raises
    ------
    ValueError
        One sentence naming the accepted form.
    """
    form = (
        "--attack takes KIND[:START[:STOP[:EVERY]]] with KIND one of "
        + "|".join(ATTACK_KINDS)
        + ", 0 <= START < STOP seconds since the release and EVERY an integer 1..1000"
    )
    parts = text.strip().split(":")
    if not 1 <= len(parts) <= 4 or parts[0] not in ATTACK_KINDS:
        raise ValueError(f"{form}, got {text!r}")
    try:
        start = float(parts[1]) if len(parts) > 1 else 0.0
        stop = float(parts[2]) if len(parts) > 2 else math.inf
        every = int(parts[3]) if len(parts) > 3 else 1
        return AttackSpec(parts[0], start, stop, every)
    except ValueError:
        raise ValueError(f"{form}, got {text!r}") from None


class AttackedChannel:
    """A radio network with an attacker on it (see module docstring).

    Parameters
    ----------
    net : RadioNetwork
        The victim channel, not started yet (the attacker node is added to it).
    spec : AttackSpec
        The attack.
    victim_src, victim_dst : str
        The link attacked (e.g. the ground node and the plant node of the command link).
    t_offset_s : float
        Timeline instant of the release: the window of ``spec`` is ``[t_offset_s + start_s,
        t_offset_s + stop_s)`` on the network's clock.
    position_m : float or (float, float)
        Where the attacker is.
    forge : callable, optional
        The forger (``inject`` needs one).
    replay_delay_s : float
        Delay of a replayed frame after its capture, s.
    reaction_s : float
        Reaction time of the reactive jammer, s.
    tx_power_dbm : float, optional
        The attacker's transmit power (default the network's).
    burst_s : float
        Burst length of the continuous jammer, s (bursts are back to back).
    link_security : bool
        The victim's radio runs 802.15.4 link-layer security: the attacker's frames are
        discarded by it (counted in :meth:`report` as ``dropped_by_link_security``).
    """

    def __init__(
        self,
        net: RadioNetwork,
        spec: AttackSpec,
        victim_src: str,
        victim_dst: str,
        *,
        t_offset_s: float = 0.0,
        position_m: float | Sequence[float] = (10.0, 5.0),
        forge: Forger | None = None,
        replay_delay_s: float = 0.25,
        reaction_s: float = 128e-6,
        tx_power_dbm: float | None = None,
        burst_s: float = 1e-3,
        link_security: bool = False,
    ) -> None:
        if spec.kind == "inject" and forge is None:
            raise ValueError("an injecting attacker needs a forger")
        if replay_delay_s <= 0.0:
            raise ValueError("replay_delay_s must be > 0")
        self._net = net
        self.spec = spec
        self._src, self._dst = victim_src, victim_dst
        self._t_on = t_offset_s + spec.start_s
        self._t_off = t_offset_s + spec.stop_s
        self._forge = forge
        self._replay_delay_s = float(replay_delay_s)
        if spec.kind == "jam":
            net.add_interferer(
                ATTACKER_NODE, position_m, 1.0, burst_s, tx_power_dbm,
                t_on_s=self._t_on, t_off_s=self._t_off,
            )  # fmt: skip
        elif spec.kind == "jam-reactive":
            net.add_reactive_jammer(
                ATTACKER_NODE, position_m, self._t_on, self._t_off,
                reaction_s=reaction_s, victims=[victim_src], tx_power_dbm=tx_power_dbm,
            )  # fmt: skip
        else:
            net.add_node(ATTACKER_NODE, position_m, tx_power_dbm)
        #: frames of the victim link the attacker captured
        self.captured = 0
        #: frames the attacker handed to its MAC (forged or replayed)
        self.sent = 0
        #: frame ids (in the network's traces) of the attacker's frames
        self.frame_ids: list[int] = []
        self._link_security = bool(link_security)
        #: attacker frames the victim's radio discarded (link-layer security)
        self.dropped = 0

    @property
    def now_s(self) -> float:
        """The network's clock, s."""
        return self._net.now_s

    def __getattr__(self, name: str) -> Any:
        return getattr(self._net, name)

    def _emit(self, t_s: float, payload: bytes) -> None:
        t_s = max(t_s, self._net.now_s)
        if not self._t_on <= t_s < self._t_off:
            return
        self.frame_ids.append(
            self._net.send(t_s, ATTACKER_NODE, self._dst, payload, ack_request=False)
        )
        self.sent += 1

    def send(
        self, t_s: float, src: str, dst: str, payload: bytes, *, ack_request: bool = True
    ) -> int:
        """Queue a frame (:meth:`RadioNetwork.send`); capture it if it is of the victim link.

        The attacker reacts to a captured frame (``inject``: the forger's frames; ``replay``: the
        same bytes later). ``t_s``, ``src``, ``dst``, ``payload`` and ``ack_request`` and the
        frame id returned are those of :meth:`RadioNetwork.send`.
        """
        fid = self._net.send(t_s, src, dst, payload, ack_request=ack_request)
        if src == self._src and dst == self._dst:
            self.captured += 1
            if self.captured % self.spec.every:
                return fid
            if self.spec.kind == "inject":
                assert self._forge is not None
                for t_f, forged in self._forge(payload, t_s):
                    self._emit(t_f, forged)
            elif self.spec.kind == "replay":
                self._emit(t_s + self._replay_delay_s, payload)
        return fid

    def advance(self, until_t_s: float) -> list[Delivery]:
        """:meth:`RadioNetwork.advance` (the attacker's frames reach ``victim_dst`` too).

        Parameters
        ----------
        until_t_s : float
            Time to run to, s.

        Returns
        -------
        list of Delivery
        """
        out = self._net.advance(until_t_s)
        if self._link_security and out:
            kept = [d for d in out if d.src != ATTACKER_NODE]
            self.dropped += len(out) - len(kept)
            return kept
        return out

    def report(self) -> dict[str, Any]:
        """What the attacker did: kind, window, frames captured, sent and delivered.

        Returns
        -------
        dict
            JSON-able (the window's end is ``None`` when open).
        """
        traces = self._net.traces
        delivered = sum(1 for i in self.frame_ids if traces[i].delivered)
        return {
            "kind": self.spec.kind,
            "start_s": self.spec.start_s,
            "stop_s": None if math.isinf(self.spec.stop_s) else self.spec.stop_s,
            "every": self.spec.every,
            "captured": self.captured,
            "sent": self.sent,
            "delivered": delivered,
            "dropped_by_link_security": self.dropped,
        }
