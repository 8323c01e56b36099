"""Run a sweep on Dask: a ``distributed.LocalCluster`` (one worker process per core) or the
scheduler of an existing cluster, writing each point to the store as it finishes.

The client submits every unfinished point as one task (:func:`scenarios.sweep.task.run_point`)
and writes results in the order they arrive; only the client writes the store. When a worker
dies, its tasks are rescheduled by Dask on the others (the client still receives each result
once, so no point is written twice). On an interrupt the pending tasks are cancelled and the
store keeps every point finished so far.
"""

from __future__ import annotations

import logging
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from scenarios.sweep.grid import iter_points, shape
from scenarios.sweep.store import FLUSH_S, STORE, SweepSpec, SweepStore, flush_interval_s

__all__ = ["Progress", "SweepRun", "default_workers", "plan", "run_sweep"]

#: ``progress(done, total, eta_s)`` after each finished point (``eta_s`` NaN before the first).
Progress = Callable[[int, int, float], None]

#: Seconds to wait for a scheduler given with ``--scheduler``.
CONNECT_TIMEOUT_S = 5.0


def default_workers() -> int:
    """One worker per core this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


@dataclass
class SweepRun:
    """What one invocation did.

    Parameters
    ----------
    total : int
        Points of the grid.
    skipped : int
        Points already finished before (``--resume``).
    written : list of int
        Flat indices written by this run, in order.
    added : int
        Variables added to the store after its first point (metrics that point did not have).
    partial : list of str
        Variables that some finished point lacks (masked by ``present.<name>`` in the store).
    wall_s : float
        Wall-clock time of the run, in s.
    """

    total: int
    skipped: int
    written: list[int] = field(default_factory=list)
    added: int = 0
    partial: list[str] = field(default_factory=list)
    wall_s: float = 0.0


def plan(out_dir: Path, spec: SweepSpec, resume: bool) -> tuple[SweepStore, list[tuple[int, ...]]]:
    """The store of the sweep and the indices of the points still to run.

    Parameters
    ----------
    out_dir : pathlib.Path
        Output folder.
    spec : SweepSpec
        The sweep (checked names and values).
    resume : bool
        Continue the sweep stored in ``out_dir``.

    Returns
    -------
    store : SweepStore
    todo : list of tuple
        Indices of the unfinished points, C order.

    Raises
    ------
    ValueError
        If ``out_dir`` holds a sweep and ``resume`` is off, or holds another sweep.
    """
    path = Path(out_dir) / STORE
    if path.exists() and not resume:
        raise ValueError(
            f"--out {out_dir} holds a sweep already ({path}); pass --resume to continue it "
            "or choose another --out"
        )
    store = SweepStore(Path(out_dir), spec)
    done = store.finished()
    dims = shape(spec.axes)
    todo = [
        index
        for index, _ in iter_points(spec.axes)
        if int(np.ravel_multi_index(index, dims)) not in done
    ]
    return store, todo


@contextmanager
def _client(workers: int | None, scheduler: str | None) -> Iterator[Any]:
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError) as exc:
            raise ConnectionError(
                f"--scheduler {scheduler}: no Dask scheduler answers there "
                f"(waited {CONNECT_TIMEOUT_S:g} s: {type(exc).__name__})"
            ) from None
        try:
            yield client
        finally:
            client.close()
        return
    cluster = LocalCluster(
        n_workers=workers or default_workers(),
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",  # no fixed port: several sweeps may run side by side
        silence_logs=logging.ERROR,
    )
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


_SHUTDOWN_LOGGERS = ("distributed", "tornado", "tornado.application", "asyncio")


def _silence_shutdown_logs() -> None:
    """Closing the connections mid-flight makes distributed and tornado log tracebacks of their
    own (e.g. distributed.utils.sync's cancel callback); the user asked to stop and gets one
    sentence from the caller."""
    for name in _SHUTDOWN_LOGGERS:
        logging.getLogger(name).setLevel(logging.CRITICAL)


def _quiet_on_sigint() -> Callable[[], None]:
    """Silence the shutdown logs in the SIGINT handler itself, before the interrupt reaches
    distributed's event loop (which logs from its own thread, racing an ``except`` clause).

    Returns
    -------
    callable
        Restores the previous handler (a no-op outside the main thread, where none is set).
    """
    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    previous = signal.getsignal(signal.SIGINT)

    def handler(signum: int, frame: Any) -> None:
        _silence_shutdown_logs()
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, handler)

    def restore() -> None:
        signal.signal(signal.SIGINT, previous)

    return restore


def run_sweep(
    out_dir: Path,
    spec: SweepSpec,
    *,
    resume: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Progress | None = None,
) -> SweepRun:
    """Run every unfinished point of ``spec`` and store its metrics as it finishes.

    Parameters
    ----------
    out_dir : pathlib.Path
        Output folder (``sweep.zarr``, ``points.jsonl``).
    spec : SweepSpec
        The sweep (names and values checked by :func:`scenarios.sweep.params.check_values`).
    resume : bool
        Continue a sweep stored in ``out_dir`` (its finished points are not run again).
    workers : int, optional
        Worker processes of the local cluster (default one per core); ignored with
        ``scheduler``.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://HOST:PORT``).
    progress : callable, optional
        :data:`Progress`.

    Returns
    -------
    SweepRun

    Raises
    ------
    ValueError
        From :func:`plan`, or the error sentence of a point whose scenario refused its values.
    ConnectionError
        If the scheduler does not answer.
    KeyboardInterrupt
        Re-raised after the pending tasks were cancelled (the store keeps what finished).
    """
    from dask.base import tokenize
    from distributed import as_completed

    from scenarios.sweep.task import run_point

    t0 = time.perf_counter()
    store, todo = plan(out_dir, spec, resume)
    total = int(np.prod(shape(spec.axes)))
    run = SweepRun(total=total, skipped=total - len(todo))
    if not todo:
        store.flush()  # a group behind its journal (killed between two flushes) catches up
        return run
    dims = shape(spec.axes)
    points = dict(iter_points(spec.axes))
    with _client(workers, scheduler) as client:
        futures: dict[str, tuple[tuple[int, ...], int]] = {}
        submitted = []
        for index in todo:
            flat = int(np.ravel_multi_index(index, dims))
            assignment = spec.assignment(points[index])
            # The key names the inputs, not the position: a scheduler shared by several sweeps
            # may only hand back a result computed from the same scenario and settings.
            key = f"wnc-point-{tokenize(spec.scenario, sorted(assignment.items()))}"
            fut = client.submit(run_point, spec.scenario, assignment, key=key)
            futures[fut.key] = (index, flat)
            submitted.append(fut)
        started = last_flush = time.perf_counter()
        wait_s = FLUSH_S
        pending = as_completed(submitted)
        restore = _quiet_on_sigint()
        try:
            for fut in pending:
                index, flat = futures[fut.key]
                try:
                    metrics = fut.result()
                except ValueError as exc:
                    raise ValueError(f"point {_describe_point(points[index])}: {exc}") from None
                # Finished once journaled; the zarr group follows FLUSH_S or more later (and at
                # every exit, below): rewriting it per point would cost the client as much as a
                # worker's point.
                run.added += store.write(index, metrics, flush=False)
                run.written.append(flat)
                if time.perf_counter() - last_flush >= wait_s:
                    t_flush = time.perf_counter()
                    store.flush()
                    last_flush = time.perf_counter()
                    wait_s = flush_interval_s(last_flush - t_flush)
                if progress is not None:
                    n = len(run.written)
                    rate = (time.perf_counter() - started) / n
                    progress(run.skipped + n, total, rate * (len(todo) - n))
        except KeyboardInterrupt:
            _silence_shutdown_logs()
            client.cancel(submitted)
            store.flush()
            raise
        except BaseException:
            client.cancel(submitted)
            store.flush()
            raise
        finally:
            restore()
        store.flush()
    run.partial = store.partial()
    run.wall_s = time.perf_counter() - t0
    return run


def _describe_point(point: dict[str, float]) -> str:
    return ", ".join(f"{k} = {v!r}" for k, v in point.items())
