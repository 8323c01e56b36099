"""`wnc sim quadrotor-switching` end to end on a shortened horizon (the full 20 s run and its
figures are in docs/reproduction.md)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from scenarios import ScenarioOptions, get_scenario


@pytest.mark.slow
def test_switching_beats_the_single_step(tmp_path: Path) -> None:
    # 8 s: the switch (after t_s = 6.31 s) and the start of the second leg are inside.
    r = get_scenario("quadrotor-switching")(tmp_path, ScenarioOptions(duration_s=8.0))
    m = r.metrics
    text = json.dumps(m, allow_nan=False)  # strict JSON
    assert "J_tilde_switching_pct" in text and "J_tilde_single_step_pct" in text
    assert m["J_tilde_single_step_pct"] > 2.0 * m["J_tilde_switching_pct"]
    assert len(m["switch_times_s"]) == 1 and m["switches_at_cycle_starts"] is True
    assert m["switch_times_s"][0] >= m["t_s_s"]
    # ρ*_1 near ρ_1 = (2.5, 1.5) (§6.5.3.2: (2.25052 [OCR of 2.50052?], 1.49970)).
    assert m["rho_star_1_m_s"] == pytest.approx([2.5, 1.5], abs=0.06)
    kinds = [e["kind"] for e in m["events"]]
    assert kinds[:4] == ["step", "settled", "switch", "step"]
    for name in ("fig6_5_areas", "fig6_7_vx", "fig6_13_V_r"):
        assert (tmp_path / f"{name}.png").stat().st_size > 1000
