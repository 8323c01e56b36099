"""Controllers of the co-simulated scenarios, built from the controller library (issue 4).

* quadrotor (§5.3–5.4): ``K`` from the printed ``(k2, ρ, δρ)`` by the pole placement of §5.3.2
  (:class:`ground.controller.design.quadrotor.QuadrotorDesign`), ``G`` the decoupling
  precompensator of eq. 5.10 with ``h_i = z_1/Π(T_{i,j}s + 1)``
  (:func:`ground.controller.decoupling.design_decoupling`);
* crane (§3.2.10–3.2.11): :func:`ground.controller.design.crane.design` (printed K of eq. 3.17,
  G of eq. 3.18).

Delays come from the C core (:func:`ground.protocol.core.delay`, ``τ = 3(n_g+1)T_s`` per
direction, n_g slot groups, n_g = n_s in the thesis layout) for the link timing and groups of
the node description ``firmware/config/<node>.toml``. The runtime
(:class:`ground.controller.runtime.RuntimeController`) ticks at the node tick ``T_s/r_p``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ground.protocol.node_config import NodeConfig
from plants.base import LinearModel, OperatingPoint

__all__ = [
    "DATA_PATH",
    "QUAD_GAINS",
    "LoopDesign",
    "crane_loop",
    "link_delays_s",
    "loop_controller_file",
    "quadrotor_loop",
    "quadrotor_parts",
    "quadrotor_precompensator",
    "robot_loop",
    "runtime",
    "scenario_data",
]

Array = NDArray[np.float64]

#: Scenario inputs (value/unit/source tables).
DATA_PATH = Path(__file__).resolve().parent / "data" / "scenarios.toml"


def scenario_data() -> dict[str, Any]:
    """The scenario inputs of ``data/scenarios.toml`` as ``{key: value}``."""
    from ground.controller.controller_file import load_design_data

    return load_design_data("scenarios", DATA_PATH)


def link_delays_s(cfg: NodeConfig, zoh: bool = False) -> tuple[float, float]:
    """``(τ_u, τ_ψ)``: command and measurement delays ``3(n_g+1)T_s`` from the C core.

    Parameters
    ----------
    cfg : NodeConfig
        Node description (T_s, r_p, signal counts).
    zoh : bool
        Reconstruction by ZOH instead of delayed interpolation: ``τ = (n_g+1)T_s``.

    Returns
    -------
    tuple of float
        Command (ground → plant) and measurement (plant → ground) delays [s].
    """
    from ground.protocol.core import Mode, delay

    mode = Mode.ZOH if zoh else Mode.DQI
    # n_g slot groups per direction (n_g = n_s in the thesis layout): tau = 3 (n_g + 1) T_s.
    n_g_u, n_g_psi = len(cfg.downlink_group_lens), len(cfg.uplink_group_lens)
    tau_u = delay(len(cfg.commands), cfg.slot_s, cfg.repeats, mode, n_g_u).tau_s
    tau_psi = delay(len(cfg.measured), cfg.slot_s, cfg.repeats, mode, n_g_psi).tau_s
    return tau_u, tau_psi


@dataclass(frozen=True)
class LoopDesign:
    """A designed loop: plant model, operating point, controller parts and delays.

    Parameters
    ----------
    plant : str
        Registry name of the plant (``"quadrotor"``, ``"robot"``, ``"crane"``).
    op : OperatingPoint
        Operating point the loop was designed at.
    lm : LinearModel
        Linearization of the plant at ``op``.
    K : ndarray, shape (m, q)
        Static feedback on the measured deviations.
    A_w, B_w : ndarray
        Continuous-time shared state of the precompensator ``G`` (``n_w × n_w``, ``n_w × p``).
    outputs : dict
        Delay-exponent tuple ``(k_1, k_2)`` → ``(C_k, D_k)`` (``m × n_w``, ``m × p``), as taken by
        :class:`~ground.controller.runtime.RuntimeController`.
    basis_s : tuple of float
        Delays ``(τ_1, τ_2)`` the exponents of ``outputs`` refer to, in s, in the design's own
        naming (the crane's chapter 3 calls the measurement delay ``τ_1``).
    tau_u_s : float
        Command (ground → plant) delay of the link, in s.
    tau_psi_s : float
        Measurement (plant → ground) delay of the link, in s.
    info : dict
        JSON-ready summary of the design (gains, delays, order of ``G``; plant-specific keys).
    """

    plant: str
    op: OperatingPoint
    lm: LinearModel
    K: Array
    A_w: Array
    B_w: Array
    outputs: dict[tuple[int, ...], tuple[Array, Array]]
    basis_s: tuple[float, float]
    tau_u_s: float
    tau_psi_s: float
    info: dict[str, Any]

    @property
    def psi_bar(self) -> Array:
        """Measured signals at the operating point (the controller sees deviations from it)."""
        return self.op.psi

    @property
    def u_bar(self) -> Array:
        """Commands at the operating point (the controller's output is added to it)."""
        return self.op.u

    def controller(self, dt_s: float, delayless: bool = False) -> Any:
        """A fresh controller of the loop ticking every ``dt_s`` (:func:`runtime`).

        Parameters
        ----------
        dt_s : float
            Controller tick, in s.
        delayless : bool
            The delayless controller ``G(s, 1, 1)`` of the §3.2.11 comparison.

        Returns
        -------
        RuntimeController
        """
        return runtime(self, dt_s, delayless=delayless)


def runtime(loop: LoopDesign, dt_s: float, delayless: bool = False) -> Any:
    """A fresh :class:`~ground.controller.runtime.RuntimeController` of the loop.

    Parameters
    ----------
    loop : LoopDesign
    dt_s : float
        Controller tick.
    delayless : bool
        Use ``G(s, 1, 1)`` (every delay of the precompensator set to 0): the delayless controller
        of the §3.2.11 comparison.
    """
    from ground.controller.runtime import RuntimeController

    basis = (0.0, 0.0) if delayless else loop.basis_s
    return RuntimeController(loop.K, loop.A_w, loop.B_w, loop.outputs, basis, dt_s)


def quadrotor_precompensator(
    lm: LinearModel, K: Array, T_lags_s: list[float]
) -> tuple[Array, Array, dict[tuple[int, ...], tuple[Array, Array]]]:
    """State-space realization of ``G = [I − z_1 z_2 K Φ B] W`` (eq. 5.10), ``Φ = (sI − A)^{-1}``.

    ``W = (C Φ B)^{-1} diag(h̃)`` with ``h̃ = 1/Π_j (T_j s + 1)`` (the ``z_1`` of ``h_i`` cancels
    the one of ``H = z_1 C Φ B``). The quadrotor is not decouplable by static state feedback
    (the Falb–Wolovich matrix ``[C_i A^{r_i−1} B]`` is singular: both rows are proportional to
    ``[1, 1]``), so :func:`ground.controller.decoupling.design_decoupling` refuses it; but
    ``C Φ B`` has no finite transmission zeros and its inverse has relative degree ≥ −4, so ``W``
    is proper for five lags. ``(C Φ B)^{-1}`` is computed exactly (sympy, rational entries of the
    float64 model), which shows every entry of ``W`` to have the denominator ``Π(s + 1/T_j)``;
    ``W`` is realized with one controllable companion chain per input (hand-written because
    python-control needs slycot for MIMO transfer-function conversion). The term
    ``Φ B W ω`` is the state ``x_p`` of a plant copy driven by ``W ω``, appended to the state.

    Parameters
    ----------
    lm : LinearModel
        Quadrotor linearization (``L = I``: all states measured).
    K : ndarray
        ``2 × 6`` feedback.
    T_lags_s : list of float
        ``T_{i,1..5}`` (same for both outputs).

    Returns
    -------
    A_w, B_w : ndarray
        Shared state ``[w_1; w_2; x_p]`` (5 + 5 + 6).
    outputs : dict
        ``{(0, 0): (C_W, 0), (1, 1): (−K [0 I], 0)}`` (exponents of ``(z_1, z_2)``).
    """
    import sympy as sp

    s = sp.symbols("s")

    def rat(M: Array) -> sp.Matrix:
        return sp.Matrix(M.shape[0], M.shape[1], [sp.Rational(repr(float(v))) for v in M.ravel()])

    A, B, C = rat(lm.A), rat(lm.B), rat(lm.C)
    n, m = lm.A.shape[0], lm.B.shape[1]
    p = lm.C.shape[0]
    if p != m:
        raise ValueError("square plants only")
    Msi = s * sp.eye(n) - A
    Hn = C * Msi.adjugate() * B  # C Φ B = Hn / det(sI − A)
    ht = sp.Integer(1)
    for T in T_lags_s:
        ht = ht / (sp.Rational(repr(float(T))) * s + 1)
    W = (Hn.adjugate() * Msi.det() / Hn.det() * ht).applyfunc(sp.cancel)
    den = sp.Poly(sp.prod([s + 1 / sp.Rational(repr(float(T))) for T in T_lags_s]), s)
    q = den.degree()
    A_c = np.zeros((q, q))
    A_c[:-1, 1:] = np.eye(q - 1)
    A_c[-1, :] = [-float(c) for c in den.all_coeffs()[::-1][:-1]]
    nw = q * m
    A_w = np.zeros((nw + n, nw + n))
    B_w = np.zeros((nw + n, m))
    C_W = np.zeros((m, nw + n))
    for j in range(m):
        A_w[j * q : (j + 1) * q, j * q : (j + 1) * q] = A_c
        B_w[(j + 1) * q - 1, j] = 1.0
        for i in range(m):
            num, d_ij = sp.fraction(sp.together(W[i, j]))
            quo, rem = sp.div(sp.Poly(num, s), sp.Poly(d_ij, s))
            if not quo.is_zero:
                raise ValueError("W is not strictly proper: more lags needed")
            # W_ij = rem / d_ij and d_ij = lead · den (checked): coefficients on s^k / den.
            lead = sp.Poly(d_ij, s).LC()
            if sp.Poly(d_ij, s).monic() != den.monic():
                raise ValueError("unexpected denominator of W")
            coeffs = [float(c / lead) for c in rem.all_coeffs()[::-1]]
            C_W[i, j * q : j * q + len(coeffs)] = coeffs
    # Plant copy x_p' = A x_p + B v, v = C_W [w; x_p].
    A_w[nw:, nw:] = lm.A
    A_w[nw:, :] += lm.B @ C_W
    C_K = np.zeros((m, nw + n))
    C_K[:, nw:] = -np.asarray(K) @ lm.L
    zero = np.zeros((m, m))
    return A_w, B_w, {(0, 0): (C_W, zero), (1, 1): (C_K, zero.copy())}


#: Gain sets of the climb in ``data/scenarios.toml``: ``(k2, ρ, δρ)`` keys and the total delay
#: τ1 + τ2 each was designed for (``None``: the thesis's §5.4 set, printed for its own layout).
QUAD_GAINS: dict[str, str] = {"thesis": "quad", "grouped": "quad_grouped"}


@lru_cache(maxsize=4)
def quadrotor_parts(gains: str = "thesis") -> tuple[Any, ...]:
    """The delay-independent parts of the quadrotor loop of gain set ``gains`` (cached).

    ``K`` comes from the printed ``(k2, ρ, δρ)`` and ``G`` (eq. 5.10) from ``K`` and the lags;
    the delays enter only through the basis ``(τ1, τ2)`` of ``z_1, z_2``, so every node timing
    (T_s, r_p: the maps of docs/robustness.md) shares these parts and the costly exact
    (sympy) inversion of :func:`quadrotor_precompensator` runs once per gain set, and once
    per machine: its result is kept on disk, keyed by its inputs
    (:func:`scenarios.design_cache.cached_arrays`), so the workers of a sweep and later runs
    read it instead of computing it again.

    Parameters
    ----------
    gains : str
        A key of :data:`QUAD_GAINS` (checked by :func:`quadrotor_loop`).

    Returns
    -------
    tuple
        ``(op, lm, K, A_w, B_w, outputs)``: trim, linearization, feedback, precompensator.
    """
    from ground.controller.design.quadrotor import QuadrotorDesign
    from plants.registry import get_plant

    key = QUAD_GAINS[gains]
    d = scenario_data()
    plant = get_plant("quadrotor")
    op = plant.trim(vx_m_s=float(d["quad_trim_vx"]), vz_m_s=0.0)
    lm = plant.linearize(op)
    params = [*d[f"{key}_k2"], d[f"{key}_rho"], d[f"{key}_delta_rho"]]
    K = QuadrotorDesign(float(d["quad_trim_vx"]), 0.0).gains(params)[0]
    lags = [float(v) for v in d["quad_T_lags"]]

    def compute() -> dict[str, Array]:
        A_w, B_w, outputs = quadrotor_precompensator(lm, K, lags)
        out = {"A_w": A_w, "B_w": B_w}
        for exps, (C, D) in outputs.items():
            tag = "_".join(str(k) for k in exps)
            out[f"C_{tag}"], out[f"D_{tag}"] = C, D
        return out

    from scenarios.design_cache import cached_arrays

    inputs = {"A": lm.A, "B": lm.B, "C": lm.C, "L": lm.L, "K": K, "T_lags": np.asarray(lags)}
    g = cached_arrays("quadrotor-G", quadrotor_precompensator, inputs, compute)
    outputs = {
        tuple(int(k) for k in name[2:].split("_")): (g[name], g["D" + name[1:]])
        for name in sorted(g)
        if name.startswith("C_")
    }
    return op, lm, K, g["A_w"], g["B_w"], outputs


@lru_cache(maxsize=64)
def quadrotor_loop(cfg: NodeConfig, gains: str = "thesis") -> LoopDesign:
    """The §5.4 quadrotor loop at the horizontal-cruise trim (see module docstring; cached).

    Parameters
    ----------
    cfg : NodeConfig
        Node description: its link timing and slot groups give τ1, τ2 (:func:`link_delays_s`).
    gains : str
        Gain set (:data:`QUAD_GAINS`): ``"thesis"`` the §5.4 ``(k2, ρ, δρ)``; ``"grouped"`` the
        same procedure (§5.3.2) run for the grouped node's smaller delays.

    Returns
    -------
    LoopDesign

    Raises
    ------
    ValueError
        For an unknown gain set, or a set designed for another total delay than the node's
        (``<prefix>_tau_s`` in the data file, where the set names one).
    """
    if gains not in QUAD_GAINS:
        raise ValueError(f"unknown quadrotor gain set {gains!r}; known: {', '.join(QUAD_GAINS)}")
    key = QUAD_GAINS[gains]
    d = scenario_data()
    tau_u, tau_psi = link_delays_s(cfg)
    designed_s = d.get(f"{key}_tau_s")
    if designed_s is not None and abs(float(designed_s) - (tau_u + tau_psi)) > 1e-9:
        raise ValueError(
            f"gain set {gains!r} was designed for tau1 + tau2 = {float(designed_s):g} s, the node "
            f"{cfg.node_name!r} has {tau_u + tau_psi:g} s"
        )
    op, lm, K, A_w, B_w, outputs = quadrotor_parts(gains)
    return LoopDesign(
        plant="quadrotor",
        op=op,
        lm=lm,
        K=K,
        A_w=A_w,
        B_w=B_w,
        outputs=outputs,
        basis_s=(tau_u, tau_psi),
        tau_u_s=tau_u,
        tau_psi_s=tau_psi,
        info={
            "gains": gains,
            "K": K.tolist(),
            "tau1_s": tau_u,
            "tau2_s": tau_psi,
            "G_order": A_w.shape[0],
            "T_lags_s": list(d["quad_T_lags"]),
        },
    )


def _from_controller_file(
    cf: Any,
    plant_name: str,
    op: OperatingPoint,
    lm: LinearModel,
    tau_u: float,
    tau_psi: float,
    info: dict[str, Any],
) -> LoopDesign:
    """LoopDesign of a controller file's state-space realization."""
    r = cf.realization
    nw = len(r["A"])
    outputs = {
        tuple(o["exponents"]): (np.asarray(o["C"], dtype=float), np.asarray(o["D"], dtype=float))
        for o in r["outputs"]
    }
    return LoopDesign(
        plant=plant_name,
        op=op,
        lm=lm,
        K=np.asarray(cf.K, dtype=float),
        A_w=np.asarray(r["A"], dtype=float).reshape(nw, -1),
        B_w=np.asarray(r["B"], dtype=float).reshape(nw, -1),
        outputs=outputs,
        basis_s=(cf.tau1_s, cf.tau2_s),
        tau_u_s=tau_u,
        tau_psi_s=tau_psi,
        info=info,
    )


@lru_cache(maxsize=8)
def robot_loop(cfg: NodeConfig, x_m: float, z_m: float) -> LoopDesign:
    """The §4.4 robot loop (:func:`ground.controller.design.robot.design`, printed K) at the
    rest position ``(x_m, z_m)``; delays from the protocol (0.12 s commands, 0.21 s ψ)."""
    from ground.controller.design.robot import design
    from plants.registry import get_plant

    tau_u, tau_psi = link_delays_s(cfg)
    trim = {"x_m": x_m, "z_m": z_m}
    cf, summary = design(tau1_s=tau_u, tau2_s=tau_psi, trim=trim)
    plant = get_plant("robot")
    op = plant.trim(**trim)
    lm = plant.linearize(op)
    info = {"tau1_s": cf.tau1_s, "tau2_s": cf.tau2_s, "K": np.asarray(cf.K).tolist()}
    info.update({k: v for k, v in summary.items() if isinstance(v, int | float | str | bool)})
    return _from_controller_file(cf, "robot", op, lm, tau_u, tau_psi, info)


@lru_cache(maxsize=4)
def crane_loop(cfg: NodeConfig, zoh: bool = False) -> LoopDesign:
    """The §3.2.11 crane loop (:func:`ground.controller.design.crane.design`; cached).

    ``zoh``: designed for the delays of ZOH reconstruction (one cycle per direction).
    """
    from ground.controller.design.crane import design
    from plants.registry import get_plant

    tau_u, tau_psi = link_delays_s(cfg, zoh)
    # Chapter 3 calls the measurement delay τ1 and the actuation delay τ2 (eq. 3.9).
    cf, summary = design(tau1_s=tau_psi, tau2_s=tau_u)
    plant = get_plant("crane")
    op = plant.trim()
    lm = plant.linearize(op)
    r = cf.realization
    nw = len(r["A"])
    outputs = {
        tuple(o["exponents"]): (np.asarray(o["C"], dtype=float), np.asarray(o["D"], dtype=float))
        for o in r["outputs"]
    }
    return LoopDesign(
        plant="crane",
        op=op,
        lm=lm,
        K=np.asarray(cf.K, dtype=float),
        A_w=np.asarray(r["A"], dtype=float).reshape(nw, -1),
        B_w=np.asarray(r["B"], dtype=float).reshape(nw, -1),
        outputs=outputs,
        basis_s=(cf.tau1_s, cf.tau2_s),
        tau_u_s=tau_u,
        tau_psi_s=tau_psi,
        info={
            "tau1_s": cf.tau1_s,
            "tau2_s": cf.tau2_s,
            **{
                k: summary[k]
                for k in ("stable_at_design_delay", "spectral_abscissa_at_design_delay", "G_order")
            },
        },
    )


def loop_controller_file(loop: LoopDesign, rate_hz: float) -> Any:
    """The controller file of a scenario's loop (what ``wnc station run --controller`` reads).

    ``G`` is written as coefficient arrays derived from the loop's own state-space form
    (:meth:`~ground.controller.delay_rational.DelayRationalMatrix.from_state_space` per delay
    term); the runtime of the file uses the realization, so a station loading it runs the same
    controller as the co-simulation.

    Parameters
    ----------
    loop : LoopDesign
        The designed loop (e.g. :func:`quadrotor_loop`).
    rate_hz : float
        Controller tick rate (the node tick ``r_p / T_s``).

    Returns
    -------
    ControllerFile
    """
    from ground.controller.controller_file import ControllerFile
    from ground.controller.delay_rational import DelayRationalMatrix

    G = None
    for k, (C, D) in sorted(loop.outputs.items()):
        part = DelayRationalMatrix.from_state_space(loop.A_w, loop.B_w, C, D, loop.basis_s, k)
        G = part if G is None else G + part
    assert G is not None  # every loop has at least one output term
    lm = loop.lm
    return ControllerFile(
        plant=loop.plant,
        tau1_s=float(loop.basis_s[0]),
        tau2_s=float(loop.basis_s[1]),
        actuation="tau1" if np.isclose(loop.basis_s[0], loop.tau_u_s) else "tau2",
        rate_hz=float(rate_hz),
        K=np.asarray(loop.K, dtype=float),
        G=G.to_json(),
        realization={
            "A": np.asarray(loop.A_w).tolist(),
            "B": np.asarray(loop.B_w).tolist(),
            "outputs": [
                {
                    "exponents": [int(v) for v in k],
                    "C": np.asarray(C).tolist(),
                    "D": np.asarray(D).tolist(),
                }
                for k, (C, D) in sorted(loop.outputs.items())
            ],
        },
        linear_model={"A": lm.A, "B": lm.B, "C": lm.C, "L": lm.L, "Q": lm.Q},
        trim=loop.op.to_json(),
        design={"source": f"scenarios.controllers ({loop.plant} loop)", **loop.info},
    )
