"""`wnc hil sim`: a thesis scenario with the firmware image on the simulated board, same outputs
as `wnc sim` (plots, trace, metrics) and a clean JSON object on stdout."""

from __future__ import annotations

import hashlib
import re
import subprocess
import sys
from pathlib import Path

from jsonstrict import loads_strict

WNC = str(Path(sys.executable).with_name("wnc"))
ROOT = Path(__file__).resolve().parents[2]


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
    # The run records the board and the image it ran (issue 15), also in metrics.json.
    node = metrics["run"]["counters"]["plant_node"]
    assert loads_strict((out / "metrics.json").read_text())["run"]["counters"]["plant_node"] == node
    assert (node["board"], node["mcu"]) == ("uno", "atmega328p")
    assert node["image"].endswith("build/firmware/uno-quadrotor-hil.elf")
    side = node["image_sidecar"]
    config = ROOT / "firmware" / "config" / "quadrotor.toml"
    assert (side["mcu"], side["plant"], side["hil"]) == ("atmega328p", "quadrotor", True)
    assert side["config_sha256"] == hashlib.sha256(config.read_bytes()).hexdigest()
    header = (ROOT / "firmware" / "core" / "wnc_common.h").read_text()
    version = ".".join(
        re.search(rf"WNC_VERSION_{k} (\d+)", header).group(1)  # type: ignore[union-attr]
        for k in ("MAJOR", "MINOR", "PATCH")
    )
    assert side["firmware_version"] == version
    assert node["released"] > 0


def test_hil_sim_rejects_unknown_scenario_and_board() -> None:
    for args in (["robot-spiral"], ["quadrotor-climb", "--board", "due"]):
        proc = subprocess.run([WNC, "hil", "sim", *args], capture_output=True, text=True)
        assert proc.returncode == 2
        assert "board" in proc.stderr or "scenario" in proc.stderr
