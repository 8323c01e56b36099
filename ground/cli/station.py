"""`wnc station`: the live ground station (the multi-delay controller in real time over a radio),
and `wnc report`: the figures of a recorded run (live or simulated)."""

from __future__ import annotations

import json
import math
import re
import signal
import sys
from collections import deque
from pathlib import Path
from typing import Any

import typer

app = typer.Typer(
    help="The live ground station: the multi-delay controller in real time over a radio.",
    no_args_is_help=True,
)

#: Command profiles of --profile: name -> scenario whose command it is.
PROFILES = ("quadrotor-climb",)
#: State estimators of --estimator (ground.node.estimation.ESTIMATORS, without its imports).
ESTIMATORS = ("none", "kf", "ukf")
_NAME_RE = re.compile(r"^[A-Za-z0-9_-]{1,64}$")
_RECORD = typer.Option(None, "--record", help="Write the run to this folder.")
_OUT = typer.Option(..., "--out", help="Controller file to write (JSON).")
_ZLISTEN = typer.Option(
    None, "--zenoh-listen", help="zenoh endpoint to listen on, e.g. tcp/127.0.0.1:7447 (repeat)."
)
_ZCONNECT = typer.Option(None, "--zenoh-connect", help="zenoh endpoint to connect to (repeatable).")
_KEY = typer.Option(
    None,
    "--key",
    help="Link key file the commands are signed with (default: $WNC_KEY_FILE, else "
    "keys/link.key; `wnc keys new`).",
    show_default=False,
)
_UNSIGNED = typer.Option(
    False,
    "--unsigned",
    help="Send unsigned commands, for a board without signing code (the Uno, --board uno-sim); "
    "the PIC32 and the emulated node reject them.",
)


def _fail(message: str, code: int = 2) -> typer.Exit:
    typer.echo(f"error: {message}", err=True)
    return typer.Exit(code=code)


def _crosscheck(inputs: Any, node: str) -> None:
    """The node description's plant and signals are the plant's (ground.controller.crosscheck,
    as `wnc hil run`); the controller's fit to the node was checked by load_inputs."""
    from ground.controller.crosscheck import MismatchError, check_node_plant

    try:
        check_node_plant(inputs.cfg, node)
    except MismatchError as exc:
        raise _fail(str(exc)) from None


def command_signing(key: Path | None, unsigned: bool) -> Any:
    """The station's signing of ``--key``/``--unsigned`` (None: unsigned commands).

    Parameters
    ----------
    key : pathlib.Path or None
        ``--key`` (None: ``$WNC_KEY_FILE``, else ``keys/link.key``).
    unsigned : bool
        ``--unsigned``.

    Returns
    -------
    ground.station.signing.StationSigning or None

    Raises
    ------
    typer.Exit
        Exit 2 with one sentence: both options, or a key or timestamp file that cannot be used.
    """
    if unsigned:
        if key is not None:
            raise _fail("--key and --unsigned exclude each other (unsigned commands need no key)")
        return None
    from ground.protocol.link_key import KeyFileError, default_key_path
    from ground.station.signing import SigningStateError, StationSigning

    path = default_key_path() if key is None else key
    try:
        return StationSigning.from_key_file(path)
    except KeyFileError as exc:
        raise _fail(f"{exc} (or --unsigned for a board without link security, the Uno)") from None
    except SigningStateError as exc:
        raise _fail(str(exc)) from None


def _on_sigterm(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt  # the loop stops cleanly and the record is written


def _profile(name: str | None) -> Any:
    if name is None:
        return None
    if name == "quadrotor-climb":
        import numpy as np

        from scenarios.controllers import scenario_data
        from scenarios.quadrotor import quadrotor_command

        d = scenario_data()
        return quadrotor_command(np.asarray(d["quad_alpha"], dtype=float), d)
    raise AssertionError(name)  # checked before


def check_switching_options(
    controller: str | None,
    bank: str | None,
    trim: str | None,
    eps_s: float | None,
    estimator: str | None,
) -> str | None:
    """The first bad option among ``--controller/--bank/--trim/--eps-s/--estimator``, or None.

    Parameters
    ----------
    controller, bank, trim, eps_s, estimator
        The options as given.

    Returns
    -------
    str or None

    Examples
    --------
    >>> check_switching_options(None, None, None, None, None)
    'give one of --controller FILE or --bank FILE'
    """
    if (controller is None) == (bank is None):
        return "give one of --controller FILE or --bank FILE"
    if bank is None and (trim is not None or eps_s is not None):
        return "--trim and --eps-s apply with --bank only"
    if eps_s is not None and not (math.isfinite(eps_s) and 0.0 < eps_s < 1.0):
        return f"--eps-s must be a number in (0, 1) (got {eps_s})"
    if estimator is not None and estimator not in ESTIMATORS:
        return f"--estimator must be one of {', '.join(ESTIMATORS)} (got {estimator!r})"
    return None


def check_options(
    duration: float | None,
    late_bound_ms: float,
    link_loss_cycles: int,
    release: float,
    name: str,
    profile: str | None,
) -> str | None:
    """The first bad option of ``wnc station run`` as one sentence, or None.

    Parameters
    ----------
    duration, late_bound_ms, link_loss_cycles, release, name, profile
        The options as given.

    Returns
    -------
    str or None

    Examples
    --------
    >>> check_options(-1.0, 1.0, 3, 1.0, "quad", None)
    '--duration must be a finite number of seconds > 0 (got -1.0)'
    """
    if duration is not None and not (math.isfinite(duration) and duration > 0.0):
        return f"--duration must be a finite number of seconds > 0 (got {duration})"
    if not (math.isfinite(late_bound_ms) and late_bound_ms > 0.0):
        return f"--late-bound-ms must be a finite number > 0 (got {late_bound_ms})"
    if not 1 <= link_loss_cycles <= 1000:
        return f"--link-loss-cycles must be 1 to 1000 (got {link_loss_cycles})"
    if not (math.isfinite(release) and release >= 0.0):
        return f"--release must be a finite number of seconds >= 0 (got {release})"
    if not _NAME_RE.match(name):
        return f"--name must be 1 to 64 letters, digits, '_' or '-' (got {name!r})"
    if profile is not None and profile not in PROFILES:
        return f"--profile must be one of {', '.join(PROFILES)} (got {profile!r})"
    return None


class JsonLines:
    """Telemetry and events as JSON lines on stdout (strict JSON: no NaN)."""

    def telemetry(self, msg: dict[str, Any]) -> None:
        """One line ``{"telemetry": {...}}``."""
        sys.stdout.write(json.dumps({"telemetry": msg}, allow_nan=False) + "\n")
        sys.stdout.flush()

    def event(self, msg: dict[str, Any]) -> None:
        """One line ``{"event": {...}}``."""
        sys.stdout.write(json.dumps({"event": msg}, allow_nan=False) + "\n")
        sys.stdout.flush()

    def close(self) -> None:
        """Nothing to release."""


class StderrEvents:
    """Events as one line each on stderr (when neither a console nor JSON lines is wanted)."""

    def telemetry(self, msg: dict[str, Any]) -> None:
        """Not shown."""

    def event(self, msg: dict[str, Any]) -> None:
        """``[t] event: message``."""
        typer.echo(f"[{msg['t_s']:9.3f} s] {msg['event']}: {msg['message']}", err=True)

    def close(self) -> None:
        """Nothing to release."""


@app.command("run")
def run(
    node: str = typer.Option(..., "--node", help="Node description TOML (or a plant name)."),
    controller: str = typer.Option(None, "--controller", help="Controller file (JSON); or --bank."),
    radio: str = typer.Option(..., "--radio", help="Radio port serial:PATH or serial:PATH:BAUD."),
    duration: float = typer.Option(None, "--duration", help="Run time, s (default: until ^C)."),
    record: Path = _RECORD,
    json_lines: bool = typer.Option(
        False, "--json-lines", help="Telemetry and events as JSON lines on stdout."
    ),
    name: str = typer.Option("node", "--name", help="Node name on the bus (wnc/<name>/...)."),
    late_bound_ms: float = typer.Option(
        1.0, "--late-bound-ms", help="A tick later than this, ms, is counted and raised."
    ),
    link_loss_cycles: int = typer.Option(
        3, "--link-loss-cycles", help="Cycles without a complete one that make a link loss."
    ),
    profile: str = typer.Option(
        None, "--profile", help="External command profile: quadrotor-climb (§5.4)."
    ),
    release: float = typer.Option(
        2.0, "--release", help="Station time at which --profile starts, s."
    ),
    rt_priority: int = typer.Option(
        0, "--rt-priority", help="Run the loop under SCHED_FIFO at this priority (1-99; 0 off)."
    ),
    zenoh_listen: list[str] = _ZLISTEN,
    zenoh_connect: list[str] = _ZCONNECT,
    mavlink: str = typer.Option(
        None, "--mavlink", help="MAVLink telemetry to ground control: udpout:HOST:PORT."
    ),
    mavlink_rate: float = typer.Option(
        10.0, "--mavlink-rate", help="Rate of the NAMED_VALUE_FLOAT messages, Hz (0-50)."
    ),
    bank: str = typer.Option(
        None,
        "--bank",
        help="Controller bank (JSON) instead of --controller: the switching supervisor runs "
        'and takes {"trim": [vx, vz]} requests on wnc/<name>/command.',
    ),
    trim: str = typer.Option(
        None, "--trim", help="With --bank: trim VX,VZ (m/s) the plant rests at at the start."
    ),
    eps_s: float = typer.Option(
        None,
        "--eps-s",
        help="With --bank: eps_s of the settling wait, in (0, 1) (default the bank's).",
    ),
    estimator: str = typer.Option(
        None, "--estimator", help="State estimator: none, kf, ukf (default the node description's)."
    ),
    key: Path = _KEY,
    unsigned: bool = _UNSIGNED,
) -> None:
    """Run the ground node in real time: receive, reconstruct, control, transmit.

    Ticks at T_s / r_p of the host's monotonic clock; measures each tick's lateness, supervises
    the measurement link (incomplete cycles, resyncs, rejected frames, loss and recovery) and
    reports telemetry and events. The command frames are MAVLink 2 signed with the link key
    (the emulated node and the PIC32 verify them), unless --unsigned (the Uno).
    Exit 1 if no complete cycle ever arrived or the port closed.
    """
    from ground.station.realtime import check_priority, use_realtime_priority

    problem = check_options(duration, late_bound_ms, link_loss_cycles, release, name, profile)
    problem = problem or check_priority(rt_priority)
    if not problem and not (math.isfinite(mavlink_rate) and 0.0 < mavlink_rate <= 50.0):
        problem = f"--mavlink-rate must be > 0 and at most 50 Hz (got {mavlink_rate})"
    if not problem and mavlink is not None:
        from ground.station.mavlink_out import parse_udpout

        try:
            parse_udpout(mavlink)
        except ValueError as exc:
            problem = str(exc)
    problem = problem or check_switching_options(controller, bank, trim, eps_s, estimator)
    if problem:
        raise _fail(problem)
    from ground.cli.station_setup import build_estimator, build_switching, parse_trim_option
    from ground.controller.runtime import RuntimeController
    from ground.station.inputs import load_inputs, load_node
    from ground.station.loop import Station, StationOptions
    from ground.station.port import StationError, open_radio, parse_radio

    switching = None
    try:
        path, baud = parse_radio(radio)
        start_trim = parse_trim_option(trim)
        if bank is not None:
            inputs, switching = build_switching(load_node(node), bank, start_trim, eps_s)
        else:
            inputs = load_inputs(node, controller)
            _crosscheck(inputs, node)
        kind = inputs.cfg.estimator if estimator is None else estimator
        lm = None
        if switching is not None:
            lm = {p.name: p.controller.lm for p in switching.sup.bank.points}[inputs.name]
        stage = build_estimator(kind, inputs.cfg, inputs.controller_file, lm)
        if record is not None and record.exists() and not record.is_dir():
            raise StationError(f"--record {record} exists and is not a folder")
        signing = command_signing(key, unsigned)
        port = open_radio(path, baud)
    except StationError as exc:
        raise _fail(str(exc)) from None
    outputs: list[Any] = []
    try:
        if switching is not None:
            ctrl: Any = switching.sup
        else:
            ctrl = RuntimeController.from_controller_file(inputs.controller_file, inputs.cfg.sub_s)
        opts = StationOptions(
            node_name=name,
            late_bound_s=late_bound_ms * 1e-3,
            link_loss_cycles=link_loss_cycles,
            omega_profile=_profile(profile),
            release_s=release,
        )
        if json_lines:
            outputs.append(JsonLines())
        elif sys.stderr.isatty():
            from ground.station.console import ConsoleView

            cfg0 = inputs.cfg
            outputs.append(
                ConsoleView([m.name for m in cfg0.measured], [c.name for c in cfg0.commands])
            )
        else:
            outputs.append(StderrEvents())
        commands: deque[dict[str, Any]] = deque()
        if mavlink is not None:
            from ground.station.mavlink_out import MavlinkOut

            cfg = inputs.cfg
            outputs.append(
                MavlinkOut(
                    mavlink,
                    cfg.plant,
                    [s.name for s in cfg.measured],
                    [c.name for c in cfg.commands],
                    cfg.sysid,
                    cfg.compid,
                    mavlink_rate,
                )
            )
        if zenoh_listen or zenoh_connect:
            from ground.station.bus import ZenohBus, open_session
            from ground.station.inputs import summary

            try:
                session = open_session(zenoh_listen or [], zenoh_connect or [])
            except ValueError as exc:
                raise _fail(str(exc)) from None
            outputs.append(ZenohBus(session, name, summary(inputs, name), commands, inputs.n_omega))
        if record is not None:
            from ground.station.record import EventLog

            outputs.append(EventLog(record))
        signal.signal(signal.SIGTERM, _on_sigterm)
        station = Station(
            inputs, ctrl, port.fd, opts, outputs, commands, switching=switching, estimator=stage,
            signing=signing,
        )  # fmt: skip
        try:
            use_realtime_priority(rt_priority)
        except StationError as exc:
            raise _fail(str(exc), 1) from None
        result = station.run(duration)
    finally:
        port.close()
        for out in outputs:
            out.close()
    typer.echo(f"station: loop stopped ({result.stop}); writing the record", err=True)
    from ground.station.record import run_record

    metrics, arrays, cols = run_record(result, opts, inputs.name, duration)
    if record is not None:
        from emulator.cosim.output import write_run

        write_run(record, metrics, arrays, cols)
    brief = {k: metrics[k] for k in ("stop", "ticks", "lateness", "tick_cost", "late_ticks")}
    brief["link"] = metrics["link"]
    brief["signed"] = metrics["signing"]["signed"]
    if json_lines:
        sys.stdout.write(json.dumps({"summary": brief}, allow_nan=False) + "\n")
    else:
        _print_summary(metrics)
    if result.stop == "radio port closed":
        raise _fail(f"the station stopped because the radio port {path} was closed", 1)
    if result.link["complete"] == 0:
        raise _fail(f"no complete measurement cycle arrived on {path}", 1)


def _ms(v: float | None) -> str:
    return "-" if v is None else f"{v * 1e3:.3f} ms"


def _print_summary(metrics: dict[str, Any]) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(
        title=f"station {metrics['node']}: {metrics['elapsed_s']:.2f} s, stop: {metrics['stop']}"
    )
    table.add_column("")
    table.add_column("p50")
    table.add_column("p99")
    table.add_column("max")
    for key in ("lateness", "tick_cost"):
        q = metrics[key]
        table.add_row(key.replace("_", " "), _ms(q["p50_s"]), _ms(q["p99_s"]), _ms(q["max_s"]))
    Console(stderr=True).print(table)
    link = metrics["link"]
    typer.echo(
        f"ticks {metrics['ticks']}, late {metrics['late_ticks']}; link {link['state']}: "
        f"{link['complete']} complete, {link['incomplete']} incomplete cycles, "
        f"{link['rejected']} rejected frames, {link['resyncs']} resyncs, "
        f"{link['losses']} losses",
        err=True,
    )
    sg = metrics["signing"]
    typer.echo(
        f"commands signed (MAVLink 2, link id {sg['link_id']}; next timestamp "
        f"{sg['next_timestamp']} stored in {sg['state_file']})"
        if sg["signed"]
        else "commands unsigned (--unsigned)",
        err=True,
    )


@app.command("controller")
def export_controller(
    scenario: str = typer.Argument(..., help="Scenario whose loop to write: quadrotor-climb."),
    out: Path = _OUT,
) -> None:
    """Write the controller of a co-simulation scenario as a controller file.

    The station running this file runs the same controller as `wnc sim SCENARIO`.
    """
    if scenario not in PROFILES:
        raise _fail(f"SCENARIO must be one of {', '.join(PROFILES)} (got {scenario!r})")
    if not out.parent.is_dir():
        raise _fail(f"--out folder {out.parent} does not exist")
    from ground.controller.controller_file import save
    from ground.protocol.node_config import load_node_config
    from scenarios.controllers import loop_controller_file, quadrotor_loop

    cfg = load_node_config("quadrotor")
    save(loop_controller_file(quadrotor_loop(cfg), 1.0 / cfg.sub_s), out)
    typer.echo(str(out))
