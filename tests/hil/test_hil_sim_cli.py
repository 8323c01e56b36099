"""`wnc hil sim`: a thesis scenario with the firmware image on the simulated board, same outputs
as `wnc sim` (plots, trace, metrics) and a clean JSON object on stdout."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from jsonstrict import loads_strict

WNC = str(Path(sys.executable).with_name("wnc"))


def test_hil_sim_writes_the_scenario_outputs_and_json(tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = subprocess.run(
        [WNC, "hil", "sim", "quadrotor-climb", "--board", "uno", "--duration", "1",
         "--out", str(out), "--json"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    metrics = loads_strict(proc.stdout)  # nothing but the JSON object on stdout
    assert metrics["scenario"] == "quadrotor-climb"
    assert metrics["duration_s"] == 1.0
    for name in ("trace.npz", "trace.csv", "metrics.json", "fig5_4_vx.png"):
        assert (out / name).is_file(), name


def test_hil_sim_rejects_unknown_scenario_and_board() -> None:
    for args in (["robot-spiral"], ["quadrotor-climb", "--board", "due"]):
        proc = subprocess.run([WNC, "hil", "sim", *args], capture_output=True, text=True)
        assert proc.returncode == 2
        assert "board" in proc.stderr or "scenario" in proc.stderr
