"""A fifth plant and its scenario, added from outside the product (docs/architecture.md,
"Checklist: adding a plant / a scenario"): a cart (double integrator ``p'' = F/m``) registered in
the plant registry, its node description in a temporary TOML, a delay-dependent design with the
controller library, and a co-simulation through the scenario registry: C protocol core at both
ends, the two radio networks, the ground node. No product file is touched.

The plant-side node is the C-core node with ZOH commands (:class:`emulator.cosim.zoh_node.
ZohPlantNode`), because the firmware application's host build exists only for the plants of
``firmware/config``. The co-simulated positions are checked against the linear delay simulator
with ideal constant delays (independent of the protocol and the radio).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from emulator.cosim.loop import run_loop
from emulator.cosim.zoh_node import ZohPlantNode
from ground.controller.delay_loop import DelayedStateFeedback
from ground.protocol.core import Mode, delay
from ground.protocol.node_config import NodeConfig, load_node_config
from plants.base import LinearModel, OperatingPoint
from plants.registry import PLANTS, get_plant, register_plant
from scenarios import (
    SCENARIOS,
    Scenario,
    ScenarioOptions,
    ScenarioResult,
    get_scenario,
    register_scenario,
)
from scenarios.common import linear_reference, loop_kwargs, result
from scenarios.controllers import scenario_data

Array = NDArray[np.float64]

MASS_KG = 2.0
STEP_M = 0.5
NODE_TOML = """
plant = "cart"
[link]
slot_s = 0.01
repeats = 2
uplink_id = 1
downlink_id = 2
guard_s = 0.0
safe_after_cycles = 3
[firmware]
tick_hz = 250000
radio_baud = 250000
bench_baud = 250000
sysid = 1
compid = 1
[[measured]]
name = "p_m"
unit = "m"
adc_channel = 0
scale = 0.01
offset = -5.12
[[measured]]
name = "v_m_s"
unit = "m/s"
adc_channel = 1
scale = 0.01
offset = -5.12
[[command]]
name = "F_N"
unit = "N"
pwm_channel = 0
min = -20.0
max = 20.0
safe = 0.0
"""


class Cart:
    """``p' = v``, ``v' = F/m``; measured ``(p, v)``, performance output ``p``."""

    name = "cart"
    state_names = ("p_m", "v_m_s")
    input_names = ("F_N",)
    disturbance_names: tuple[str, ...] = ()
    output_names = ("p_m",)
    measured_names = ("p_m", "v_m_s")

    @property
    def params(self) -> Mapping[str, float]:
        return {"m_kg": MASS_KG}

    def f(self, x: Array, u: Array, xi: Array) -> Array:
        x, u = np.asarray(x, dtype=float), np.asarray(u, dtype=float)
        return np.stack([x[..., 1], u[..., 0] / MASS_KG], axis=-1)

    def outputs(self, x: Array) -> Array:
        return np.asarray(x, dtype=float)[..., :1].copy()

    def measured(self, x: Array) -> Array:
        return np.asarray(x, dtype=float).copy()

    def trim(self, **options: float) -> OperatingPoint:
        z = np.zeros(2)
        return OperatingPoint(z, np.zeros(1), np.zeros(0), z[:1].copy(), z.copy(), "rest")

    def jacobians(self, x: Array, u: Array, xi: Array) -> tuple[Array, Array, Array]:
        return (
            np.array([[0.0, 1.0], [0.0, 0.0]]),
            np.array([[0.0], [1.0 / MASS_KG]]),
            np.zeros((2, 0)),
        )

    def linearize(self, op: OperatingPoint) -> LinearModel:
        A, B, Q = self.jacobians(op.x, op.u, op.xi)
        return LinearModel(A, B, Q, np.array([[1.0, 0.0]]), np.eye(2), op)


class _Gain:
    """Ground-node controller ``Δu = K (ψ − [ω, 0])``: state feedback tracking the position."""

    def __init__(self, K: Array) -> None:
        self.K = K

    def step(self, psi_dev: Array, omega: Array) -> Array:
        return self.K @ (np.asarray(psi_dev) - np.array([float(omega[0]), 0.0]))


@dataclass(frozen=True)
class CartLoop:
    """What :func:`emulator.cosim.loop.run_loop` and :func:`scenarios.common.linear_reference`
    need of a designed loop."""

    lm: LinearModel
    K: Array
    tau_u_s: float
    tau_psi_s: float

    @property
    def psi_bar(self) -> Array:
        return self.lm.op.psi

    @property
    def u_bar(self) -> Array:
        return self.lm.op.u

    def controller(self, dt_s: float, delayless: bool = False) -> _Gain:
        return _Gain(self.K)


def design(lm: LinearModel, tau_s: float) -> tuple[Array, float]:
    """The gain of a small grid with the rightmost closed-loop root furthest left at delay τ
    (the delay-dependent design of ch. 4–6, by the controller library's DDE roots)."""
    loop = DelayedStateFeedback(lm.A, lm.B, np.zeros((2, 1)), lm.C)
    best: tuple[float, Array] | None = None
    for kp in (2.0, 5.0, 10.0):
        for kd in (2.0, 5.0, 10.0):
            K = np.array([[-kp, -kd]])
            a = float(loop.rightmost_roots(K, tau_s, 2)[0].real)
            if best is None or a < best[0]:
                best = (a, K)
    assert best is not None
    return best[1], best[0]


def cart_step(out_dir: Path, opts: ScenarioOptions, /, *, cfg: NodeConfig) -> ScenarioResult:
    """A position step of ``STEP_M`` co-simulated, compared with the ideal-delay linear loop."""
    plant = get_plant("cart")
    lm = plant.linearize(plant.trim())
    tau_psi = delay(len(cfg.measured), cfg.slot_s, cfg.repeats, Mode.DQI).tau_s
    tau_u = delay(len(cfg.commands), cfg.slot_s, cfg.repeats, Mode.ZOH).tau_s
    K, abscissa = design(lm, tau_u + tau_psi)
    loop = CartLoop(lm, K, tau_u, tau_psi)
    T = 4.0 if opts.duration_s is None else opts.duration_s
    dt = 0.001

    def omega(t: float) -> Array:
        return np.array([STEP_M if t >= 0.0 else 0.0])

    kw = loop_kwargs(opts, scenario_data())
    kw["node_factory"] = kw["node_factory"] or (lambda c, t0: ZohPlantNode(c, t0_s=t0))
    run = run_loop(loop, cfg, plant, lm.op.x, omega, T, dt, **kw)
    ref = linear_reference(loop, omega, T, dt)
    metrics: dict[str, Any] = {
        "K": K.tolist(),
        "spectral_abscissa": abscissa,
        "p_final_m": float(run.y[-1, 0]),
        "max_abs_p_error_vs_linear_m": float(np.abs(run.y[:, 0] - ref.y[:, 0]).max()),
        "uplink": run.delays["uplink"],
    }
    return result(metrics, [("p final [m]", metrics["p_final_m"], STEP_M)], out_dir)


@pytest.fixture(scope="module")
def cart(tmp_path_factory) -> NodeConfig:
    toml = tmp_path_factory.mktemp("cart") / "cart.toml"
    toml.write_text(NODE_TOML)
    register_plant("cart", Cart, "Cart, double integrator (test)")
    cfg = load_node_config(toml)

    def run(out_dir: Path, opts: ScenarioOptions, /) -> ScenarioResult:
        return cart_step(out_dir, opts, cfg=cfg)

    register_scenario(Scenario("cart-step", "cart", "Cart position step (test).", run))
    yield cfg
    # leave the registries as the other tests expect them
    del PLANTS["cart"]
    del SCENARIOS["cart-step"]


def test_the_fifth_plant_is_designed_and_co_simulated(cart: NodeConfig, tmp_path: Path) -> None:
    res = get_scenario("cart-step")(tmp_path, ScenarioOptions(duration_s=4.0, write=False))
    m = res.metrics
    # the design: stable at the loop's total delay 3(2+1)T_s + (1+1)T_s = 0.11 s
    assert m["spectral_abscissa"] < -0.5
    # the step is reached (the linear loop's own error after 4 s is below 1e-3 m here)
    assert m["p_final_m"] == pytest.approx(STEP_M, abs=0.01)
    # Against the ideal delays (measured 5.9 mm, 1.2 % of the step): the co-simulation samples
    # the measured vector once per 20 ms uplink cycle, holds each command over its 10 ms downlink
    # cycle and adds the radio's constant (< T_sub) to the uplink; the reference does none of
    # that. A broken protocol path or a wrong delay is off by a large part of the step.
    assert m["max_abs_p_error_vs_linear_m"] < 0.02 * STEP_M
    up = m["uplink"]
    assert up["nominal_end_to_end_s"] == pytest.approx(0.09)
    assert up["end_to_end"]["spread_s"] < cart.sub_s
    assert res.table[0].metric == "p final [m]"


def test_registration_refuses_a_taken_name(cart: NodeConfig) -> None:
    with pytest.raises(ValueError, match="registered already"):
        register_plant("cart", Cart, "again")
    with pytest.raises(ValueError, match="registered already"):
        register_scenario(Scenario("cart-step", "cart", "again", cart_step))
