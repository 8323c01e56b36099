"""Controller-file schema: round trip and clear errors."""

from __future__ import annotations

import json

import numpy as np
import pytest
from jsonstrict import loads_strict

from ground.controller.controller_file import ControllerFileError, from_design, load, save
from ground.controller.decoupling import DelayedPlant, design_decoupling, lag_shape


@pytest.fixture()
def small_file(tmp_path):
    A = np.array([[0.0, 1.0], [-2.0, -3.0]])
    plant = DelayedPlant(A, [[0.0], [1.0]], [[1.0, 0.0]], np.eye(2), 0.1, 0.2)
    d = design_decoupling(plant, np.array([[-0.5, -0.2]]), [lag_shape([0.5, 0.6])])
    return save(from_design(d, "toy", 100.0), tmp_path / "c.json")


def test_round_trip(small_file) -> None:
    cf = load(small_file)
    assert cf.plant == "toy" and cf.K.shape == (1, 2)
    data = loads_strict(small_file.read_text())
    assert data["format"] == "wnc-controller" and data["version"] == 1
    assert {tuple(o["exponents"]) for o in data["realization"]["outputs"]} == {(0, 0), (1, 1)}
    assert cf.achieved["coefficient_rel_error"] < 1e-8


@pytest.mark.parametrize(
    ("mutate", "match"),
    [
        (lambda d: d.update(version=7), "unsupported version"),
        (lambda d: d.update(K=[[1.0, 2.0, 3.0]]), "rows|columns"),
        (lambda d: d.update(rate_hz=-1), "rate_hz"),
        (lambda d: d["realization"]["outputs"][0].update(exponents=[-1, 0]), "prediction"),
        (lambda d: d.pop("linear_model"), "linear_model"),
    ],
)
def test_validation_errors(small_file, tmp_path, mutate, match) -> None:
    data = loads_strict(small_file.read_text())
    mutate(data)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    with pytest.raises(ControllerFileError, match=match):
        load(bad)


def test_not_json(tmp_path) -> None:
    p = tmp_path / "x.json"
    p.write_text("{")
    with pytest.raises(ControllerFileError, match="not valid JSON"):
        load(p)
