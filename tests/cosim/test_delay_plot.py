"""delays.png: both links as time series with human labels and the nominal τ of each link."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import emulator.cosim.plots as plots
from scenarios.common import delay_histogram


def test_links_get_labels_and_nominal_delays(tmp_path: Path, monkeypatch) -> None:
    seen: dict = {}
    draw = plots.delay_series_png

    def capture(series, path, title, nominal):
        seen.update(series=series, path=path, nominal=nominal)
        return draw(series, path, title, nominal)

    monkeypatch.setattr(plots, "delay_series_png", capture)
    arrays = {
        "delay_uplink_end_to_end_s": np.full(20, 0.1815),
        "delay_downlink_end_to_end_s": np.full(30, 0.125),
        "delay_uplink_age_s": np.zeros(3),  # not an end-to-end series: not drawn
    }
    delay_histogram(tmp_path, arrays, "test", (0.18, 0.12))
    assert sorted(seen["series"]) == [
        "downlink (ground → plant), end-to-end",
        "uplink (plant → ground), end-to-end",
    ]
    assert seen["nominal"]["uplink (plant → ground), end-to-end"] == 0.18
    assert seen["nominal"]["downlink (ground → plant), end-to-end"] == 0.12
    png = tmp_path / "delays.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
