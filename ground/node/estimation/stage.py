"""The estimator stage of the ground node: between the release of a measured vector and its
reconstruction, one filter step per measurement cycle.

At the release of cycle ``c`` (instant ``R_c``) the stage knows

- which value slots of the cycle arrived (:meth:`ground.protocol.core.Receiver.slots_due`);
- the sampling instant ``S_c``: the plant-side node samples at its cycle start, ``R_c − C −
  guard − d_floor`` (``wnc_rx.h``), i.e. the ground tick at or before ``R_c − C − guard`` as
  long as the constant part ``d_floor`` of the delay is below one tick (the receiver's own
  condition on the jitter);
- the actuator values applied between ``S_{c−1}`` and ``S_c``
  (:class:`~ground.node.estimation.inputs.AppliedInputs`: the ground's own commands rebuilt by
  the same C reconstruction).

It predicts the filter from ``S_{c−1}`` to ``S_c`` with those inputs, updates it with the rows
that arrived (an empty cycle is a pure prediction) and hands the filtered vector to the
reconstruction, pushed at the same ``R_c`` as an unfiltered one: the estimate is the value *at
its own sampling instant*, so the loop's delay stays τ_ψ exactly. Before the first complete
vector the stage passes nothing (the ground node shows ψ̄, as without estimator). Reset rule:
after more than ``reset_cycles`` consecutive empty cycles the prediction is no longer trusted,
nothing is pushed (the reconstruction holds, as without estimator) and the filter restarts from
the next complete vector.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ground.node.estimation.filters import CycleFilter, KfFilter, UkfFilter
from ground.node.estimation.inputs import AppliedInputs
from ground.node.estimation.model import cycle_model, measurement_variance
from ground.protocol.core import LinkConfig, Receiver
from ground.protocol.node_config import NodeConfig

__all__ = ["ESTIMATORS", "EstimatorStage", "EstimatorStats", "adc_full_scale", "estimator_stage"]

Array = NDArray[np.float64]

#: Estimator kinds of the node description and the command line.
ESTIMATORS = ("none", "kf", "ukf")

#: Counts of a 10-bit ADC (``firmware/config/*.toml``: value = offset + scale · counts).
ADC_COUNTS = 1024

_TICK_MOD = 1 << 32

#: Default model error per cycle relative to full scale. In the quadrotor climb without sensor
#: noise the innovations of the linear approximant are about 3e-7 of full scale (NIS of the
#: noiseless run); 1e-5 bounds them with margin and stays far below a 1 % sensor's noise.
MODEL_ERROR_REL = 1e-5


def adc_full_scale(cfg: NodeConfig) -> Array:
    """Span of each measured signal: ADC scale × 1024 counts (unit of the signal).

    Parameters
    ----------
    cfg : NodeConfig
        Node description.

    Returns
    -------
    ndarray
        One span per measured signal (absolute value of the scale).
    """
    return np.array([abs(m.scale) * ADC_COUNTS for m in cfg.measured])


@dataclass
class EstimatorStats:
    """What the stage did (reported in the metrics), counts per released cycle.

    Parameters
    ----------
    cycles : int
        Released measurement cycles seen.
    complete, partial, empty : int
        Cycles updated with every row, with some rows, predicted only.
    pushed : int
        Filtered vectors handed to the reconstruction.
    resets : int
        Restarts (long outage, or a gap in the sampling instants).
    nis : list of float
        Normalized innovation squared of each update, with its number of rows.
    """

    cycles: int = 0
    complete: int = 0
    partial: int = 0
    empty: int = 0
    pushed: int = 0
    resets: int = 0
    nis: list[tuple[float, int]] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        """Counts and the mean NIS per row (1 for a consistent filter); no NaN."""
        rows = sum(n for _, n in self.nis)
        out: dict[str, Any] = {
            k: getattr(self, k) for k in ("cycles", "complete", "partial", "empty", "pushed")
        }
        out["resets"] = self.resets
        out["mean_nis_per_row"] = sum(v for v, _ in self.nis) / rows if rows else None
        return out


class EstimatorStage:
    """One filter on the measured-signal link of a ground node (module docstring).

    Parameters
    ----------
    kind : str
        ``"kf"`` or ``"ukf"`` (for the name in reports).
    filt : CycleFilter
        The filter (:class:`~ground.node.estimation.filters.KfFilter` or ``UkfFilter``).
    inputs : AppliedInputs
        The rebuilt actuator values.
    up : LinkConfig
        Measured-signal link (cycle length).
    n_sub : int
        Ticks per measurement cycle.
    guard_ticks : int
        Guard added to the release instants.
    reset_cycles : int
        Consecutive empty cycles after which the filter restarts.
    """

    def __init__(
        self,
        kind: str,
        filt: CycleFilter,
        inputs: AppliedInputs,
        up: LinkConfig,
        n_sub: int,
        guard_ticks: int,
        reset_cycles: int,
    ) -> None:
        self.kind = kind
        self.filter = filt
        self.inputs = inputs
        self.stats = EstimatorStats()
        self._n_psi = up.n_signals
        self._sub_ticks = up.slot_ticks // up.repeats
        self._lag0 = up.cycle_ticks + int(guard_ticks)
        self._n_sub = int(n_sub)
        self._reset_cycles = int(reset_cycles)
        self._z = np.zeros(self._n_psi)
        self._mask = -1
        self._full = (1 << self._n_psi) - 1
        self._rows = (
            [
                np.flatnonzero([(m >> i) & 1 for i in range(self._n_psi)])
                for m in range(self._full + 1)
            ]
            if self._n_psi <= 12
            else None
        )
        self._on = False
        self._anchor: tuple[int, int] | None = None
        self._k_last = 0
        self._empty_run = 0
        #: The vector to push after :meth:`released` returned True (absolute, float64).
        self.values = np.zeros(self._n_psi)

    def before_release(self, rx: Receiver, now: int) -> None:
        """Start of a ground tick: the plant's command path, then the slots of a due cycle.

        Parameters
        ----------
        rx : Receiver
            The ground node's measured-signal receiver (not yet ticked at ``now``).
        now : int
            Tick instant [ticks].
        """
        self.inputs.tick(now)
        self._mask = rx.slots_due(now, self._z)

    def _rows_of(self, mask: int) -> NDArray[np.intp]:
        if self._rows is not None:
            return self._rows[mask]
        return np.flatnonzero([(mask >> i) & 1 for i in range(self._n_psi)])

    def _sample_tick(self, now: int, cycle: int, t_release: int) -> int:
        """Index of the ground tick at which cycle ``cycle`` was sampled.

        From the release instant, ``R_c − C − guard`` rounded down to the tick grid; the
        receiver's lock moves ``R_c`` when a burst of late copies fills its window, the
        transmitter's cycle clock does not, so once anchored the instant follows the cycle
        number (re-anchored when the two disagree by half a cycle: a transmitter restart).
        """
        lag = ((now - t_release) % _TICK_MOD) + self._lag0
        k_rel = self.inputs.ticks_recorded - 1 - -(-lag // self._sub_ticks)
        if self._anchor is not None:
            c0, k0 = self._anchor
            k_cyc = k0 + ((cycle - c0) % _TICK_MOD) * self._n_sub
            if abs(k_cyc - k_rel) <= self._n_sub // 2:
                return k_cyc
        self._anchor = (cycle, k_rel)
        return k_rel

    def released(self, now: int, cycle: int, t_release: int, flags: int) -> bool:
        """A cycle was released at ``now`` (scheduled ``t_release``): run one filter step.

        Parameters
        ----------
        now : int
            Tick instant [ticks].
        cycle : int
            The released cycle's number (the transmitter's cycle counter).
        t_release : int
            Scheduled release instant ``R_c`` [ticks].
        flags : int
            ``WNC_RX_FLAG_*`` of the release.

        Returns
        -------
        bool
            True if :attr:`values` (the filtered vector at the cycle's sampling instant) is to
            be pushed into the reconstruction at ``t_release``.
        """
        st = self.stats
        st.cycles += 1
        mask = max(self._mask, 0)
        k_s = self._sample_tick(now, cycle, t_release)
        complete = mask == self._full
        if not self._on:
            return self._start(k_s) if complete and k_s >= 0 else False
        n = k_s - self._k_last
        u = self.inputs.window(self._k_last, n) if n > 0 and n % self._n_sub == 0 else None
        if u is None:
            st.resets += 1
            self._on = False
            return self._start(k_s) if complete and k_s >= 0 else False
        filt = self.filter
        for j in range(0, n, self._n_sub):
            filt.predict(u[j : j + self._n_sub])
        self._k_last = k_s
        if mask:
            rows = self._rows_of(mask)
            filt.update(self._z, rows)
            st.nis.append((filt.nis, int(rows.size)))
            self._empty_run = 0
            if complete:
                st.complete += 1
            else:
                st.partial += 1
        else:
            st.empty += 1
            self._empty_run += 1
            if self._empty_run > self._reset_cycles:
                st.resets += 1
                self._on = False
                return False
        self.values = filt.psi
        st.pushed += 1
        return True

    def idle(self, max_ticks: int = 2) -> int:
        """Work between ticks: propagate the filter ahead towards the next release.

        Runs up to ``max_ticks`` ticks of the next cycle's propagation with the applied values
        already known (the first call after a step also draws the sigma points and counts as
        one), for a filter that stages it (:attr:`CycleFilter.stages`; the UKF). The next
        :meth:`released` then integrates only the rest: the estimate is the same with or without
        these calls, only the work moves off the release tick.

        Parameters
        ----------
        max_ticks : int
            Most units of work (ticks, or the sigma-point draw) in this call.

        Returns
        -------
        int
            Units done (0: nothing to do).
        """
        filt = self.filter
        if not (self._on and filt.stages):
            return 0
        done = 0
        while done < max_ticks:
            n = filt.staged_ticks
            if n is None:
                filt.stage_tick(None)
            else:
                if n >= self._n_sub:
                    break
                u = self.inputs.window(self._k_last + n, 1)
                if u is None:
                    break
                filt.stage_tick(u[0])
            done += 1
        return done

    def _start(self, k_s: int) -> bool:
        self.filter.init(self._z)
        self._on = True
        self._k_last = k_s
        self._empty_run = 0
        self.stats.complete += 1
        self.stats.pushed += 1
        self.values = self.filter.psi
        return True

    def sent(self, now: int, frame: bytes | None) -> None:
        """The command frame the ground node sent at ``now`` (if any).

        Parameters
        ----------
        now : int
            Tick instant [ticks].
        frame : bytes or None
            The frame, or None if this tick sent none.
        """
        if frame is not None:
            self.inputs.sent(now, frame)


def estimator_stage(
    kind: str,
    cfg: NodeConfig,
    lm: Any,
    *,
    xi_bound: ArrayLike,
    plant: Any | None = None,
    sigma: ArrayLike | None = None,
    quant_step: ArrayLike | None = None,
    floor_ticks: int = 0,
    reset_cycles: int = 5,
    model_error_rel: float = MODEL_ERROR_REL,
) -> EstimatorStage | None:
    """Build the stage of ``kind`` for a loop (``"none"``: None, the ground node as today).

    Parameters
    ----------
    kind : str
        One of :data:`ESTIMATORS`.
    cfg : NodeConfig
        Node description (timing, command ranges; sensor σ and quantization step per signal
        unless given).
    lm : LinearModel
        Linear approximant at the trim (``A, B, Q, L`` and its operating point ``op``).
    xi_bound : array_like
        Bound of each disturbance channel (the process-noise model), in its unit.
    plant : Plant, optional
        The nonlinear plant (``f``, ``measured``), required for ``"ukf"``.
    sigma, quant_step : array_like, optional
        Sensor noise σ and quantization step per measured signal (default: the node
        description's ``sigma`` and ``quant_step``).
    floor_ticks : int
        Constant part of the command link's one-way delay, in ticks (see
        :class:`~ground.node.estimation.inputs.AppliedInputs`).
    reset_cycles : int
        Consecutive empty cycles after which the filter restarts (>= 0).
    model_error_rel : float
        Model-error standard deviation per cycle, relative to each signal's full scale
        (:data:`MODEL_ERROR_REL`; ``model_var`` of
        :func:`~ground.node.estimation.model.cycle_model`).

    Returns
    -------
    EstimatorStage or None

    Raises
    ------
    ValueError
        For an unknown kind, ``"ukf"`` without a plant, or a negative ``reset_cycles``.
    """
    from ground.node.ground_node import link_configs

    if kind not in ESTIMATORS:
        raise ValueError(f"estimator must be one of {', '.join(ESTIMATORS)}, not {kind!r}")
    if kind == "none":
        return None
    if kind == "ukf" and plant is None:
        raise ValueError("the ukf estimator needs the nonlinear plant")
    if reset_cycles < 0:
        raise ValueError("reset_cycles must be >= 0")
    up, down = link_configs(cfg)
    sub_ticks = up.slot_ticks // up.repeats
    n_sub = up.cycle_ticks // sub_ticks
    sig = [m.sigma for m in cfg.measured] if sigma is None else sigma
    qs = [m.quant_step for m in cfg.measured] if quant_step is None else quant_step
    fs = adc_full_scale(cfg)
    var = measurement_variance(sig, qs, fs)
    model = cycle_model(
        lm.A, lm.B, lm.Q, lm.L, cfg.sub_s, n_sub, xi_bound, var, (model_error_rel * fs) ** 2
    )
    op = lm.op
    filt: CycleFilter
    if kind == "kf":
        filt = KfFilter(model, op.x, op.u, op.psi)
    else:
        assert plant is not None  # checked above
        filt = UkfFilter(model, plant.f, plant.measured, op.x, op.u, op.xi, op.psi)
    inputs = AppliedInputs(cfg, down, floor_ticks, history=4 * n_sub)
    guard = round(cfg.guard_s * cfg.tick_hz)
    return EstimatorStage(kind, filt, inputs, up, n_sub, guard, reset_cycles)
