"""The quadrotor climb with the grouped node (issue 16): ``firmware/config/quadrotor-grouped.toml``
(6 measured signals in one slot group up, both commands in one group down, T_s = 10 ms, r_p = 2)
through the emulated firmware, both radio networks and the ground node, with the gains the
§5.3.2 procedure gives for its delays (``quad_grouped_*`` of ``scenarios/data/scenarios.toml``).

- stable: the nonlinear co-simulated velocities stay with the linear closed loop of the same
  design (a loop unstable at its delays would leave it exponentially), the voltages inside the
  motors' range;
- the measured delays (:mod:`emulator.cosim.delays`: sample to end of reconstruction, every
  cycle) equal ``τ = 3 (n_g + 1) T_s = 0.06 s`` per direction within one tick ``T_s / r_p`` (what
  is left is the radio's constant floor, ``wnc_rx.h``), constant over the run;
- the ground's controller runs with exactly the node description's delays.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ground.protocol.node_config import load_node_config
from scenarios.controllers import quadrotor_loop
from scenarios.quadrotor import quadrotor_climb
from scenarios.registry import ScenarioOptions

CFG = load_node_config("quadrotor-grouped")
DURATION_S = 4.0  # s: through the climbing command's transient (peak rate near t = 1 s)


@pytest.fixture(scope="module")
def metrics(tmp_path_factory: pytest.TempPathFactory) -> dict:
    out = Path(tmp_path_factory.mktemp("grouped"))
    opts = ScenarioOptions(seed=2, duration_s=DURATION_S, write=False)
    return quadrotor_climb(out, opts, groups="one").metrics


def test_the_controller_uses_the_node_descriptions_delays() -> None:
    loop = quadrotor_loop(CFG, "grouped")
    assert loop.tau_u_s == pytest.approx(CFG.downlink_tau_s())
    assert loop.tau_psi_s == pytest.approx(CFG.uplink_tau_s())
    assert loop.basis_s == pytest.approx((0.06, 0.06))
    with pytest.raises(ValueError, match="designed for"):
        quadrotor_loop(load_node_config("quadrotor"), "grouped")


def test_grouped_climb_is_stable(metrics: dict) -> None:
    assert metrics["node"] == "quadrotor-grouped"
    # within 2 cm/s of the linear closed loop all along (the §5.4 climb moves v by 0.5 m/s)
    assert metrics["max_abs_vx_error_vs_linear_m_s"] < 0.02
    assert metrics["max_abs_vz_error_vs_linear_m_s"] < 0.02
    lo, hi = metrics["voltage_range_V"]
    assert 0.0 < lo < hi < 12.0


@pytest.mark.parametrize("link", ["uplink", "downlink"])
def test_grouped_delays_are_the_formula(metrics: dict, link: str) -> None:
    rep = metrics["delays"][link]
    tau_s = 3 * (1 + 1) * CFG.slot_s  # n_g = 1 group per direction
    assert rep["nominal_end_to_end_s"] == pytest.approx(tau_s)
    assert rep["incomplete"] == 0
    e2e = rep["end_to_end"]
    assert e2e["n"] >= int(0.9 * DURATION_S / CFG.uplink_cycle_s()) - 3
    # the formula, plus the radio's floor (uplink) or that floor rounded up to the node tick at
    # which the firmware's release counter moved (downlink: the node reports counters only)
    assert tau_s <= e2e["min_s"] and e2e["max_s"] <= tau_s + CFG.sub_s + 1e-9
    assert rep["constant_within_one_tick"]


def test_grouped_gains_are_faster_at_the_same_relative_delay_margin() -> None:
    """The stored gains meet the redesign's constraint (scenarios/quadrotor_redesign.py): stable
    up to the thesis design's margin-to-delay ratio times 0.12 s, and attenuate more."""
    from ground.controller.design.quadrotor import QuadrotorDesign

    thesis = quadrotor_loop(load_node_config("quadrotor"))
    grouped = quadrotor_loop(CFG, "grouped")
    qd = QuadrotorDesign(1.0, 0.0)
    m_thesis, m_grouped = qd.loop.margin_sweep(np.stack([thesis.K, grouped.K]))
    tau_thesis = thesis.tau_u_s + thesis.tau_psi_s
    tau_grouped = grouped.tau_u_s + grouped.tau_psi_s
    assert (tau_thesis, tau_grouped) == pytest.approx((0.30, 0.12))
    assert m_grouped / tau_grouped >= m_thesis / tau_thesis * (1 - 1e-3)
    j_thesis = qd.loop.disturbance_norm(thesis.K[None], tau_thesis)[0][0]
    j_grouped = qd.loop.disturbance_norm(grouped.K[None], tau_grouped)[0][0]
    assert j_grouped < 0.5 * j_thesis
    # faster delay-free poles: -(rho + j delta_rho), j = 0..5
    slowest = [max(np.linalg.eigvals(lp.lm.A + lp.lm.B @ lp.K).real) for lp in (thesis, grouped)]
    assert slowest[1] < slowest[0] < 0
