"""Progress lines: none for a short job, one per EVERY_S with an ETA, silenced by `wnc -q`."""

from __future__ import annotations

import io

from ground.cli import progress as pg


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_lines_with_eta_and_none_for_short_jobs() -> None:
    clock, out = Clock(), io.StringIO()
    bar = pg.Progress("job", total=100, unit="gains", stream=out, clock=clock)
    clock.t = 0.5
    bar.update(10)
    assert out.getvalue() == ""  # within FIRST_AFTER_S
    clock.t = 2.0
    bar.update(20)  # 20 % after 2 s: 8 s to go
    assert out.getvalue() == "job: 20/100 gains (20 %), 2 s elapsed, ETA 8 s\n"
    clock.t = 3.0
    bar.update(30)
    assert bar.lines == 1  # next line only EVERY_S later
    clock.t = 2.0 + pg.EVERY_S
    bar.update(50)
    assert bar.lines == 2 and out.getvalue().endswith("(50 %), 5 s elapsed, ETA 5 s\n")


def test_quiet_silences() -> None:
    clock, out = Clock(), io.StringIO()
    bar = pg.Progress("job", stream=out, clock=clock)
    pg.set_quiet(True)
    try:
        clock.t = 10.0
        bar.update(1)
    finally:
        pg.set_quiet(False)
    assert out.getvalue() == ""
    bar.update(2)
    assert out.getvalue() == "job: 2, 10 s elapsed\n"


def test_search_reports_progress_after_every_batch() -> None:
    from ground.controller.metaheuristic import contracting_random_search

    calls: list[tuple[int, int, float]] = []
    report = contracting_random_search(
        lambda x: ((x - 0.3) ** 2).sum(axis=1), [0, 0], [1, 1], n_loop=10, n_rep=5,
        n_total=400, threshold=1e-3, convergence="absolute", width_factor=0.5, rng=1,
        batch_size=16, progress=lambda *a: calls.append(a),
    )  # fmt: skip
    assert len(calls) == report.n_evaluations // 16  # one call per evaluated batch
    done = [c[0] for c in calls]
    assert done == sorted(done) and done[-1] <= report.n_accepted
    assert {c[1] for c in calls} == {400}
    best = [c[2] for c in calls]
    assert best == sorted(best, reverse=True) and best[-1] >= report.best_cost


def _fast_lines(monkeypatch) -> None:
    monkeypatch.setattr(pg, "FIRST_AFTER_S", 0.0)
    monkeypatch.setattr(pg, "EVERY_S", 0.0)


def test_design_search_prints_progress_with_eta_and_q_silences(monkeypatch, tmp_path) -> None:
    """`wnc design quadrotor --search --budget N`: the search's counts reach stderr as lines.

    The design itself is replaced by one that reports 10 and 20 of 40 samples and then fails
    (the real search takes minutes); what is tested is the wiring CLI -> design -> lines.
    """
    from typer.testing import CliRunner

    import ground.controller.design.quadrotor_decoupling as qd
    from ground.cli.main import app

    def fake_design(**kw):
        kw["progress"](10, 40, 1.0)
        kw["progress"](20, 40, 0.5)
        raise ValueError("stopped by the test")

    _fast_lines(monkeypatch)
    monkeypatch.setattr(qd, "design", fake_design)
    args = ["design", "quadrotor", "--search", "--budget", "40", "--out", str(tmp_path / "q.json")]
    r = CliRunner().invoke(app, args)
    lines = r.stderr.strip().splitlines()
    assert r.exit_code == 1 and lines[-1] == "error: design failed: stopped by the test"
    assert lines[0].startswith("design quadrotor --search: 10/40 samples (25 %)")
    assert "ETA" in lines[0] and lines[1].startswith("design quadrotor --search: 20/40 samples")
    r = CliRunner().invoke(app, ["-q", *args])
    assert r.stderr.strip().splitlines() == ["error: design failed: stopped by the test"]
    pg.set_quiet(False)


def test_pmsm_region_prints_progress(monkeypatch) -> None:
    from typer.testing import CliRunner

    from ground.cli.main import app

    _fast_lines(monkeypatch)
    r = CliRunner().invoke(
        app, ["analyze", "pmsm-region", "--lambda1", "2:140:2", "--lambda2", "2:140:2", "--json"]
    )
    assert r.exit_code == 0, r.output
    lines = r.stderr.strip().splitlines()
    assert lines[-1].startswith("analyze pmsm-region: 4/4 points (100 %)"), lines
