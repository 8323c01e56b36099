"""`wnc radio`: the 802.15.4 radio model in real time (``wnc radio bridge``)."""

from __future__ import annotations

import signal
import sys
from typing import Any

import typer

from ground.cli.output import echo_json

app = typer.Typer(help="The 802.15.4 radio model in real time.", no_args_is_help=True)

_LINK = typer.Option(
    None,
    "--link",
    "--radio",
    help="Radio parameter override KEY=VALUE, repeatable, as `wnc sim --radio`"
    " (e.g. ge_p_good_to_bad=0.05).",
)


def _fmt_s(v: float | None) -> str:
    return "-" if v is None else f"{v * 1e3:.3f} ms"


def _print_table(report: dict[str, Any]) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"radio bridge: {report['elapsed_s']:.2f} s, stop: {report['stop']}")
    table.add_column("")
    table.add_column("A → B")
    table.add_column("B → A")
    ab, ba = report["a_to_b"], report["b_to_a"]
    for key in (
        "frames_offered",
        "frames_delivered",
        "frames_lost",
        "frames_in_flight",
        "frames_dropped_overflow",
        "bytes_offered",
        "bytes_delivered",
    ):
        table.add_row(key.replace("_", " "), str(ab[key]), str(ba[key]))
    for group in ("lateness", "delay"):
        for q in ("p50_s", "p99_s", "max_s"):
            table.add_row(f"{group} {q[:-2]}", _fmt_s(ab[group][q]), _fmt_s(ba[group][q]))
    Console().print(table)


def _on_sigterm(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt  # the bridge stops cleanly and prints its counters


@app.command("bridge")
def bridge(
    port_a: str = typer.Argument(None, metavar="PTY_A", help="Serial device or pty of side A."),
    port_b: str = typer.Argument(None, metavar="PTY_B", help="Serial device or pty of side B."),
    link: list[str] = _LINK,
    make_ptys: bool = typer.Option(
        False, "--make-ptys", help="Create a pty pair per side and print the names to open."
    ),
    duration: float = typer.Option(None, "--duration", help="Run time, s (default: until ^C)."),
    seed: int = typer.Option(1, "--seed", help="Seed of the radio networks (as `wnc sim`)."),
    distance: float = typer.Option(
        None, "--distance", help="Distance A-B, m (default: the scenarios', 20 m)."
    ),
    channels: int = typer.Option(
        2, "--channels", help="2: one network per direction (as `wnc sim`); 1: one shared."
    ),
    max_payload: int = typer.Option(
        100, "--max-payload", help="Largest frame payload, B (XBee 802.15.4: 100)."
    ),
    ro_chars: float = typer.Option(
        3.0, "--ro-chars", help="Packetization timeout in character times (XBee RO, default 3)."
    ),
    baud: int = typer.Option(115_200, "--baud", help="Baud rate of the ports (character time)."),
    no_ack: bool = typer.Option(
        False, "--no-ack", help="Send without ACK request and retries (XBee MM=1)."
    ),
    as_json: bool = typer.Option(False, "--json", help="Print the counters as one JSON object."),
    rt_priority: int = typer.Option(
        0, "--rt-priority", help="Run the loop under SCHED_FIFO at this priority (1-99; 0 off)."
    ),
) -> None:
    """Apply the 802.15.4 channel model between two serial byte streams, in real time.

    Bytes read on one side are framed like a transparent-mode module (timeout or maximum
    payload), go through CSMA-CA/ACK timing, airtime and losses, and are written to the other
    side at their delivery instant. Counters and lateness are printed at the end.
    """
    from emulator.radio.bridge import (
        BridgeConfig,
        BridgeError,
        RadioBridge,
        load_link,
        make_pty,
        open_serial,
        parse_link_overrides,
    )

    ends = []
    try:
        if duration is not None and not duration > 0.0:
            raise BridgeError(f"the duration must be > 0 s (got {duration})")
        config = BridgeConfig(
            radio=load_link(parse_link_overrides(link)),
            max_payload_bytes=max_payload,
            packet_timeout_chars=ro_chars,
            baud=baud,
            channels=channels,
            distance_m=_scenario_distance_m() if distance is None else distance,
            seed=seed,
            ack_request=not no_ack,
        )
        signal.signal(signal.SIGTERM, _on_sigterm)
        if make_ptys:
            if port_a is not None or port_b is not None:
                raise BridgeError("give either PTY_A and PTY_B or --make-ptys, not both")
            ends = [make_pty(), make_pty()]
            for side, end in zip("AB", ends, strict=True):
                typer.echo(f"{side} {end.name}")
            sys.stdout.flush()
        else:
            if port_a is None or port_b is None:
                raise BridgeError("give two serial ports PTY_A PTY_B, or --make-ptys")
            if port_a == port_b:
                raise BridgeError(f"PTY_A and PTY_B are the same device ({port_a})")
            ends.append(open_serial(port_a, baud))
            ends.append(open_serial(port_b, baud))
        from ground.station.port import StationError
        from ground.station.realtime import check_priority, use_realtime_priority

        problem = check_priority(rt_priority)
        if problem:
            raise BridgeError(problem)
        bridge_loop = RadioBridge(config, ends[0], ends[1])
        try:
            use_realtime_priority(rt_priority)
        except StationError as exc:
            raise BridgeError(str(exc)) from None
        report = bridge_loop.run(duration)
    except BridgeError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(code=2) from None
    except KeyboardInterrupt:  # before the loop started: nothing to report
        typer.echo("error: interrupted before the bridge started", err=True)
        raise typer.Exit(code=130) from None
    finally:
        for end in ends:
            end.close()
    if as_json:
        echo_json(report)
    else:
        _print_table(report)
    if report["stop"].endswith(" closed"):
        typer.echo(f"error: the bridge stopped because {report['stop']}", err=True)
        raise typer.Exit(code=1)


def _scenario_distance_m() -> float:
    """Plant-ground distance of the co-simulation scenarios (scenarios/data/scenarios.toml), m."""
    from scenarios.controllers import scenario_data

    return float(scenario_data()["distance"])
