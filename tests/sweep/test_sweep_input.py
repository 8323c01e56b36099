"""`wnc sweep` input checks: grids, parameter names and values, the cluster options; the store's
journal and its refusal of another sweep. No scenario runs here (fast)."""

from __future__ import annotations

import math
import socket

import numpy as np
import pytest
from jsonstrict import loads_strict
from typer.testing import CliRunner

from ground.cli.main import app
from scenarios import get_scenario
from scenarios.sweep.grid import iter_points, parse_axis, seed_axis
from scenarios.sweep.params import check_values, point_call
from scenarios.sweep.store import (
    FLUSH_S,
    JOURNAL,
    STORE,
    SweepSpec,
    SweepStore,
    flush_interval_s,
    open_dataset,
)
from scenarios.sweep.task import flatten_metrics


def test_parse_axis_values_are_linspace():
    a = parse_axis("beta_1=0:1:21")
    assert a.name == "beta_1"
    assert a.values == tuple(np.linspace(0.0, 1.0, 21))
    assert parse_axis("x=2:2:1").values == (2.0,)


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("beta_1", "name=start:stop:n"),
        ("beta_1=0:1", "name=start:stop:n"),
        ("beta_1=a:1:3", "numbers"),
        ("beta_1=0:1:x", "integer"),
        ("beta_1=0:1:0", "empty"),
        ("beta_1=1:1:3", "empty"),
        ("beta_1=1:0:3", "reversed"),
        ("beta_1=0:1:1", "start == stop"),
        ("beta_1=0:inf:3", "finite"),
    ],
)
def test_parse_axis_rejects(text, words):
    with pytest.raises(ValueError, match=words):
        parse_axis(text)


def test_seed_axis():
    assert seed_axis(3).values == (1.0, 2.0, 3.0)
    with pytest.raises(ValueError, match="--seeds"):
        seed_axis(0)


def test_check_values():
    climb = get_scenario("quadrotor-climb")
    check_values(climb, "alpha_1", (-2.0, 2.0), {})
    check_values(climb, "ge_p_good_to_bad", (0.0, 0.3), {})
    with pytest.raises(ValueError, match="no parameter 'alpha_3'; known: seed"):
        check_values(climb, "alpha_3", (1.0,), {})
    with pytest.raises(ValueError, match="integers"):
        check_values(climb, "seed", (1.5,), {})
    with pytest.raises(ValueError, match="flag"):
        check_values(climb, "scheme", (0.5,), {})
    with pytest.raises(ValueError, match="beta-1 must be >= 0"):
        check_values(climb, "beta_1", (-0.1,), {})
    with pytest.raises(ValueError, match="probability"):
        check_values(climb, "ge_p_good_to_bad", (1.5,), {})
    with pytest.raises(ValueError, match="mac_min_be"):  # checked with the fixed settings
        check_values(climb, "mac_min_be", (5.0,), {"mac_max_be": 4.0})
    contours = get_scenario("quadrotor-contours")
    with pytest.raises(ValueError, match="no parameter 'distance_m'"):
        check_values(contours, "distance_m", (10.0,), {})


def test_point_call_types():
    climb = get_scenario("quadrotor-climb")
    options, extra = point_call(
        climb, {"seed": 3.0, "scheme": 0.0, "ge_p_good_to_bad": 0.1, "alpha_1": 1.0}
    )
    assert options == {
        "write": False,
        "seed": 3,
        "scheme": False,
        "radio": {"ge_p_good_to_bad": 0.1},
    }
    assert type(options["seed"]) is int
    assert extra == {"alpha_1": 1.0}


def test_flatten_leaves_host_timing_out():
    m = {
        "a": 1,
        "b": [0.5, None, True],
        "run": {"wall_s": 2.0, "real_time_factor": 9.0, "timing_s": {"x": 1}, "counters": {"n": 3}},
        "s": "text",
    }
    flat = flatten_metrics(m)
    assert set(flat) == {"a", "b.0", "b.1", "b.2", "run.counters.n"}
    assert np.isnan(flat["b.1"])
    assert (flat["a"], flat["b.0"], flat["b.2"], flat["run.counters.n"]) == (1.0, 0.5, 1.0, 3.0)


def _spec():
    return SweepSpec("quadrotor-climb", (parse_axis("alpha_1=0.5:1:2"), seed_axis(3)), {})


def test_store_journal_and_resume(tmp_path):
    spec = _spec()
    store = SweepStore(tmp_path, spec)
    assert store.finished() == set()
    points = list(iter_points(spec.axes))
    for index, p in points[:4]:
        store.write(index, {"eps": p["alpha_1"] * p["seed"], "seed": p["seed"]})
    assert store.finished() == {0, 1, 2, 3}
    # a torn last line (killed while appending) is not a finished point
    with (tmp_path / JOURNAL).open("a") as fh:
        fh.write('{"point": 4, "ind')
    again = SweepStore(tmp_path, spec)
    assert again.finished() == {0, 1, 2, 3}
    ds = open_dataset(tmp_path)
    assert ds.sizes == {"alpha_1": 2, "seed": 3}
    assert ds["eps"].values[0].tolist() == [0.5, 1.0, 1.5]
    assert ds["eps"].values[1, 0] == 1.0 and np.isnan(ds["eps"].values[1, 1])
    assert ds["metric.seed"].values[0].tolist() == [1.0, 2.0, 3.0]  # a metric named like an axis
    assert ds["done"].values.tolist() == [[1, 1, 1], [1, 0, 0]]
    assert loads_strict(ds.attrs["wnc_sweep"])["axes"] == ["alpha_1=0.5:1.0:2", "seed=1.0:3.0:3"]


def test_store_group_catches_up_with_its_journal(tmp_path):
    """Points journaled without a flush (a sweep killed between two flushes) are finished, and
    the next flush (``--resume``) writes them; NaN and infinities survive the strict-JSON
    journal."""
    spec = _spec()
    store = SweepStore(tmp_path, spec)
    points = list(iter_points(spec.axes))
    store.write(points[0][0], {"eps": 0.25, "gain": math.inf})  # flushed (creates the group)
    for index, p in points[1:4]:
        store.write(index, {"eps": p["seed"] / 3.0, "gain": math.nan}, flush=False)
    for line in (tmp_path / JOURNAL).read_text().splitlines():
        loads_strict(line)
    behind = open_dataset(tmp_path)
    assert behind["done"].values.tolist() == [[1, 0, 0], [0, 0, 0]]  # killed here
    again = SweepStore(tmp_path, spec)
    assert again.finished() == {0, 1, 2, 3}
    again.flush()
    ds = open_dataset(tmp_path)
    assert ds["done"].values.tolist() == [[1, 1, 1], [1, 0, 0]]
    assert ds["eps"].values[0].tolist() == [0.25, 2.0 / 3.0, 1.0]  # bit for bit
    assert ds["eps"].values[1, 0] == 1.0 / 3.0
    assert ds["gain"].values[0, 0] == math.inf and np.isnan(ds["gain"].values[0, 1])


def test_store_union_of_metric_sets(tmp_path):
    """A later point with a metric the first lacks adds its variable; a point without a metric
    is told apart from a metric that is NaN by the mask present.<metric>, also after a resume
    whose group is behind its journal."""
    spec = _spec()
    store = SweepStore(tmp_path, spec)
    points = [index for index, _ in iter_points(spec.axes)]
    store.write(points[0], {"eps": 1.0, "gain": math.nan})
    assert store.write(points[1], {"eps": 2.0, "extra": 5.0}) == 1  # new metric, no gain
    # a point with a metric new to the store, journaled but not flushed (killed before)
    store.write(points[2], {"eps": 3.0, "gain": 0.5, "late": -1.0}, flush=False)
    again = SweepStore(tmp_path, spec)
    assert again.finished() == {0, 1, 2}
    again.flush()
    ds = open_dataset(tmp_path)
    row = ds.isel(alpha_1=0)
    assert row["eps"].values.tolist() == [1.0, 2.0, 3.0]
    assert np.isnan(row["gain"].values[0]) and np.isnan(row["gain"].values[1])
    assert row["present.gain"].values.tolist() == [1, 0, 1]  # NaN metric vs missing metric
    assert row["extra"].values[1] == 5.0 and row["present.extra"].values.tolist() == [0, 1, 0]
    assert row["late"].values[2] == -1.0 and row["present.late"].values.tolist() == [0, 0, 1]
    assert "present.eps" not in ds  # every finished point has it: no mask
    assert sorted(again.partial()) == ["extra", "gain", "late"]
    assert ds["present.gain"].values[1].tolist() == [0, 0, 0]  # unfinished points: 0
    # a metric named like a mask does not clash with one
    again.write(points[3], {"eps": 4.0, "present.gain": 7.0})
    assert float(open_dataset(tmp_path)["metric.present.gain"].values[1, 0]) == 7.0


def test_flush_interval_bounds_the_group_share():
    assert flush_interval_s(0.0) == FLUSH_S == 10.0
    assert flush_interval_s(0.5) == pytest.approx(25.0)  # 0.5 s per flush: at most 2 %
    assert flush_interval_s(2.0) == pytest.approx(100.0)


def test_store_refuses_another_sweep(tmp_path):
    SweepStore(tmp_path, _spec()).write((0, 0), {"eps": 1.0})
    other = SweepSpec("quadrotor-climb", (parse_axis("alpha_1=0.5:2:2"), seed_axis(3)), {})
    with pytest.raises(ValueError, match="holds another sweep"):
        SweepStore(tmp_path, other)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--grid", "alpha_3=0:1:3"], "no parameter 'alpha_3'"),
        (["--grid", "alpha_1=0:1:0"], "empty"),
        (["--grid", "alpha_1=1:0:3"], "reversed"),
        ([], "at least one --grid"),
        (["--grid", "seed=1:2:2", "--seeds", "2"], "swept twice"),
        (["--grid", "alpha_1=0:1:2", "--set", "alpha_1=1"], "also swept"),
        (["--grid", "alpha_1=0:1:2", "--set", "duration_s=-1"], "duration_s must be > 0"),
        (["--grid", "alpha_1=0:1:2", "--workers", "0"], "--workers must be between"),
        (["--grid", "alpha_1=0:1:2", "--scheduler", "localhost:8786"], "tcp://HOST:PORT"),
        (
            ["--grid", "alpha_1=0:1:2", "--scheduler", "tcp://127.0.0.1:8786", "--workers", "2"],
            "leave it out",
        ),
    ],
)
def test_cli_bad_input_one_sentence_nothing_written(tmp_path, args, words):
    out = tmp_path / "sw"
    r = CliRunner().invoke(app, ["sweep", "quadrotor-climb", *args, "--out", str(out)])
    assert r.exit_code == 2, r.output
    assert words in r.stderr
    assert r.stderr.startswith("error: ") and r.stderr.count("\n") == 1
    assert "Traceback" not in r.output
    assert not out.exists()


def test_cli_scheduler_not_answering(tmp_path):
    out = tmp_path / "sw"
    port = _free_port()
    r = CliRunner().invoke(
        app,
        [
            "sweep",
            "quadrotor-climb",
            "--grid",
            "alpha_1=0:1:2",
            "--scheduler",
            f"tcp://127.0.0.1:{port}",
            "--out",
            str(out),
        ],
    )
    assert r.exit_code == 2, r.output
    assert "no Dask scheduler answers" in r.stderr
    assert r.stderr.count("\n") == 1
    assert not (out / STORE).exists()


def test_cli_existing_sweep_needs_resume(tmp_path):
    spec = SweepSpec("quadrotor-climb", (parse_axis("alpha_1=0:1:2"),), {})
    SweepStore(tmp_path, spec).write((0,), {"eps": 1.0})
    base = ["sweep", "quadrotor-climb", "--grid", "alpha_1=0:1:2", "--out", str(tmp_path)]
    r = CliRunner().invoke(app, base)
    assert r.exit_code == 2 and "pass --resume" in r.stderr
    r = CliRunner().invoke(app, [*base[:3], "alpha_1=0:2:2", *base[4:], "--resume"])
    assert r.exit_code == 2 and "holds another sweep" in r.stderr
    assert SweepStore(tmp_path, spec).finished() == {0}  # untouched


def test_gilbert_elliott_loss_and_burst():
    from scenarios.sweep.params import check_pairs, gilbert_elliott

    ge = gilbert_elliott(0.3, 5.0)
    p_gb, p_bg = ge["ge_p_good_to_bad"], ge["ge_p_bad_to_good"]
    # independent: the stationary distribution of the two-state chain and its sojourn time
    P = np.array([[1 - p_gb, p_gb], [p_bg, 1 - p_bg]])
    vals, vecs = np.linalg.eig(P.T)
    pi = np.real(vecs[:, np.argmin(np.abs(vals - 1))])
    pi /= pi.sum()
    assert pi[1] == pytest.approx(0.3, rel=1e-12)
    assert 1 / p_bg == pytest.approx(5.0, rel=1e-12)
    climb = get_scenario("quadrotor-climb")
    options, _ = point_call(climb, {"loss_rate": 0.3, "burst_frames": 5.0})
    assert options["radio"] == ge
    options, _ = point_call(climb, {"loss_rate": 0.2})  # bursts of one: independent losses
    assert options["radio"]["ge_p_bad_to_good"] == 1.0
    with pytest.raises(ValueError, match="probability > 1"):
        check_values(climb, "loss_rate", (0.7,), {})  # burst 1: p_gb = 2.33
    check_values(climb, "loss_rate", (0.7,), {}, swept=("loss_rate", "burst_frames"))
    with pytest.raises(ValueError, match="probability > 1"):
        check_pairs({"loss_rate": (0.0, 0.7), "burst_frames": (1.0, 20.0)})
    with pytest.raises(ValueError, match="drop --set ge_p_bad_to_good"):
        check_values(climb, "loss_rate", (0.1,), {"ge_p_bad_to_good": 0.5})
    with pytest.raises(ValueError, match="burst_frames must be >= 1"):
        check_values(climb, "burst_frames", (0.5,), {})
