"""The station's signing timestamps (ground/station/signing.py): MAVLink 2's rules for the first
timestamp of a session and its persistent store, without real time."""

from __future__ import annotations

import datetime as dt
import stat
from pathlib import Path

import pytest

from ground.protocol.link_key import write_key
from ground.station.signing import (
    TIMESTAMP_MAX,
    SigningStateError,
    StationSigning,
    TimestampStore,
    load_timestamp,
    save_timestamp,
    start_timestamp,
    state_path,
    wall_timestamp,
)

#: 2026-01-01T00:00:00Z, and the same as a signing timestamp computed here from the calendar
#: (10 µs units since 2015-01-01T00:00:00Z).
_UNIX_2026 = dt.datetime(2026, 1, 1, tzinfo=dt.UTC).timestamp()
_TS_2026 = round(
    (dt.datetime(2026, 1, 1, tzinfo=dt.UTC) - dt.datetime(2015, 1, 1, tzinfo=dt.UTC))
    / dt.timedelta(microseconds=10)
)


def test_wall_clock_in_mavlink_units() -> None:
    assert wall_timestamp(_UNIX_2026) == _TS_2026
    assert wall_timestamp(0.0) == 1  # before the epoch: the smallest valid timestamp


def test_session_start_is_the_larger_of_clock_and_store(tmp_path: Path) -> None:
    state = tmp_path / "link.key.timestamp"
    assert start_timestamp(state, _UNIX_2026) == _TS_2026  # nothing stored yet
    assert start_timestamp(None, _UNIX_2026) == _TS_2026
    save_timestamp(state, _TS_2026 + 500)
    assert start_timestamp(state, _UNIX_2026) == _TS_2026 + 501  # the clock is behind the store
    assert start_timestamp(state, _UNIX_2026 + 1.0) == _TS_2026 + 100_000  # clock ahead


def test_the_store_never_moves_back_and_is_private(tmp_path: Path) -> None:
    state = tmp_path / "s.timestamp"
    assert save_timestamp(state, 1000) == 1000
    assert save_timestamp(state, 10) == 1000  # another station's older value
    assert load_timestamp(state) == 1000
    assert stat.S_IMODE(state.stat().st_mode) == 0o600
    save_timestamp(state, TIMESTAMP_MAX)
    with pytest.raises(SigningStateError, match="48-bit limit"):
        start_timestamp(state, _UNIX_2026)


@pytest.mark.parametrize("text", ["", "12 13\n", "-4\n", f"{1 << 48}\n", "# only a comment\n"])
def test_a_broken_store_is_one_sentence(tmp_path: Path, text: str) -> None:
    state = tmp_path / "s.timestamp"
    state.write_text(text)
    with pytest.raises(SigningStateError, match="holds no 48-bit timestamp") as err:
        load_timestamp(state)
    assert "\n" not in str(err.value)


def test_timestamp_store_interval_and_a_single_failure_message(tmp_path: Path) -> None:
    store = TimestampStore(tmp_path / "s.timestamp", interval_s=30.0)
    assert store.save(10, 0.0) is None and load_timestamp(store.path) == 10
    assert store.save(20, 29.0) is None and load_timestamp(store.path) == 10  # not due
    assert store.save(30, 30.0) is None and load_timestamp(store.path) == 30
    assert store.save(40, 31.0, force=True) is None and load_timestamp(store.path) == 40
    gone = TimestampStore(tmp_path / "no-such-dir" / "s.timestamp")
    msg = gone.save(1, 0.0)
    assert msg is not None and msg.startswith("cannot store the signing timestamp in")
    assert gone.save(2, 100.0) is None  # reported once


def test_station_signing_from_a_key_file(tmp_path: Path) -> None:
    key_file = tmp_path / "link.key"
    key = write_key(key_file)
    save_timestamp(state_path(key_file), _TS_2026)
    sg = StationSigning.from_key_file(key_file, unix_s=_UNIX_2026 - 60.0)
    assert sg.key == key and sg.key_file == key_file
    assert sg.state == tmp_path / "link.key.timestamp"
    assert sg.first_timestamp == _TS_2026 + 1
