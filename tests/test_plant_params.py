"""Parameter-file loader: provenance is mandatory, overrides are explicit."""

from __future__ import annotations

from pathlib import Path

import pytest

from plants.params import load_params


def test_loader_keeps_provenance_and_rejects_missing_source(tmp_path: Path) -> None:
    good = tmp_path / "p.toml"
    good.write_text('[m]\nvalue = 2.5\nunit = "kg"\nsource = "§9.9"\n')
    params = load_params("p", good)
    assert params["m"] == 2.5
    assert params.record("m").source == "§9.9"
    assert params.replace(m=3.0)["m"] == 3.0
    assert params["m"] == 2.5  # replace returns a copy

    bad = tmp_path / "q.toml"
    bad.write_text('[m]\nvalue = 2.5\nunit = "kg"\n')
    with pytest.raises(ValueError, match="source"):
        load_params("q", bad)
