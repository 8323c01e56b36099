"""Integration: linear plant + full protocol + lossless radio vs the delay simulator.

The quadrotor's linear approximant (in absolute coordinates, :class:`AffinePlant`) is closed
through the emulated firmware (C transmitter of ψ, C receiver + DQI of the commands), the two
802.15.4 networks at 1 m (no loss) and the ground node (C receiver + DQI of ψ, controller
runtime, C transmitter). The reference is the delay simulator with the closed-form delays
``τ = 3(n_s+1)T_s + d_floor`` per direction (d_floor: the documented constant of wnc_rx.h, here
the radio's minimum frame delay, computed in closed form from the radio parameters) and the same
controller runtime ticking on the same 5 ms grid.

The reference plays the nodes' timing exactly (controller every T_sub on ψ(t − τ_ψ), actuator
updated every T_sub with the command delayed by τ_u and held), so what differs is only what the
protocol adds: the delayed quadratic interpolation of samples one cycle apart, float32 on the
wire, and d_floor as measured vs its closed form (2 receiver ticks, first test).

Bound (derivation in :mod:`emulator.cosim.bounds`). Per signal, at the node ticks,
    ψ_i (uplink, T_up = 70 ms):   e_ψ,i = (B1)(T_up, max|ψ_i⁽³⁾|) + (B3)(2 ticks, max|ψ_i'|) + (B4)
    u_j (downlink, T_dn = 30 ms): e_u,j = (B1)(T_dn, max|u_j⁽³⁾|) + (B3)(2 ticks, max|u_j'|) + (B4)
(derivatives from the reference trajectory). The loop is linear, so the output difference obeys
    |Δy_m(t)| ≤ Σ_i S_{m,i}·e_ψ,i + Σ_j L_{m,j}·e_u,j
with S_{m,i} (L_{m,j}) the sum over node ticks of |response of y_m| to a unit error on ψ_i (u_j)
at one tick, worst phase — the l1 gain of the sampled loop, computed by the same simulator.
Measured: |Δy| ~ 1e-5 m/s against a bound ~ 1e-3 m/s (the bound takes the worst sign pattern);
`pytest -s` prints both.
"""

from __future__ import annotations

import numpy as np
import pytest

from emulator.cosim.affine import AffinePlant
from emulator.cosim.bounds import FLOAT32_EPS, dqi_bound, hold_bound, max_abs_derivative
from emulator.cosim.loop import run_loop
from emulator.radio import load_radio_params
from ground.protocol.node_config import load_node_config
from plants.registry import get_plant
from plants.sim_linear import LinearPlant
from plants.simulator import simulate
from scenarios.controllers import quadrotor_loop, runtime, scenario_data
from scenarios.quadrotor import quadrotor_command

T_END = 4.0  # s: the climbing command has done most of its transient
DT_REF = 0.0005  # s: reference grid, divides the node tick; delays rounded to it


def _d_floor_s(frames: list[tuple[float, bytes]]) -> float:
    """Smallest frame delay of the radio: CCA + turnaround + airtime of the shortest frame."""
    p = load_radio_params()
    return p.min_frame_delay_s(p.psdu_bytes(min(len(f) for _, f in frames)))


@pytest.fixture(scope="module")
def setup():
    cfg = load_node_config("quadrotor")
    loop = quadrotor_loop(cfg)
    d = scenario_data()
    omega = quadrotor_command(np.asarray(d["quad_alpha"], dtype=float), d)
    plant = AffinePlant(get_plant("quadrotor"), loop.lm)
    run = run_loop(loop, cfg, plant, loop.op.x, omega, T_END, cfg.sub_s, seed=3, distance_m=1.0)
    return cfg, loop, omega, run


def _reference(cfg, loop, omega, tau_u, tau_psi, psi_kick=None, u_kick=None):
    """The loop with ideal, exact delays and the nodes' timing, on the delay simulator.

    The simulator runs with zero delays; the callback plays both nodes: at every node tick
    (every T_sub) the ground controller steps on ``ψ(t − tau_psi)`` (linear interpolation of the
    fine ψ history) and the actuator takes ``u_s(t − tau_u)``, held until the next tick, where
    ``u_s`` is the linear interpolant of the controller outputs (what a reconstruction of the
    command samples converges to). ``psi_kick = (tick, i)`` adds 1 to ψ_i seen at that tick,
    ``u_kick = (tick, j)`` adds 1 to actuator j during that tick.
    """
    ctrl = runtime(loop, cfg.sub_s)
    n = round(cfg.sub_s / DT_REF)
    m = loop.K.shape[0]
    hist_t: list[float] = []
    hist_psi: list[np.ndarray] = []
    cmd_t: list[float] = []
    cmd_u: list[np.ndarray] = []
    held = np.zeros(m)

    def interp(ts, vs, t):
        if t <= ts[0]:
            return vs[0]
        i = int(np.searchsorted(ts, t)) - 1
        a = (t - ts[i]) / (ts[i + 1] - ts[i])
        return (1.0 - a) * vs[i] + a * vs[i + 1]

    def step(t, psi_now):
        hist_t.append(t)
        hist_psi.append(np.asarray(psi_now, dtype=float).reshape(-1).copy())
        k = round(t / DT_REF)
        if k % n == 0:
            psi = interp(hist_t, hist_psi, t - tau_psi).copy()
            if psi_kick is not None and k == psi_kick[0]:
                psi[psi_kick[1]] += 1.0
            cmd_t.append(t)
            cmd_u.append(ctrl.step(psi, omega(t)).copy())
            held[:] = interp(cmd_t, cmd_u, t - tau_u) if len(cmd_t) > 1 else 0.0
            if u_kick is not None and k == u_kick[0]:
                held[u_kick[1]] += 1.0  # for this tick only: the next tick overwrites held
        return held.copy()

    lin = LinearPlant.from_model(loop.lm)
    return simulate(lin, np.zeros(loop.lm.A.shape[0]), T_END, DT_REF, controller=step)


def test_documented_constant_is_the_radio_floor(setup):
    """Measured e2e delay = 3(n_s+1)T_s + d_floor (closed form) within 2 receiver ticks."""
    cfg, loop, _, run = setup
    up = run.delays["uplink"]
    assert up["incomplete"] == 0 and run.delays["downlink"]["incomplete"] == 0
    d_floor = _d_floor_s(run.result.uplink_sent)
    assert up["end_to_end"]["min_s"] == pytest.approx(loop.tau_psi_s + d_floor, abs=2 / cfg.tick_hz)
    # constant: every cycle within one tick T_s/r_p of the minimum (wnc_rx.h condition)
    assert up["end_to_end"]["spread_s"] < cfg.sub_s
    assert up["constant_within_one_tick"]


def test_linear_loop_matches_delay_simulator_within_bound(setup):
    cfg, loop, omega, run = setup
    res = run.result
    d_up = _d_floor_s(res.uplink_sent)
    d_dn = _d_floor_s(res.downlink_sent)
    tau_psi = loop.tau_psi_s + d_up
    tau_u = loop.tau_u_s + d_dn
    ref = _reference(cfg, loop, omega, tau_u, tau_psi)
    # co-simulated outputs in deviations, on the reference grid (co-sim grid = every n-th point)
    n = round(cfg.sub_s / DT_REF)
    y_cos = res.x[:, [1, 2]] - loop.op.x[[1, 2]]
    y_ref = ref.y[::n][: y_cos.shape[0]]
    err = np.abs(y_cos - y_ref).max(axis=0)

    # --- interface error bounds (B1), (B3), (B4) of emulator.cosim.bounds
    t = ref.t
    psi = ref.x  # L = I
    u = ref.u_command[::n]  # actuator values at the node ticks (smooth command, delayed)
    tu = t[::n]
    m1_psi = max_abs_derivative(t, psi, 1, cfg.sub_s)
    m3_psi = max_abs_derivative(t, psi, 3, 2 * cfg.sub_s)
    m1_u = max_abs_derivative(tu, u, 1, cfg.sub_s)
    m3_u = max_abs_derivative(tu, u, 3, 2 * cfg.sub_s)
    up_cycle = (len(cfg.measured) + 1) * cfg.slot_s
    dn_cycle = (len(cfg.commands) + 1) * cfg.slot_s
    f32_psi = 8 * FLOAT32_EPS * np.abs(psi + loop.op.x).max(axis=0)
    f32_u = 8 * FLOAT32_EPS * np.abs(u + loop.op.u).max(axis=0)
    tick = 2.0 / cfg.tick_hz  # d_floor as measured vs closed form (first test)
    e_psi = dqi_bound(up_cycle, m3_psi) + hold_bound(tick, m1_psi) + f32_psi
    e_u = dqi_bound(dn_cycle, m3_u) + hold_bound(tick, m1_u) + f32_u

    # --- loop gains from the same simulator (omega = 0, deviations from rest)
    def zero_cmd(t):
        return np.zeros(2)

    base = _reference(cfg, loop, zero_cmd, tau_u, tau_psi)
    k0 = round(0.5 / DT_REF)
    S = np.zeros((2, 6))
    for i in range(6):
        g = np.abs(_reference(cfg, loop, zero_cmd, tau_u, tau_psi, psi_kick=(k0, i)).y - base.y)
        g = g[k0:]
        # kicks at every controller tick: sum of the response sampled every T_sub, worst phase
        S[:, i] = np.max([g[ph::n].sum(axis=0) for ph in range(n)], axis=0)
    L = np.zeros((2, 2))
    for j in range(2):
        g = np.abs(_reference(cfg, loop, zero_cmd, tau_u, tau_psi, u_kick=(k0, j)).y - base.y)
        g = g[k0:]
        L[:, j] = np.max([g[ph::n].sum(axis=0) for ph in range(n)], axis=0)
    bound = S @ e_psi + L @ e_u
    # the outputs agree within the bound (measured: err ~ 1e-5 m/s, bound ~ 1e-3 m/s; the bound
    # is a worst case over the sign pattern of the errors) ...
    print(f"\nmax |dy| = {err} m/s, bound = {bound} m/s")  # shown with pytest -s
    assert np.all(err <= bound), (err, bound)
    assert np.all(bound < 0.01 * np.abs(y_ref).max(axis=0)), (bound, np.abs(y_ref).max(axis=0))
    # ... and the comparison can fail: a reference whose measurement delay misses one
    # synchronization cycle is far outside it
    wrong = _reference(cfg, loop, omega, tau_u, tau_psi + up_cycle)
    err_wrong = np.abs(y_cos - wrong.y[::n][: y_cos.shape[0]]).max(axis=0)
    assert np.all(err_wrong > 5 * bound), (err_wrong, bound)
