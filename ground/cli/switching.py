"""`wnc switching`: stepwise safe switching of thesis ch. 6 (settling time, target areas, plans).

Every option is checked before any work: a bad value prints one sentence ``error: <option and
accepted range>`` on stderr and exits with 2 (1 for a failure while working). JSON output is
strict (no NaN, no Infinity).
"""

from __future__ import annotations

import json
import math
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
