"""The co-simulation timeline: plant at a fixed step, two nodes, two radio networks.

One step ``[t_j, t_j + dt)`` (``dt`` divides ``T_s / r_p``, so node ticks fall on the grid):

1. the plant-side node gets the sensor values ``ψ(x(t_j))`` (``sensors_in``) and is advanced to
   ``t_j`` (``advance``): its tick, if due, samples, emits a frame and updates the actuators;
2. the ground node is advanced to ``t_j`` (its tick: release, reconstruction, controller,
   command frame);
3. the frames both emitted are handed to their radio network (``send`` at their instant);
4. both networks run to ``t_j + dt``; each delivery at ``t_d`` advances its destination node to
   ``t_d`` (radio delivery times are continuous; nodes stamp arrivals in their own ticks) and
   hands it the bytes (``radio_in``);
5. the plant is integrated over the step (classical RK4) with the actuators held at the node's
   latest value (as PWM holds a duty cycle between ticks) and the disturbance ``ξ(t)``.

The nodes only need the :class:`ground.node.interface.PlantSideNode` interface, so the
emulated firmware (:class:`emulator.node.emulated.EmulatedNode`) and the board in the loop
(:class:`hil.board_node.BoardNode`) are interchangeable. A node output stamped before the radio's
current instant (possible only for a board, whose frames leave the UART between grid points) is
sent at the radio's current instant, i.e. at most one plant step late.

Warm-up: the timeline starts at 0 (the radio clock's origin) with the plant held at ``x0`` (a
test stand) for ``warmup_s``, so that both links lock and the reconstructors fill with
operating-point samples before the plant is released — the constant initial histories of the
thesis's simulations. Without it the plant-side node would keep the actuators at their safe values
for the first ~0.3 s. Recorded times are relative to the release (``t = timeline − warmup_s``);
node, radio and frame times stay on the timeline.
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from emulator.cosim.c_rk4 import CRk4, c_rk4_for
from emulator.radio import RadioNetwork
from ground.node.interface import NodeOutput
from ground.protocol.pacing import steps_per_tick
from plants.base import Plant

__all__ = ["GROUND_NODE", "PLANT_NODE", "Cosim", "CosimResult"]

Array = NDArray[np.float64]

#: Radio node names of the two ends.
PLANT_NODE = "plant"
GROUND_NODE = "ground"


@dataclass
class CosimResult:
    """Trajectories on the plant grid ``t >= 0`` and the raw material of the delay analysis.

    Parameters
    ----------
    t : ndarray, shape (n + 1,)
        Plant grid, in s since the release (the warm-up is not recorded).
    x : ndarray, shape (n + 1, n_x)
        Plant state at each grid instant.
    u_applied : ndarray, shape (n + 1, n_u)
        Actuator values the plant saw at each grid instant (held between node ticks).
    xi : ndarray, shape (n + 1, n_xi)
        Disturbance at each grid instant.
    uplink_sent, downlink_sent : list of (float, bytes)
        Frames as handed to the radio, with their send instants on the timeline (s, warm-up
        included), per link.
    node_ticks : list of (float, tuple of float, int, int, int)
        Plant-side node, per tick: timeline instant (s), actuator values, released-cycles
        counter, incomplete-cycles counter and the number of the cycle released last (-1 where
        the node does not report them).
    wall_s : float
        Wall-clock time of the timeline loop, in s.
    cpu_s : float
        CPU time of the loop's thread, in s (``time.thread_time``; robust to other processes
        sharing the machine, unlike ``wall_s``).
    t_release_s : float
        Timeline instant of the release (= warm-up length), in s; subtract it from node and
        frame times to compare them with ``t``.
    timing_s : dict of str to float
        Wall-clock time spent in the loop's parts, in s: ``nodes_and_sensors``,
        ``radio_and_deliveries``, ``plant_rk4``.
    """

    t: Array
    x: Array
    u_applied: Array
    xi: Array
    #: frames as sent: (t [s], bytes) per link
    uplink_sent: list[tuple[float, bytes]]
    downlink_sent: list[tuple[float, bytes]]
    #: plant-side node: (t, actuator values, released counter, incomplete counter) per tick
    node_ticks: list[tuple[float, tuple[float, ...], int, int, int]]
    #: wall-clock time of the timeline loop [s]
    wall_s: float
    #: CPU time of the loop's thread [s] (``time.thread_time``; robust to other
    #: processes sharing the machine, unlike ``wall_s``)
    cpu_s: float = 0.0
    #: timeline instant of the release (= warm-up length); subtract from node/frame times
    t_release_s: float = 0.0
    timing_s: dict[str, float] = field(default_factory=dict)


class Cosim:
    """One closed loop on one timeline (see module docstring).

    Parameters
    ----------
    plant : Plant
        Plant integrated by RK4 (nonlinear or :class:`~plants.sim_linear.LinearPlant`).
    x0 : array_like
        Initial state.
    plant_node, ground_node : object
        The two ends (``radio_in``, ``sensors_in`` for the plant side, ``advance``).
    uplink, downlink : RadioNetwork
        Networks with nodes :data:`PLANT_NODE` and :data:`GROUND_NODE`.
    dt_s : float
        Plant step; must divide the node tick ``sub_s``.
    sub_s : float
        Node tick ``T_s / r_p``.
    u_initial : array_like
        Actuator values before the node's first tick (its safe values).
    xi_fn : callable, optional
        Disturbance ``ξ(t)`` (``(n_xi,)`` or ``(1, n_xi)``), ``t`` since release; default zeros.
    xi_half_steps : array_like, optional
        Instead of ``xi_fn``: ``ξ`` at ``t = k·dt/2``, ``k = 0 … 2·n_steps`` (shape
        ``(2·n_steps + 1, n_xi)``), precomputed by the caller in one vectorized pass (saves three
        calls per step).
    c_rk4 : bool
        Integrate in C (:mod:`emulator.cosim.c_rk4`, one call per step) where the plant has a C
        right-hand side and the extension is built (default); the same bits as the Python RK4,
        which ``False`` forces.
    """

    def __init__(
        self,
        plant: Plant,
        x0: ArrayLike,
        plant_node: Any,
        ground_node: Any,
        uplink: RadioNetwork,
        downlink: RadioNetwork,
        dt_s: float,
        sub_s: float,
        u_initial: ArrayLike,
        xi_fn: Callable[[float], ArrayLike] | None = None,
        xi_half_steps: ArrayLike | None = None,
        c_rk4: bool = True,
    ) -> None:
        steps_per_tick(dt_s, sub_s, "plant step")
        self.plant = plant
        self.x0 = np.asarray(x0, dtype=float).copy()
        self.plant_node = plant_node
        self.ground_node = ground_node
        self.uplink = uplink
        self.downlink = downlink
        self.dt_s = float(dt_s)
        self.u_initial = np.asarray(u_initial, dtype=float).copy()
        n_xi = len(plant.disturbance_names)
        self._xi0 = np.zeros(n_xi)
        self.xi_fn = xi_fn
        self._xi_half = (
            None if xi_half_steps is None else np.ascontiguousarray(xi_half_steps, dtype=float)
        )
        #: the C RK4 step, or None (Python RK4)
        self.c_rk4: CRk4 | None = c_rk4_for(plant, self.x0.size) if c_rk4 else None

    def _xi(self, t: float) -> Array:
        if self._xi_half is not None:
            k = min(round(2.0 * t / self.dt_s), self._xi_half.shape[0] - 1)
            return self._xi_half[k]
        if self.xi_fn is None:
            return self._xi0
        return np.asarray(self.xi_fn(t), dtype=float).reshape(-1)

    def run(
        self,
        duration_s: float,
        warmup_s: float = 1.0,
        progress: Callable[[float], None] | None = None,
    ) -> CosimResult:
        """Run from ``-warmup_s`` to ``duration_s``.

        Parameters
        ----------
        duration_s : float
            Simulated time after the plant is released [s].
        warmup_s : float
            Locking time with the plant held at ``x0`` [s], a whole number of steps. ``xi_fn``
            is called with the time since release.
        progress : callable, optional
            Called with the simulated time about every 1 % of the run.

        Returns
        -------
        CosimResult
        """
        dt = self.dt_s
        n_warm = round(warmup_s / dt)
        n_run = round(duration_s / dt)
        f = self.plant.f
        measured = self.plant.measured
        x = self.x0.copy()
        u = self.u_initial.copy()
        pn, gn, up, down = self.plant_node, self.ground_node, self.uplink, self.downlink
        up_sent: list[tuple[float, bytes]] = []
        down_sent: list[tuple[float, bytes]] = []
        node_ticks: list[tuple[float, tuple[float, ...], int, int, int]] = []
        ts = np.empty(n_run + 1)
        xs = np.empty((n_run + 1, x.size))
        us = np.empty((n_run + 1, u.size))
        xis = np.empty((n_run + 1, self._xi0.size))
        every = max((n_warm + n_run) // 100, 1)
        perf = time.perf_counter
        t_nodes = t_radio = t_plant = 0.0

        # The release counter is not part of the node interface; the emulated firmware and the
        # board nodes (from the low byte in their STATUS frames) report it through released()
        # (or counters(), a dict: slower), polled once per tick; a node with neither: -1.
        node_released = getattr(pn, "released", None)
        if node_released is None and hasattr(pn, "counters"):

            def node_released() -> int:
                return int(pn.counters()["released"])

        # The number of the cycle released last, where the node can tell it (the emulated
        # firmware); -1 otherwise: then the k-th release is taken as cycle k - 1 (exact only
        # without resynchronizations).
        node_released_cycle = getattr(pn, "released_cycle", None)
        # Both from one read of the node's counters where it offers that (the emulated firmware).
        node_released_report = getattr(pn, "released_report", None)

        # Bound methods and constants hoisted out of the loop (attribute lookups per step are a
        # measurable share of a step that costs ~0.1 ms).
        pn_advance, pn_radio_in, pn_sensors_in = pn.advance, pn.radio_in, pn.sensors_in
        gn_advance, gn_radio_in = gn.advance, gn.radio_in
        up_send, up_advance = up.send, up.advance
        down_send, down_advance = down.send, down.advance
        up_sent_append, down_sent_append = up_sent.append, down_sent.append
        ticks_append = node_ticks.append
        xi_half = self._xi_half  # direct indexing when it covers the run (else _xi clamps)
        if xi_half is not None and xi_half.shape[0] < 2 * n_run + 1:
            xi_half = None
        xi_at = self._xi
        xi_fn = self.xi_fn
        xi_zero = self._xi0
        half_dt = 0.5 * dt
        sixth_dt = dt / 6.0
        # The C step works on x and u in place (pointers taken once) and reads the three
        # disturbance rows of the step from xi_half (rows 2i, 2i + 1, 2i + 2 are consecutive)
        # or from a scratch block filled per step.
        crk = self.c_rk4
        n_xi = self._xi0.size
        if crk is not None:
            c_step, c_rhs, c_p, n_x = crk.step, crk.rhs, crk.params, x.size
            c_buf = crk.ffi.from_buffer
            x_c, u_c = c_buf("double[]", x, require_writable=True), c_buf("double[]", u)
            xi_scratch = np.zeros((3, n_xi))
            xi_c = c_buf("double[]", xi_half if xi_half is not None else xi_scratch)

        def from_plant_node(o: NodeOutput) -> None:
            for t_f, frame in o.radio:
                now = up.now_s
                t_send = t_f if t_f > now else now  # max(t_f, now), as the radio's contract
                up_send(t_send, PLANT_NODE, GROUND_NODE, frame)
                up_sent_append((t_send, frame))
            acts = o.actuators
            if acts:
                st = o.status
                inc = st.incomplete if st is not None else -1
                if node_released_report is not None:
                    rel, cyc = node_released_report()
                else:
                    rel = node_released() if node_released is not None else -1
                    cyc = node_released_cycle() if node_released_cycle is not None else -1
                for t_a, vals in acts:
                    ticks_append((t_a, vals, rel, inc, cyc))
                u[:] = acts[-1][1]  # in place: the C step holds a pointer to u

        def from_ground(o: NodeOutput) -> None:
            for t_f, frame in o.radio:
                now = down.now_s
                t_send = t_f if t_f > now else now
                down_send(t_send, GROUND_NODE, PLANT_NODE, frame)
                down_sent_append((t_send, frame))

        # The loop allocates many small objects (frame traces, logs, tuples) and frees them by
        # reference counting; it creates no reference cycles of its own. The cyclic collector's
        # passes over the growing traces and logs cost 5-10 % of the loop's CPU time (quadrotor
        # climb, bench/cosim/bench_cosim.py), so it is paused for the loop and restored after.
        gc_was_enabled = gc.isenabled()
        gc.disable()
        cpu0 = time.thread_time()
        wall0 = perf()
        t_rel0 = n_warm * dt
        try:
            for j in range(n_warm + n_run):
                t = j * dt
                c0 = perf()
                pn_sensors_in(measured(x).tolist())
                from_plant_node(pn_advance(t))
                from_ground(gn_advance(t))
                c1 = perf()
                t_next = t + dt
                for d in up_advance(t_next):
                    from_ground(gn_advance(d.t_s))
                    gn_radio_in(d.payload)
                for d in down_advance(t_next):
                    from_plant_node(pn_advance(d.t_s))
                    pn_radio_in(d.payload)
                c2 = perf()
                if j >= n_warm:
                    i = j - n_warm
                    tr = i * dt
                    if xi_half is not None:
                        # = _xi(tr), _xi(tr + dt/2), _xi(tr + dt): indices 2i, 2i + 1, 2i + 2
                        xi0, xim, xi1 = xi_half[2 * i], xi_half[2 * i + 1], xi_half[2 * i + 2]
                    elif xi_fn is None:  # no disturbance: _xi() would return zeros thrice
                        xi0 = xim = xi1 = xi_zero
                    else:
                        xi0, xim, xi1 = xi_at(tr), xi_at(tr + half_dt), xi_at(tr + dt)
                    ts[i], xs[i], us[i], xis[i] = tr, x, u, xi0
                    rc = -1
                    if crk is not None:
                        if xi_half is not None:
                            rc = c_step(c_rhs, c_p, n_x, x_c, u_c, xi_c + 2 * i * n_xi, n_xi, dt)
                        else:
                            if xi_fn is not None:
                                xi_scratch[0], xi_scratch[1], xi_scratch[2] = xi0, xim, xi1
                            rc = c_step(c_rhs, c_p, n_x, x_c, u_c, xi_c, n_xi, dt)
                    if rc != 0:  # Python RK4: no C step, or its right-hand side refused a stage
                        k1 = f(x, u, xi0)
                        k2 = f(x + half_dt * k1, u, xim)
                        k3 = f(x + half_dt * k2, u, xim)
                        k4 = f(x + dt * k3, u, xi1)
                        x[:] = x + sixth_dt * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
                c3 = perf()
                t_nodes += c1 - c0
                t_radio += c2 - c1
                t_plant += c3 - c2
                if progress is not None and j % every == 0:
                    progress(t - t_rel0)
            ts[n_run], xs[n_run], us[n_run], xis[n_run] = n_run * dt, x, u, xi_at(n_run * dt)
            wall = perf() - wall0
            cpu = time.thread_time() - cpu0
        finally:
            if gc_was_enabled:
                gc.enable()
        return CosimResult(
            t=ts,
            x=xs,
            u_applied=us,
            xi=xis,
            uplink_sent=up_sent,
            downlink_sent=down_sent,
            node_ticks=node_ticks,
            wall_s=wall,
            cpu_s=cpu,
            t_release_s=t_rel0,
            timing_s={
                "nodes_and_sensors": t_nodes,
                "radio_and_deliveries": t_radio,
                "plant_rk4": t_plant,
            },
        )
