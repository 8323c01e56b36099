"""The engine's RK4 in C (emulator/cosim/_rk4.c) gives the bits of its Python RK4.

- the crane co-simulation (plant with the generated C right-hand side) with the C step equals the
  same run with the Python step, bit for bit, in every trajectory and frame;
- the quadrotor's eq. 6.1 in C (``_quadrotor_rhs.c``) equals ``Quadrotor._f_point`` bit for bit
  on random states well outside the flight envelope, and the engine picks it for the quadrotor;
- a plant whose C right-hand side refuses some states (a cffi callback standing in for the
  crane's Cholesky failure) is integrated in Python exactly at those steps, with the same result
  as the Python step throughout; a disturbance function (no precomputed half steps) is read
  through the scratch rows.
"""

from __future__ import annotations

import numpy as np
import pytest

from emulator.cosim import engine
from emulator.cosim.c_rk4 import c_rk4_for
from emulator.cosim.engine import Cosim
from emulator.cosim.loop import radio_networks
from ground.node.interface import NodeOutput


def test_crane_c_step_equals_python_step(monkeypatch: pytest.MonkeyPatch) -> None:
    from emulator.cosim.loop import run_loop
    from ground.protocol.node_config import load_node_config
    from plants.registry import get_plant
    from scenarios.controllers import crane_loop, scenario_data

    d = scenario_data()
    cfg = load_node_config("crane")
    loop = crane_loop(cfg)
    plant = get_plant("crane")
    assert c_rk4_for(plant, 16) is not None, "C step not built (make build)"
    step = np.asarray(d["crane_step_fraction"]) * loop.op.y

    def run() -> object:
        return run_loop(
            loop, cfg, plant, loop.op.x, lambda t: step if t >= 0 else np.zeros(3), 1.5,
            float(d["crane_dt"]), seed=3, warmup_s=float(d["warmup"]),
            distance_m=float(d["distance"]),
        )  # fmt: skip

    c = run().result
    monkeypatch.setattr(engine, "c_rk4_for", lambda plant, n_x: None)
    py = run().result
    for name in ("t", "x", "u_applied", "xi"):
        assert np.array_equal(getattr(c, name), getattr(py, name)), name
    assert c.uplink_sent == py.uplink_sent and c.downlink_sent == py.downlink_sent
    assert c.node_ticks == py.node_ticks
    assert np.abs(c.x - c.x[0]).max() > 1e-4  # the plant moved (the step command reached it)


def test_quadrotor_c_rhs_equals_python_bit_for_bit() -> None:
    from emulator.cosim._rk4_c import ffi, lib

    from plants.registry import get_plant

    quad = get_plant("quadrotor")
    crk = c_rk4_for(quad, 6)
    assert crk is not None, "C step not built (make build)"
    rhs = ffi.cast("wncs_rhs_fn", ffi.addressof(lib, "wncs_quadrotor_xdot"))
    buf = ffi.from_buffer
    rng = np.random.default_rng(5)
    scale = np.array([1.5, 5.0, 5.0, 3.0, 400.0, 400.0])
    out = np.empty(6)
    for _ in range(3000):
        x, u, xi = rng.normal(size=6) * scale, rng.normal(size=2) * 20.0, rng.normal(size=2)
        assert rhs(buf("double[]", x), buf("double[]", u), buf("double[]", xi), crk.params,
                   buf("double[]", out, require_writable=True)) == 0  # fmt: skip
        assert np.array_equal(out, quad.f(x, u, xi))


class _Quiet:
    """A node that never sends (the plant runs on its initial actuator values)."""

    def advance(self, t_s: float) -> NodeOutput:
        return NodeOutput()

    def radio_in(self, frame: bytes) -> None:
        pass

    def sensors_in(self, values: list[float]) -> None:
        pass


class _Refusing:
    """``ẋ = A x + u + ξ`` (2 states) whose C right-hand side refuses states with ``x_0 > 0.6``."""

    disturbance_names = ("xi1", "xi2")

    def __init__(self) -> None:
        from emulator.cosim._rk4_c import ffi

        self.A = np.array([[0.3, -1.0], [1.2, 0.1]])
        self.refused = 0

        @ffi.callback("wncs_rhs_fn")
        def rhs(x, u, xi, p, xdot):  # type: ignore[no-untyped-def]
            if x[0] > 0.6:
                self.refused += 1
                return -1
            xv = np.array([x[0], x[1]])
            out = self.A @ xv + np.array([u[0], u[1]]) + np.array([xi[0], xi[1]])
            xdot[0], xdot[1] = out[0], out[1]
            return 0

        self._rhs = rhs
        self._address = int(ffi.cast("uintptr_t", rhs))

    def f(self, x: np.ndarray, u: np.ndarray, xi: np.ndarray) -> np.ndarray:
        return self.A @ x + u + xi

    def measured(self, x: np.ndarray) -> np.ndarray:
        return x.copy()

    def c_rhs(self) -> tuple[int, np.ndarray]:
        return self._address, np.zeros(1)


def _cosim(plant: _Refusing, c_rk4: bool, xi_fn: object) -> Cosim:
    up, down = radio_networks(1, 10.0, None)
    return Cosim(
        plant, [0.5, 0.0], _Quiet(), _Quiet(), up, down, 0.01, 0.01, [0.2, -0.1],
        xi_fn=xi_fn, c_rk4=c_rk4,
    )  # fmt: skip


@pytest.mark.parametrize("with_xi", [False, True])
def test_refused_states_fall_back_to_python(with_xi: bool) -> None:
    def xi_fn(t: float) -> np.ndarray:
        return np.array([0.1 * np.sin(3.0 * t), 0.05])

    xi = xi_fn if with_xi else None
    plant_c, plant_py = _Refusing(), _Refusing()
    sim_c = _cosim(plant_c, True, xi)
    assert sim_c.c_rk4 is not None
    c = sim_c.run(4.0, warmup_s=0.1)
    py = _cosim(plant_py, False, xi).run(4.0, warmup_s=0.1)
    assert plant_py.refused == 0 and plant_c.refused > 0  # the fallback was exercised
    assert np.max(c.x[:, 0]) > 0.6
    assert np.array_equal(c.x, py.x) and np.array_equal(c.xi, py.xi)
