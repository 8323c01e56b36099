"""The delay simulator on every registered plant (generic: only the Plant protocol is used).

Independent reference: ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-11) on the same
``plant.f`` with the same delayed input, one scenario at a time (a batch of 3 is simulated,
the first two are checked; batch == loop itself is tested in test_simulator.py).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from plants.registry import PLANTS, get_plant
from plants.sim_step import suggest_step
from plants.simulator import simulate

N_STEPS = 40  # a short run at the suggested step: the test checks wiring and accuracy, not speed
BATCH = 3
N_REFERENCE = 2  # scenarios checked against solve_ivp (the crane's f is slow unbatched)


def _max_rel_error(plant, op, dt: float, horizon: float) -> tuple[float, object]:
    """Max over scenarios, states and times of |x − x_ref| / peak|x_ref| (per state)."""
    tau1 = 10 * dt
    rng = np.random.default_rng(3)
    amp = 0.05 * np.abs(op.u) + 0.01
    omega = rng.uniform(0.5, 2.0, (BATCH, op.u.size)) * np.pi / horizon  # a few half-waves

    def u_batch(t: float) -> np.ndarray:
        return op.u + amp * np.sin(omega * t)

    x0 = op.x + 1e-3 * rng.standard_normal((BATCH, op.x.size)) * (1.0 + np.abs(op.x))
    res = simulate(plant, x0, horizon, dt, tau1_s=tau1, op=op, u_fn=u_batch)
    assert res.x.shape == (BATCH, round(horizon / dt) + 1, len(plant.state_names))
    worst = 0.0
    for i in range(N_REFERENCE):

        def fun(t: float, x: np.ndarray, i: int = i) -> np.ndarray:
            u = op.u + amp * np.sin(omega[i] * (t - tau1)) if t >= tau1 else op.u
            return plant.f(x[None, :], u[None, :], op.xi[None, :])[0]

        ref = solve_ivp(
            fun, (0.0, horizon), x0[i], method="DOP853", t_eval=res.t, rtol=1e-11, atol=1e-13
        )
        assert ref.success
        scale = np.abs(ref.y.T).max(axis=0) + 1e-12
        worst = max(worst, float(np.max(np.abs(res.x[i] - ref.y.T) / scale)))
        # the applied input is the command shifted by τ1 (history ū before)
        t = res.t
        shifted = op.u + amp[None, :] * np.sin(omega[i][None, :] * (t - tau1)[:, None])
        expected_u = np.where((t >= tau1 - 1e-12)[:, None], shifted, op.u)
        np.testing.assert_allclose(res.u_applied[i], expected_u, atol=1e-12)
    return worst, res


@pytest.mark.parametrize("name", sorted(PLANTS))
def test_registered_plant_batch_matches_solve_ivp_at_order_four(name: str) -> None:
    plant = get_plant(name)
    op = plant.trim()
    dt = suggest_step(plant, op).dt_s
    horizon = N_STEPS * dt
    factors = np.array([1.0, 2.0, 4.0])
    errs = []
    for k in factors:
        err, res = _max_rel_error(plant, op, dt / k, horizon)
        assert np.all(np.isfinite(res.x))
        errs.append(err)
    slope = -np.polyfit(np.log(factors), np.log(errs), 1)[0]
    # At the suggested step the error is small (measured: crane 1.1e-4 of a state's peak, the
    # others < 1e-5; the per-mode criterion of suggest_step does not see the coupling of
    # non-normal modes), and the fitted order over dt, dt/2, dt/4 is RK4's 4 (measured
    # 3.9-4.7, pre-asymptotic above 4); a wrong delay, stage input or batch wiring gives <= 2.
    assert errs[0] < 1e-3
    assert 3.5 < slope < 5.0


@pytest.mark.parametrize("m", [1, 4, 9])
def test_delays_shift_the_response_by_whole_steps_exactly(m: int) -> None:
    # Time invariance of the delay line: from rest with zero histories, delaying the input by m
    # steps shifts the state by m steps, and delaying the measurement shifts ψ_d; bit for bit,
    # since the arithmetic after the shift is the same.
    from plants.sim_linear import LinearPlant

    plant = LinearPlant([[0.0, 1.0], [-4.0, -0.4]], [[0.0], [1.0]], C=[[1.0, 0.0]])
    dt = 0.01

    def u_fn(t: float) -> np.ndarray:
        return np.array([np.sin(3.0 * t) + t])

    base = simulate(plant, np.zeros(2), 1.0, dt, u_fn=u_fn)
    shifted = simulate(plant, np.zeros(2), 1.0, dt, tau1_s=m * dt, tau2_s=2 * m * dt, u_fn=u_fn)
    np.testing.assert_array_equal(shifted.x[m:], base.x[:-m])
    np.testing.assert_array_equal(shifted.x[:m], 0.0)
    np.testing.assert_array_equal(shifted.psi_delayed[3 * m :], base.psi_delayed[: -3 * m])
