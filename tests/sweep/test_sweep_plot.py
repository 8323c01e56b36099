"""`wnc sweep plot`: contour maps and seed-band lines from a store (written here, no runs)."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from ground.cli.main import app
from scenarios.sweep.grid import iter_points, parse_axis, seed_axis
from scenarios.sweep.plot import plot_sweep
from scenarios.sweep.store import SweepSpec, SweepStore, open_dataset


@pytest.fixture
def store_dir(tmp_path):
    spec = SweepSpec(
        "quadrotor-climb",
        (parse_axis("beta_1=0:1:3"), parse_axis("beta_2=0:1:4"), seed_axis(2)),
        {},
    )
    store = SweepStore(tmp_path, spec)
    for index, p in iter_points(spec.axes):
        if index == (2, 3, 1):
            continue  # one unfinished point
        store.write(index, {"eps1": p["beta_1"] + 10 * p["beta_2"] + p["seed"]})
    return tmp_path


def test_contour_and_band(store_dir):
    ds = open_dataset(store_dir)
    path, note = plot_sweep(ds, x="beta_1", y="beta_2", z="eps1", path=store_dir / "map.png")
    assert path.stat().st_size > 1000
    assert "mean" in note and "1 unfinished" in note
    path, note = plot_sweep(
        ds, x="beta_2", z="eps1", at={"beta_1": 0.5}, path=store_dir / "line.png"
    )
    assert path.stat().st_size > 1000 and "band" in note
    # the mean over the seeds that the map draws: eps1 = b1 + 10 b2 + 1.5
    assert np.nanmean(ds["eps1"].values, axis=2)[1, 2] == pytest.approx(0.5 + 10 * 2 / 3 + 1.5)


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--x", "beta_1", "--z", "nope"], "no such metric"),
        (["--x", "alpha_1", "--z", "eps1"], "not a swept parameter"),
        (["--x", "beta_1", "--y", "beta_1", "--z", "eps1"], "two different"),
        (["--x", "beta_1", "--z", "eps1", "--at", "beta_2=0.3"], "not a grid value"),
        (["--x", "beta_1", "--z", "eps1", "--at", "beta_2"], "--at expects"),
    ],
)
def test_cli_plot_errors(store_dir, args, words):
    r = CliRunner().invoke(app, ["sweep", "plot", str(store_dir), *args])
    assert r.exit_code == 2, r.output
    assert words in r.stderr and r.stderr.startswith("error: ")


def test_cli_plot_writes_png(store_dir, tmp_path):
    r = CliRunner().invoke(
        app, ["sweep", "plot", str(store_dir), "--x", "beta_1", "--y", "beta_2", "--z", "eps1"]
    )
    assert r.exit_code == 0, r.output
    assert (store_dir / "eps1_beta_1_beta_2.png").is_file()
    r = CliRunner().invoke(app, ["sweep", "plot", str(tmp_path / "none"), "--x", "a", "--z", "b"])
    assert r.exit_code == 2 and "holds no sweep store" in r.stderr
