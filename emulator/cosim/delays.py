"""Measured delays of a co-simulation run (issue 5, item 4).

Definitions (times on the timeline; ``S_c`` = instant the transmitter sampled cycle ``c``, read
from the first frame of that cycle the node emitted, decoded with the C codec: a WNC_SLOT, a
WNC_GROUP of a grouped node, or the completion frame):

* **sample-to-release** of cycle ``c``: ``R_c − S_c`` with ``R_c`` the receiver's scheduled
  release instant (``t_release`` of ``wnc_rx``, converted from receiver ticks) — by
  ``firmware/core/wnc_rx.h`` equal to ``(n_g+1)·T_s + guard + d_floor`` (n_g slot groups;
  n_g = n_s signals in the thesis layout); and the *actual* release
  instant (the receiver's tick that released it), later by less than one tick ``T_s/r_p``;
* **end-to-end** of the reconstructed signals: with delayed quadratic interpolation the
  reconstruction passes through ``φ_c`` at ``R_{c+2}`` (local time s = 0 of the segment pushed
  at ``R_{c+2}``), so the delay of sample ``c`` is ``R_{c+2} − S_c = 3(n_g+1)T_s + guard +
  d_floor`` (ZOH: ``R_c − S_c``). All signals of a link share it (they are released together);
  it is counted only when cycles ``c … c+2`` are complete;
* **fitted delay** per signal (independent check): the shift ``d`` minimizing the RMS of
  ``φ_r(t) − φ(t − d)`` between the reconstructed signal and the true one (cubic interpolation
  of the true signal, bounded scalar search).

The plant-side node is the firmware application (it reports counters only), so on the command
link the release instant is the node tick at which its ``released`` counter moved (tick
resolution), and cycle ``k`` is the ``k``-th release after lock.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ground.protocol.core import Decoder, FrameKind

__all__ = ["cycle_sample_times", "fitted_delay_s", "link_report", "summary_stats"]

Array = NDArray[np.float64]

#: Frames of a cycle whose first one dates its sample: one signal (thesis layout), a slot group
#: (issue 16: without it a grouped cycle would be dated by its completion frame, T_s late), DONE.
_CYCLE_FRAMES = (FrameKind.SLOT, FrameKind.GROUP, FrameKind.DONE)


def cycle_sample_times(
    sent: Sequence[tuple[float, bytes]], key: bytes | None = None
) -> dict[int, float]:
    """Instant of the first frame of every cycle among the frames a transmitter emitted.

    Parameters
    ----------
    sent : sequence of (float, bytes)
        ``(t, frame)`` as handed to the radio.
    key : bytes, optional
        The link key the frames are signed with (signed commands); ``None``: unsigned frames.

    Returns
    -------
    dict
        Cycle number → instant [s] (the transmitter samples at its first frame of a cycle).
    """
    dec = Decoder(key)
    first: dict[int, float] = {}
    for t, frame in sent:
        for fr in dec.push(frame):
            if fr.kind in _CYCLE_FRAMES and fr.cycle not in first:
                first[fr.cycle] = t
    return first


def summary_stats(values: Sequence[float] | Array) -> dict[str, Any]:
    """``n``, min, max, mean, spread (max − min) and std of a sample, or ``n = 0``.

    Parameters
    ----------
    values : sequence of float or ndarray
        The sample (delays, in s; any shape, flattened).

    Returns
    -------
    dict
        ``{"n", "min_s", "max_s", "mean_s", "spread_s", "std_s"}`` (population std), or
        ``{"n": 0}`` for an empty sample.

    Examples
    --------
    >>> summary_stats([0.1, 0.3])["spread_s"]
    0.19999999999999998
    >>> summary_stats([])
    {'n': 0}
    """
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return {"n": 0}
    return {
        "n": int(v.size),
        "min_s": float(v.min()),
        "max_s": float(v.max()),
        "mean_s": float(v.mean()),
        "spread_s": float(v.max() - v.min()),
        "std_s": float(v.std()),
    }


def link_report(
    samples: dict[int, float],
    releases: Sequence[tuple[float, int, float | None, bool]],
    cycle_s: float,
    tick_s: float,
    extra_cycles: int,
    t_from_s: float = 0.0,
) -> dict[str, Any]:
    """Delay statistics of one link.

    Parameters
    ----------
    samples : dict
        Cycle → sample instant (:func:`cycle_sample_times`).
    releases : sequence of (t_actual, cycle, t_scheduled or None, complete)
        One entry per released vector.
    cycle_s : float
        Cycle length ``(n_g+1)·T_s``.
    tick_s : float
        Receiver tick ``T_s/r_p`` (the resolution of the actual release).
    extra_cycles : int
        Cycles of delay the reconstruction adds (DQI 2, ZOH 0).
    t_from_s : float
        Only releases at or after this instant (the lock has settled) are counted.

    Returns
    -------
    dict
        ``sample_to_release`` (scheduled and actual), ``end_to_end``, nominal values, incomplete
        cycles (count and fraction), whether the delay was constant (spread below one tick) and
        the raw ``samples`` (arrays).
    """
    sched: dict[int, float] = {}
    s2r_sched, s2r_actual = [], []
    complete: dict[int, bool] = {}
    n_rel = n_inc = 0
    for t_act, c, t_sched, ok in releases:
        if t_act < t_from_s:
            continue
        n_rel += 1
        n_inc += 0 if ok else 1
        complete[c] = ok
        if c not in samples:
            continue
        s2r_actual.append(t_act - samples[c])
        if t_sched is not None:
            sched[c] = t_sched
            s2r_sched.append(t_sched - samples[c])
    e2e = []
    ref = sched if sched else {c: t for t, c, _, _ in releases if t >= t_from_s}
    for c in sorted(ref):
        c_end = c + extra_cycles
        window = range(c, c_end + 1)
        if c in samples and c_end in ref and all(complete.get(k, False) for k in window):
            e2e.append(ref[c_end] - samples[c])
    nominal_e2e = (1 + extra_cycles) * cycle_s
    e2e_stats = summary_stats(e2e)
    s2r = summary_stats(s2r_sched if s2r_sched else s2r_actual)
    out = {
        "cycle_s": cycle_s,
        "nominal_sample_to_release_s": cycle_s,
        "nominal_end_to_end_s": nominal_e2e,
        "sample_to_release_scheduled": summary_stats(s2r_sched),
        "sample_to_release_actual": summary_stats(s2r_actual),
        "end_to_end": e2e_stats,
        "end_to_end_source": "scheduled release" if sched else "actual release (tick resolution)",
        "released": n_rel,
        "incomplete": n_inc,
        "incomplete_fraction": (n_inc / n_rel) if n_rel else None,
        "tick_s": tick_s,
        # raw samples (arrays; written to the trace file, not to the metrics JSON)
        "samples": {
            "sample_to_release_scheduled_s": np.asarray(s2r_sched),
            "sample_to_release_actual_s": np.asarray(s2r_actual),
            "end_to_end_s": np.asarray(e2e),
        },
    }
    if e2e_stats["n"]:
        out["constant_s"] = e2e_stats["mean_s"] - nominal_e2e
        out["constant_within_one_tick"] = bool(e2e_stats["spread_s"] < tick_s)
    if s2r["n"]:
        out["sample_to_release_constant_s"] = s2r["mean_s"] - cycle_s
    return out


def fitted_delay_s(
    t_true: Array,
    phi_true: Array,
    t_rec: Array,
    phi_rec: Array,
    lo_s: float,
    hi_s: float,
) -> float | None:
    """Delay ``d`` minimizing the RMS of ``φ_rec(t) − φ_true(t − d)`` on ``[lo_s, hi_s]``.

    Parameters
    ----------
    t_true, phi_true : ndarray
        True signal on its grid (interpolated by a cubic spline).
    t_rec, phi_rec : ndarray
        Reconstructed signal at its instants.
    lo_s, hi_s : float
        Search interval of the delay [s].

    Returns
    -------
    float or None
        The delay, or None if the true signal does not vary (the fit is meaningless).
    """
    from scipy.interpolate import CubicSpline
    from scipy.optimize import minimize_scalar

    if np.ptp(phi_true) <= 1e-9 * max(1.0, float(np.max(np.abs(phi_true)))):
        return None
    spline = CubicSpline(t_true, phi_true)
    keep = (t_rec - hi_s >= t_true[0]) & (t_rec <= t_true[-1])
    tr, pr = t_rec[keep], phi_rec[keep]
    if tr.size < 10:
        return None

    def rms(d: float) -> float:
        return float(np.sqrt(np.mean((pr - spline(tr - d)) ** 2)))

    res = minimize_scalar(rms, bounds=(lo_s, hi_s), method="bounded", options={"xatol": 1e-6})
    return float(res.x)
