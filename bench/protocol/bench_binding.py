"""Benchmark of the Python binding: host ns per call through cffi, for n_s = 6, r_p = 2.

The C core's own figures (ns per tx/rx tick and per reconstruction evaluation, measured in C)
come from the core's benchmark (bench/core); this one measures what the ground station pays when
it drives the same code from Python: the raw cffi call (``lib.*``), the Pythonic wrapper
(``ground.protocol.core``; the transmitter also with one frame per call, unsigned and signed),
and one evaluation inside the C sweep loop used by
``wnc reproduce fig3.3``. Median of 7 repeats of ``timeit``. Run: ``make bench-binding`` or
``.venv/bin/python bench/protocol/bench_binding.py [--json]``.
"""

from __future__ import annotations

import json
import platform
import statistics
import sys
import timeit

import numpy as np

from ground.protocol import core
from ground.protocol.reference import Scheme, test_signal

N_S, RP, SUB = 6, 2, 5
REPEATS = 7


def _median_ns(stmt, number: int) -> float:  # type: ignore[no-untyped-def]
    return statistics.median(timeit.repeat(stmt, number=number, repeat=REPEATS)) / number * 1e9


def main() -> dict[str, float]:
    """Run the benchmark; return ns per operation by name."""
    cfg = core.LinkConfig(slot_ticks=RP * SUB, n_signals=N_S, repeats=RP)
    ffi, lib = core.ffi, core.lib
    results: dict[str, float] = {}
    clock = iter(range(10**9))
    results["baseline: Python lambda + clock (included in all rows)"] = _median_ns(
        lambda: next(clock), 20000
    )

    # Raw cffi calls (argument conversion + C call), time advancing one tick per call.
    tx = core.Transmitter(cfg)
    buf = ffi.new("uint8_t[]", core.MAX_FRAME_LEN)
    n = ffi.new("size_t *")
    sample = ffi.new("float[]", [0.5] * core.MAX_SIGNALS)
    clock = iter(range(10**9))
    results["raw wnc_tx_tick"] = _median_ns(
        lambda: lib.wnc_tx_tick(tx._tx, next(clock), sample, buf, core.MAX_FRAME_LEN, n), 20000
    )
    rx = core.Receiver(cfg)
    out = ffi.new("wnc_rx_out_t *")
    clock = iter(range(10**9))
    results["raw wnc_rx_tick"] = _median_ns(
        lambda: lib.wnc_rx_tick(rx._rx, next(clock), out), 20000
    )
    rec = core.Reconstructor(N_S, 70)
    for k in range(3):
        rec.push(70 * k, [0.1 * k] * N_S)
    vals = ffi.new("float[]", core.MAX_SIGNALS)
    results["raw wnc_recon_eval (DQI, 6 signals)"] = _median_ns(
        lambda: lib.wnc_recon_eval(rec._r, lib.WNC_RECON_DQI, 170, vals), 20000
    )

    # Wrapper calls (what ground-station code written against ground.protocol.core pays).
    tx2 = core.Transmitter(cfg)
    sample_py = [0.5] * N_S
    clock = iter(range(10**9))
    results["wrapper Transmitter.tick"] = _median_ns(
        lambda: tx2.tick(next(clock), sample_py), 20000
    )
    # One frame per call (the clock advances one sub-slot), unsigned and MAVLink 2 signed: what
    # signing the commands adds to the station's tick that sends a frame (issue 12).
    for signed in (False, True):
        tx3 = core.Transmitter(cfg)
        if signed:
            tx3.set_signing(bytes(range(32)), link_id=2, timestamp=1)
        clock = iter(range(0, 10**9, SUB))
        name = "signed (MAVLink 2)" if signed else "unsigned"
        results[f"wrapper Transmitter.tick, a frame per call, {name}"] = _median_ns(
            lambda t=tx3, c=clock: t.tick(next(c), sample_py), 20000
        )
    rx2 = core.Receiver(cfg)
    clock = iter(range(10**9))
    results["wrapper Receiver.tick"] = _median_ns(lambda: rx2.tick(next(clock)), 20000)
    results["wrapper Reconstructor.eval (DQI, 6 signals)"] = _median_ns(
        lambda: rec.eval(core.Mode.DQI, 170), 20000
    )

    # One evaluation inside the C sweep (1 signal; the loop is in C, no per-point cffi call).
    m, first = 100, -3
    grid = np.arange(0, 50_001, dtype=np.int64)
    samples = test_signal(np.arange(first, 501) * m * 1e-3)
    per_sweep = _median_ns(lambda: core.reconstruct_c(Scheme.DQI, samples, m, grid, first), 5)
    results["sweep per evaluation (DQI, 1 signal, in C)"] = per_sweep / grid.size
    return results


if __name__ == "__main__":
    res = main()
    if "--json" in sys.argv:
        print(json.dumps({"ns_per_op": res, "n_s": N_S, "r_p": RP}))
    else:
        print(
            f"Python binding, n_s={N_S}, r_p={RP}, {platform.python_implementation()} "
            f"{platform.python_version()}, median of {REPEATS} (ns per operation):"
        )
        for name, ns in res.items():
            print(f"  {name:56s} {ns:9.1f} ns")
