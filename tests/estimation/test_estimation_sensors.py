"""Plant-side sensor noise and quantization (emulator.node.sensors), the node description keys."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from emulator.node.sensors import NoisySensors, sensor_model
from ground.protocol.node_config import CONFIG_DIR, load_node_config


class Sink:
    """A plant-side node that only records its sensor values."""

    def __init__(self) -> None:
        self.seen: list[list[float]] = []
        self.time_s = 0.0

    def sensors_in(self, values):
        self.seen.append(list(values))

    def released(self) -> int:
        return 7


def test_noise_is_seeded_unbiased_and_of_the_given_sigma() -> None:
    sigma = np.array([0.5, 0.0, 2.0])
    runs = []
    for _ in range(2):
        sink = Sink()
        node = NoisySensors(sink, sigma, [0.0] * 3, [0.0] * 3, seed=5)
        for _ in range(20000):
            node.sensors_in([1.0, 2.0, 3.0])
        runs.append(np.asarray(sink.seen))
    np.testing.assert_array_equal(runs[0], runs[1])
    v = runs[0]
    # mean within 4 standard errors, sigma within 3 % (20000 samples: se of sigma ~0.5 %)
    assert np.all(np.abs(v.mean(axis=0) - [1.0, 2.0, 3.0]) <= 4 * sigma / np.sqrt(len(v)) + 1e-15)
    np.testing.assert_allclose(v.std(axis=0), sigma, rtol=0.03)
    assert NoisySensors(Sink(), sigma, [0.0] * 3, [0.0] * 3, seed=5).released() == 7


def test_quantization_rounds_to_the_adc_grid() -> None:
    sink = Sink()
    node = NoisySensors(sink, [0.0, 0.0], [0.02, 0.0], [-10.24, 0.0], seed=1)
    node.sensors_in([0.0149, 0.0149])
    node.sensors_in([0.0051, 1.23456])
    got = np.asarray(sink.seen)
    np.testing.assert_allclose(got[:, 0], [0.02, 0.0], atol=1e-12)  # grid -10.24 + k 0.02
    np.testing.assert_allclose(got[:, 1], [0.0149, 1.23456], atol=0)


def test_negative_sigma_is_rejected() -> None:
    with pytest.raises(ValueError, match=">= 0"):
        NoisySensors(Sink(), [-1.0], [0.0], [0.0], seed=1)


def test_sensor_model_from_percent_of_full_scale() -> None:
    cfg = load_node_config("quadrotor")
    sigma, step = sensor_model(cfg, 1.0, True)
    assert sigma[1] == pytest.approx(0.01 * 0.02 * 1024)  # v_x: 0.02 m/s per count, 10 bits
    assert step == [abs(m.scale) for m in cfg.measured]
    assert sensor_model(cfg, None, False) == ([0.0] * 6, [0.0] * 6)


def test_node_description_estimator_and_sensor_keys(tmp_path: Path) -> None:
    text = (CONFIG_DIR / "quadrotor.toml").read_text()
    assert load_node_config("quadrotor").estimator == "none"
    good = tmp_path / "good.toml"
    good.write_text(
        'estimator = "kf"\n'
        + text.replace("offset = -10.24\n", "offset = -10.24\nsigma = 0.2\n", 1)
    )
    cfg = load_node_config(good)
    assert cfg.estimator == "kf" and cfg.measured[1].sigma == 0.2
    bad = tmp_path / "bad.toml"
    bad.write_text('estimator = "ekf"\n' + text)
    with pytest.raises(ValueError, match="estimator must be"):
        load_node_config(bad)
    bad.write_text(text.replace("offset = -10.24\n", "offset = -10.24\nquant_step = -1\n", 1))
    with pytest.raises(ValueError, match="quant_step"):
        load_node_config(bad)
