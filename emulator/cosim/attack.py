"""The WNC command forger of the channel attacker (:mod:`emulator.radio.attacker`).

The attacker knows the protocol (it is public: ``firmware/core/mavlink/wnc.xml``, the schedule of
thesis §3.2.8) but not the link key. From each captured first copy (repeat 0) of a command frame
it learns the cycle, the slot and the ids, and it forges the first copy of the *next* frame of
the schedule (the next slot of the cycle, the cycle's DONE frame, or slot 0 of the next cycle)
with its own value, sent ``lead_s`` before the genuine one is due, so that it arrives first: the
receiver keeps the first copy of every slot (``firmware/core/README.md``), so without
authentication the forged value is the one released. The forged frames are plain unsigned
MAVLink 2 frames (a forger without the key cannot sign); with signing on they are refused as
``bad_signature``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from ground.protocol.core import Frame, FrameKind, encode_frame
from ground.protocol.mavlink_dialect import decode
from ground.protocol.node_config import NodeConfig

__all__ = ["command_forger"]


def command_forger(
    cfg: NodeConfig, values: Sequence[float] | None = None, lead_s: float = 2e-3
) -> Callable[[bytes, float], list[tuple[float, bytes]]]:
    """A forger of command frames for :class:`~emulator.radio.attacker.AttackedChannel`.

    Parameters
    ----------
    cfg : NodeConfig
        The node description (the schedule: T_s, number of commands).
    values : sequence of float, optional
        The commands the attacker wants applied, one per command (default: each command's
        ``max``, e.g. full motor voltage).
    lead_s : float
        How long before the genuine first copy is due the forged one is sent, s (< T_s).

    Returns
    -------
    callable
        ``forge(captured_payload, t_s) -> [(t_send_s, forged_payload)]``.
    """
    n_c = len(cfg.commands)
    vals = [c.max for c in cfg.commands] if values is None else [float(v) for v in values]
    if len(vals) != n_c:
        raise ValueError(f"the attacker needs {n_c} command values, got {len(vals)}")
    if not 0.0 < lead_s < cfg.slot_s:
        raise ValueError("lead_s must be in (0, T_s)")
    slot_s = cfg.slot_s

    def forge(payload: bytes, t_s: float) -> list[tuple[float, bytes]]:
        out = []
        for msg in decode(payload):  # pymavlink parses signed frames too (no key configured)
            kind = msg.get_type()
            if kind not in ("WNC_SLOT", "WNC_DONE") or msg.repeat != 0:
                continue
            index = msg.slot if kind == "WNC_SLOT" else n_c  # position in the cycle's schedule
            cycle = msg.cycle + (1 if index == n_c else 0)
            nxt = 0 if index == n_c else index + 1
            frame = Frame(
                kind=FrameKind.DONE if nxt == n_c else FrameKind.SLOT,
                cycle=cycle & 0xFFFFFFFF,
                link_id=msg.link_id,
                n_slots=msg.n_slots,
                repeat=0,
                slot=0 if nxt == n_c else nxt,
                value=0.0 if nxt == n_c else vals[nxt],
                seq=(msg.get_seq() + 1) & 0xFF,
                sysid=msg.get_srcSystem(),
                compid=msg.get_srcComponent(),
            )
            out.append((t_s + slot_s - lead_s, encode_frame(frame)))
        return out

    return forge
