"""`wnc sweep` on real Dask clusters: a LocalCluster, and a `dask scheduler` with two `dask worker`
processes on 127.0.0.1. Each point equals `wnc sim` at that point bit for bit; the cluster run
gives the same store as the local run; a worker killed mid-sweep loses and duplicates no point;
SIGINT then --resume redoes no finished point.

Short runs (0.2 s simulated) keep the points cheap; most of the time is the workers' start-up
(imports and one loop design per worker process).
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from jsonstrict import loads_strict
from typer.testing import CliRunner

from ground.cli.main import app
from scenarios.sweep.store import JOURNAL, open_dataset
from scenarios.sweep.task import flatten_metrics

pytestmark = pytest.mark.slow

BIN = Path(sys.executable).parent
SMALL = ["--grid", "alpha_1=0.5:1:2", "--seeds", "2", "--set", "duration_s=0.2"]
#: A longer sweep (12 points) whose first two seeds are the points of SMALL.
LONG = ["--grid", "alpha_1=0.5:1:2", "--seeds", "6", "--set", "duration_s=0.2"]


def _sweep(*args: str) -> dict:
    r = CliRunner().invoke(app, ["sweep", "quadrotor-climb", *args, "--json"])
    assert r.exit_code == 0, r.output
    return loads_strict(r.stdout)


def _journal(out: Path) -> list[int]:
    return [loads_strict(line)["point"] for line in (out / JOURNAL).read_text().splitlines()]


@pytest.fixture(scope="module")
def local_store(tmp_path_factory) -> xr.Dataset:
    out = tmp_path_factory.mktemp("local")
    summary = _sweep(*SMALL, "--workers", "1", "--out", str(out))
    assert summary["points"] == 4 and summary["run"] == 4
    return open_dataset(out)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def cluster():
    """``dask scheduler`` and two ``dask worker`` processes; yields (address, worker processes)."""
    from distributed import Client

    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    procs = [
        subprocess.Popen(
            [
                str(BIN / "dask"),
                "scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                str(port),
                "--no-dashboard",
            ],
            **quiet,
        )
    ]
    workers = [
        subprocess.Popen(
            [
                str(BIN / "dask"),
                "worker",
                address,
                "--nthreads",
                "1",
                "--no-nanny",
                "--no-dashboard",
                "--host",
                "127.0.0.1",
            ],
            **quiet,
        )
        for _ in range(2)
    ]
    procs += workers
    try:
        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=120)
        yield address, workers
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def _same(a: float, b: float) -> bool:
    return a == b or (np.isnan(a) and np.isnan(b))


def test_points_equal_wnc_sim(local_store, tmp_path):
    ds = local_store
    assert int(ds["done"].sum()) == 4
    for alpha in ds["alpha_1"].values:
        for seed in ds["seed"].values:
            r = CliRunner().invoke(
                app,
                [
                    "sim",
                    "quadrotor-climb",
                    "--json",
                    "--duration",
                    "0.2",
                    "--seed",
                    str(int(seed)),
                    "--alpha-1",
                    repr(float(alpha)),
                    "--out",
                    str(tmp_path / "s"),
                ],
            )
            assert r.exit_code == 0, r.output
            serial = flatten_metrics(loads_strict(r.stdout))
            point = ds.sel(alpha_1=alpha, seed=seed)
            names = [v for v in ds.data_vars if v != "done"]
            stored = {v.removeprefix("metric."): float(point[v]) for v in names}
            assert set(stored) == set(serial)
            diff = [k for k in serial if not _same(serial[k], stored[k])]
            assert not diff, diff
            assert stored["alpha_m_s.0"] == alpha and stored["seed"] == seed


def test_cluster_gives_the_local_store(cluster, local_store, tmp_path):
    address, _ = cluster
    summary = _sweep(*SMALL, "--scheduler", address, "--out", str(tmp_path))
    assert summary["run"] == 4
    xr.testing.assert_identical(open_dataset(tmp_path), local_store)
    assert sorted(_journal(tmp_path)) == [0, 1, 2, 3]


def test_sigint_then_resume_redoes_no_point(cluster, local_store, tmp_path):
    address, _ = cluster
    cmd = [
        str(BIN / "wnc"),
        "sweep",
        "quadrotor-climb",
        *LONG,
        "--scheduler",
        address,
        "--out",
        str(tmp_path),
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None:
        if (tmp_path / JOURNAL).exists() and _journal(tmp_path):
            break
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    before = _journal(tmp_path)
    assert proc.returncode == 130, err
    assert "--resume continues" in err and "Traceback" not in err, err
    assert 1 <= len(before) < 12
    summary = _sweep(*LONG, "--scheduler", address, "--out", str(tmp_path), "--resume")
    assert summary["resumed"] == len(before) and summary["run"] == 12 - len(before)
    after = _journal(tmp_path)
    assert after[: len(before)] == before
    assert sorted(after) == list(range(12))  # every point once
    ds = open_dataset(tmp_path)
    assert int(ds["done"].sum()) == 12
    xr.testing.assert_identical(ds.isel(seed=slice(0, 2)).drop_attrs(), local_store.drop_attrs())


def test_killed_worker_loses_no_point(cluster, local_store, tmp_path):
    from scenarios.sweep.grid import parse_axis, seed_axis
    from scenarios.sweep.runner import run_sweep
    from scenarios.sweep.store import SweepSpec

    address, workers = cluster
    spec = SweepSpec(
        "quadrotor-climb", (parse_axis("alpha_1=0.5:1:2"), seed_axis(6)), {"duration_s": 0.2}
    )
    killed = []

    def kill_one(done: int, total: int, eta_s: float) -> None:
        if not killed:
            os.kill(workers[1].pid, signal.SIGKILL)
            killed.append(done)

    run = run_sweep(tmp_path, spec, scheduler=address, progress=kill_one)
    assert killed and workers[1].wait(timeout=30) == -signal.SIGKILL
    assert sorted(run.written) == list(range(12))  # none lost, none twice
    assert sorted(_journal(tmp_path)) == list(range(12))
    ds = open_dataset(tmp_path)
    xr.testing.assert_identical(ds.isel(seed=slice(0, 2)).drop_attrs(), local_store.drop_attrs())
