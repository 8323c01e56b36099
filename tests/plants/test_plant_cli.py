"""`wnc plant`: list / options / trim / linearize, JSON shapes and error exits."""

from __future__ import annotations

import numpy as np
import pytest
from jsonstrict import loads_strict
from typer.testing import CliRunner

from ground.cli.main import app
from ground.cli.plant import _options
from ground.protocol.node_config import load_node_config
from plants.registry import get_plant

runner = CliRunner()

SIZES = {"pmsm": (3, 2, 1, 1, 3), "robot": (6, 3, 2, 2, 6), "quadrotor": (6, 2, 2, 2, 6)}


def _json(args: list[str]) -> dict:
    result = runner.invoke(app, ["plant", *args])
    assert result.exit_code == 0, result.output
    return loads_strict(result.stdout)  # the whole stdout is one JSON object


def test_list_reports_sizes_and_chapters() -> None:
    rows = {r["name"]: r for r in _json(["list", "--json"])["plants"]}
    for name, sizes in SIZES.items():
        r = rows[name]
        keys = ("n_states", "n_inputs", "n_disturbances", "n_outputs", "n_measured")
        assert tuple(r[k] for k in keys) == sizes
    assert (rows["pmsm"]["chapter"], rows["robot"]["chapter"]) == ("2", "4")
    assert rows["quadrotor"]["chapter"] == "5-6"


def test_trim_quadrotor_json_has_x_u_y_in_si() -> None:
    out = _json(["trim", "quadrotor", "--vx", "2.5", "--vz", "1.5", "--json"])
    assert len(out["x"]) == 6 and len(out["u"]) == 2 and out["y"] == [2.5, 1.5]
    assert abs(out["u"][0] - 6.0931) <= 0.5e-4  # thesis §6.5.3.1, ρ_1
    assert out["options"] == {"vx_m_s": 2.5, "vz_m_s": 1.5}
    assert out["names"]["u"] == ["V_f_V", "V_r_V"]


def test_negative_values_and_equals_form() -> None:
    a = _json(["trim", "quadrotor", "--vx", "-1", "--vz=-1", "--json"])
    assert abs(a["u"][0] - 5.9889) <= 0.5e-4  # thesis §6.5.3.1, ρ_0
    b = _json(["trim", "pmsm", "--iq=0.5", "--load-torque", "0.01", "--json"])
    assert b["x"][1] == 0.5 and b["xi"] == [0.01]


@pytest.mark.parametrize("name", sorted(SIZES))
def test_linearize_json_matches_python(name: str) -> None:
    # The printed PMSM trim needs u_q = 513 V, beyond the ±100 V bus of firmware/config/pmsm.toml.
    out = _json(["linearize", name, "--json", *(["--ignore-limits"] if name == "pmsm" else [])])
    assert {"A", "B", "Q", "C", "L", "operating_point", "plant"} <= out.keys()
    plant = get_plant(name)
    lm = plant.linearize(plant.trim())
    for key in ("A", "B", "Q", "C", "L"):
        np.testing.assert_array_equal(np.array(out[key]), getattr(lm, key))
    n_x, n_u, n_xi, n_y, n_psi = SIZES[name]
    shapes = {k: np.array(out[k]).shape for k in ("A", "B", "Q", "C", "L")}
    assert shapes == {
        "A": (n_x, n_x),
        "B": (n_x, n_u),
        "Q": (n_x, n_xi),
        "C": (n_y, n_x),
        "L": (n_psi, n_x),
    }


def test_linearize_uses_the_plant_options() -> None:
    a = _json(["linearize", "quadrotor", "--vx", "4", "--vz", "3", "--json"])
    assert a["operating_point"]["y"] == [4.0, 3.0]
    assert abs(a["operating_point"]["u"][0] - 6.1559) <= 0.5e-4  # thesis §6.5.3.1, χ̄_2


def test_options_lists_declared_flags() -> None:
    out = _json(["options", "robot", "--json"])
    assert list(out["options"]) == ["x", "z", "q1-share"]
    assert out["options"]["x"]["unit"] == "m"


def test_options_fall_back_to_the_trim_signature() -> None:
    class Bare:
        name = "bare"

        def trim(self, speed_m_s: float = 1.0, *, gap_m: float | None = None) -> None: ...

    opts = _options(Bare())
    assert opts == {
        "speed-m-s": {"param": "speed_m_s", "unit": "", "default": 1.0, "help": ""},
        "gap-m": {"param": "gap_m", "unit": "", "default": None, "help": ""},
    }


@pytest.mark.parametrize(
    ("args", "code", "message"),
    [
        (["trim", "nosuch"], 2, "unknown plant"),
        (["trim", "quadrotor", "--vy", "1"], 2, "unknown option --vy"),
        (["trim", "quadrotor", "--vx"], 2, "needs a value"),
        (["trim", "quadrotor", "--vx", "fast"], 2, "needs a number"),
        (["linearize", "quadrotor", "--vz", "-1000"], 1, "no trim"),
    ],
)
def test_errors_are_clear_and_nonzero(args: list[str], code: int, message: str) -> None:
    result = runner.invoke(app, ["plant", *args])
    assert result.exit_code == code
    assert message in result.stderr


def test_human_readable_output() -> None:
    result = runner.invoke(app, ["plant", "trim", "robot", "--z", "0.3"])
    assert result.exit_code == 0 and "q1_m" in result.stdout
    result = runner.invoke(app, ["plant", "linearize", "pmsm", "--ignore-limits"])
    assert result.exit_code == 0 and "A =" in result.stdout


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["trim", "quadrotor", "--vx", "1e9"],
            "--vx 1e+09 m/s needs V_f_V = 1.17e+07 V, outside the actuator range 0 to 12 V "
            "(firmware/config/quadrotor.toml)",
        ),
        (
            ["linearize", "crane", "--omega", "1.5"],
            "--omega 1.5 rad/s needs w1_rad_s = 1.5 rad/s, outside the actuator range -1 to 1",
        ),
        (["trim", "pmsm"], "the default trim needs u_q_V = 513 V, outside the actuator range"),
    ],
)
def test_a_trim_beyond_the_actuator_range_is_refused(args: list[str], message: str) -> None:
    result = runner.invoke(app, ["plant", *args])
    assert result.exit_code == 2 and message in result.stderr, result.output
    assert "--ignore-limits prints it anyway" in result.stderr
    forced = _json([*args, "--json", "--ignore-limits"])
    # The refusal is the node description's range, checked independently here.
    u = forced["operating_point"]["u"] if args[0] == "linearize" else forced["u"]
    by_name = dict(zip(get_plant(args[1]).input_names, u, strict=True))
    cfg = load_node_config(args[1])
    assert any(not c.min <= by_name[c.name] <= c.max for c in cfg.commands)


def test_trims_inside_the_range_pass_and_the_range_is_listed() -> None:
    out = _json(["trim", "quadrotor", "--vx", "10", "--json"])  # 6.04 V per motor
    assert all(0.0 <= v <= 12.0 for v in out["u"])
    opts = _json(["options", "quadrotor", "--json"])
    assert opts["actuators_source"] == "firmware/config/quadrotor.toml"
    assert [(a["name"], a["min"], a["max"]) for a in opts["actuators"]] == [
        ("V_f_V", 0.0, 12.0),
        ("V_r_V", 0.0, 12.0),
    ]
    assert _json(["options", "robot", "--json"])["actuators"] == []  # no node of its own
