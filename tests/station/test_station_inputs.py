"""`wnc station run` / `wnc node emulate` input checks: each bad input is one sentence on
stderr and exit 2, before any real-time work (ground/station/inputs.py, port.py)."""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from pathlib import Path

import pytest
import serial
from jsonstrict import loads_strict
from typer.testing import CliRunner

from ground.cli.main import app
from ground.station.port import StationError, parse_radio


@pytest.fixture()
def pty_path() -> Iterator[str]:
    m, s = os.openpty()
    yield os.ttyname(s)
    os.close(m)
    os.close(s)


def _bad(args: list[str], code: int = 2) -> str:
    result = CliRunner().invoke(app, args)
    assert result.exit_code == code, result.output
    assert "Traceback" not in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)
    lines = result.output.strip().splitlines()
    assert len(lines) == 1, result.output
    assert lines[0].startswith("error: ")
    return lines[0]


def _station(controller: Path, radio: str, *extra: str, node: str = "quadrotor") -> list[str]:
    return ["station", "run", "--node", node, "--controller", str(controller), "--radio", radio,
            "--duration", "1", *extra]  # fmt: skip


def _edited(src: Path, tmp_path: Path, **changes: object) -> Path:
    data = loads_strict(src.read_text())
    data.update(changes)
    out = tmp_path / "edited.json"
    out.write_text(json.dumps(data))
    return out


def test_parse_radio() -> None:
    assert parse_radio("serial:/dev/ttyUSB0:115200") == ("/dev/ttyUSB0", 115200)
    for bad in ("xbee:/dev/ttyUSB0", "serial:", "serial:/dev/x:fast", "serial:/dev/x:0", "/dev/x"):
        with pytest.raises(StationError):
            parse_radio(bad)


def test_missing_and_busy_ports(climb_controller: Path, pty_path: str, tmp_path: Path) -> None:
    assert "does not exist" in _bad(_station(climb_controller, "serial:/dev/no-such-tty"))
    regular = tmp_path / "file"
    regular.write_text("x")
    assert "not a serial device" in _bad(_station(climb_controller, f"serial:{regular}"))
    holder = serial.Serial(pty_path, exclusive=True)  # another program has the port
    try:
        assert "busy" in _bad(_station(climb_controller, f"serial:{pty_path}"))
    finally:
        holder.close()


def test_node_and_controller_that_do_not_match(
    climb_controller: Path, pty_path: str, tmp_path: Path
) -> None:
    radio = f"serial:{pty_path}"
    msg = _bad(_station(_edited(climb_controller, tmp_path, rate_hz=100.0), radio))
    assert "ticks at 100 Hz" in msg and "200 Hz" in msg
    msg = _bad(_station(_edited(climb_controller, tmp_path, tau1_s=0.12), radio))
    assert "designed for tau_u = 120 ms" in msg and "gives tau_u = 90 ms" in msg
    # the same controller for a node with other signal counts (the crane: 5 measured, 3 commands)
    msg = _bad(_station(_edited(climb_controller, tmp_path, plant="crane"), radio, node="crane"))
    assert "2x6 feedback K" in msg and "3 commands" in msg and "5 measured" in msg
    assert "for plant 'quadrotor'" in _bad(_station(climb_controller, radio, node="crane"))
    bad_json = tmp_path / "bad.json"
    bad_json.write_text("{")
    assert "not valid JSON" in _bad(_station(bad_json, radio))
    missing = str(tmp_path / "n.toml")
    assert "does not exist" in _bad(_station(climb_controller, radio, node=missing))


def test_bad_options(climb_controller: Path, pty_path: str) -> None:
    radio = f"serial:{pty_path}"
    assert "--duration" in _bad(_station(climb_controller, radio, "--duration", "-2"))
    assert "--duration" in _bad(_station(climb_controller, radio, "--duration", "nan"))
    assert "--late-bound-ms" in _bad(_station(climb_controller, radio, "--late-bound-ms", "0"))
    assert "--link-loss-cycles" in _bad(
        _station(climb_controller, radio, "--link-loss-cycles", "0")
    )
    assert "--name" in _bad(_station(climb_controller, radio, "--name", "a/b"))
    assert "--profile" in _bad(_station(climb_controller, radio, "--profile", "loop"))
    assert "--rt-priority" in _bad(_station(climb_controller, radio, "--rt-priority", "100"))
    assert "udpout:HOST:PORT" in _bad(_station(climb_controller, radio, "--mavlink", "udpin:h:1"))
    assert "--mavlink-rate" in _bad(_station(climb_controller, radio, "--mavlink-rate", "0"))


def test_node_emulate_bad_input(pty_path: str) -> None:
    radio = f"serial:{pty_path}"
    assert "PLANT" in _bad(["node", "emulate", "blimp", "--radio", radio])
    assert "--trim" in _bad(["node", "emulate", "quadrotor", "--radio", radio, "--trim", "1"])
    assert "--dt" in _bad(["node", "emulate", "quadrotor", "--radio", radio, "--dt", "0.007"])
    assert "does not exist" in _bad(["node", "emulate", "quadrotor", "--radio", "serial:/dev/nx"])
    assert "--duration" in _bad(
        ["node", "emulate", "quadrotor", "--radio", radio, "--duration", "0"]
    )


def test_grouped_node_needs_a_controller_for_its_groups(
    climb_controller: Path, pty_path: str, tmp_path: Path
) -> None:
    """The station's check is crosscheck's and follows the slot groups: quadrotor-grouped
    (one group per direction) gives tau = 3 (1 + 1) T_s = 60 ms per direction (T_s = 10 ms),
    not the 90/210 ms of the ungrouped quadrotor the climb's controller was designed for."""
    from ground.controller.controller_file import save
    from ground.protocol.node_config import load_node_config
    from ground.station.inputs import load_inputs
    from scenarios.controllers import loop_controller_file, quadrotor_loop

    cfg = load_node_config("quadrotor-grouped")
    assert 3 * (1 + 1) * cfg.slot_s == pytest.approx(0.06)
    grouped = save(loop_controller_file(quadrotor_loop(cfg), 1.0 / cfg.sub_s),
                   tmp_path / "grouped.json")  # fmt: skip
    inputs = load_inputs("quadrotor-grouped", str(grouped))
    assert inputs.cfg.uplink_group_lens == (6,)
    taus = inputs.controller_file.tau1_s, inputs.controller_file.tau2_s
    assert taus == pytest.approx((0.06, 0.06), abs=1e-9)
    with pytest.raises(StationError, match="node description quadrotor gives tau_u = 90 ms"):
        load_inputs("quadrotor", str(grouped))
    msg = _bad(_station(climb_controller, f"serial:{pty_path}", node="quadrotor-grouped"))
    assert msg == (
        f"error: {climb_controller} was designed for tau_u = 90 ms, tau_psi = 210 ms but the "
        "node description quadrotor-grouped gives tau_u = 60 ms, tau_psi = 60 ms (T_s = 0.01 s,"
        " tolerance 1 us)"
    )


def test_key_options(climb_controller: Path, pty_path: str, tmp_path: Path) -> None:
    """`--key`/`--unsigned` of both ends: a missing key, both options, a key the board cannot
    use, and a broken signing-timestamp file are one sentence and exit 2 before any work."""
    from ground.protocol.link_key import write_key

    radio = f"serial:{pty_path}"
    missing = tmp_path / "none.key"
    msg = _bad(_station(climb_controller, radio, "--key", str(missing)))
    assert msg.startswith(f"error: key file {missing} not found") and "--unsigned" in msg
    msg = _bad(_station(climb_controller, radio, "--key", str(missing), "--unsigned"))
    assert msg == "error: --key and --unsigned exclude each other (unsigned commands need no key)"
    key = tmp_path / "link.key"
    write_key(key)
    (tmp_path / "link.key.timestamp").write_text("yesterday\n")
    msg = _bad(_station(climb_controller, radio, "--key", str(key)))
    assert msg.startswith(f"error: signing timestamp file {key}.timestamp holds no 48-bit")
    node = ["node", "emulate", "quadrotor", "--radio", radio]
    msg = _bad([*node, "--board", "uno-sim", "--key", str(key)])
    assert msg == (
        "error: --key does not apply with --board uno-sim (the Uno image has no signing code)"
    )
    assert "--key does not apply with --unsigned" in _bad([*node, "--key", str(key), "--unsigned"])
    msg = _bad([*node, "--key", str(missing)])
    assert msg.startswith(f"error: key file {missing} not found") and "--unsigned" in msg
