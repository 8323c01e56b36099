"""`wnc plant`: Plant library: list, trim points, linear approximants, accuracy.

Operating-point options are generic: a plant declares them in ``trim_options`` (CLI flag ->
``{"param", "unit", "default", "help"}``), or, if it does not, they are read from the keyword
arguments of its ``trim`` method. ``wnc plant options <plant>`` lists them; ``trim`` and
``linearize`` accept them as ``--flag VALUE`` after the plant name, e.g.
``wnc plant trim quadrotor --vx 2.5 --vz 1.5 --json``.
"""

from __future__ import annotations

import inspect
import re
from typing import Annotated, Any

import typer

from ground.cli import validate
from ground.cli.errors import fail as _fail
from ground.cli.output import echo_json

app = typer.Typer(
    help="Plant library: list, trim points, linear approximants, accuracy.",
    no_args_is_help=True,
)

_JSON_HELP = "Print one JSON object instead of tables."
_EXTRA = {"allow_extra_args": True, "ignore_unknown_options": True}
_PLANT_ARG_HELP = "Plant name (see `wnc plant list`)."
_IGNORE_HELP = (
    "Print a trim whose input leaves the actuator range of firmware/config/PLANT.toml "
    "(refused otherwise)."
)


def _load(name: str) -> Any:
    from plants.registry import get_plant

    try:
        return get_plant(name)
    except KeyError as exc:
        raise _fail(str(exc.args[0])) from None


def _options(plant: Any) -> dict[str, dict[str, Any]]:
    """The plant's trim options: declared ``trim_options``, else ``trim``'s keyword arguments."""
    declared = getattr(plant, "trim_options", None)
    if declared is not None:
        return {flag: dict(spec) for flag, spec in declared.items()}
    options: dict[str, dict[str, Any]] = {}
    for param in inspect.signature(plant.trim).parameters.values():
        if param.kind in (param.KEYWORD_ONLY, param.POSITIONAL_OR_KEYWORD):
            default = None if param.default is inspect.Parameter.empty else param.default
            options[param.name.replace("_", "-")] = {
                "param": param.name,
                "unit": "",
                "default": default,
                "help": "",
            }
    return options


def _parse(plant: Any, args: list[str]) -> dict[str, float]:
    """Turn ``--flag VALUE`` / ``--flag=VALUE`` tokens into ``trim`` keyword arguments."""
    options = _options(plant)
    known = ", ".join(f"--{f}" for f in options) or "(none)"
    kwargs: dict[str, float] = {}
    i = 0
    while i < len(args):
        token = args[i]
        if not token.startswith("--"):
            raise _fail(f"unexpected argument {token!r}; options of {plant.name}: {known}")
        flag, sep, value = token[2:].partition("=")
        if flag == "trim" and "trim" not in options:
            # `--trim V1,V2,...`: the values in the order of the options (quadrotor: VX,VZ).
            if not sep:
                if i + 1 >= len(args):
                    raise _fail("option --trim needs a value")
                i += 1
                value = args[i]
            labels = ",".join(f.upper() for f in options)
            values = validate.numbers(f"--trim {labels}", value)
            if len(values) > len(options):
                raise _fail(f"--trim takes at most {len(options)} values ({labels}), got {value!r}")
            for spec, v in zip(options.values(), values, strict=False):
                kwargs[str(spec["param"])] = v
            i += 1
            continue
        if flag not in options:
            raise _fail(f"unknown option --{flag} for {plant.name}; options: {known}")
        if not sep:
            if i + 1 >= len(args):
                raise _fail(f"option --{flag} needs a value")
            i += 1
            value = args[i]
        unit = str(options[flag].get("unit") or "")
        kwargs[str(options[flag]["param"])] = validate.numbers(f"--{flag}", value, 1, unit)[0]
        i += 1
    return kwargs


def _trim(plant: Any, args: list[str], ignore_limits: bool = False) -> Any:
    from ground.cli.limits import check_trim, trim_text

    kwargs = _parse(plant, args)
    try:
        op = plant.trim(**kwargs)
    except ValueError as exc:
        raise _fail(f"{plant.name}: {exc}", code=1) from None
    what = trim_text(kwargs, _options(plant))
    check_trim(plant, op, what, ignore_limits, "; --ignore-limits prints it anyway")
    return op


def _chapter(description: str) -> str:
    match = re.search(r"ch\.\s*([0-9][0-9\-–]*)", description)
    return match.group(1) if match else ""


@app.command("list")
def list_plants(
    json_out: Annotated[bool, typer.Option("--json", help=_JSON_HELP)] = False,
) -> None:
    """List the registered plants: sizes of x, u, ξ, y, ψ, description and thesis chapter."""
    from plants.registry import PLANTS, get_plant

    rows = []
    for name, (_target, description) in sorted(PLANTS.items()):
        row: dict[str, Any] = {
            "name": name,
            "description": description,
            "chapter": _chapter(description),
        }
        try:
            plant = get_plant(name)
        except Exception as exc:  # a broken plant is reported, not hidden, and not fatal
            row["error"] = f"{type(exc).__name__}: {exc}"
        else:
            row.update(
                n_states=len(plant.state_names),
                n_inputs=len(plant.input_names),
                n_disturbances=len(plant.disturbance_names),
                n_outputs=len(plant.output_names),
                n_measured=len(plant.measured_names),
            )
        rows.append(row)
    if json_out:
        echo_json({"plants": rows})
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(title="WNC plants")
    for col in ("name", "x", "u", "ξ", "y", "ψ", "ch.", "description"):
        table.add_column(col)
    keys = ("n_states", "n_inputs", "n_disturbances", "n_outputs", "n_measured")
    for r in rows:
        sizes = [str(r.get(k, "?")) for k in keys]
        desc = r["description"] + (f"  [{r['error']}]" if "error" in r else "")
        table.add_row(r["name"], *sizes, r["chapter"], desc)
    Console().print(table)


@app.command("options")
def options(
    plant_name: Annotated[str, typer.Argument(metavar="PLANT", help=_PLANT_ARG_HELP)],
    json_out: Annotated[bool, typer.Option("--json", help=_JSON_HELP)] = False,
) -> None:
    """Operating-point options of a plant (flags of `trim` and `linearize`), with defaults,
    and the actuator range a trim must keep its inputs in (firmware/config/PLANT.toml).

    JSON: `options` (flag → param, unit, default, help), `actuators` (name, unit, min, max;
    empty for a plant without a node description of its own), `actuators_source`.
    """
    from ground.cli.limits import actuator_ranges

    plant = _load(plant_name)
    opts = _options(plant)
    ranges = actuator_ranges(plant)
    actuators = [
        {"name": c.name, "unit": c.unit, "min": c.min, "max": c.max}
        for c in (ranges[1].values() if ranges else ())
    ]
    source = str(ranges[0].relative_to(ranges[0].parents[2])) if ranges else None
    if json_out:
        echo_json(
            {"plant": plant.name, "options": opts, "actuators": actuators,
             "actuators_source": source}
        )  # fmt: skip
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"{plant.name}: operating-point options")
    for col in ("flag", "unit", "default", "meaning"):
        table.add_column(col)
    for flag, spec in opts.items():
        table.add_row(f"--{flag}", str(spec["unit"]), str(spec["default"]), str(spec["help"]))
    Console().print(table)
    if actuators:
        Console().print(f"actuator range a trim must keep (from {source}):")
        limits = Table()
        for col in ("input", "unit", "min", "max"):
            limits.add_column(col)
        for a in actuators:
            limits.add_row(a["name"], a["unit"], f"{a['min']:g}", f"{a['max']:g}")
        Console().print(limits)


@app.command("trim", context_settings=_EXTRA)
def trim(
    ctx: typer.Context,
    plant_name: Annotated[str, typer.Argument(metavar="PLANT", help=_PLANT_ARG_HELP)],
    json_out: Annotated[bool, typer.Option("--json", help=_JSON_HELP)] = False,
    ignore_limits: Annotated[bool, typer.Option("--ignore-limits", help=_IGNORE_HELP)] = False,
) -> None:
    """Operating (trim) point of PLANT; options follow: `--trim 2.5,1.5` or `--vx 2.5 --vz 1.5`.

    `--trim` takes the values in the order of `wnc plant options PLANT` (quadrotor: VX,VZ);
    `wnc plant options PLANT` lists each option's unit and the actuator range. A trim whose
    input leaves the actuator range (firmware/config/PLANT.toml, e.g. quadrotor 0 to 12 V per
    motor) is refused with exit 2 unless --ignore-limits.

    JSON: arrays `x`, `u`, `xi`, `y`, `psi` (SI units), `label`, `options`, `plant`, `names`.
    """
    plant = _load(plant_name)
    op = _trim(plant, list(ctx.args), ignore_limits)
    names = {
        "x": list(plant.state_names),
        "u": list(plant.input_names),
        "xi": list(plant.disturbance_names),
        "y": list(plant.output_names),
        "psi": list(plant.measured_names),
    }
    if json_out:
        echo_json({"plant": plant.name, **op.to_json(), "names": names})
        return
    from rich.console import Console
    from rich.table import Table

    console = Console()
    console.print(f"[bold]{plant.name}[/bold] trim: {op.label}")
    for key in ("x", "u", "xi", "y"):
        table = Table(title=key)
        table.add_column("name")
        table.add_column("value", justify="right")
        for n, v in zip(names[key], getattr(op, key).tolist(), strict=True):
            table.add_row(n, f"{v:.10g}")
        console.print(table)


@app.command("linearize", context_settings=_EXTRA)
def linearize(
    ctx: typer.Context,
    plant_name: Annotated[str, typer.Argument(metavar="PLANT", help=_PLANT_ARG_HELP)],
    json_out: Annotated[bool, typer.Option("--json", help=_JSON_HELP)] = False,
    ignore_limits: Annotated[bool, typer.Option("--ignore-limits", help=_IGNORE_HELP)] = False,
) -> None:
    """Linear approximant (A, B, Q, C, L) of PLANT at its trim for the given plant options.

    The trim is checked as in `wnc plant trim` (actuator range, --ignore-limits). Q is the
    disturbance matrix (the thesis's Q, J or D). JSON keys: `A`, `B`, `Q`, `C`, `L`,
    `operating_point`, `plant`.
    """
    plant = _load(plant_name)
    lm = plant.linearize(_trim(plant, list(ctx.args), ignore_limits))
    if json_out:
        echo_json({"plant": plant.name, **lm.to_json()})
        return
    import numpy as np

    typer.echo(f"{plant.name} linear approximant at {lm.op.label}")
    with np.printoptions(precision=6, suppress=False, linewidth=120):
        for key in ("A", "B", "Q", "C", "L"):
            typer.echo(f"{key} =\n{getattr(lm, key)}")


# --- accuracy ---


@app.command("accuracy")
def accuracy(
    plant_name: Annotated[str, typer.Argument(metavar="PLANT", help="Plant name (crane).")],
    absolute: Annotated[
        bool,
        typer.Option("--absolute", help="Read |ŵ_i| < 0.15 in SI units, not relative to w̄_i."),
    ] = False,
    levels: Annotated[
        str | None,
        typer.Option(
            "--levels",
            help="Comma-separated levels h (e.g. '-0.15,0.15'); every combination for the "
            "three commands is a scenario. Default ±0.15, ±0.075 (64 scenarios).",
        ),
    ] = None,
    tau_max_s: Annotated[
        float | None, typer.Option("--tau-max", help="Horizon of the norm (3.6), in s.")
    ] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Accuracy of the linear approximant, thesis §3.2.3 (pulse 3.5, norm 3.6).

    Prints the accuracy level (max of p over y1..y3, psi1..psi5 and all scenarios), the worst
    signal and scenario, and the pulse parameters used (the thesis gives none).
    """
    if plant_name != "crane":
        raise _fail(f"no §3.2.3-style accuracy experiment for plant {plant_name!r} (only 'crane')")
    level_values = None if levels is None else validate.numbers("--levels", levels)
    validate.finite_positive("--tau-max", tau_max_s, unit="s")
    from plants.crane.accuracy import accuracy_experiment

    result = accuracy_experiment(levels=level_values, relative=not absolute, tau_max_s=tau_max_s)
    if json_out:
        echo_json(result.to_json())
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(title="crane §3.2.3: max p (eq. 3.6) over the scenarios")
    table.add_column("signal")
    table.add_column("p [%]", justify="right")
    for name, value in result.per_signal_max().items():
        table.add_row(name, f"{value:.3f}")
    console = Console()
    console.print(table)
    kind = "relative (ŵ = h·w̄)" if result.relative else "absolute (ŵ = h)"
    console.print(
        f"accuracy level {result.max_percent:.3f} % (thesis: 10.16 %), worst signal "
        f"{result.worst_signal} at ŵ = {result.worst_w_hat.tolist()}; {len(result.w_hat)} "
        f"scenarios, levels {list(result.levels)} {kind}; pulse {result.pulse.to_json()}, "
        f"tau_max {result.tau_max_s} s; operating point {result.operating_point.label}"
    )
