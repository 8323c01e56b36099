"""`wnc design`: Design a multi-delay controller for a plant and write a controller file."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from ground.cli import validate
from ground.cli.errors import fail
from ground.cli.output import echo_json
from ground.cli.progress import Progress

app = typer.Typer(
    help="Design a multi-delay controller for a plant and write a controller file.",
    invoke_without_command=True,
    # A group normally stops parsing options at its first positional; `wnc design PLANT --json`
    # must accept options after the plant name.
    context_settings={"allow_interspersed_args": True},
)

#: Plants with an I/O-decoupling design procedure here (module ground.controller.design.<name>).
DESIGNS = ("crane", "robot", "quadrotor")
#: Plants of the registry without one, and where their loop is designed or analysed instead.
NO_DESIGN = {"pmsm": "its ch. 2 PI loop is analysed by `wnc analyze pmsm` / `pmsm-margins`"}


def _parse_trim(plant: str, items: list[str]) -> dict[str, float]:
    """``--trim`` values as keyword arguments of the plant's ``trim``.

    Accepted: the values in the order of the plant's trim options (``--trim 1,0`` for the
    quadrotor's VX,VZ), or named ``--trim vx=1,vz=0`` (option flag or parameter name, also
    repeated ``--trim vx=1 --trim vz=0``).
    """
    from ground.cli.plant import _options
    from plants.registry import get_plant

    options = _options(get_plant(plant))
    by_name = {flag: str(o["param"]) for flag, o in options.items()}
    by_name.update({str(o["param"]): str(o["param"]) for o in options.values()})
    order = [str(o["param"]) for o in options.values()]
    labels = ",".join(f.upper() for f in options) or "(none)"
    parts = [p.strip() for item in items for p in item.split(",") if p.strip()]
    out: dict[str, float] = {}
    if parts and all("=" not in p for p in parts):
        values = validate.numbers("--trim", ",".join(parts))
        if len(values) > len(order):
            raise fail(
                f"--trim takes at most {len(order)} values for {plant} ({labels}), "
                f"got {len(values)}"
            )
        return dict(zip(order, values, strict=False))
    for part in parts:
        key, sep, value = part.partition("=")
        if not sep:
            raise fail(
                f"--trim must be {labels} (numbers in that order) or KEY=VALUE, got {part!r}"
            )
        key = key.strip()
        if key not in by_name:
            raise fail(f"--trim: {plant} has no trim option {key!r}; options: {', '.join(options)}")
        out[by_name[key]] = validate.numbers(f"--trim {key}", value, count=1)[0]
    return out


@app.callback()
def design(
    plant: Annotated[
        str,
        typer.Argument(
            help=f"Plant to design for: {', '.join(DESIGNS)} (pmsm: see `wnc analyze pmsm`)."
        ),
    ],
    trim: Annotated[
        list[str] | None,
        typer.Option(
            "--trim",
            help="Operating point: values in the order of the plant's trim options "
            "(quadrotor: VX,VZ in m/s, e.g. 1,0) or KEY=VALUE (e.g. vx=1,vz=0); the trim's "
            "inputs must lie in the actuator range of firmware/config/PLANT.toml "
            "(`wnc plant options PLANT`).",
        ),
    ] = None,
    tau1: Annotated[float | None, typer.Option("--tau1", help="Delay τ1 in s (thesis).")] = None,
    tau2: Annotated[float | None, typer.Option("--tau2", help="Delay τ2 in s (thesis).")] = None,
    seed: Annotated[
        int | None, typer.Option("--seed", help="Seed of the search (implies --search).")
    ] = None,
    search: Annotated[
        bool,
        typer.Option(
            "--search",
            help="Design K by the metaheuristic (robot §4.3.3, quadrotor "
            "§6.3.2) instead of the printed K.",
        ),
    ] = False,
    budget: Annotated[
        int | None, typer.Option("--budget", help="Search budget n_total (implies --search).")
    ] = None,
    rate: Annotated[float | None, typer.Option("--rate", help="Controller tick rate, Hz.")] = None,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out", help="Controller file to write (default build/controllers/PLANT.json)."
        ),
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="JSON summary on stdout.")] = False,
    check: Annotated[
        float | None,
        typer.Option(
            "--check",
            help="Also run the realized controller on the linear delayed "
            "plant for this many seconds per command and report step errors.",
        ),
    ] = None,
    check_plant: Annotated[
        str | None,
        typer.Option(
            "--check-plant",
            help="Comma-separated step amplitudes: run the realized controller on the plant "
            "model itself (RK4 delay simulator) for --check seconds (default 30) per command.",
        ),
    ] = None,
    force: Annotated[
        bool,
        typer.Option("--force", help="Write the controller file even if the loop is not stable."),
    ] = False,
) -> None:
    """Design the controller of PLANT (I/O decoupling, eqs. 3.15/4.11); write a controller file.

    The file is written only if the loop is stable at τ1 + τ2 (the verdict of
    ground.controller.stability: root count and certified spectrum), unless --force.
    """
    if plant not in DESIGNS:
        hint = f" ({NO_DESIGN[plant]})" if plant in NO_DESIGN else ""
        raise fail(f"no design procedure for plant {plant!r}{hint}; known: {', '.join(DESIGNS)}")
    tau1 = validate.finite("--tau1", tau1, lo=0.0, unit="s")
    tau2 = validate.finite("--tau2", tau2, lo=0.0, unit="s")
    rate = validate.finite_positive("--rate", rate, unit="Hz")
    seed = validate.int_range("--seed", seed, lo=0)
    budget = validate.int_range("--budget", budget, lo=1)
    check = validate.finite_positive("--check", check, unit="s")
    amps = None if check_plant is None else validate.numbers("--check-plant", check_plant)
    trim_kw = _parse_trim(plant, trim or [])
    if trim_kw:
        from ground.cli.limits import check_trim_options

        check_trim_options(plant, trim_kw, "--trim " + ",".join(trim or []))
    wants_search = search or seed is not None or budget is not None
    if plant not in ("robot", "quadrotor") and wants_search:
        raise fail(f"{plant}: the design has no search (K is printed, eq. 3.17)")
    out = validate.output_file("--out", out or Path("build") / "controllers" / f"{plant}.json")
    from importlib import import_module

    from ground.controller.controller_file import save

    name = "quadrotor_decoupling" if plant == "quadrotor" else plant
    module = import_module(f"ground.controller.design.{name}")
    kwargs: dict = {
        "tau1_s": tau1,
        "tau2_s": tau2,
        "trim": trim_kw,
        "seed": seed,
        "rate_hz": rate,
    }
    bar = Progress(f"design {plant} --search", total=budget, unit="samples")
    if plant in ("robot", "quadrotor"):
        kwargs.update(search=wants_search, n_total=budget)
        if wants_search:
            # Without --budget the search ends when it converges: a count, no ETA.
            kwargs["progress"] = lambda done, _total, _best: bar.update(done)
    try:
        cf, summary = module.design(**kwargs)
    except (ValueError, TypeError, KeyError, ArithmeticError) as exc:
        raise fail(f"design failed: {exc}", 1) from None
    finally:
        bar.close()
    if check is not None:
        from ground.controller.runtime import step_check

        res: dict[str, Any] = step_check(cf, check)
        summary.update({f"runtime_{k}": v for k, v in res.items()})
        cf.achieved.update({f"runtime_{k}": v for k, v in res.items()})
    if amps is not None:
        from ground.controller.runtime import plant_step_check

        res = plant_step_check(cf, amps, 30.0 if check is None else check)
        summary.update({f"plant_check_{k}": v for k, v in res.items()})
        cf.achieved.update({f"plant_check_{k}": v for k, v in res.items()})
    stab = summary.get("stability") or {}
    if not summary.get("stable_at_design_delay") and not force:
        windows = ", ".join(
            f"[{lo:.4g}, {hi:.4g}]" for lo, hi in stab.get("stable_delay_windows_s", [])
        )
        raise fail(
            f"the {plant} loop is not stable at τ1 + τ2 = {cf.tau1_s + cf.tau2_s:g} s "
            f"({stab.get('reason', 'no verdict')}); stable delay windows: {windows or 'none'} s; "
            "nothing written (--force writes it anyway)",
            1,
        )
    save(cf, out)
    summary["out"] = str(out)
    if as_json:
        echo_json(summary)
    else:
        from rich.console import Console
        from rich.table import Table

        table = Table(title=f"wnc design {plant}")
        table.add_column("quantity")
        table.add_column("value")
        for key, value in summary.items():
            table.add_row(key, f"{value:.6g}" if isinstance(value, float) else str(value))
        Console().print(table)
