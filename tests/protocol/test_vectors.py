"""Shared frame vectors: pymavlink encoding == stored bytes == C encoding; both decoders agree.

The vectors (tests/vectors/frames.json) were made once by tests/vectors/make_vectors.py with
pymavlink, an implementation independent of the C codec (firmware/core/wnc_codec.c).
"""

from __future__ import annotations

import hashlib
import struct
from pathlib import Path
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st
from jsonstrict import loads_strict

from ground.protocol import core, mavlink_dialect


def _frame(v: dict[str, Any]) -> core.Frame:
    return core.Frame.from_fields(v["name"], v["fields"], v["seq"], v["sysid"], v["compid"])


def test_vectors_made_from_current_dialect(vectors: dict[str, Any]) -> None:
    digest = hashlib.sha256(mavlink_dialect.XML_PATH.read_bytes()).hexdigest()
    assert vectors["xml_sha256"] == digest, "wnc.xml changed: rerun tests/vectors/make_vectors.py"
    assert len(vectors["frames"]) >= 10


def test_pymavlink_encoding_equals_vectors(vectors: dict[str, Any]) -> None:
    for v in vectors["frames"]:
        got = mavlink_dialect.encode(v["name"], v["fields"], v["seq"], v["sysid"], v["compid"])
        assert got.hex() == v["hex"], v


def test_c_encoding_equals_vectors(vectors: dict[str, Any]) -> None:
    for v in vectors["frames"]:
        assert core.encode_frame(_frame(v)).hex() == v["hex"], v


def test_c_decoder_parses_every_vector(vectors: dict[str, Any]) -> None:
    dec = core.Decoder()
    stream = b"".join(bytes.fromhex(v["hex"]) for v in vectors["frames"])
    frames = dec.push(stream)
    assert frames == [_frame(v) for v in vectors["frames"]]
    assert dec.rejected == 0 and dec.counters["bytes_discarded"] == 0


def test_pymavlink_decoder_parses_every_vector(vectors: dict[str, Any]) -> None:
    stream = b"".join(bytes.fromhex(v["hex"]) for v in vectors["frames"])
    msgs = mavlink_dialect.decode(stream)
    assert [m.get_type() for m in msgs] == [v["name"] for v in vectors["frames"]]
    for m, v in zip(msgs, vectors["frames"], strict=True):
        for name, value in v["fields"].items():
            got = getattr(m, name)
            if isinstance(value, float):
                assert struct.pack("<f", got) == struct.pack("<f", value)
            else:
                assert got == value
        assert (m.get_seq(), m.get_srcSystem(), m.get_srcComponent()) == (
            v["seq"],
            v["sysid"],
            v["compid"],
        )


def test_both_decoders_reject_mutated_vectors(vectors: dict[str, Any]) -> None:
    assert len(vectors["rejects"]) >= 4
    for r in vectors["rejects"]:
        bad = bytes.fromhex(r["hex"])
        dec = core.Decoder()
        assert dec.push(bad) == [], r
        # Exactly one rejection, in the counter the vector names (wnc_codec.h guarantee).
        counts = {k: v for k, v in dec.counters.items() if k not in ("bytes_discarded",)}
        assert counts == {**dict.fromkeys(counts, 0), r["counter"]: 1}, r
        assert mavlink_dialect.decode(bad) == [], r


_u8 = st.integers(0, 255)


@settings(max_examples=60, deadline=None)
@given(
    slot_frame=st.booleans(),
    cycle=st.integers(0, 2**32 - 1),
    value=st.floats(width=32, allow_nan=False),
    link_id=_u8,
    slot=_u8,
    repeat=_u8,
    n_slots=_u8,
    seq=_u8,
    sysid=_u8,
    compid=_u8,
)
def test_random_frames_pymavlink_and_c_encodings_are_identical(
    slot_frame: bool,
    cycle: int,
    value: float,
    link_id: int,
    slot: int,
    repeat: int,
    n_slots: int,
    seq: int,
    sysid: int,
    compid: int,
) -> None:
    """Beyond the stored vectors: any field values encode to the same bytes in both codecs
    (including trailing-zero trimming of the payload, e.g. when n_slots = 0)."""
    if slot_frame:
        fields = {"cycle": cycle, "value": value, "link_id": link_id, "slot": slot}
        fields |= {"repeat": repeat, "n_slots": n_slots}
        name, kind = "WNC_SLOT", core.FrameKind.SLOT
    else:
        fields = {"cycle": cycle, "link_id": link_id, "repeat": repeat, "n_slots": n_slots}
        name, kind = "WNC_DONE", core.FrameKind.DONE
    py = mavlink_dialect.encode(name, fields, seq, sysid, compid)
    c = core.encode_frame(core.Frame(kind=kind, seq=seq, sysid=sysid, compid=compid, **fields))
    assert c == py


def test_cli_vectors_ok_and_detects_a_tampered_file(
    vectors: dict[str, Any], tmp_path: Path
) -> None:
    import json

    from typer.testing import CliRunner

    from ground.cli.main import app

    runner = CliRunner()
    committed = Path(__file__).resolve().parents[1] / "vectors" / "frames.json"
    ok = runner.invoke(app, ["protocol", "vectors", "--json", "--path", str(committed)])
    assert ok.exit_code == 0, ok.output
    assert loads_strict(ok.stdout)["ok"] is True
    tampered = loads_strict(json.dumps(vectors))
    tampered["frames"][3]["fields"]["cycle"] += 1
    path = tmp_path / "frames.json"
    path.write_text(json.dumps(tampered))
    bad = runner.invoke(app, ["protocol", "vectors", "--json", "--path", str(path)])
    assert bad.exit_code == 1
    assert loads_strict(bad.stdout)["mismatched"] == [3]
