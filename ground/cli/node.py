"""`wnc node`: the plant side without hardware (`wnc node emulate`)."""

from __future__ import annotations

import json
import math
import signal
import sys
from pathlib import Path
from typing import Any

import typer

app = typer.Typer(help="The plant side without hardware.", no_args_is_help=True)

_RECORD = typer.Option(None, "--record", help="Write the plant-side run here.")
_READY = typer.Option(
    None, "--ready-file", help="Create this file when the real-time loop starts (scripts)."
)
_KEY = typer.Option(
    None,
    "--key",
    help="Link key file commands must be signed with (default: $WNC_KEY_FILE, else "
    "keys/link.key); --board host only.",
    show_default=False,
)


def _fail(message: str, code: int = 2) -> typer.Exit:
    typer.echo(f"error: {message}", err=True)
    return typer.Exit(code=code)


def _on_sigterm(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt  # the loop stops cleanly and the record is written


#: ``--board`` values: the host build of the board main loop, the Uno's image on simavr.
_BOARDS = ("host", "uno-sim")


def _plant_side(
    board: str, cfg: Any, model: Any, x0: Any, step: float, fd: int, key: bytes | None
) -> Any:
    """The real-time plant side for ``--board`` (ValueError on a bad step, FileNotFoundError or
    ImportError on a missing build)."""
    if board == "uno-sim":
        from hil.live_uno import SimUnoPlantSide

        return SimUnoPlantSide(cfg, model, x0, step, fd)
    from emulator.node.realtime import RealtimePlantSide

    return RealtimePlantSide(cfg, model, x0, step, fd, key=key)


def verify_key(board: str, key: Path | None, unsigned: bool) -> bytes | None:
    """The link key the plant side verifies commands with (None: unsigned commands).

    ``--board host`` verifies by default (as the PIC32 image); ``--board uno-sim`` cannot (the
    Uno image has no signing code) and takes unsigned commands only.

    Parameters
    ----------
    board : str
        ``--board``.
    key : pathlib.Path or None
        ``--key`` (None: ``$WNC_KEY_FILE``, else ``keys/link.key``).
    unsigned : bool
        ``--unsigned``.

    Returns
    -------
    bytes or None

    Raises
    ------
    typer.Exit
        Exit 2 with one sentence: conflicting options, or a key file that cannot be used.
    """
    if key is not None and (unsigned or board == "uno-sim"):
        why = "--unsigned" if unsigned else "--board uno-sim (the Uno image has no signing code)"
        raise _fail(f"--key does not apply with {why}")
    if unsigned or board == "uno-sim":
        return None
    from ground.protocol.link_key import KeyFileError, default_key_path, load_key

    try:
        return load_key(default_key_path() if key is None else key)
    except KeyFileError as exc:
        raise _fail(f"{exc} (or --unsigned to accept unsigned commands)") from None


def parse_trim(text: str | None) -> tuple[float, float] | None:
    """``--trim VX,VZ`` → ``(vx, vz)`` in m/s, or None; ValueError with one sentence.

    Examples
    --------
    >>> parse_trim("1,0")
    (1.0, 0.0)
    """
    if text is None:
        return None
    parts = text.split(",")
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        vals = ()
    if len(vals) != 2 or not all(math.isfinite(v) for v in vals):
        raise ValueError(f"--trim must be VX,VZ in m/s (two finite numbers), got {text!r}")
    return vals[0], vals[1]


@app.command("emulate")
def emulate(
    plant: str = typer.Argument(..., help="Plant (node description firmware/config/PLANT.toml)."),
    radio: str = typer.Option(..., "--radio", help="Radio port serial:PATH or serial:PATH:BAUD."),
    duration: float = typer.Option(None, "--duration", help="Run time, s (default: until ^C)."),
    record: Path = _RECORD,
    trim: str = typer.Option(
        None, "--trim", help="Quadrotor initial trim VX,VZ, m/s (default the plant's (1, 0))."
    ),
    dt: float = typer.Option(None, "--dt", help="Plant step, s (default T_s / r_p)."),
    as_json: bool = typer.Option(False, "--json", help="Print the summary as one JSON object."),
    rt_priority: int = typer.Option(
        0, "--rt-priority", help="Run the loop under SCHED_FIFO at this priority (1-99; 0 off)."
    ),
    ready_file: Path = _READY,
    board: str = typer.Option(
        "host",
        "--board",
        help="Plant-side firmware: host (host build of the board main loop) or uno-sim (the "
        "Uno's HIL image on simavr, paced to real time; unsigned commands only).",
    ),
    key: Path = _KEY,
    unsigned: bool = typer.Option(
        False, "--unsigned", help="Accept unsigned commands (as the Uno) instead of verifying."
    ),
) -> None:
    """Run the plant model and the plant-side firmware (host build of the board main loop) in
    real time on a radio port: the station's counterpart without hardware.

    The plant is held at its trim until the first complete command cycle arrives. With
    --board host the firmware accepts only commands signed with the link key (as the PIC32),
    unless --unsigned; rejected frames are counted and never move an actuator.
    """
    from ground.protocol.node_config import load_node_config
    from ground.station.port import StationError, open_radio, parse_radio
    from ground.station.realtime import check_priority, use_realtime_priority

    problem = check_priority(rt_priority)
    if problem:
        raise _fail(problem)
    if board not in _BOARDS:
        raise _fail(f"--board must be one of {', '.join(_BOARDS)} (got {board!r})")

    if duration is not None and not (math.isfinite(duration) and duration > 0.0):
        raise _fail(f"--duration must be a finite number of seconds > 0 (got {duration})")
    try:
        vxz = parse_trim(trim)
    except ValueError as exc:
        raise _fail(str(exc)) from None
    from plants.registry import get_plant

    try:
        model = get_plant(plant)
        cfg = load_node_config(plant)
    except (KeyError, ValueError, FileNotFoundError):
        raise _fail(f"PLANT must be a plant with a node description, got {plant!r}") from None
    if vxz is not None and plant != "quadrotor":
        raise _fail("--trim VX,VZ applies to the quadrotor only")
    step = cfg.sub_s if dt is None else dt
    if not (math.isfinite(step) and 0.0 < step <= cfg.sub_s):
        raise _fail(f"--dt must be > 0 and at most T_s / r_p = {cfg.sub_s:g} s (got {dt})")
    op = model.trim(*vxz) if vxz is not None else model.trim()
    link_key = verify_key(board, key, unsigned)
    import numpy as np

    from emulator.node.realtime import plant_record
    from ground.station.loop import quantiles_s

    try:
        path, baud = parse_radio(radio)
        port = open_radio(path, baud)
    except StationError as exc:
        raise _fail(str(exc)) from None
    try:
        try:
            side = _plant_side(board, cfg, model, op.x, step, port.fd, link_key)
        except ValueError as exc:
            raise _fail(str(exc)) from None
        except (ImportError, FileNotFoundError) as exc:
            raise _fail(str(exc), 1) from None
        signal.signal(signal.SIGTERM, _on_sigterm)
        try:
            use_realtime_priority(rt_priority)
        except StationError as exc:
            raise _fail(str(exc), 1) from None
        if ready_file is not None:
            ready_file.write_text(f"{path}\n")
        rec = side.run(duration)
    finally:
        port.close()
    arrays = plant_record(rec, cfg)
    summary = {
        "plant": plant,
        "stop": rec.stop,
        "ticks": len(rec.t),
        "t0_monotonic_s": rec.t0_monotonic_s,
        "t_release_s": rec.t_release_s,
        "uplink_frames": len(rec.up_frames),
        "bytes_in": rec.bytes_in,
        "safe_at_end": bool(rec.safe[-1]) if rec.safe else True,
        "released_command_cycles": int(rec.released[-1]) if rec.released else 0,
        "incomplete_command_cycles": int(rec.incomplete[-1]) if rec.incomplete else 0,
        "dt_s": step,
        "state_names": list(model.state_names),
        "board": board,
        "lateness": quantiles_s(np.asarray(rec.lateness_s, dtype=float)),
        "signed_commands": link_key is not None,
        "bad_signature": int(rec.counters.get("bad_signature", 0)),
    }
    if board == "uno-sim":
        from hil.live_uno import sim_uno_record

        summary["uno_sim"] = sim_uno_record(rec)
    if record is not None:
        from emulator.cosim.output import write_run

        cols: dict[str, Any] = {"t_s": arrays["t"]}
        for i, n in enumerate(model.state_names):
            cols[n] = arrays["x"][:, i]
        for i, c in enumerate(cfg.commands):
            cols[c.name] = arrays["u_applied"][:, i]
        write_run(record, {"scenario": "node-emulate", **summary}, arrays, cols)
    if as_json:
        sys.stdout.write(json.dumps(summary, allow_nan=False) + "\n")
    else:
        typer.echo(
            f"{plant}: {summary['ticks']} ticks, stop: {rec.stop}, command cycles "
            f"{summary['released_command_cycles']} released / "
            f"{summary['incomplete_command_cycles']} incomplete, "
            f"{'safe' if summary['safe_at_end'] else 'commanded'} at the end",
            err=True,
        )
    if summary["bad_signature"]:
        typer.echo(
            f"warning: {summary['bad_signature']} command frames failed the signature check "
            "(unsigned, another key or replayed) and were dropped: does the station sign with "
            "the same link key?",
            err=True,
        )
    if rec.stop == "radio port closed":
        raise _fail(f"the plant side stopped because the radio port {path} was closed", 1)
    if rec.stop == "signed commands":
        raise _fail(
            "the station sends signed commands, but the Uno image has no signing code (it "
            "would drop every command): run the station unsigned for --board uno-sim",
            1,
        )
    if rec.stop.startswith("firmware crashed"):
        raise _fail(f"the simulated Uno stopped: {rec.stop}", 1)
