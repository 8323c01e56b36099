"""`wnc protocol`: Transmission scheme: delays, frame codec, vectors (binding to the C core)."""

from __future__ import annotations

import dataclasses
import json
from enum import StrEnum
from typing import Annotated, Any

import typer

from ground.cli import validate
from ground.cli.errors import fail
from ground.cli.output import echo_json

app = typer.Typer(
    help="Transmission scheme: delays, frame codec, vectors (binding to the C core).",
    no_args_is_help=True,
)


class _ModeName(StrEnum):
    dqi = "dqi"
    linear_delayed = "linear_delayed"
    foh = "foh"
    zoh = "zoh"


def _core():
    try:
        from ground.protocol import core
    except ImportError as exc:
        raise fail(f"the C core binding is not built ({exc}); run `make build`", 1) from None
    return core


@app.command()
def delay(
    n_signals: Annotated[int, typer.Option("--n-signals", help="Signals n_s per cycle.")],
    ts: Annotated[float, typer.Option("--ts", help="Slot length T_s, in s.")],
    rp: Annotated[int, typer.Option("--rp", help="Copies per slot r_p (>= 2).")] = 2,
    n_groups: Annotated[
        int | None,
        typer.Option("--n-groups", help="Slot groups n_g, 1..n_s (default n_s: one per slot)."),
    ] = None,
    mode: Annotated[
        _ModeName, typer.Option("--mode", help="Reconstruction at the receiver.")
    ] = _ModeName.dqi,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Cycle length (n_g+1)·T_s and per-direction delay τ (3·(n_g+1)·T_s with DQI), from the C core.

    n_g is the number of slot groups (one frame each per slot; n_g = n_s: one signal per slot,
    the thesis layout). Ticks are sub-slots T_s/r_p (one transmission each).
    """
    core = _core()
    mode_enum = {
        _ModeName.dqi: core.Mode.DQI,
        _ModeName.linear_delayed: core.Mode.LIN_DELAYED,
        _ModeName.foh: core.Mode.FOH,
        _ModeName.zoh: core.Mode.ZOH,
    }[mode]
    # The core's limits (wnc_delay.h), checked here so that the user reads them, not a C code.
    validate.int_range("--n-signals", n_signals, 1, 255)
    validate.int_range("--rp", rp, 2, 255)
    validate.finite_positive("--ts", ts, unit="s")
    if n_groups is not None:
        validate.int_range("--n-groups", n_groups, 1, n_signals)
    try:
        result = core.delay(n_signals, ts, rp, mode_enum, n_groups)
    except core.WncError as exc:
        raise fail(f"the core rejects n_s={n_signals}, T_s={ts} s, r_p={rp} ({exc})") from None
    if json_out:
        echo_json(dataclasses.asdict(result))
        return
    typer.echo(
        f"n_s={result.n_signals}, n_g={result.n_groups}, T_s={result.ts_s} s, r_p={result.rp}, "
        f"mode={result.mode}: "
        f"cycle = {result.cycle_s:.6g} s ({result.cycle_ticks} ticks of {result.tick_s:.6g} s), "
        f"tau = {result.tau_s:.6g} s ({result.tau_ticks} ticks)"
    )


@app.command()
def decode(
    hex_bytes: Annotated[str, typer.Argument(help="Bytes as hex (spaces allowed).")],
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Decode MAVLink 2 bytes of the WNC dialect with the C decoder; print frames and counters."""
    try:
        data = bytes.fromhex(hex_bytes.replace(" ", ""))
    except ValueError as exc:
        raise fail(f"HEX_BYTES must be hexadecimal bytes (spaces allowed): {exc}") from None
    core = _core()
    dec = core.Decoder()
    frames = dec.push(data)
    result = {
        "frames": [{**dataclasses.asdict(f), "kind": f.kind.name} for f in frames],
        "counters": dec.counters,
    }
    if json_out:
        echo_json(result)
        return
    for f in result["frames"]:
        typer.echo(" ".join(f"{k}={v}" for k, v in f.items()))
    typer.echo(" ".join(f"{k}={v}" for k, v in dec.counters.items()))


@app.command()
def vectors(
    path: Annotated[
        str,
        typer.Option(
            "--path", help="Vector file to check (the repository's: tests/vectors/frames.json)."
        ),
    ],
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Check a file of frame vectors: C encoding == stored bytes == pymavlink; C decodes them.

    Exit code 1 if any vector disagrees. The file is the caller's (the product reads no test
    data): the repository's vectors are ``tests/vectors/frames.json``.
    """
    from pathlib import Path

    core = _core()
    from ground.protocol import mavlink_dialect

    file = Path(path)
    try:
        doc = json.loads(file.read_text())
        mavlink_dialect.dialect()
    except (OSError, ValueError, ImportError) as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(code=2) from exc
    bad = []
    for i, v in enumerate(doc["frames"]):
        f = v["fields"]
        try:
            frame = core.Frame.from_fields(v["name"], f, v["seq"], v["sysid"], v["compid"])
        except (KeyError, TypeError) as exc:
            typer.echo(f"error: {file}: frame {i} is not a WNC_SLOT/WNC_GROUP/WNC_DONE message "
                       f"({exc})", err=True)  # fmt: skip
            raise typer.Exit(code=2) from exc
        c_hex = core.encode_frame(frame).hex()
        py_hex = mavlink_dialect.encode(v["name"], f, v["seq"], v["sysid"], v["compid"]).hex()
        decoded = core.decode_frames(bytes.fromhex(v["hex"]))
        if not (c_hex == py_hex == v["hex"] and decoded == [frame]):
            bad.append(i)
    rejected = [not core.decode_frames(bytes.fromhex(r["hex"])) for r in doc.get("rejects", [])]
    result: dict[str, Any] = {
        "file": str(file),
        "frames": len(doc["frames"]),
        "mismatched": bad,
        "rejects": len(rejected),
        "rejects_accepted": [i for i, ok in enumerate(rejected) if not ok],
    }
    ok = not bad and all(rejected)
    if json_out:
        echo_json({**result, "ok": ok})
    else:
        typer.echo(
            f"{result['frames']} vectors: {len(bad)} mismatched {bad}; "
            f"{result['rejects']} mutated frames: {len(result['rejects_accepted'])} accepted"
        )
    if not ok:
        raise typer.Exit(code=1)
