"""Generate ``tests/vectors/frames.json``: shared MAVLink 2 test vectors of the WNC dialect.

Run once (after ``make build``) and commit the output; the tests then check that pymavlink's
encoding, the stored bytes and the C core's encoding are byte-identical, and that both decoders
parse every vector and reject every mutated one::

    .venv/bin/python tests/vectors/make_vectors.py

The frames are encoded by pymavlink (``ground.protocol.mavlink_dialect``), an implementation
independent of the C codec. ``xml_sha256`` records which ``wnc.xml`` they were made from, so a
dialect change makes the vector tests fail until the vectors are regenerated deliberately.
Float values are float32-exact so that they round-trip through JSON unchanged.
"""

from __future__ import annotations

import hashlib
import json
import struct
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from ground.protocol.mavlink_dialect import XML_PATH, encode  # noqa: E402

OUT = Path(__file__).with_name("frames.json")


def _f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def _cases() -> list[dict]:
    slot_fields = [
        # (cycle, value, link_id, slot, repeat, n_slots)
        (0, 0.0, 0, 0, 0, 1),
        (1, 1.5, 1, 0, 1, 6),
        (2, -2.25, 1, 5, 1, 6),
        (123456789, _f32(3.14159265), 7, 3, 0, 8),
        (0xFFFFFFFF, _f32(-1e-30), 255, 7, 3, 8),
        (42, _f32(6.02e23), 2, 2, 2, 3),
        (0x01000000, -0.0, 3, 1, 0, 2),
    ]
    done_fields = [
        # (cycle, link_id, repeat, n_slots)
        (0, 0, 0, 1),
        (1, 1, 1, 6),
        (0xFFFFFFFF, 255, 3, 8),
        (77, 2, 0, 3),
    ]
    group_fields = [
        # (cycle, values, link_id, slot, repeat, n_slots): slot groups, at most 6 values so that
        # every C target's default build (WNC_MAX_GROUP 8) takes them; the last value 0.0 in
        # one case shows MAVLink 2's trailing-zero truncation inside the values array.
        (0, (1.0, 2.0), 1, 0, 0, 1),
        (5, (_f32(0.1), _f32(-0.2), _f32(0.3), 4.0, -5.5, _f32(6e-7)), 1, 0, 1, 1),
        (0xFFFFFFFF, (-1.0, 0.5, 0.0), 2, 1, 1, 2),
        (99, (0.0, 0.0, 0.0, 0.0, 0.0, _f32(1e30)), 255, 2, 3, 3),
    ]
    cases = []
    for i, (cycle, value, link, slot, rep, n) in enumerate(slot_fields):
        cases.append(
            {
                "name": "WNC_SLOT",
                "seq": (37 * i) % 256,
                "sysid": 1 + i,
                "compid": 200 - i,
                "fields": {
                    "cycle": cycle,
                    "value": value,
                    "link_id": link,
                    "slot": slot,
                    "repeat": rep,
                    "n_slots": n,
                },
            }
        )
    for i, (cycle, link, rep, n) in enumerate(done_fields):
        cases.append(
            {
                "name": "WNC_DONE",
                "seq": (255 - 11 * i) % 256,
                "sysid": 10 + i,
                "compid": 1,
                "fields": {"cycle": cycle, "link_id": link, "repeat": rep, "n_slots": n},
            }
        )
    for i, (cycle, values, link, slot, rep, n) in enumerate(group_fields):
        cases.append(
            {
                "name": "WNC_GROUP",
                "seq": (19 * i + 5) % 256,
                "sysid": 30 + i,
                "compid": 100 + i,
                "fields": {
                    "cycle": cycle,
                    "link_id": link,
                    "slot": slot,
                    "repeat": rep,
                    "n_slots": n,
                    "n_values": len(values),
                    "values": [*values] + [0.0] * (20 - len(values)),
                },
            }
        )
    return cases


def _rejects(good: bytes) -> list[dict]:
    """Mutations of a valid WNC_SLOT frame that every decoder must reject.

    ``counter`` names the wnc_dec_counters_t field the C decoder increments (wnc_codec.h).
    """
    bad_crc = bytearray(good)
    bad_crc[-1] ^= 0x01
    bad_payload = bytearray(good)
    bad_payload[12] ^= 0x40  # a payload byte: CRC no longer matches
    known_id_too_long = bytearray(good)
    known_id_too_long[7] ^= 0x01  # msgid 44800 -> 44801 (WNC_DONE): payload 12 > 7 bytes
    unknown_id = bytearray(good)
    unknown_id[7:10] = b"\x00\x00\x00"  # msgid 0 (HEARTBEAT of common.xml): not a WNC id
    return [
        {"reason": "bad_crc", "counter": "bad_crc", "hex": bad_crc.hex()},
        {"reason": "bad_crc_payload_bit", "counter": "bad_crc", "hex": bad_payload.hex()},
        {
            "reason": "bad_length_known_id",
            "counter": "bad_length",
            "hex": known_id_too_long.hex(),
        },
        {"reason": "unknown_id", "counter": "unknown_id", "hex": unknown_id.hex()},
    ]


def main() -> None:
    """Encode every case with pymavlink and write ``frames.json``."""
    frames = []
    for case in _cases():
        frame = encode(case["name"], case["fields"], case["seq"], case["sysid"], case["compid"])
        frames.append({**case, "hex": frame.hex()})
    doc = {
        "description": "MAVLink 2 frames of firmware/core/mavlink/wnc.xml encoded by pymavlink "
        "(tests/vectors/make_vectors.py); every decoder must accept `frames` with these fields "
        "and reject `rejects`.",
        "xml_sha256": hashlib.sha256(XML_PATH.read_bytes()).hexdigest(),
        "frames": frames,
        "rejects": _rejects(bytes.fromhex(frames[1]["hex"])),
    }
    OUT.write_text(json.dumps(doc, indent=2) + "\n")
    print(f"wrote {len(frames)} frames and {len(doc['rejects'])} rejects to {OUT}")


if __name__ == "__main__":
    main()
