"""`wnc analyze`: Analyse delay systems: rightmost roots, delay margin, H-infinity norm, J_d.

Commands (each prints tables, or one JSON object with ``--json``):

* ``wnc analyze quadrotor --trim VX,VZ --K "k11,…,k16;k21,…,k26" --tau 0.3`` — ch. 5–6 loop
  ``x' = A x + BK x(t − τ)``: delay margin (Kronecker, spectral, sweep), J_d (6.9), roots.
* ``wnc analyze pmsm --psi-r 0.031 --lambda1 20 --lambda2 20 --fp 2 --fi 6`` — ch. 2 checks:
  §2.3.1 (a)–(c) and outer-loop margins (Re s < 0 and Re s < λ); ``pmsm-region`` and
  ``pmsm-margins`` tabulate Fig. 2.2(a) (λ1, λ2) and Fig. 2.2(b) (f_p, f_i).
* ``wnc analyze robot|crane --K "…" --tau T`` — the same loop analysis as the quadrotor for a
  static gain on the measured outputs ``u = K ψ`` at the plant's default operating point.
* ``wnc analyze margin --controller FILE.json [--ray C]`` and ``wnc analyze hinf --controller
  FILE.json`` — for a controller file (:mod:`ground.controller.controller_file`): the loop
  ``x' = A x + B K L x(t − τ1 − τ2) + Q ξ`` of its design model; ``margin --A0 … --A1 …
  [--A2 … --ray C]`` for given matrices.
* ``wnc analyze region --A0 … --A1 … --A2 … [--plot FILE.png]`` — stability region of
  ``x' = A0 x + A1 x(t − τ1) + A2 x(t − τ2)`` on a (τ1, τ2) grid with its boundary curves.

Results that could not be certified carry ``"warnings": [{"code", "message"}, …]`` in the JSON
and are printed as ``warning (code): …`` on stderr; two methods that disagree are an error.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from ground.cli import validate
from ground.cli.errors import fail as _fail
from ground.cli.output import dumps, plain
from ground.cli.progress import Progress

app = typer.Typer(
    help="Analyse delay systems: rightmost roots, delay margin, H-infinity norm, J_d.",
    no_args_is_help=True,
)

_JSON_HELP = "Print one JSON object instead of tables."
_K_HELP = 'Feedback gain, rows separated by ";" and entries by ",", e.g. "1,2,3;4,5,6".'
_TAU_HELP = "Total loop delay τ1 + τ2 (s) at which J_d and the roots are evaluated."


def _parse_matrix(text: str, shape: tuple[int, int] | None = None, name: str = "gain") -> Any:
    import numpy as np

    try:
        rows = [[float(v) for v in row.split(",")] for row in text.strip().split(";")]
    except ValueError:
        raise _fail(f"cannot parse matrix {text!r}: {_K_HELP}") from None
    if len({len(r) for r in rows}) != 1:
        raise _fail(f"matrix {text!r} has rows of different lengths")
    M = np.array(rows, dtype=float)
    if shape is not None and M.shape != shape:
        raise _fail(f"{name} must be {shape[0]}×{shape[1]}, got {M.shape[0]}×{M.shape[1]}")
    if not np.all(np.isfinite(M)):
        raise _fail(f"{name} has non-finite entries")
    return M


def _warnings_json(*groups: Any) -> list[dict[str, str]]:
    """Distinct AnalysisWarning objects of several results, as JSON dicts (order kept)."""
    out: list[dict[str, str]] = []
    for group in groups:
        for w in group:
            d = w.to_json()
            if d not in out:
                out.append(d)
    return out


def _emit(result: dict[str, Any], as_json: bool, title: str) -> None:
    result = plain(result)
    if as_json:
        typer.echo(dumps(result))
        return
    from rich.console import Console
    from rich.table import Table

    for w in result.pop("warnings", []):
        typer.echo(f"warning ({w['code']}): {w['message']}", err=True)
    table = Table(title=title)
    table.add_column("quantity")
    table.add_column("value")
    for key, value in result.items():
        if isinstance(value, float):
            text = f"{value:.9g}"
        elif key in ("rightmost_roots", "delay_free_poles"):
            text = "\n".join(f"{re:+.6f} {im:+.6f}j" for re, im in value)
        else:
            text = dumps(value)
        table.add_row(key, text)
    Console().print(table)


@app.command()
def quadrotor(
    K: Annotated[
        str | None,
        typer.Option(
            "--k", "--K", help="Gain K (thesis K). " + _K_HELP + " 2×6 for the quadrotor."
        ),
    ] = None,
    k2: Annotated[
        str | None,
        typer.Option("--k2", help="Instead of --K: row k2 (6 values); k1 by pole placement."),
    ] = None,
    rho: Annotated[float | None, typer.Option("--rho", help="ρ of eq. 6.13 (with --k2).")] = None,
    delta_rho: Annotated[
        float | None, typer.Option("--delta-rho", help="δρ of eq. 6.13 (with --k2).")
    ] = None,
    trim: Annotated[
        str,
        typer.Option(
            "--trim",
            help="Trim velocities VX,VZ in m/s (§6.2); the trim's motor voltages must lie in "
            "the actuator range of firmware/config/quadrotor.toml (0 to 12 V).",
        ),
    ] = "1,0",
    tau: Annotated[float, typer.Option("--tau", help=_TAU_HELP)] = 0.3,
    as_json: Annotated[bool, typer.Option("--json", help=_JSON_HELP)] = False,
) -> None:
    """Ch. 5–6 loop at a trim: delay margin (first crossing of τ1+τ2), J_d (6.9), roots.

    Give the gain either as --K (both rows) or as --k2/--rho/--delta-rho, in which case row k1
    is placed so that the delay-free poles are −(ρ + jδρ), j = 0..5 (eqs. 6.13–6.14).
    """
    from ground.cli.limits import check_trim_options
    from ground.controller.design.quadrotor import QuadrotorDesign

    vx, vz = validate.pair("--trim", trim, ("VX", "VZ"), unit="m/s")
    check_trim_options("quadrotor", {"vx_m_s": vx, "vz_m_s": vz}, f"--trim {vx:g},{vz:g} m/s")
    tau = _tau(tau)
    validate.finite_positive("--rho", rho)
    validate.finite_positive("--delta-rho", delta_rho)
    design = QuadrotorDesign(vx, vz)
    placed = None
    if K is not None:
        if k2 is not None:
            raise _fail("give either --K or --k2/--rho/--delta-rho, not both")
        gain = _parse_matrix(K, (2, 6))
    elif k2 is not None and rho is not None and delta_rho is not None:
        row = _parse_matrix(k2, (1, 6))[0]
        if rho <= 0.0 or delta_rho <= 0.0:
            raise _fail("--rho and --delta-rho must be positive (§6.3.2)")
        gain = design.gains([[*row, rho, delta_rho]])[0]
        placed = {"k2": row.tolist(), "rho": rho, "delta_rho": delta_rho, "k1": gain[0].tolist()}
    else:
        raise _fail("give --K, or all of --k2, --rho and --delta-rho")
    from ground.controller.analysis_warnings import MethodDisagreementError

    try:
        result = design.analyze(gain, tau)
    except MethodDisagreementError as exc:
        raise _fail(f"the delay margin is not reliable: {exc}", 1) from None
    if placed is not None:
        result["pole_placement"] = placed
    _emit(result, as_json, f"quadrotor at trim ({vx:g}, {vz:g}) m/s, τ = {tau:g} s")


@app.command()
def pmsm(
    psi_r: Annotated[
        float | None,
        typer.Option("--psi-r", help="Magnet flux ψ_r (N m/A); default: the packaged 0.9."),
    ] = None,
    lambda1: Annotated[float, typer.Option("--lambda1", help="λ1 of eq. 2.2 (1/s).")] = 20.0,
    lambda2: Annotated[float, typer.Option("--lambda2", help="λ2 of eq. 2.2 (1/s).")] = 20.0,
    f_p: Annotated[float, typer.Option("--fp", help="Outer PI proportional gain f_p.")] = 2.0,
    f_i: Annotated[float, typer.Option("--fi", help="Outer PI integral gain f_i.")] = 6.0,
    lam: Annotated[
        float, typer.Option("--lam", help="Regional abscissa λ (roots left of Re s = λ).")
    ] = -1.0,
    tau: Annotated[
        float, typer.Option("--tau", help="One-way delay τ (s) for the reported roots.")
    ] = 0.03,
    as_json: Annotated[bool, typer.Option("--json", help=_JSON_HELP)] = False,
) -> None:
    """Ch. 2: §2.3.1 conditions (a)–(c) of the inner loop and the outer-loop delay margins."""
    from ground.controller.design.pmsm import PMSMDesign

    validate.finite_positive("--psi-r", psi_r, unit="N m/A")
    validate.finite_positive("--lambda1", lambda1, unit="1/s")
    validate.finite_positive("--lambda2", lambda2, unit="1/s")
    validate.finite("--fp", f_p)
    validate.finite("--fi", f_i)
    validate.finite("--lam", lam, unit="1/s")
    tau = _tau(tau)
    result = PMSMDesign(psi_r=psi_r).analyze(lambda1, lambda2, f_p, f_i, tau, lam)
    _emit(result, as_json, "PMSM (ch. 2)")


def _grid(text: str, name: str) -> Any:
    import numpy as np

    lo, hi, n = validate.grid(name, text)
    return np.linspace(lo, hi, n)


#: Largest total delay accepted by the analyses, in s: the certified spectrum needs a
#: Chebyshev grid that grows with τ·|s|; the loops of WNC have delays below a second.
TAU_MAX_S = 100.0


def _tau(tau: float, name: str = "--tau") -> float:
    value = validate.finite(name, tau, lo=0.0, hi=TAU_MAX_S, unit="s")
    assert value is not None
    return value


@app.command("pmsm-region")
def pmsm_region(
    psi_r: Annotated[
        float | None,
        typer.Option("--psi-r", help="Magnet flux ψ_r (N m/A); default: the packaged 0.9."),
    ] = None,
    lambda1: Annotated[
        str, typer.Option("--lambda1", help="Grid of λ1 as MIN:MAX:N (1/s).")
    ] = "2:140:24",
    lambda2: Annotated[
        str, typer.Option("--lambda2", help="Grid of λ2 as MIN:MAX:N (1/s).")
    ] = "2:140:24",
    as_json: Annotated[bool, typer.Option("--json", help=_JSON_HELP)] = False,
) -> None:
    """Fig. 2.2(a): where the inner loop is stable independently of the delay (§2.3.1 a–c)."""
    from ground.controller.design.pmsm import PMSMDesign

    validate.finite_positive("--psi-r", psi_r, unit="N m/A")
    l1, l2 = _grid(lambda1, "--lambda1"), _grid(lambda2, "--lambda2")
    design = PMSMDesign(psi_r=psi_r)
    bar = Progress("analyze pmsm-region", total=l1.size * l2.size, unit="points")
    region = design.delay_independent_region(l1, l2, bar.update)
    bar.close()
    result = {
        "plant": "pmsm",
        "psi_r": design.psi_r,
        "lambda1": l1.tolist(),
        "lambda2": l2.tolist(),
        "stable": region.tolist(),
        "fraction_stable": float(region.mean()),
    }
    if as_json:
        _emit(result, True, "")
        return
    typer.echo(f"ψ_r = {design.psi_r:g}: rows λ1, columns λ2 ('#' = delay-independently stable)")
    for value, row in zip(l1, region, strict=True):
        typer.echo(f"{value:8.2f} " + "".join("#" if v else "." for v in row))


@app.command("pmsm-margins")
def pmsm_margins(
    psi_r: Annotated[
        float | None,
        typer.Option("--psi-r", help="Magnet flux ψ_r (N m/A); default: the packaged 0.9."),
    ] = None,
    f_p: Annotated[str, typer.Option("--fp", help="Grid of f_p as MIN:MAX:N.")] = "0.5:4:8",
    f_i: Annotated[str, typer.Option("--fi", help="Grid of f_i as MIN:MAX:N.")] = "1:10:10",
    lambda1: Annotated[float, typer.Option("--lambda1", help="λ1 of eq. 2.2 (1/s).")] = 20.0,
    lambda2: Annotated[float, typer.Option("--lambda2", help="λ2 of eq. 2.2 (1/s).")] = 20.0,
    lam: Annotated[float, typer.Option("--lam", help="Regional abscissa λ.")] = -1.0,
    as_json: Annotated[bool, typer.Option("--json", help=_JSON_HELP)] = False,
) -> None:
    """Fig. 2.2(b): regional delay margin (one-way τ, roots left of λ) over PI gains."""
    import numpy as np

    from ground.controller.delay_margin import regional_delay_margin
    from ground.controller.design.pmsm import PMSMDesign

    validate.finite_positive("--psi-r", psi_r, unit="N m/A")
    validate.finite_positive("--lambda1", lambda1, unit="1/s")
    validate.finite_positive("--lambda2", lambda2, unit="1/s")
    validate.finite("--lam", lam, unit="1/s")
    fp, fi = _grid(f_p, "--fp"), _grid(f_i, "--fi")
    design = PMSMDesign(psi_r=psi_r)
    margins = np.zeros((fp.size, fi.size))
    bar = Progress("analyze pmsm-margins", total=margins.size, unit="gains")
    for a, p_gain in enumerate(fp):
        for b, i_gain in enumerate(fi):
            A0, A1 = design.outer_loop(lambda1, lambda2, float(p_gain), float(i_gain))
            margins[a, b] = regional_delay_margin(A0, A1, lam, 2.0).tau_s / 2.0
            bar.update(a * fi.size + b + 1)
    bar.close()
    result = {
        "plant": "pmsm",
        "psi_r": design.psi_r,
        "lam": lam,
        "f_p": fp.tolist(),
        "f_i": fi.tolist(),
        "regional_margin_s": margins.tolist(),
    }
    if as_json:
        _emit(result, True, "")
        return
    typer.echo(f"ψ_r = {design.psi_r:g}, λ = {lam:g}: regional margin (ms), rows f_p, cols f_i")
    typer.echo("        " + "".join(f"{v:8.2f}" for v in fi))
    for value, row in zip(fp, margins, strict=True):
        typer.echo(f"{value:8.2f}" + "".join(f"{1e3 * v:8.1f}" for v in row))


def _checked_margin(loop: Any, gain: Any) -> Any:
    """``loop.margin(gain)``; a disagreement of the methods is a user-facing error."""
    from ground.controller.analysis_warnings import MethodDisagreementError

    try:
        return loop.margin(gain)
    except MethodDisagreementError as exc:
        raise _fail(f"the delay margin is not reliable: {exc}", 1) from None


def _verdict(loop: Any, gain: Any, tau: float) -> Any:
    """The stability verdict of ``x' = A x + B gain x(t − τ)`` (one function for every command)."""
    from ground.controller.stability import stability_verdict

    return stability_verdict(loop.A, loop.B @ gain, tau, loop.C)


def _loop_report(loop: Any, gain: Any, tau: float) -> dict[str, Any]:
    m = _checked_margin(loop, gain)
    verdict = _verdict(loop, gain, tau)
    stable = verdict.stable
    roots = loop.closed_loop_dde(gain, tau).rightmost(6)
    out: dict[str, Any] = {
        "tau_s": tau,
        "delay_margin_s": m.margin_s,
        "delay_margin_kronecker_s": m.kronecker_s,
        "delay_margin_spectral_s": m.spectral_s,
        "delay_margin_frequency_sweep_s": m.sweep_s,
        "margin_methods_agree": m.methods_agree,
        "crossing_omega_rad_s": m.omega_rad_s,
        "stable_at_tau": stable,
        "stability": verdict.to_json(),
        "rightmost_roots": [[float(r.real), float(r.imag)] for r in roots.roots],
        "rightmost_root_multiplicity": list(roots.multiplicity),
    }
    warns = [m.warnings, roots.warnings, verdict.warnings]
    if loop.Q.shape[1]:
        # Norms of an unstable loop are infinite: reported as null.
        out["J_d"] = out["hinf_norm"] = None
        if stable:
            jd = loop.disturbance_hinf(gain, tau, "elementwise")
            hi = loop.disturbance_hinf(gain, tau, "sigma")
            out["J_d"], out["hinf_norm"] = jd.norm, hi.norm
            warns += [jd.warnings, hi.warnings]
    out["warnings"] = _warnings_json(*warns)
    return out


def _generic_plant(name: str, K: str, tau: float, as_json: bool) -> None:
    from ground.controller.delay_loop import DelayedStateFeedback
    from plants.registry import get_plant

    try:
        plant = get_plant(name)
    except KeyError as exc:
        raise _fail(str(exc.args[0])) from None
    tau = _tau(tau)
    lm = plant.linearize(plant.trim())
    gain = _parse_matrix(K, (lm.B.shape[1], lm.L.shape[0]))
    loop = DelayedStateFeedback(lm.A, lm.B, lm.Q, lm.C)
    result = {"plant": name, "K": gain.tolist(), **_loop_report(loop, gain @ lm.L, tau)}
    _emit(result, as_json, f"{name}: u = K ψ(t − τ)")


@app.command()
def robot(
    K: Annotated[
        str,
        typer.Option(
            "--k", "--K", help="Gain K (thesis K). " + _K_HELP + " m×q (inputs × measured outputs)."
        ),
    ],
    tau: Annotated[float, typer.Option("--tau", help=_TAU_HELP)] = 0.33,
    as_json: Annotated[bool, typer.Option("--json", help=_JSON_HELP)] = False,
) -> None:
    """Ch. 4 loop ``u = K ψ(t − τ)`` at the default operating point: margins, norms, roots."""
    _generic_plant("robot", K, tau, as_json)


@app.command()
def crane(
    K: Annotated[
        str,
        typer.Option(
            "--k", "--K", help="Gain K (thesis K). " + _K_HELP + " m×q (inputs × measured outputs)."
        ),
    ],
    tau: Annotated[float, typer.Option("--tau", help=_TAU_HELP)] = 0.0,
    as_json: Annotated[bool, typer.Option("--json", help=_JSON_HELP)] = False,
) -> None:
    """Ch. 3 loop ``u = K ψ(t − τ)`` at the default operating point: margins, norms, roots."""
    _generic_plant("crane", K, tau, as_json)


def _controller_loop(path: Path) -> tuple[Any, Any, Any, float]:
    """The controller file's loop without its cyclic states (as the stability verdict sees it).

    A cyclic state (e.g. the crane's slew angle) feeds nothing and is measured by nothing: its
    root s = 0 is the same for every controller, and it does not enter the disturbance map.
    """
    import numpy as np

    from ground.controller.controller_file import ControllerFileError, load
    from ground.controller.crosscheck import MismatchError, check_controller_plant
    from ground.controller.delay_loop import DelayedStateFeedback
    from ground.controller.stability import non_cyclic_states

    try:
        cf = load(path)
        check_controller_plant(cf, str(path))
    except (ControllerFileError, MismatchError) as exc:
        raise _fail(str(exc)) from None
    lm = cf.linear_model
    A, B, C, L = (np.asarray(lm[k], dtype=float) for k in ("A", "B", "C", "L"))
    Q = np.asarray(lm.get("Q", np.zeros((A.shape[0], 0))), dtype=float).reshape(A.shape[0], -1)
    gain = cf.K @ L
    keep = non_cyclic_states(A, B @ gain, C)
    loop = DelayedStateFeedback(A[np.ix_(keep, keep)], B[keep], Q[keep], C[:, keep])
    return cf, loop, gain[:, keep], cf.tau1_s + cf.tau2_s


_RAY_HELP = (
    "Margin along the ray τ2 = C·τ1 (C ≥ 0): the first τ1 at which the loop loses stability."
)


@app.command()
def margin(
    controller: Annotated[
        Path | None, typer.Option("--controller", help="Controller file (JSON) to analyse.")
    ] = None,
    a0: Annotated[
        str | None,
        typer.Option("--a0", "--A0", help="Instead of --controller: A0 of x' = A0 x + …"),
    ] = None,
    a1: Annotated[str | None, typer.Option("--a1", "--A1", help="A1 (delayed by τ1).")] = None,
    a2: Annotated[
        str | None, typer.Option("--a2", "--A2", help="A2 (delayed by τ2; needs --ray).")
    ] = None,
    ray: Annotated[float | None, typer.Option("--ray", help=_RAY_HELP)] = None,
    tau1_max: Annotated[
        float, typer.Option("--tau1-max", help="Search bound of τ1 for --ray with --A2 (s).")
    ] = 10.0,
    as_json: Annotated[bool, typer.Option("--json", help=_JSON_HELP)] = False,
) -> None:
    """Delay margin (frequency sweep, Kronecker and spectral methods, cross-checked) and roots.

    Either a controller file (loop x' = A x + B K L x(t − τ1 − τ2)) or matrices --A0 --A1
    [--A2]. With --ray C the margin is taken along τ2 = C·τ1: for a controller file the loop
    depends on τ1 + τ2 only (τ1* = τ*/(1 + C)); with --A2 the two-delay system
    x' = A0 x + A1 x(t − τ1) + A2 x(t − τ2) is scanned along the ray.
    """
    validate.finite("--ray", ray, lo=0.0)
    validate.finite_positive("--tau1-max", tau1_max, unit="s")
    if controller is not None:
        validate.input_file("--controller", controller)
        if a0 is not None or a1 is not None or a2 is not None:
            raise _fail("give either --controller or --A0/--A1[/--A2], not both")
        result = _controller_margin(controller, ray)
        title = f"{controller}: delay margin"
    elif a0 is not None and a1 is not None:
        result = _matrix_margin(a0, a1, a2, ray, tau1_max)
        title = "delay margin"
    else:
        raise _fail("give --controller FILE, or --A0 and --A1 (and --A2 with --ray)")
    _emit(result, as_json, title)


def _controller_margin(controller: Path, ray: float | None) -> dict[str, Any]:
    cf, loop, gain, tau = _controller_loop(controller)
    m = _checked_margin(loop, gain)
    verdict = _verdict(loop, gain, tau)
    roots = loop.closed_loop_dde(gain, tau).rightmost(6)
    result = {
        "plant": cf.plant,
        "tau_s": tau,
        "delay_margin_s": m.margin_s,
        "delay_margin_kronecker_s": m.kronecker_s,
        "delay_margin_spectral_s": m.spectral_s,
        "delay_margin_frequency_sweep_s": m.sweep_s,
        "margin_methods_agree": m.methods_agree,
        "crossing_omega_rad_s": m.omega_rad_s,
        "stable_at_design_delay": verdict.stable,
        "stability": verdict.to_json(),
        "rightmost_roots": [[float(r.real), float(r.imag)] for r in roots.roots],
        "rightmost_root_multiplicity": list(roots.multiplicity),
    }
    if ray is not None:
        # The loop sees τ1 + τ2 only (z1 z2 = e^{−s(τ1+τ2)}): on τ2 = c·τ1 the margin is at
        # τ1 = τ*/(1 + c).
        result["ray_c"] = ray
        result["ray_margin_tau1_s"] = m.margin_s / (1.0 + ray)
        result["ray_margin_tau2_s"] = ray * m.margin_s / (1.0 + ray)
    result["warnings"] = _warnings_json(m.warnings, roots.warnings, verdict.warnings)
    return result


def _square_matrices(*texts: str | None) -> list[Any]:
    names = ("--A0", "--A1", "--A2")
    mats = [_parse_matrix(t, name=n) for t, n in zip(texts, names, strict=False) if t is not None]
    n = mats[0].shape[0]
    for M, name in zip(mats, names, strict=False):
        if M.shape != (n, n):
            raise _fail(
                f"{name} must be {n}×{n} (square, like --A0), got {M.shape[0]}×{M.shape[1]}"
            )
    return mats


def _matrix_margin(
    a0: str, a1: str, a2: str | None, ray: float | None, tau1_max: float
) -> dict[str, Any]:
    from ground.controller.analysis_warnings import MethodDisagreementError
    from ground.controller.delay_margin import delay_margin_report
    from ground.controller.multi_delay import ray_margin

    if a2 is None:
        A0, A1 = _square_matrices(a0, a1)
        try:
            m = delay_margin_report(A0, A1)
        except MethodDisagreementError as exc:
            raise _fail(f"the delay margin is not reliable: {exc}", 1) from None
        result: dict[str, Any] = {
            "delay_margin_s": m.tau_s,
            "crossing_omega_rad_s": m.omega_rad_s,
            "degenerate_crossing": m.degenerate,
            "by_method_s": m.by_method,
        }
        if ray is not None:
            result["ray_c"] = ray
            result["ray_margin_tau1_s"] = m.tau_s / (1.0 + ray)
            result["ray_margin_tau2_s"] = ray * m.tau_s / (1.0 + ray)
        result["warnings"] = _warnings_json(m.warnings)
        return result
    if ray is None:
        raise _fail("with --A2 (two delays) give the ray --ray C (τ2 = C·τ1)")
    if not (tau1_max > 0.0 and tau1_max < float("inf")):
        raise _fail("--tau1-max must be a positive number")
    A0, A1, A2 = _square_matrices(a0, a1, a2)
    r = ray_margin(A0, A1, A2, ray, tau1_max)
    return {
        "ray_c": ray,
        "ray_margin_tau1_s": r.tau1_s,
        "ray_margin_tau2_s": r.tau2_s,
        "crossing_omega_rad_s": r.omega_rad_s,
        "crossing_residual": r.residual,
        "tau1_search_max_s": tau1_max,
        "warnings": _warnings_json(r.warnings),
    }


@app.command()
def region(
    a0: Annotated[
        str, typer.Option("--a0", "--A0", help="A0 of x' = A0 x + A1 x(t − τ1) + A2 x(t − τ2).")
    ],
    a1: Annotated[str, typer.Option("--a1", "--A1", help="A1 (delayed by τ1).")],
    a2: Annotated[str, typer.Option("--a2", "--A2", help="A2 (delayed by τ2).")],
    tau1: Annotated[str, typer.Option("--tau1", help="Grid of τ1 as MIN:MAX:N (s).")] = "0:2:21",
    tau2: Annotated[str, typer.Option("--tau2", help="Grid of τ2 as MIN:MAX:N (s).")] = "0:2:21",
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Write a picture of the region (e.g. r.png).")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help=_JSON_HELP)] = False,
) -> None:
    """Stability region in the (τ1, τ2) plane on a grid, with its boundary curves."""
    from ground.controller.multi_delay import stability_region

    t1, t2 = _grid(tau1, "--tau1"), _grid(tau2, "--tau2")
    A0, A1, A2 = _square_matrices(a0, a1, a2)
    if plot is not None:
        plot = validate.output_file("--plot", plot)
    for t, name in ((t1, "--tau1"), (t2, "--tau2")):
        if t.size < 2 or t[0] < 0.0 or not bool((t[1:] > t[:-1]).all()):
            raise _fail(f"{name} must be an increasing grid of delays >= 0 with N >= 2")
    reg = stability_region(A0, A1, A2, t1, t2)
    curves = reg.boundary_curves()
    result: dict[str, Any] = {
        "tau1_s": t1.tolist(),
        "tau2_s": t2.tolist(),
        "stable": reg.stable.tolist(),
        "fraction_stable": float(reg.stable.mean()),
        "spectral_abscissa": reg.abscissa.tolist(),
        "boundary_curves": [c.tolist() for c in curves],
    }
    if plot is not None:
        try:
            result["plot"] = str(reg.plot(plot))
        except (OSError, ValueError) as exc:
            raise _fail(f"cannot write the picture {plot}: {exc}") from None
    result["warnings"] = _warnings_json(reg.warnings)
    if as_json:
        _emit(result, True, "")
        return
    for w in result["warnings"]:
        typer.echo(f"warning ({w['code']}): {w['message']}", err=True)
    typer.echo("rows τ1, columns τ2 ('#' = stable)")
    for value, row in zip(t1, reg.stable, strict=True):
        typer.echo(f"{value:8.3f} " + "".join("#" if v else "." for v in row))
    typer.echo(f"{len(curves)} boundary curve(s)" + (f"; picture: {plot}" if plot else ""))


@app.command()
def hinf(
    controller: Annotated[
        Path, typer.Option("--controller", help="Controller file (JSON) to analyse.")
    ],
    tau: Annotated[
        float | None, typer.Option("--tau", help="Total delay (s); default τ1 + τ2 of the file.")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help=_JSON_HELP)] = False,
) -> None:
    """H∞ norm (σ_max) and max element norm of the disturbance map ``C(sI − A − e^{−sτ}BKL)⁻¹Q``."""
    from ground.controller.analysis_warnings import UnstableLoopError

    validate.input_file("--controller", controller)
    if tau is not None:
        tau = _tau(tau)
    cf, loop, gain, tau_file = _controller_loop(controller)
    tau = tau_file if tau is None else tau
    if loop.Q.shape[1] == 0:
        raise _fail(f"{controller}: the design model has no disturbance input (Q is empty)")
    verdict = _verdict(loop, gain, tau)
    if not verdict.stable:
        raise _fail(
            f"{controller}: no H∞ norm, the loop is "
            f"{'unstable' if verdict.certified else 'not certified stable'} ({verdict.reason})",
            1,
        )
    try:
        sigma = loop.disturbance_hinf(gain, tau, "sigma")
        element = loop.disturbance_hinf(gain, tau, "elementwise")
    except UnstableLoopError as exc:
        raise _fail(f"{controller}: {exc}", 1) from None
    result = {
        "plant": cf.plant,
        "tau_s": tau,
        "hinf_norm": sigma.norm,
        "hinf_peak_omega_rad_s": sigma.omega_peak_rad_s,
        "max_element_norm": element.norm,
        "warnings": _warnings_json(sigma.warnings, element.warnings),
    }
    _emit(result, as_json, f"{controller}: disturbance H∞ norm")
