"""`wnc hil`: Board-in-the-loop: the real firmware image in simavr or on a board."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer

from ground.cli import validate
from ground.cli.errors import fail as cli_fail
from ground.cli.output import echo_json

app = typer.Typer(
    help="Board-in-the-loop: the real firmware image in simavr or on a board.",
    no_args_is_help=True,
)

# --- run ---
#: Default length of the link check [s]: ~70 uplink cycles of the quadrotor node.
_LINK_DEFAULT_S = 5.0
#: --port value that starts the byte-level board emulator (hil/pty_board.py) instead.
EMULATED_PORT = "emulated"
_DBC = typer.Option(None, "--write-dbc", help="Also write the bench-link DBC to this file (CAN).")
_OUT = typer.Option(None, "--out", help="Output folder of a closed-loop scenario.")
_FORCE = typer.Option(
    False, "--force", help="Write into an --out folder that holds another scenario's run."
)


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return "-" if v is None else str(v)


@app.command("run")
def run(
    port: str = typer.Option(
        ...,
        "--port",
        help="Serial port of the board (UART0; with --can-channel: the radio UART), "
        "e.g. /dev/ttyUSB0; 'emulated': the firmware app on the host behind a pty (no hardware).",
    ),
    plant: str = typer.Option(
        "quadrotor", "--plant", help="Node description firmware/config/<plant>.toml of the image."
    ),
    board: str = typer.Option("uno", "--board", help="Board: uno, mega2560 (or pic32 with CAN)."),
    baud: int = typer.Option(None, "--baud", help="Baud rate of --port (default: the image's)."),
    radio_port: str = typer.Option(
        None, "--radio-port", help="Mega: serial port on the board's UART1 (the radio)."
    ),
    can_channel: str = typer.Option(
        None, "--can-channel", help="Bench link on this CAN channel (e.g. can0) instead of --port."
    ),
    can_interface: str = typer.Option(
        "socketcan", "--can-interface", help="python-can interface: socketcan or virtual."
    ),
    write_dbc: Path = _DBC,
    duration: float = typer.Option(
        None,
        "--duration",
        help="Run length in seconds (default: 5 for the link check, else the scenario's).",
    ),
    out: Path = _OUT,
    scenario: str = typer.Option(
        "link",
        "--scenario",
        help="link (self-test: uplink vectors, downlink ramp), quadrotor-climb or crane-steps "
        "(closed loop in real time with the plant emulator and the ground station).",
    ),
    seed: int = typer.Option(1, "--seed", help="Seed of the radio networks and disturbances."),
    timeout: float = typer.Option(
        None, "--timeout", help="Longest wait for the board's first report, in seconds (default 2)."
    ),
    as_json: bool = typer.Option(False, "--json", help="Print the result as one JSON object."),
    force: bool = _FORCE,
) -> None:
    """Connect to a real board running the HIL image and run it in real time."""
    from rich.console import Console

    from hil.realtime import HilLinkError

    err = Console(stderr=True)

    def fail(msg: str, code: int = 2) -> None:
        raise cli_fail(msg, code)

    validate.finite_positive("--duration", duration, unit="s")
    validate.finite_positive("--timeout", timeout, unit="s")
    validate.int_range("--baud", baud, 1200, 2_000_000)
    validate.int_range("--seed", seed, lo=0)
    realtime = _scenarios("realtime")
    if scenario != "link" and scenario not in realtime:
        fail(f"unknown scenario {scenario!r}; known: link, {', '.join(realtime)}")
    if can_interface not in ("socketcan", "virtual"):
        fail(f"unknown CAN interface {can_interface!r}; use socketcan or virtual")
    if out is not None:
        if scenario == "link":
            fail("--out is for a closed-loop --scenario; the link check writes no folder")
        validate.output_dir("--out", out, scenario, force)
    try:
        result = _run(
            err,
            port,
            plant,
            board,
            baud,
            radio_port,
            can_channel,
            can_interface,
            write_dbc,
            duration,
            out,
            scenario,
            seed,
            timeout,
            as_json,
        )
    except HilLinkError as exc:
        fail(str(exc))
    except (ValueError, FileNotFoundError) as exc:
        fail(str(exc))
    except KeyboardInterrupt:
        fail("interrupted", code=130)
    _report(result, scenario, as_json)


def _run(
    err: Any,
    port: str,
    plant: str,
    board: str,
    baud: int | None,
    radio_port: str | None,
    can_channel: str | None,
    can_interface: str,
    write_dbc: Path | None,
    duration: float | None,
    out: Path | None,
    scenario: str,
    seed: int,
    timeout: float | None,
    as_json: bool,
) -> dict[str, Any]:
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from ground.cli.progress import Progress as PlainProgress
    from ground.protocol.node_config import bench_database, load_node_config
    from hil.run import closed_loop, link_check
    from hil.serial_link import FIRST_DATA_TIMEOUT_S

    cfg = load_node_config(plant)
    if scenario != "link":
        _check_scenario_node(scenario, cfg, plant)
    wait_s = FIRST_DATA_TIMEOUT_S if timeout is None else timeout
    if write_dbc is not None:
        write_dbc.parent.mkdir(parents=True, exist_ok=True)
        write_dbc.write_text(bench_database(cfg).as_dbc_string())
        err.print(f"bench DBC written to {write_dbc}", highlight=False)

    emulated: list[Any] = []

    def connect() -> Any:
        nonlocal port
        if port == EMULATED_PORT:
            from hil.pty_board import PtyBoard

            emulated.append(PtyBoard(cfg, can_channel, can_interface))
            port = emulated[-1].port
            err.print(f"emulated board (firmware app on the host) on {port}", highlight=False)
        if can_channel is not None:
            from hil.can_link import CanBoardNode

            err.print(
                f"connecting: radio on {port}, bench on CAN {can_channel} ({can_interface}) ...",
                highlight=False,
            )
            node: Any = CanBoardNode(
                cfg,
                port,
                can_channel,
                can_interface,
                radio_baud=baud,
                board=board,
                first_data_timeout_s=wait_s,
            )
        else:
            from hil.serial_link import SerialBoardNode

            err.print(f"connecting to the {board} on {port} ...", highlight=False)
            node = SerialBoardNode(cfg, port, baud, board, radio_port, None, wait_s)
        streams = getattr(node, "streams", [getattr(node, "radio", None)])
        if not emulated and any(s is not None and not s.low_latency for s in streams):
            err.print(
                "[yellow]note:[/] the serial driver refused low-latency mode; USB "
                "packet latency may exceed T_s/r_p (FTDI: set latency_timer to 1)"
            )
        err.print("board answered; running in real time", highlight=False)
        return node

    T = duration
    total = (T or _LINK_DEFAULT_S) if scenario == "link" else T
    with Progress(
        TextColumn(f"[bold]{scenario}[/] t ="),
        TextColumn("{task.completed:6.2f} s"),
        BarColumn(),
        TimeElapsedColumn(),
        console=err,
        transient=True,
        disable=as_json or not err.is_terminal,
    ) as bar:
        task = bar.add_task(scenario, total=total)
        # On a terminal the rich bar; piped, a plain line every few seconds (as `wnc sim`).
        plain = None if err.is_terminal or as_json else PlainProgress(
            f"hil run {scenario}", total=total, unit="s"
        )

        def progress(t: float) -> None:
            bar.update(task, completed=max(t, 0.0))
            if plain is not None:
                plain.update(max(t, 0.0))

        try:
            if scenario == "link":
                node = connect()
                try:
                    return link_check(node, cfg, T or _LINK_DEFAULT_S, progress)
                finally:
                    node.close()
            from scenarios import ScenarioOptions, get_scenario
            from scenarios.controllers import scenario_data

            entry = get_scenario(scenario)

            def run_it(out_dir: Path, write: bool, prog: Any, factory: Any) -> Any:
                opts = ScenarioOptions(seed, T, write=write, progress=prog, node_factory=factory)
                return entry(out_dir, opts)

            warmup_s = float(scenario_data()["warmup"])
            return closed_loop(connect, cfg, run_it, warmup_s, out, progress)
        finally:
            for b in emulated:
                b.close()


def _check_scenario_node(scenario: str, cfg: Any, node_source: str) -> None:
    """The node description of ``--plant`` fits the closed-loop scenario's controller.

    The real-time scenarios design their controller for the packaged node description of their
    plant (``load_node_config(plant)`` in ``scenarios/<plant>.py``), so a board whose node
    description differs in plant, signals, tick or link delays would run against a controller
    made for another loop; :class:`ground.controller.crosscheck.MismatchError` (a ValueError:
    exit 2) says which.
    """
    from ground.controller.crosscheck import (
        LoopTiming,
        check_controller_node,
        check_node_plant,
        link_delays_s,
    )
    from ground.protocol.node_config import load_node_config
    from scenarios import get_scenario

    entry = get_scenario(scenario)
    designed = load_node_config(entry.plant)
    tau_u, tau_psi = link_delays_s(designed)
    timing = LoopTiming(
        entry.plant,
        len(designed.commands),
        len(designed.measured),
        1.0 / designed.sub_s,
        tau_u,
        tau_psi,
        f"the controller of scenario {scenario}",
    )
    check_controller_node(timing, cfg, node_source)
    check_node_plant(cfg, node_source)


def _report(result: dict[str, Any], scenario: str, as_json: bool) -> None:
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    if as_json:
        body = result if scenario == "link" else {**result["metrics"], "table": result["table"]}
        echo_json(body)
    elif scenario == "link":
        table = Table(title="link check (ideal loop against the board, real time)")
        for col in ("check", "measured", "expected", "ok"):
            table.add_column(col)
        verdict = {True: "[green]yes[/]", False: "[red]NO[/]", None: "info"}
        for r in result["rows"]:
            table.add_row(
                escape(r["check"]),
                escape(_fmt(r["measured"])),
                escape(r["expected"]),
                verdict[r["ok"]],
            )
        Console().print(table)
        typer.echo("link OK" if result["ok"] else "link check FAILED")
    else:
        table = Table(title=f"{scenario} with the board in the loop (real time)")
        for col in ("metric", "ours", "reference"):
            table.add_column(col)
        for metric, ours, ref in result["table"]:
            table.add_row(escape(metric), escape(_fmt(ours)), escape(_fmt(ref)))
        Console().print(table)
        if result["out_dir"]:
            typer.echo(f"trace and metrics in {result['out_dir']}/")
    if scenario == "link" and not result["ok"]:
        raise typer.Exit(code=1)


# --- sim ---


def _scenarios(kind: str) -> tuple[str, ...]:
    """Registered scenarios whose plant-side node can be a simulated board (``"board"``) or a
    real board in real time (``"realtime"``)."""
    from scenarios import SCENARIOS

    return tuple(name for name, sc in SCENARIOS.items() if getattr(sc, kind))


_BOARD_SCENARIOS = _scenarios("board")


_SIM_BOARD = typer.Option("uno", "--board", help="Simulated board: uno or mega2560.")
_SIM_OUT = typer.Option(None, "--out", help="Output folder (default out/hil-<scenario>).")
_SIM_SEED = typer.Option(1, "--seed", help="Seed of the radio networks and disturbances.")
_SIM_DUR = typer.Option(None, "--duration", help="Simulated time after release, in s.")
_SIM_JSON = typer.Option(False, "--json", help="Print the metrics as one JSON object.")


@app.command("sim")
def sim(
    scenario: str = typer.Argument(..., help=f"Scenario: {', '.join(_BOARD_SCENARIOS)}."),
    board: str = _SIM_BOARD,
    out: Path | None = _SIM_OUT,
    seed: int = _SIM_SEED,
    duration: float | None = _SIM_DUR,
    as_json: bool = _SIM_JSON,
    force: bool = _FORCE,
) -> None:
    """Run a thesis scenario with the real firmware image on a simulated board (simavr, lockstep).

    The board runs build/firmware/<board>-<plant>-hil.elf (`make build`); sensors and actuators
    cross its bench link, radio frames its radio UART, everything else is as in `wnc sim`, whose
    outputs (plots, trace.npz/.csv, metrics.json) this writes too.
    """
    from ground.cli.sim import run_scenario
    from hil.board_node import BoardNode, firmware_elf
    from hil.flash import BOARDS

    if scenario not in _BOARD_SCENARIOS:
        raise typer.BadParameter(
            f"{scenario!r}: board-in-the-loop scenarios are {_BOARD_SCENARIOS}"
        )
    if board not in BOARDS:
        raise typer.BadParameter(f"unknown board {board!r}; known: {', '.join(sorted(BOARDS))}")
    from scenarios import get_scenario

    plant = get_scenario(scenario).plant
    elf = firmware_elf(board, plant)
    if not elf.exists():
        typer.echo(f"error: {elf} is missing; build it with `make build`", err=True)
        raise typer.Exit(code=2)
    run_scenario(
        scenario,
        out if out is not None else Path("out") / f"hil-{scenario}",
        as_json,
        force,
        seed=seed,
        duration_s=duration,
        node_factory=BoardNode.factory(board, elf),
    )
