"""The climb of §5.4 live: station ↔ radio bridge ↔ emulated quadrotor node as three processes.

:func:`launch` starts ``wnc radio bridge --make-ptys`` (the 802.15.4 model between two ptys it
makes with ``os.openpty``), ``wnc node emulate quadrotor`` on one pty and ``wnc station run``
with the climb's controller file and command profile on the other, each recording its run.
:func:`analyse` reads both records on one time axis (the processes share the host's
``CLOCK_MONOTONIC``; each record holds its ``t0_monotonic_s``) and measures what the
co-simulation measures (:mod:`emulator.cosim.delays`): per-direction delays from the frames
sent and the releases, incomplete cycles, tick lateness, and the plant's trajectory against
``wnc sim quadrotor-climb`` with the same seed and no disturbance.

Tolerance of the trajectory comparison (derived, not fitted): the live loop differs from the
co-simulation in timing only. The station's and the node's tick grids have an arbitrary phase
``φ ∈ [0, T_s/r_p)`` (the co-simulation: φ = 0), so a command vector reaches the actuators up
to one node tick earlier or later, and the measurement samples are taken up to one tick apart;
the minimum network delay the receivers lock to (``d_floor``) differs by the pty and process
latencies (< one tick when the delays are constant). Each shifts the loop's signals in time by
at most one tick ``T_s/r_p`` per direction, so the plant state differs by at most
``tol_i = 2 (T_s/r_p) max_t |ẋ_i(t)|``, with ``ẋ_i`` from the co-simulated trajectory itself.
Float32 quantization of the frames (relative 6e-8) is far below this.

With the simulated Uno as the plant side (``launch(board="uno-sim")``, :mod:`hil.live_uno`) the
same derivation holds, with two differences. The sensor values reach the board as bench frames
on its shared UART after the previous tick's report: a vector that entered after its tick
(``sensors_late`` in the node's summary; the line was busy with command bytes) leaves that
tick the previous values, one more tick of measurement delay, so then
``tol_i = 3 (T_s/r_p) max_t |ẋ_i(t)|``. The AVR computes in IEEE single precision as the host
build does (avr-libc's soft float; differences of an ulp per operation, relative ~1e-7), far
below either. The board reports no scheduled release instant ``R_c``, only its release tick;
the plant side records the ``R_c`` of its shadow receiver (the same C receiver fed the same
bytes at the instants they entered the board, :mod:`hil.live_uno`), and the command link's
end-to-end delay is measured to it, as with the host build. The actual release, the first
board tick at or after ``R_c`` (up to one tick ``T_s/r_p`` later), is in
``sample_to_release_actual``: it moves by a whole tick whenever ``R_c`` crosses a board tick,
which depends on the arbitrary phase of the two tick grids.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["LiveRun", "analyse", "launch"]

Array = NDArray[np.float64]

#: Time to wait for a process to come up (imports, C extension loading) on a loaded machine [s].
_START_TIMEOUT_S = 60.0


@dataclass(frozen=True)
class LiveRun:
    """Where a three-process run left its records.

    Attributes
    ----------
    out_dir : pathlib.Path
        Folder with ``station/`` and ``node/`` records and each process's output files.
    returncodes : dict
        Exit status per process (``station``, ``node``, ``bridge``).
    bridge : dict or None
        The bridge's JSON report (counters, lateness), None if it printed none.
    """

    out_dir: Path
    returncodes: dict[str, int]
    bridge: dict[str, Any] | None


def _wnc(*args: str) -> list[str]:
    return [sys.executable, "-m", "ground.cli.main", *args]


def _wait_line(proc: subprocess.Popen[str], prefix: str, what: str) -> str:
    """Read ``proc``'s stdout until a line starting with ``prefix``."""
    assert proc.stdout is not None
    deadline = time.monotonic() + _START_TIMEOUT_S
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        if line.startswith(prefix):
            return line[len(prefix) :].strip()
    proc.kill()
    raise RuntimeError(f"{what} did not start (no '{prefix.strip()}' line)")


def _wait_file(path: Path, proc: subprocess.Popen[Any], what: str) -> None:
    deadline = time.monotonic() + _START_TIMEOUT_S
    while not path.exists():
        if proc.poll() is not None or time.monotonic() > deadline:
            raise RuntimeError(f"{what} did not start ({path.name} missing)")
        time.sleep(0.05)


def _wait_text(path: Path, text: str, proc: subprocess.Popen[Any], timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and proc.poll() is None:
        if path.exists() and text in path.read_text(errors="replace"):
            return
        time.sleep(0.05)


def launch(
    out_dir: Path,
    controller: Path,
    duration_s: float,
    release_s: float = 3.0,
    link: list[str] | None = None,
    seed: int = 1,
    rt_priority: int = 0,
    board: str = "host",
    signed: bool | None = None,
) -> LiveRun:
    """Run station, bridge and emulated node as three processes; wait for all three.

    Parameters
    ----------
    out_dir : pathlib.Path
        Output folder (created): ``station/``, ``node/`` records, ``*.out``/``*.err`` files.
    controller : pathlib.Path
        The climb's controller file (``wnc station controller quadrotor-climb``).
    duration_s : float
        Station run time, s (node and bridge run until the station has stopped).
    release_s : float
        Station time at which the climb's command starts, s.
    link : list of str, optional
        Radio overrides ``KEY=VALUE`` of the bridge (default: the default link).
    seed : int
        Seed of the bridge's radio networks.
    rt_priority : int
        ``--rt-priority`` of the three processes (0: the normal scheduler).
    board : str
        ``--board`` of the plant side: ``"host"`` (the host build of the board main loop) or
        ``"uno-sim"`` (the Uno's HIL image on simavr in real time, ``hil/live_uno.py``).
    signed : bool, optional
        Signed commands (the link key of ``wnc keys``, both ends' default) or ``--unsigned`` at
        both ends; default: signed, except for ``"uno-sim"`` (no signing code on the Uno).

    Returns
    -------
    LiveRun
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    procs: dict[str, subprocess.Popen[Any]] = {}
    files = []
    rt = ["--rt-priority", str(rt_priority)]
    rt_station = ["--rt-priority", str(rt_priority + 10 if rt_priority else 0)]
    if signed is None:
        signed = board != "uno-sim"  # the Uno image has no signing code
    unsigned = [] if signed else ["--unsigned"]
    try:
        bridge_args = ["radio", "bridge", "--make-ptys", "--json", "--seed", str(seed), *rt]
        for item in link or []:
            bridge_args += ["--link", item]
        bridge_err = (out_dir / "bridge.err").open("w")
        files.append(bridge_err)
        bridge = subprocess.Popen(
            _wnc(*bridge_args), stdout=subprocess.PIPE, stderr=bridge_err, text=True, env=env
        )
        procs["bridge"] = bridge
        pty_a = _wait_line(bridge, "A ", "the radio bridge")
        pty_b = _wait_line(bridge, "B ", "the radio bridge")
        ready = out_dir / "node.ready"
        node_out = (out_dir / "node.out").open("w")
        node_err = (out_dir / "node.err").open("w")
        files += [node_out, node_err]
        procs["node"] = subprocess.Popen(
            _wnc(
                "node", "emulate", "quadrotor", "--radio", f"serial:{pty_b}",
                "--record", str(out_dir / "node"),
                "--json", "--ready-file", str(ready), "--board", board, *rt,
                *unsigned,
            ),
            stdout=node_out, stderr=node_err, env=env,
        )  # fmt: skip
        _wait_file(ready, procs["node"], "the emulated node")
        st_out = (out_dir / "station.out").open("w")
        st_err = (out_dir / "station.err").open("w")
        files += [st_out, st_err]
        procs["station"] = subprocess.Popen(
            _wnc(
                "station", "run", "--node", "quadrotor", "--controller", str(controller),
                "--radio", f"serial:{pty_a}", "--duration", f"{duration_s:g}",
                "--record", str(out_dir / "station"), "--json-lines",
                "--profile", "quadrotor-climb", "--release", f"{release_s:g}", *rt_station,
                *unsigned,
            ),
            stdout=st_out, stderr=st_err, env=env,
        )  # fmt: skip
        # node and bridge stop as soon as the station's loop has (not after its record is
        # written, while the bridge would queue frames for nobody and count them late)
        _wait_text(out_dir / "station.err", "station: loop stopped", procs["station"],
                   duration_s + _START_TIMEOUT_S)  # fmt: skip
        for name in ("node", "bridge"):
            procs[name].terminate()
        codes = {"station": procs["station"].wait(timeout=_START_TIMEOUT_S)}
        for name in ("node", "bridge"):  # SIGTERM sent above: both stop and report
            codes[name] = procs[name].wait(timeout=_START_TIMEOUT_S)
        assert bridge.stdout is not None
        text = bridge.stdout.read()
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
        for fh in files:
            fh.close()
    report = None
    for line in text.splitlines():
        if line.startswith("{"):
            report = json.loads(line)
    return LiveRun(out_dir, codes, report)


def _load(folder: Path) -> tuple[dict[str, Any], dict[str, Array]]:
    metrics = json.loads((folder / "metrics.json").read_text())
    with np.load(folder / "trace.npz") as npz:
        arrays = {k: npz[k] for k in npz.files}
    return metrics, arrays


def _command_key(metrics: dict[str, Any]) -> bytes | None:
    """The link key the station's record says its commands were signed with (None: unsigned;
    a record from before signed stations has no ``signing``)."""
    signing = metrics.get("signing") or {}
    if not signing.get("signed"):
        return None
    from ground.protocol.link_key import load_key

    return load_key(Path(signing["key_file"]))


def _frames(t: Array, lengths: Array, data: Array, shift_s: float) -> list[tuple[float, bytes]]:
    raw = data.tobytes()
    out, pos = [], 0
    for ti, n in zip(t, lengths, strict=True):
        out.append((float(ti) + shift_s, raw[pos : pos + int(n)]))
        pos += int(n)
    return out


def analyse(
    run_dir: Path, sim: dict[str, Array] | None = None, trajectory: bool = True
) -> dict[str, Any]:
    """Delays, incomplete cycles, lateness and the trajectory check of a live climb.

    Parameters
    ----------
    run_dir : pathlib.Path
        :attr:`LiveRun.out_dir`.
    sim : dict, optional
        ``trace.npz`` arrays of ``wnc sim quadrotor-climb`` (same seed, β = 0); default: run
        it (:func:`sim_reference`).
    trajectory : bool
        Compare the trajectory (False: ``trajectory`` is None, no co-simulation is run).

    Returns
    -------
    dict
        JSON-able: ``delays`` (uplink/downlink :func:`~emulator.cosim.delays.link_report`
        without samples), ``formula`` (τ per direction), ``lateness`` (station, node),
        ``trajectory`` (max errors and tolerances per state), ``station`` summary.
    """
    from emulator.cosim.delays import cycle_sample_times, link_report
    from emulator.cosim.output import split_samples
    from ground.protocol.node_config import load_node_config
    from ground.station.loop import quantiles_s
    from scenarios.controllers import link_delays_s

    cfg = load_node_config("quadrotor")
    st_m, st = _load(run_dir / "station")
    nd_m, nd = _load(run_dir / "node")
    t_rel_mono = st_m["t0_monotonic_s"] + st_m["release_s"]
    st_shift = st_m["t0_monotonic_s"] - t_rel_mono  # station time -> time since the release
    nd_shift = nd_m["t0_monotonic_s"] - t_rel_mono
    # only cycles from 1 s before the release on (the receivers have locked)
    t_from = -1.0
    up_samples = cycle_sample_times(
        _frames(nd["up_frame_t"], nd["up_frame_len"], nd["up_frame_bytes"], nd_shift)
    )
    rel_up = [
        (float(r[0]) + st_shift, int(r[1]), float(r[2]) + st_shift, bool(int(r[3]) & 1))
        for r in st["releases"]
    ]
    up_cycle, down_cycle = cfg.uplink_cycle_s(), cfg.downlink_cycle_s()
    # and only releases while the station ran (after it, the node's command link is lost)
    t_end = float(st["t_ground"][-1]) + st_shift if st["t_ground"].size else 0.0
    rel_up = [r for r in rel_up if r[0] <= t_end]
    up = link_report(up_samples, rel_up, up_cycle, cfg.sub_s, 2, t_from_s=t_from)
    down_samples = cycle_sample_times(
        _frames(st["down_frame_t"], st["down_frame_len"], st["down_frame_bytes"], st_shift),
        _command_key(st_m),
    )
    # command releases by cycle number, complete unless the node's incomplete counter moved
    t_inc = {float(t) for t, a, b in zip(nd["t"][1:], nd["incomplete"][1:], nd["incomplete"][:-1],
                                         strict=True) if a > b}  # fmt: skip
    # R_c is NaN where the plant side has none (a simulated-Uno release its shadow did not
    # make): that cycle is left out of the end-to-end delays, taken to the scheduled releases
    rel_down = [
        (float(t) + nd_shift, int(c), float(r) + nd_shift if np.isfinite(r) else None,
         float(t) not in t_inc)
        for t, c, r in nd["releases"]
    ]  # fmt: skip
    rel_down = [r for r in rel_down if r[0] <= t_end]
    down = link_report(down_samples, rel_down, down_cycle, cfg.sub_s, 2, t_from_s=t_from)
    delays, _ = split_samples({"uplink": up, "downlink": down})
    tau_u, tau_psi = link_delays_s(cfg)
    uno = nd_m.get("uno_sim")
    traj = None
    if trajectory:
        sim = sim if sim is not None else sim_reference()
        ticks_shift = 3 if uno is not None and uno["sensors_late"] else 2  # module docstring
        traj = _trajectory(sim, nd, nd_shift, cfg.sub_s, t_end, ticks_shift)
    return {
        "formula": {"uplink_end_to_end_s": tau_psi, "downlink_end_to_end_s": tau_u},
        "delays": delays,
        "lateness": {
            "station": st_m["lateness"],
            "station_tick_cost": st_m["tick_cost"],
            "node": quantiles_s(np.asarray(nd["lateness_s"], dtype=float)),
        },
        "station": {k: st_m[k] for k in ("stop", "ticks", "late_ticks", "link", "counters")},
        "node": {k: nd_m[k] for k in ("stop", "ticks", "incomplete_command_cycles")}
        | {"board": nd_m.get("board", "host")}
        | {k: nd_m.get(k) for k in ("signed_commands", "bad_signature")}
        | ({"uno_sim": uno} if uno is not None else {}),
        "trajectory": traj,
    }


def sim_reference(seed: int = 1, duration_s: float | None = None) -> dict[str, Array]:
    """Arrays of ``wnc sim quadrotor-climb`` with β = 0 (no disturbance), written nowhere.

    Parameters
    ----------
    seed : int
        Seed of the radio networks.
    duration_s : float, optional
        Horizon after the release (default the scenario's 7 s).

    Returns
    -------
    dict
        ``t`` (s since the release) and ``x`` (plant state) on the plant grid.
    """
    import tempfile

    from scenarios import ScenarioOptions
    from scenarios.quadrotor import quadrotor_climb

    with tempfile.TemporaryDirectory() as tmp:
        opts = ScenarioOptions(seed=seed, duration_s=duration_s, write=True)
        quadrotor_climb(Path(tmp), opts, beta=(0.0, 0.0))
        with np.load(Path(tmp) / "trace.npz") as npz:
            return {
                k: np.asarray(npz[k]) for k in ("t", "x", "t_ground", "psi_r", "u_cmd", "omega")
            }


def _trajectory(
    sim: dict[str, Array],
    nd: dict[str, Array],
    shift_s: float,
    sub_s: float,
    t_end_s: float,
    ticks_shift: int = 2,
) -> Any:
    from plants.registry import get_plant

    names = get_plant("quadrotor").state_names
    t_sim, x_sim = sim["t"], sim["x"]
    t_live = np.asarray(nd["t"], dtype=float) + shift_s
    x_live = np.asarray(nd["x"], dtype=float)
    keep = (t_sim >= 0.0) & (t_sim <= min(t_sim[-1], t_live[-1], t_end_s))
    out: dict[str, Any] = {
        "window_s": [0.0, float(t_sim[keep][-1])],
        "tolerance_ticks": ticks_shift,
        "states": {},
    }
    ok = True
    xdot = np.gradient(x_sim, t_sim, axis=0)
    for i, n in enumerate(names):
        live_i = np.interp(t_sim[keep], t_live, x_live[:, i])
        err = float(np.max(np.abs(live_i - x_sim[keep, i])))
        tol = ticks_shift * sub_s * float(np.max(np.abs(xdot[keep, i])))
        out["states"][n] = {"max_abs_error": err, "tolerance": tol, "within": err <= tol}
        ok = ok and err <= tol
    out["within_tolerance"] = ok
    return out
