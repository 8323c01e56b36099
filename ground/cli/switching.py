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


@app.command("map")
def map_cmd(
    bank_path: Annotated[Path, typer.Argument(metavar="BANK", help="Bank file.")],
    point: Annotated[str, typer.Option("--point", help="Nominal point, e.g. chi_1.")] = "chi_1",
    span: Annotated[
        float, typer.Option("--span", help="Half width of the omega~ grid, in m/s (> 0).")
    ] = 10.0,
    n: Annotated[int, typer.Option("--n", help="Grid points per axis (3 to 21).")] = 5,
    png: Annotated[Path | None, typer.Option("--png", help="Contour picture to write.")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Fig. 6.2: J~ of the steps chi_j -> chi_j + omega~ over a small grid (6.19 marks failures)."""
    import numpy as np

    from ground.controller.switching.costs import costs
    from ground.controller.switching.transition import simulate_transitions

    if not (math.isfinite(span) and span > 0):
        _fail(f"--span expects a half width > 0 m/s, got {span!r}")
    if not 3 <= n <= 21:
        _fail(f"--n expects 3 to 21 grid points per axis, got {n}")
    bank = _bank(bank_path)
    names = [p.name for p in bank.points]
    if point not in names:
        _fail(f"--point expects one of {', '.join(names)}, got {point!r}")
    pt = bank.points[names.index(point)]
    s = bank.settings
    c = pt.controller
    T = float(pt.area["horizon_s"]) if pt.area else 20.0
    g = np.linspace(-span, span, n)
    w1, w2 = np.meshgrid(g, g)  # rows: omega~_2
    steps = np.stack([w1.ravel(), w2.ravel()], axis=1)
    keep = np.any(steps != 0.0, axis=1)  # the zero step has 0/0 costs
    typer.echo(f"{int(keep.sum())} transitions of {T:g} s ...", err=True)
    idx = np.nonzero(keep)[0]
    try:
        with np.errstate(all="ignore"):  # a diverging loop is reported, not raised
            tr = simulate_transitions(c, c.y_bar, c.y_bar + steps[idx], T, dt_s=float(s["dt"]))
    except ValueError as exc:
        _fail(f"map failed: {exc}", 1)
    jt = np.zeros(steps.shape[0])
    ok = np.ones(steps.shape[0], dtype=bool)
    for b, i in enumerate(idx):
        try:
            ci = costs(tr.pair(b), float(s["mu"]))
        except ValueError:  # non-finite response: the loop diverged
            jt[i], ok[i] = np.nan, False
            continue
        jt[i] = ci.j_tilde_pct
        ok[i] = ci.j_1_pct <= 100 * s["eps_1"] and ci.j_o_pct <= 100 * s["eps_o"]
    out = {
        "point": point,
        "grid_m_s": g.tolist(),
        "J_tilde_pct": [[None if math.isnan(v) else v for v in row] for row in jt.reshape(n, n)],
        "constraints_6_19_hold": ok.reshape(n, n).tolist(),
        "eps_tilde_pct": 100 * float(s["eps_tilde"]),
        "note": "rows: omega~_2, columns: omega~_1; the centre (zero step) is 0 by convention",
    }
    if png is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        z = np.ma.masked_where(~ok.reshape(n, n), jt.reshape(n, n))
        fig, ax = plt.subplots(figsize=(5.0, 4.2), dpi=100)
        ax.set_facecolor("0.6")  # grey where (6.19) fails
        cf = ax.contourf(g, g, z, levels=12)
        fig.colorbar(cf, ax=ax, label="J~ [%]")
        ax.contour(g, g, np.nan_to_num(jt.reshape(n, n), nan=1e3), levels=[out["eps_tilde_pct"]],
                   colors="r")  # fmt: skip
        ax.set_xlabel("omega~_1 [m/s]")
        ax.set_ylabel("omega~_2 [m/s]")
        ax.set_title(f"Fig. 6.2 J~ at {point} ({n}x{n} grid), red: e~", fontsize=10)
        fig.tight_layout()
        fig.savefig(png)
        plt.close(fig)
    if as_json:
        emit_json(out)
        return
    worst = float(np.nanmax(jt))
    typer.echo(f"max J~ = {worst:.3f} %, (6.19) fails at {int((~ok).sum())} of {n * n} points")


@app.command("map-plot")
def map_plot_cmd(
    directory: Annotated[
        Path, typer.Argument(metavar="DIR", help="Folder of a `wnc sweep switching-step` run.")
    ],
    x: Annotated[str, typer.Option("--x", help="Swept parameter of the horizontal axis.")] = (
        "dryden_g1"
    ),
    y: Annotated[str, typer.Option("--y", help="Swept parameter of the vertical axis.")] = (
        "dryden_g2"
    ),
    title: Annotated[str, typer.Option("--title", help="Figure title.")] = "Fig. 6.4 J~ at chi_1",
    png: Annotated[
        Path | None, typer.Option("--png", help="PNG to write (default DIR/map.png).")
    ] = None,
) -> None:
    """Figs 6.2 / 6.4 in the thesis's style from a stored sweep: J~ contours, grey where (6.19)
    fails, the e~ contour in red."""
    from scenarios.sweep.store import open_dataset
    from scenarios.switching_maps import map_png

    if not directory.is_dir():
        _fail(f"DIR expects the folder of a sweep, got {str(directory)!r}")
    target = png if png is not None else directory / "map.png"
    try:
        path = map_png(open_dataset(directory), x, y, target, title)
    except ValueError as exc:
        _fail(str(exc))
    except OSError as exc:
        _fail(str(exc), 1)
    typer.echo(str(path))
