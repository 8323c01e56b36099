"""Switching supervisor (Steps 12–16): switches only at command-cycle starts, deferred while the
link is incomplete, bumpless, events; the ground-node hook end to end on a short co-simulation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ground.controller.switching.bank import load_bank
from ground.controller.switching.planner import Plan, PlanRefusedError, trim_of
from ground.controller.switching.supervisor import SwitchingSupervisor

BANK = (
    Path(__file__).resolve().parents[2] / "scenarios" / "data" / "switching" / "quadrotor_bank.json"
)
DT = 0.005  # node tick T_s / r_p
CYCLE = 6  # command-link cycle (n_s + 1) T_s = 30 ms in node ticks


@pytest.fixture(scope="module")
def bank():
    return load_bank(BANK)


def _supervisor(bank, t_wait: float = 0.1) -> SwitchingSupervisor:
    c1 = bank.points[0].controller
    sup = SwitchingSupervisor(
        bank, DT, t_wait, [-1.0, -1.0], psi_bar_node=c1.op.psi, u_bar_node=c1.op.u
    )
    plan = Plan(["chi_1", "chi_2"], [trim_of(y) for y in ([-1, -1], [2.5, 1.5], [5.2, 4.8])])
    sup.execute(plan, 0.0)
    return sup


def _drive(sup, bank, n: int, link_ok=lambda k: True, y=(2.5, 1.5)):
    """Tick the supervisor with the plant held at the trim with outputs ``y``."""
    c1 = bank.points[0].controller
    from plants.registry import get_plant

    psi = get_plant("quadrotor").trim(vx_m_s=y[0], vz_m_s=y[1]).psi
    u = []
    for k in range(n):
        sup.observe(k * DT, k % CYCLE == 0, link_ok(k))
        u.append(c1.op.u + sup.step(psi - c1.op.psi, np.zeros(2)))
    return np.array(u)


def test_switch_only_at_cycle_starts(bank) -> None:
    sup = _supervisor(bank, t_wait=0.1)  # 20 ticks: due mid-cycle, at tick 20
    _drive(sup, bank, 60)
    assert sup.switch_times, sup.events
    for t in sup.switch_times:
        assert round(t / DT) % CYCLE == 0
    assert sup.switch_times[0] == pytest.approx(24 * DT)  # first cycle start after tick 20
    kinds = [e.kind for e in sup.events]
    assert kinds[:4] == ["step", "settled", "switch", "step"] and sup.active == "chi_2"


def test_switch_deferred_while_the_link_is_incomplete(bank) -> None:
    sup = _supervisor(bank, t_wait=0.1)
    outage = range(20, 40)  # ticks 24 and 30 and 36 fall into the outage
    _drive(sup, bank, 80, link_ok=lambda k: k not in outage)
    assert sup.switch_times[0] == pytest.approx(42 * DT)  # next cycle start with a full link
    deferred = [e for e in sup.events if e.kind == "deferred"]
    assert [round(e.t_s / DT) for e in deferred] == [24, 30, 36]


def test_switch_is_bumpless(bank) -> None:
    sup = _supervisor(bank, t_wait=0.1)
    u = _drive(sup, bank, 40)
    k = round(sup.switch_times[0] / DT)
    stay = _supervisor(bank, t_wait=100.0)  # the same run without the switch
    u_stay = _drive(stay, bank, 40)
    # The two designs disagree at the switch (without the transfer the command would jump) ...
    assert np.abs(sup.bump).max() > 1e-3
    # ... but at the switch tick the plant gets exactly the old controller's command.
    assert np.abs(u[k] - u_stay[k]).max() < 1e-12
    assert np.abs(u[k + 1] - u[k]).max() < 0.1 * np.abs(sup.bump).max()


def test_arrival_and_request_refusal(bank) -> None:
    sup = _supervisor(bank, t_wait=0.1)
    _drive(sup, bank, 80)
    assert any(e.kind == "arrived" for e in sup.events) and not sup.busy
    with pytest.raises(PlanRefusedError, match="outside every target area"):
        sup.request([9.0, 9.0])
    assert sup.events[-1].kind == "refused" and "reason" in sup.events[-1].to_json()


def test_replans_when_rho_star_left_the_overlap(bank) -> None:
    sup = _supervisor(bank, t_wait=0.1)
    _drive(sup, bank, 30, y=(-1.0, -1.0))  # held at ρ_0: ρ*_1 is not in T(χ̄_2)
    assert any(e.kind == "replan" for e in sup.events)
    assert not sup.switch_times


def test_ground_node_hook_in_a_short_cosimulation(bank) -> None:
    """End to end: the supervisor in the ground node switches at a command-cycle start."""
    from emulator.cosim.loop import run_loop
    from ground.controller.switching.transition import nonlinear_equilibrium, unit_step_responses
    from ground.protocol.node_config import load_node_config
    from plants.registry import get_plant

    cfg = load_node_config("quadrotor")
    c1 = bank.points[0].controller
    sup = SwitchingSupervisor(
        bank, cfg.sub_s, 0.3, [-1.0, -1.0], psi_bar_node=c1.op.psi, u_bar_node=c1.op.u
    )
    plan = Plan(["chi_1", "chi_2"], [trim_of(y) for y in ([-1, -1], [2.5, 1.5], [5.2, 4.8])])
    sup.execute(plan, 0.5)
    _, G0 = unit_step_responses(c1, 0, cfg.sub_s)
    plant = get_plant("quadrotor")
    x0 = nonlinear_equilibrium(plant, c1, G0 @ (np.array([-1.0, -1.0]) - c1.y_bar))

    class Loop:
        psi_bar, u_bar = c1.op.psi, c1.op.u

        def controller(self, dt_s, delayless=False):
            return sup

    zero = np.zeros(2)
    run_loop(Loop(), cfg, plant, x0, lambda t: zero, 1.0, cfg.sub_s, warmup_s=0.5,
             supervisor=sup)  # fmt: skip
    cycle_s = cfg.downlink_cycle_s()  # groups counted
    # The step waits for the link (three complete vectors), then the switch follows t_s later
    # (ρ*_1 is outside the overlap after 0.3 s, so the supervisor re-plans instead: either way
    # every action is at a cycle start).
    acted = [e.t_s for e in sup.events if e.kind in ("step", "switch")]
    assert acted
    for t in acted:
        assert abs(t / cycle_s - round(t / cycle_s)) < 1e-6
