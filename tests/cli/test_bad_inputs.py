"""Acceptance table of issue 15: bad inputs to every command end in one sentence, not a traceback.

Each case runs `wnc ...` in-process (typer's CliRunner) from a scratch folder and must give
exit status 2 (usage) or 1 (run time), exactly one line on stderr that starts with ``error:`` and
names the problem, no ``Traceback`` anywhere, and no output file. With ``--json`` the stdout is
one strict JSON error object. The checks run before any work, so every case takes well under a
second (the slowest import aside).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from ground.cli.main import app
from ground.cli.validate import RUN_MARKER

ROOT = Path(__file__).resolve().parents[2]
UNO_HEX = ROOT / "build" / "firmware" / "uno-quadrotor.hex"
PIC32_HEX = ROOT / "build" / "firmware" / "pic32mk-quadrotor.hex"
K6 = "1,1,1,1,1,1;1,1,1,1,1,1"

#: (arguments, exit status, text the error line must contain). Placeholders: {tmp} the scratch
#: folder, {file} a regular file in it, {ctrl} a valid controller file, {junk} a non-JSON file,
#: {uno_hex} the built Uno image.
CASES: list[tuple[str, int, str]] = [
    # wnc
    ("--bogus", 2, "no such option: --bogus"),
    ("nosuchcommand", 2, "no such command"),
    # design
    ("design nope", 2, "no design procedure for plant 'nope'"),
    ("design pmsm", 2, "wnc analyze pmsm"),
    ("design crane --tau1 nan", 2, "--tau1 must be a finite number >= 0 s, got nan"),
    ("design crane --tau1 -1", 2, "--tau1 must be a finite number >= 0 s"),
    ("design crane --tau2 inf", 2, "--tau2 must be a finite number >= 0 s, got inf"),
    ("design crane --rate 0", 2, "--rate must be a finite number > 0 Hz, got 0"),
    ("design crane --rate -5", 2, "--rate must be a finite number > 0 Hz"),
    ("design crane --out {tmp}", 2, "is a folder; give a file name"),
    ("design crane --out {file}/c.json", 2, "is a file, not a folder"),
    ("design crane --search", 2, "the design has no search"),
    ("design robot --budget 0", 2, "--budget must be an integer >= 1, got 0"),
    ("design robot --seed -1", 2, "--seed must be an integer >= 0"),
    ("design quadrotor --trim nan,0", 2, "--trim must be comma-separated finite numbers"),
    ("design quadrotor --trim 1,2,3", 2, "--trim takes at most 2 values"),
    ("design quadrotor --trim speed=1", 2, "has no trim option 'speed'"),
    ("design robot --check 0", 2, "--check must be a finite number > 0 s"),
    ("design robot --check-plant a,b", 2, "--check-plant must be comma-separated finite"),
    ("design crane --bogus", 2, "no such option: --bogus"),
    ("design crane --tau1 0 --tau2 0 --out {tmp}/c.json", 1, "not stable at τ1 + τ2 = 0 s"),
    # analyze
    (
        "analyze quadrotor --K " + K6 + " --tau nan",
        2,
        "--tau must be a finite number in [0, 100] s",
    ),
    ("analyze quadrotor --K " + K6 + " --trim nan,0", 2, "--trim must be VX,VZ"),
    ("analyze quadrotor --K " + K6 + " --trim fast", 2, "--trim must be VX,VZ"),
    ("analyze quadrotor --K 1,2;3,4", 2, "gain must be 2×6"),
    ("analyze quadrotor --K a,b", 2, "cannot parse matrix"),
    ("analyze quadrotor --K " + K6.replace("1", "nan", 1), 2, "non-finite entries"),
    (
        "analyze quadrotor --k2 1,1,1,1,1,1 --rho 0 --delta-rho 1",
        2,
        "--rho must be a finite number > 0",
    ),
    ("analyze crane --K 1 --tau -2", 2, "--tau must be a finite number in [0, 100] s, got -2"),
    ("analyze margin --controller {tmp}", 2, "is a folder, not a file"),
    ("analyze margin --controller {tmp}/none.json", 2, "no such file"),
    ("analyze margin --controller {junk}", 2, "not valid JSON"),
    ("analyze margin --controller {ctrl} --ray -1", 2, "--ray must be a finite number >= 0"),
    ("analyze margin", 2, "give --controller FILE"),
    (
        "analyze hinf --controller {ctrl} --tau inf",
        2,
        "--tau must be a finite number in [0, 100] s",
    ),
    ("analyze pmsm --psi-r 0", 2, "--psi-r must be a finite number > 0 N m/A"),
    ("analyze pmsm --lambda1 nan", 2, "--lambda1 must be a finite number > 0"),
    ("analyze pmsm-margins --fp 1:2:0", 2, "--fp must be MIN:MAX:N"),
    ("analyze pmsm-region --lambda1 5:1:3", 2, "--lambda1 must be MIN:MAX:N"),
    ("analyze region --A0 1 --A1 1 --A2 1 --tau1 0:1:x", 2, "--tau1 must be MIN:MAX:N"),
    ("analyze region --A0 1 --A1 1 --A2 1 --plot {tmp}", 2, "--plot"),
    # plant
    ("plant trim quadrotor --vx nan", 2, "--vx needs a number (finite, in m/s), got 'nan'"),
    ("plant trim quadrotor --vx abc", 2, "--vx needs a number"),
    ("plant trim nope", 2, "nope"),
    ("plant trim quadrotor --bogus 1", 2, "unknown option --bogus"),
    ("plant accuracy robot", 2, "only 'crane'"),
    (
        "plant trim quadrotor --vx 1e9",
        2,
        "--vx 1e+09 m/s needs V_f_V = 1.17e+07 V, outside the actuator range 0 to 12 V",
    ),
    ("plant linearize crane --omega 5", 2, "needs w1_rad_s = 5 rad/s, outside the actuator"),
    ("plant trim pmsm", 2, "the default trim needs u_q_V = 513 V, outside the actuator range"),
    ("design quadrotor --trim 1e9,0 --out {tmp}/q.json", 2, "outside the actuator range 0 to 12"),
    ("analyze quadrotor --K " + K6 + " --trim 1000,0", 2, "needs V_f_V = 23.7 V, outside the"),
    ("plant accuracy crane --levels a", 2, "--levels must be comma-separated finite numbers"),
    ("plant accuracy crane --tau-max -1", 2, "--tau-max must be a finite number > 0 s"),
    # sim
    ("sim crane-steps --radio ge_p_good_to_bad=nan --out {tmp}/s", 2, "--radio must be KEY=NUMBER"),
    ("sim crane-steps --radio ge_p_good_to_bad --out {tmp}/s", 2, "--radio must be KEY=NUMBER"),
    ("sim crane-steps --duration 0 --out {tmp}/s", 2, "--duration must be a finite number > 0 s"),
    ("sim crane-steps --seed -1 --out {tmp}/s", 2, "--seed must be an integer >= 0"),
    ("sim crane-steps --distance -1 --out {tmp}/s", 2, "--distance must be a finite number > 0 m"),
    ("sim crane-steps --out {other}", 2, "holds a 'robot-meander' run"),
    ("sim crane-steps --out {file}", 2, "is a file, not a folder"),
    # flash
    ("flash {tmp}/none.hex --port /dev/null --dry-run", 2, "does not exist"),
    ("flash {junk} --port /dev/null --dry-run", 2, "not an Intel HEX file"),
    ("flash {uno_hex} --board nano --port /dev/null --dry-run", 2, "--board must be one of"),
    ("flash {uno_hex} --port /dev/null --baud -1 --dry-run", 2, "--baud must be an integer in"),
    ("flash {uno_hex} --dry-run", 2, "--port is required"),
    ("flash {uno_hex} --board pic32mk --dry-run", 2, "outside the PIC32MK1024MCM100's flash"),
    ("flash {pic32_hex} --board pic32mk", 2, "write a PIC32 image with a PIC32 programmer"),
    ("flash {pic32_hex} --board uno --port /dev/null --dry-run", 2, "does not fit this board"),
    # reproduce
    ("reproduce fig3.3 --out {file}", 2, "is a file, not a folder"),
    # hil
    ("hil run --port emulated --duration nan", 2, "--duration must be a finite number > 0 s"),
    ("hil run --port emulated --baud -1", 2, "--baud must be an integer in"),
    (
        "hil run --port emulated --scenario quadrotor-climb --out {other}",
        2,
        "holds a 'robot-meander' run, not 'quadrotor-climb' (--force mixes them)",
    ),
    ("hil run --port emulated --out {tmp}/h", 2, "--out is for a closed-loop --scenario"),
    ("hil sim crane-steps --out {other}", 2, "holds a 'robot-meander' run, not 'crane-steps'"),
    # cross-checks controller <-> node description <-> plant (ground.controller.crosscheck)
    ("analyze margin --controller {ctrl_nope}", 2, "is for plant 'nope', which is not registered"),
    ("analyze hinf --controller {ctrl_nope}", 2, "is for plant 'nope', which is not registered"),
    (
        "station run --node {node_nope} --controller {ctrl_nope} --radio serial:/dev/null",
        2,
        "node description {node_nope} is for plant 'nope', which is not registered",
    ),
    (
        "station run --node {node_typo} --controller {ctrl} --radio serial:/dev/null",
        2,
        "measured signal 'psi9_m' is not one of the crane plant's",
    ),
    (
        "hil run --port emulated --scenario quadrotor-climb --plant {node_slow}",
        2,
        "the controller of scenario quadrotor-climb was designed for tau_u = 90 ms",
    ),
    (
        "hil run --port emulated --scenario crane-steps --plant {node_typo}",
        2,
        "has a 3x5 feedback K but the node description {node_typo} has 1 commands",
    ),
    (
        "hil run --port emulated --scenario quadrotor-climb --plant {node_q_typo}",
        2,
        "command 'V_front' is not one of the quadrotor plant's",
    ),
]

#: Command groups without a --json option (`wnc station run` writes --json-lines).
NO_JSON = {"station"}

#: A node description for the conftest controller (1 command, 2 measured; T_s = 20 ms, r_p = 2:
#: 100 Hz, tau_u = 3 (1 + 1) T_s = 0.12 s, tau_psi = 3 (2 + 1) T_s = 0.18 s) with its plant and
#: second measured signal as placeholders.
_NODE = """plant = "{plant}"
[link]
slot_s = 0.02
repeats = 2
uplink_id = 1
downlink_id = 2
guard_s = 0.0
safe_after_cycles = 3
[firmware]
tick_hz = 250000
radio_baud = 250000
bench_baud = 250000
sysid = 1
compid = 1
[[measured]]
name = "psi1_m"
unit = "m"
adc_channel = 0
scale = 0.002
offset = 0.0
[[measured]]
name = "{second}"
unit = "m"
adc_channel = 1
scale = 0.002
offset = 0.0
[[command]]
name = "w1_rad_s"
unit = "rad/s"
pwm_channel = 0
min = -1.0
max = 1.0
safe = 0.0
"""


@pytest.fixture
def scratch(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, write_controller) -> dict[str, str]:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "plain.txt").write_text("x\n")
    (tmp_path / "junk.json").write_text("not json {\n")
    other = tmp_path / "other-run"
    other.mkdir()
    (other / RUN_MARKER).write_text("robot-meander\n")
    ctrl = write_controller([[-1.0, -1.2]], tau1_s=0.12, tau2_s=0.18)
    ctrl_nope = write_controller(
        [[-1.0, -1.2]], tau1_s=0.12, tau2_s=0.18, plant="nope", name="nope.json"
    )
    nodes = {
        "node_nope": _NODE.format(plant="nope", second="psi2_m"),
        "node_typo": _NODE.format(plant="crane", second="psi9_m"),
        "node_slow": (ROOT / "firmware/config/quadrotor.toml")
        .read_text()
        .replace("slot_s = 0.01 ", "slot_s = 0.02 ")
        .replace("repeats = 2 ", "repeats = 4 "),  # the same 200 Hz tick, twice the delays
        "node_q_typo": (ROOT / "firmware/config/quadrotor.toml")
        .read_text()
        .replace('"V_f_V"', '"V_front"'),
    }
    for key, text in nodes.items():
        (tmp_path / f"{key}.toml").write_text(text)
    return {
        **{key: str(tmp_path / f"{key}.toml") for key in nodes},
        "ctrl_nope": str(ctrl_nope),
        "tmp": str(tmp_path),
        "file": str(tmp_path / "plain.txt"),
        "junk": str(tmp_path / "junk.json"),
        "ctrl": str(ctrl),
        "other": str(other),
        "uno_hex": str(UNO_HEX),
        "pic32_hex": str(PIC32_HEX),
    }


def _files(folder: Path) -> set[Path]:
    return {p for p in folder.rglob("*") if p.is_file()}


@pytest.mark.parametrize(("args", "code", "needle"), CASES, ids=[c[0][:60] for c in CASES])
@pytest.mark.parametrize("as_json", [False, True], ids=["text", "json"])
def test_bad_input(
    args: str,
    code: int,
    needle: str,
    as_json: bool,
    scratch: dict[str, str],
    tmp_path: Path,
    strict_json,
) -> None:
    if as_json and args.split(" ")[0] in NO_JSON:
        pytest.skip(f"wnc {args.split(' ')[0]} has no --json")
    argv = [a.format(**scratch) for a in args.split(" ")]
    needle = needle.format(**scratch)
    if as_json:
        argv.append("--json")
    before = _files(tmp_path)
    r = CliRunner().invoke(app, argv)
    lines = r.stderr.strip().splitlines()
    assert r.exit_code == code, (r.exit_code, r.output)
    assert len(lines) == 1 and lines[0].startswith("error: "), r.stderr
    assert needle in lines[0], lines[0]
    assert "Traceback" not in r.output
    new = {p for p in _files(tmp_path) - before if p.name != RUN_MARKER}
    assert not new, new
    if as_json:
        obj = strict_json(r.stdout)
        assert obj["error"]["exit_code"] == code and needle in obj["error"]["message"]
    else:
        assert r.stdout == ""


def test_the_table_covers_every_command_group() -> None:
    groups = {args.split(" ")[0] for args, _, _ in CASES}
    assert {"design", "analyze", "plant", "sim", "flash", "reproduce", "hil", "station"} <= groups
    assert len(CASES) >= 40


def test_debug_shows_the_traceback_of_an_unexpected_error(monkeypatch) -> None:
    import ground.cli.plant as plant_cli

    def boom(*_a, **_k):
        raise RuntimeError("boom")

    monkeypatch.setattr(plant_cli, "_options", boom)
    r = CliRunner().invoke(app, ["plant", "options", "crane"])
    assert r.exit_code == 1 and r.stderr.startswith("error: boom (RuntimeError;")
    r = CliRunner().invoke(app, ["--debug", "plant", "options", "crane"])
    assert isinstance(r.exception, RuntimeError)


def test_one_trim_grammar(strict_json) -> None:
    """`--trim VX,VZ` in plant trim, design and analyze; the named forms stay accepted."""
    runner = CliRunner()
    a = strict_json(
        runner.invoke(app, ["plant", "trim", "quadrotor", "--trim", "2.5,1.5", "--json"]).stdout
    )
    b = strict_json(
        runner.invoke(
            app, ["plant", "trim", "quadrotor", "--vx", "2.5", "--vz", "1.5", "--json"]
        ).stdout
    )
    assert a["x"] == b["x"] and a["y"] == [2.5, 1.5]
