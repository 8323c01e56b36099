"""`wnc hil run`: help, plain-words errors with a non-zero exit, and a real-time link check
against the byte-level board emulator (``--port emulated``, hil/pty_board.py).
"""

from __future__ import annotations

import os
import tty
from types import SimpleNamespace

import pytest
from jsonstrict import loads_strict
from typer.testing import CliRunner

from ground.cli.main import app
from ground.protocol.node_config import bench_database, load_node_config
from hil.realtime import repeat_until_realtime
from scenarios.controllers import link_delays_s

runner = CliRunner()


def test_help_lists_the_options() -> None:
    res = runner.invoke(app, ["hil", "run", "--help"])
    assert res.exit_code == 0
    for opt in ("--port", "--plant", "--board", "--baud", "--can-channel", "--can-interface",
                "--duration", "--out", "--scenario", "--json"):  # fmt: skip
        assert opt in res.output


def test_missing_port_exits_with_a_clear_message() -> None:
    res = runner.invoke(app, ["hil", "run", "--port", "/dev/ttyWNC-missing"])
    assert res.exit_code == 2
    assert "error: serial port /dev/ttyWNC-missing does not exist" in " ".join(res.output.split())


def test_port_is_required() -> None:
    res = runner.invoke(app, ["hil", "run"])
    assert res.exit_code != 0 and "--port" in res.output


def test_silent_board_suggests_flashing() -> None:
    master, slave = os.openpty()
    tty.setraw(slave)
    try:
        res = runner.invoke(app, ["hil", "run", "--port", os.ttyname(slave), "--timeout", "0.3"])
    finally:
        os.close(master)
        os.close(slave)
    text = " ".join(res.output.split())
    assert res.exit_code == 2
    assert "no data from the board" in text and "is the HIL image flashed?" in text
    assert "wnc flash --board uno" in text


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--scenario", "nope"], "unknown scenario 'nope'"),
        (["--can-channel", "x", "--can-interface", "kvaser"], "unknown CAN interface"),
        (["--scenario", "crane-steps"], "is for plant 'crane', the node description quadrotor"),
        (["--board", "nano"], "unknown board 'nano'"),
    ],
)
def test_bad_arguments_exit_with_a_message(args, message) -> None:
    res = runner.invoke(app, ["hil", "run", "--port", "emulated", "--duration", "1", *args])
    assert res.exit_code == 2, res.output
    assert message in " ".join(res.output.split())


def test_link_check_against_the_emulated_board(tmp_path) -> None:
    # The link properties themselves, with repeats of runs a host stall disturbed, are tested in
    # test_serial_bridge.py / test_can_bench.py; here: the command's plumbing and the checks
    # that hold through a stall (vectors whole, the median delay).
    dbc = tmp_path / "bench.dbc"
    cfg = load_node_config("quadrotor")
    res = runner.invoke(
        app,
        ["hil", "run", "--port", "emulated", "--duration", "2", "--json", "--write-dbc", str(dbc)],
    )
    out = loads_strict(res.stdout.strip().splitlines()[-1])  # one JSON object on stdout
    assert res.exit_code == (0 if out["ok"] else 1), res.output
    rows = {r["check"]: r for r in out["rows"]}
    assert rows["uplink vectors whole (one sampling instant)"]["ok"] is True, rows
    assert rows["downlink delay - 3C [ms]"]["ok"] is True, rows
    # The ramp's delay is the constant 3·C of the downlink plus the link's latency.
    c3 = 3 * cfg.downlink_cycle_s()
    assert c3 <= out["downlink_delay_s"] < c3 + cfg.sub_s
    assert out["ok"] == all(r["ok"] is not False for r in out["rows"])
    assert dbc.read_bytes().decode() == bench_database(cfg).as_dbc_string()


def test_closed_loop_with_the_emulated_board(tmp_path) -> None:
    cfg = load_node_config("quadrotor")

    def once():
        res = runner.invoke(
            app,
            ["hil", "run", "--port", "emulated", "--scenario", "quadrotor-climb",
             "--duration", "1.5", "--json", "--out", str(tmp_path)],
        )  # fmt: skip
        assert res.exit_code == 0, res.output
        out = loads_strict(res.stdout.strip().splitlines()[-1])
        return out, SimpleNamespace(stats=out["node_stats"])

    # Real time assumed: repeat a run in which the host stalled a whole downlink cycle or the
    # command link was disturbed enough to put the node in its safe state after release.
    out = repeat_until_realtime(
        once, cfg.downlink_cycle_s(), 3, lambda o: o["safe_state_advances_after_release"] == 0
    )
    # The plant follows the thesis's linear closed loop (ideal delays): measured 0.002-0.05 %
    # with the board bridged (0.003-0.02 % in the emulated co-simulation, wnc sim); a loop
    # broken by host stalls gave 2.5e4 % (docs/benchmarks.md).
    assert out["eps1_vx_printed_pct"] < 1.0 and out["eps2_vz_printed_pct"] < 1.0
    # Delays fitted on the signals (emulator.cosim.delays.fitted_delay_s): the formula's
    # 3(n_s+1)T_s plus the radio's frame delay and the bridge's latency (measured 3-8 ms up,
    # 1.5-3.5 ms down; up to 11 ms up with two test processes on the loaded machine).
    # The fit itself has an error of about a millisecond on a 1.5 s run (seen: 0.20999 s for a
    # true delay above 0.21 s), hence the lower bound of half a sub-slot below the formula.
    tau_u, tau_psi = link_delays_s(cfg)
    for key, tau in (("uplink", tau_psi), ("downlink", tau_u)):
        fitted = list(out["delays"][key]["fitted_delay_s"].values())
        assert all(tau - cfg.sub_s / 2 <= d < tau + 4 * cfg.sub_s for d in fitted), (key, fitted)
    files = {p.name for p in tmp_path.iterdir()}
    assert files >= {"metrics.json", "trace.csv", "trace.npz", "hil.json", "fig5_5_vz.png"}


def test_piped_run_prints_plain_progress_lines(monkeypatch) -> None:
    from ground.cli import progress as pg

    monkeypatch.setattr(pg, "FIRST_AFTER_S", 0.0)
    res = runner.invoke(app, ["hil", "run", "--port", "emulated", "--duration", "1.5"])
    # The link verdict depends on the machine's load (tested above); the lines do not.
    assert res.exit_code in (0, 1), res.output
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("hil run link: ")]
    assert lines and "/1.5 s (" in lines[0] and "elapsed" in lines[0], res.stderr
