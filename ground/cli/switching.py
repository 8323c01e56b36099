"""`wnc switching`: stepwise safe switching of thesis ch. 6 (settling time, target areas, plans).

Every option is checked before any work: a bad value prints one sentence ``error: <option and
accepted range>`` on stderr and exits with 2 (1 for a failure while working). JSON output is
strict (no NaN, no Infinity).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated, Any, NoReturn

import typer

app = typer.Typer(
    help="Stepwise safe switching (thesis ch. 6): settling time, target areas, plans.",
    no_args_is_help=True,
)


def _fail(message: str, code: int = 2) -> NoReturn:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)


def _floats(option: str, text: str, what: str) -> list[float]:
    """Comma-separated finite numbers of ``option``, or exit 2 naming the option."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        _fail(f"{option} expects {what}, got {text!r}")
    if not all(math.isfinite(v) for v in values):
        _fail(f"{option} expects {what}, got {text!r}")
    return values


def emit_json(obj: Any) -> None:
    """Print ``obj`` as one line of strict JSON (exit 1 if it holds a non-finite number).

    Parameters
    ----------
    obj : object
        JSON-able value.
    """
    try:
        text = json.dumps(obj, allow_nan=False)
    except ValueError:
        _fail("the result holds a non-finite number (not written as JSON)", 1)
    typer.echo(text)


_LAGS = "comma-separated distinct lags > 0 s (1 to 10 values), e.g. 0.3,0.4,0.5,0.6,0.7"


@app.command("settling-time")
def settling_time_cmd(
    t1: Annotated[
        str,
        typer.Option(
            "--t1", "--T1", help="T_{1,1..5} of eq. 6.12 (thesis T1), in s, comma-separated."
        ),
    ] = "0.3,0.4,0.5,0.6,0.7",
    t2: Annotated[
        str,
        typer.Option(
            "--t2", "--T2", help="T_{2,1..5} of eq. 6.12 (thesis T2), in s, comma-separated."
        ),
    ] = "0.3,0.4,0.5,0.6,0.7",
    tau: Annotated[
        float, typer.Option("--tau", help="Loop delay tau_1 + tau_2, in s (>= 0).")
    ] = 0.3,
    eps: Annotated[
        float, typer.Option("--eps", help="Settling band eps_s, a fraction in (0, 1).")
    ] = 0.01,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Settling times t_s,1, t_s,2 and t_s = max of the §6.5.2 equation (Step 14 waiting time)."""
    from ground.controller.switching.settling_time import check_lags, settling_times

    lags = []
    for option, text in (("--t1", t1), ("--t2", t2)):
        values = _floats(option, text, _LAGS)
        try:
            check_lags(values)
        except ValueError as exc:
            _fail(f"{option} expects {_LAGS} ({exc})")
        lags.append(values)
    if not (math.isfinite(tau) and tau >= 0.0):
        _fail(f"--tau expects a delay >= 0 s, got {tau!r}")
    if not (math.isfinite(eps) and 0.0 < eps < 1.0):
        _fail(f"--eps expects a fraction in (0, 1), got {eps!r}")
    r = settling_times(lags, tau, eps)
    out = {"t_s": r.t_s, "t_s_1": r.per_output[0], "t_s_2": r.per_output[1]}
    if as_json:
        emit_json(out)
        return
    for key, value in out.items():
        typer.echo(f"{key} = {value:.6f} s")


def _bank(path: Path) -> Any:
    from ground.controller.switching.bank import BankError, load_bank

    try:
        return load_bank(path)
    except BankError as exc:
        _fail(f"BANK: {exc}")


def _areas_json(bank: Any) -> dict[str, Any]:
    from ground.controller.switching.areas import adjacency, dense_web

    mu = float(bank.settings["mu"])
    gammas = [p.gamma_star for p in bank.points]
    adj = adjacency(bank.centres, gammas, mu)
    return {
        "points": [
            {
                "name": p.name,
                "chi": p.controller.chi.tolist(),
                "gamma_star": p.gamma_star,
                "capped": bool(p.area["capped"]),
                "gamma_fail": p.area["gamma_fail"],
                "horizon_s": p.area["horizon_s"],
                "adjacent": [bank.points[k].name for k in adj[j]],
            }
            for j, p in enumerate(bank.points)
        ],
        "dense": dense_web(adj),
        "mu": mu,
        "thresholds": {k: bank.settings[k] for k in ("eps_tilde", "eps_1", "eps_o")},
    }


@app.command("bank")
def bank_cmd(
    out: Annotated[Path, typer.Option("--out", help="Bank file to write.")],
) -> None:
    """Design the bank of design_data/switching.toml (Steps 1-3); areas: `wnc switching areas`."""
    from ground.controller.switching.bank import build_bank, save_bank

    if out.exists() and out.is_dir():
        _fail(f"--out must be a file path, {str(out)!r} is a folder")
    typer.echo("designing the controllers of the bank (about a minute) ...", err=True)
    try:
        bank = build_bank()
        save_bank(bank, out)
    except (ValueError, OSError) as exc:
        _fail(f"bank design failed: {exc}", 1)
    typer.echo(f"wrote {out}", err=True)


@app.command("areas")
def areas_cmd(
    bank_path: Annotated[Path, typer.Argument(metavar="BANK", help="Bank file.")],
    compute: Annotated[
        bool, typer.Option("--compute", help="Search gamma* again (minutes) instead of reading.")
    ] = False,
    write: Annotated[
        bool, typer.Option("--write", help="With --compute: store the areas in BANK.")
    ] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Target areas (eqs. 6.24-6.28): gamma*_j, adjacency Lambda_j and the dense-web test."""
    if write and not compute:
        _fail("--write needs --compute")
    bank = _bank(bank_path)
    if compute:
        from ground.controller.switching.bank import save_bank
        from ground.controller.switching.search import compute_areas

        try:
            compute_areas(bank, progress=lambda line: typer.echo(line, err=True))
        except ValueError as exc:
            _fail(f"area search failed: {exc}", 1)
        if write:
            save_bank(bank, bank_path)
    elif not bank.has_areas():
        _fail("BANK has no target areas; run `wnc switching areas BANK --compute --write`")
    out = _areas_json(bank)
    if as_json:
        emit_json(out)
        return
    for p in out["points"]:
        typer.echo(
            f"{p['name']}: y = ({p['chi'][2]:g}, {p['chi'][3]:g}) m/s, gamma* = "
            f"{p['gamma_star']:.4f} m/s, adjacent: {', '.join(p['adjacent']) or '-'}"
        )
    typer.echo(f"dense web: {'yes' if out['dense'] else 'no'}")


def _pair(option: str, text: str) -> list[float]:
    values = _floats(option, text, "two numbers VX,VZ in m/s")
    if len(values) != 2:
        _fail(f"{option} expects two numbers VX,VZ in m/s, got {text!r}")
    return values


@app.command("plan")
def plan_cmd(
    bank_path: Annotated[Path, typer.Argument(metavar="BANK", help="Bank file with areas.")],
    from_: Annotated[str, typer.Option("--from", help="Start trim rho_s as VX,VZ in m/s.")] = "",
    to: Annotated[str, typer.Option("--to", help="Final trim rho_f as VX,VZ in m/s.")] = "",
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Steps 7-11: the nominal points to pass and the intermediate trims in the overlaps."""
    from ground.controller.switching.planner import PlanRefusedError, plan

    if not from_:
        _fail("--from is required: the start trim as VX,VZ in m/s")
    if not to:
        _fail("--to is required: the final trim as VX,VZ in m/s")
    ys, yf = _pair("--from", from_), _pair("--to", to)
    bank = _bank(bank_path)
    try:
        p = plan(bank, ys, yf)
    except PlanRefusedError as exc:
        if as_json:
            emit_json({"refused": True, "reason": str(exc)})
        _fail(f"refused: {exc}", 1)
    except ValueError as exc:
        _fail(f"BANK: {exc}")
    if as_json:
        emit_json(p.to_json())
        return
    for c, a, b in p.legs():
        typer.echo(f"{c}: ({a.y[0]:g}, {a.y[1]:g}) -> ({b.y[0]:g}, {b.y[1]:g}) m/s")
