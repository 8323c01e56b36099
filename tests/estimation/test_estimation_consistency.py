"""Filter consistency over a long run of the linear model: NEES and NIS within their 95 %
chi-square bounds, for the Kalman and the unscented filter (issue 20 acceptance).

The truth is simulated independently of the filter's discretization: scipy's ZOH model at one
tick, stepped tick by tick with random actuator values, the disturbance a uniform level per
cycle on [−β, β] and a model-error kick per cycle, Gaussian sensor noise. One row in five is
lost at random and one cycle in ten entirely (pure prediction). The NIS summed over the updates
of a long run is χ² with the total number of rows; the NEES averaged over M independent runs at
their last cycle, times M, is χ²(M·n_x).
A filter whose process noise is a hundred times too small must fail the same bound (the test
can fail).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import cont2discrete
from scipy.stats import chi2

from ground.node.estimation import KfFilter, UkfFilter, cycle_model
from plants.registry import get_plant
from plants.sim_linear import LinearPlant

SUB_S, N_SUB = 0.005, 14
BETA = np.array([0.1, 0.1])
SIGMA = np.array([0.03, 0.2, 0.2, 0.1, 10.0, 10.0])  # about 1 % of the ADC full scales
MODEL_VAR = (np.array([1e-3, 1e-2, 1e-2, 1e-2, 0.5, 0.5])) ** 2


@pytest.fixture(scope="module")
def lm():
    plant = get_plant("quadrotor")
    return plant.linearize(plant.trim(vx_m_s=1.0, vz_m_s=0.0))


@pytest.fixture(scope="module")
def truth_model(lm):
    """Cycle matrices composed from scipy's ZOH model at one tick (independent of the filter's
    block-exponential discretization)."""
    Ad, Bd, *_ = cont2discrete((lm.A, lm.B, lm.L, np.zeros((6, 2))), SUB_S, method="zoh")
    _, Ed, *_ = cont2discrete((lm.A, lm.Q, lm.L, np.zeros((6, 2))), SUB_S, method="zoh")
    phi, gam, e_cyc = np.eye(6), [], np.zeros_like(Ed)
    for _ in range(N_SUB):
        phi = Ad @ phi
        gam = [Ad @ g for g in gam] + [Bd]
        e_cyc = Ad @ e_cyc + Ed
    return phi, np.hstack(gam), e_cyc


def _simulate(lm, truth, n_cycles: int, seed: int):
    """Truth (deviations), applied inputs per cycle, measurements and arrived rows."""
    phi, gam, e_cyc = truth
    rng = np.random.default_rng(seed)
    n_x = lm.A.shape[0]
    x = rng.normal(size=n_x) * SIGMA
    xs, us, zs, rows = [], [], [], []
    for _ in range(n_cycles):
        u = rng.normal(scale=0.3, size=(N_SUB, 2))
        x = phi @ x + gam @ u.reshape(-1) + e_cyc @ rng.uniform(-BETA, BETA)
        x = x + rng.normal(size=n_x) * np.sqrt(MODEL_VAR)
        z = lm.L @ x + rng.normal(size=6) * SIGMA
        keep = rng.random(6) >= 0.2
        if rng.random() < 0.1:
            keep[:] = False
        xs.append(x.copy())
        us.append(u)
        zs.append(z)
        rows.append(np.flatnonzero(keep))
    return xs, us, zs, rows


def _run(filt, lm, xs, us, zs, rows, z0):
    filt.init(z0)
    nees, nis, dof = [], 0.0, 0
    for x, u, z, r in zip(xs, us, zs, rows, strict=True):
        filt.predict(u + lm.op.u)
        if r.size:
            filt.update(z + lm.op.psi, r)
            nis += filt.nis
            dof += r.size
        e = filt.x - (x + lm.op.x)
        nees.append(float(e @ np.linalg.solve(filt.P, e)))
    return np.asarray(nees), nis, dof


def _model(lm, q_scale: float = 1.0):
    m = cycle_model(lm.A, lm.B, lm.Q, lm.L, SUB_S, N_SUB, BETA, SIGMA**2, MODEL_VAR)
    if q_scale != 1.0:
        from dataclasses import replace

        m = replace(m, Qc=m.Qc * q_scale)
    return m


def _consistent(lm, truth, make_filter, n_long: int, n_runs: int, n_short: int, seed: int):
    """NIS of one long run (innovations are white: the χ² bound of their sum is exact) and the
    NEES averaged over independent runs at their last cycle (estimation errors are correlated
    in time, so the NEES of one run is averaged over runs, as Bar-Shalom's Monte Carlo test)."""
    xs, us, zs, rows = _simulate(lm, truth, n_long + 1, seed)
    _, nis, dof = _run(
        make_filter(), lm, xs[1:], us[1:], zs[1:], rows[1:], lm.L @ xs[0] + lm.op.psi
    )
    last = []
    for i in range(n_runs):
        xs, us, zs, rows = _simulate(lm, truth, n_short + 1, seed * 1000 + i)
        z0 = lm.L @ xs[0] + lm.op.psi
        last.append(_run(make_filter(), lm, xs[1:], us[1:], zs[1:], rows[1:], z0)[0][-1])
    n_x = lm.A.shape[0]
    nees_mean = float(np.mean(last))
    nees_lo, nees_hi = chi2.ppf([0.025, 0.975], n_runs * n_x) / n_runs
    nis_lo, nis_hi = chi2.ppf([0.025, 0.975], dof)
    info = {
        "nees_mean": nees_mean,
        "nees_bounds": (nees_lo, nees_hi),
        "nis_per_row": nis / dof,
        "nis_bounds_per_row": (nis_lo / dof, nis_hi / dof),
    }
    return nees_lo <= nees_mean <= nees_hi, nis_lo <= nis <= nis_hi, info


def test_kf_nees_and_nis_within_95_percent_bounds(lm, truth_model) -> None:
    def make():
        return KfFilter(_model(lm), lm.op.x, lm.op.u, lm.op.psi)

    ok_nees, ok_nis, info = _consistent(lm, truth_model, make, 1200, 40, 25, 11)
    assert ok_nees and ok_nis, info


def _ukf(lm, model):
    lin = LinearPlant(lm.A, lm.B, lm.Q, L=lm.L)

    def f(x, u, xi):  # the linear model around the trim, in absolute coordinates
        return lin.f(np.asarray(x) - lm.op.x, np.asarray(u) - lm.op.u, np.asarray(xi) - lm.op.xi)

    def h(x):
        return lm.op.psi + lin.measured(np.asarray(x) - lm.op.x)

    return UkfFilter(model, f, h, lm.op.x, lm.op.u, lm.op.xi, lm.op.psi)


def test_ukf_nees_and_nis_within_95_percent_bounds(lm, truth_model) -> None:
    make = lambda: _ukf(lm, _model(lm))  # noqa: E731
    ok_nees, ok_nis, info = _consistent(lm, truth_model, make, 300, 25, 15, 12)
    assert ok_nees and ok_nis, info


def test_a_filter_with_too_little_process_noise_fails_the_bounds(lm, truth_model) -> None:
    def make():
        return KfFilter(_model(lm, q_scale=0.01), lm.op.x, lm.op.u, lm.op.psi)

    ok_nees, ok_nis, info = _consistent(lm, truth_model, make, 400, 25, 15, 13)
    assert not ok_nees and not ok_nis, info
