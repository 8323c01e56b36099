"""Cycles per tick and CPU load of a firmware image, measured in simavr.

The image runs in the benchmark loop of :mod:`hil.bench_run` (ideal loop, frames every
T_s / r_p both ways, sinusoidal commands inside their ranges) on the simulated board. Two
measures of the time the CPU works:

- the CPU load: cycles not spent asleep over all cycles after the warm-up, counted by the
  harness at every simulated step; interrupt handlers are work, wherever they run, and so is
  the interrupt response (4 cycles per entry, 4 more from sleep), which simavr does not charge
  and :mod:`hil.bench_run` adds from the count of entries;
- the main-loop load: the duty of the firmware's awake pin, high except while ``bsp_idle``
  sleeps (``firmware/avr/bsp_avr.c``); interrupt handlers that wake the CPU only to let it
  sleep again (a UART byte inside a frame) are not in it.

The tick work (cycles per tick) is the time the debug pin is high: from the tick to the end of
its work, with the ADC conversions of a cycle start, during which the CPU sleeps, included.

``python -m hil.tick_cost [--board uno] [--config bench6x3] [--seconds 3] [--json]``
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict, dataclass
from typing import NoReturn

import numpy as np

from ground.protocol.node_config import CONFIG_DIR
from hil.bench_run import run_bench

__all__ = ["TickCost", "measure"]

_PINS = {"uno": {"debug": ("B", 5), "awake": ("B", 4)},
         "mega2560": {"debug": ("B", 6), "awake": ("B", 5)}}  # fmt: skip


@dataclass(frozen=True)
class TickCost:
    """Tick work in CPU cycles and the CPU load, for one image.

    Parameters
    ----------
    image : str
        Image name (the ELF's stem, ``"uno-bench6x3-hil"``).
    ticks : int
        Number of ticks measured (debug-pin high phases after the warm-up).
    median_cycles, p99_cycles : float
        Median and 99th percentile of the tick work, in CPU cycles.
    max_cycles : int
        Longest tick work, in CPU cycles.
    tick_period_cycles : int
        Tick period T_s / r_p, in CPU cycles.
    cpu_load_pct : float
        Cycles awake (not asleep) over all cycles after the warm-up, in percent: the CPU load,
        interrupt handlers included.
    main_loop_load_pct : float
        Duty of the awake pin over the same span, in percent (interrupt handlers that run while
        the main loop sleeps not counted).
    worst_tick_pct : float
        ``max_cycles`` as a percentage of ``tick_period_cycles``.
    """

    image: str
    ticks: int
    median_cycles: float
    p99_cycles: float
    max_cycles: int
    tick_period_cycles: int
    cpu_load_pct: float
    main_loop_load_pct: float
    worst_tick_pct: float


def _high_durations(edges: list[tuple[int, int]]) -> np.ndarray:
    """Lengths in cycles of the high phases of a pin from its (cycle, level) edges."""
    rises = [c for c, lvl in edges if lvl == 1]
    falls = [c for c, lvl in edges if lvl == 0]
    out = []
    j = 0
    for r in rises:
        while j < len(falls) and falls[j] <= r:
            j += 1
        if j < len(falls):
            out.append(falls[j] - r)
    return np.array(out, dtype=np.int64)


def measure(board: str = "uno", plant: str = "bench6x3", seconds: float = 3.0,
            hil: bool = True, warmup_s: float = 1.0) -> TickCost:  # fmt: skip
    """Run the image for ``seconds`` and measure its ticks after ``warmup_s`` (lock, recovery).

    Parameters
    ----------
    board : str
        Board name (``"uno"`` or ``"mega2560"``).
    plant : str
        Node config name (``firmware/config/<plant>.toml``) the image was built for.
    seconds : float
        Simulated run time, in s.
    hil : bool
        Measure the board-in-the-loop image (sensor frames over the bench link) rather than
        the real-hardware one (which reads its ADCs).
    warmup_s : float
        Simulated time at the start left out of the statistics, in s (link lock, recovery).

    Returns
    -------
    TickCost

    Raises
    ------
    FileNotFoundError
        If the image or the simavr library has not been built (``make firmware-app``,
        ``make hil-tools``).
    """
    pins = _PINS[board]
    run = run_bench(board, plant, seconds, hil, warmup_s, watch=[pins["debug"], pins["awake"]])
    edges = [e for e in run.node.board.pin_edges() if e.cycle >= run.start_cycle]
    tick = _high_durations([(e.cycle, e.level) for e in edges if e.pin == 0])
    awake = _high_durations([(e.cycle, e.level) for e in edges if e.pin == 1])
    span = run.span_cycles  # the same span as the CPU load
    period = round(run.cfg.sub_s * run.node.board.freq_hz)
    return TickCost(
        image=run.elf.stem,
        ticks=int(tick.size),
        median_cycles=float(np.median(tick)),
        p99_cycles=float(np.percentile(tick, 99)),
        max_cycles=int(tick.max()),
        tick_period_cycles=period,
        cpu_load_pct=run.cpu_load_pct,
        main_loop_load_pct=100.0 * float(awake.sum()) / span,
        worst_tick_pct=100.0 * int(tick.max()) / period,
    )


def _summary(board: str, config: str, real: TickCost, images: list[TickCost]) -> dict:
    """The ``--json`` object: the real image's figures first, every image measured after."""
    return {
        "board": board,
        "config": config,
        "image": real.image,
        "cpu_load_pct": real.cpu_load_pct,
        "tick_cycles_median": real.median_cycles,
        "tick_cycles_p99": real.p99_cycles,
        "tick_cycles_max": real.max_cycles,
        "tick_period_cycles": real.tick_period_cycles,
        "main_loop_load_pct": real.main_loop_load_pct,
        "images": [asdict(r) for r in images],
    }


def _fail(message: str, code: int) -> NoReturn:
    print(f"error: {message}", file=sys.stderr)
    raise SystemExit(code)


def main(argv: list[str] | None = None) -> None:
    """Command line: print the tick cost of one or more images.

    ``--json`` prints one object (strict JSON): the real image's ``cpu_load_pct``,
    ``tick_cycles_median``, ``tick_cycles_max`` (and p99, period, main-loop load) of the first
    board, and under ``images`` every image measured (real and HIL, per board).

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name (``sys.argv[1:]`` when ``None``).
    """
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--board", action="append", choices=sorted(_PINS))
    ap.add_argument("--config", "--plant", dest="config", default="bench6x3",
                    help="node description firmware/config/NAME.toml the images were built for")
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if not (CONFIG_DIR / f"{args.config}.toml").is_file():
        names = ", ".join(sorted(p.stem for p in CONFIG_DIR.glob("*.toml")))
        _fail(f"--config must name a node description in firmware/config ({names})", 2)
    if not 1.5 <= args.seconds <= 600.0:  # the 1 s warm-up is left out of the statistics
        _fail("--seconds must be in 1.5..600", 2)
    boards = args.board or ["uno", "mega2560"]
    try:
        results = [measure(b, args.config, args.seconds, hil) for b in boards
                   for hil in (False, True)]  # fmt: skip
    except FileNotFoundError as exc:
        _fail(f"{exc} (build the images with `make firmware-app`, simavr with `make hil-tools`)", 1)
    if args.json:
        print(json.dumps(_summary(boards[0], args.config, results[0], results), indent=2,
                         allow_nan=False))  # fmt: skip
        return
    print(f"tick cost in simavr ({args.seconds:.0f} s of the ideal loop, T_s/r_p tick)")
    print(
        "cycles: tick work (debug pin); cpu%: awake cycles incl. interrupts; "
        "main%: awake pin; worst%: longest tick work over the period"
    )
    print(f"{'image':28} {'ticks':>6} {'median':>8} {'p99':>8} {'max':>7} {'period':>8} "
          f"{'cpu%':>6} {'main%':>6} {'worst%':>7}")  # fmt: skip
    for r in results:
        print(f"{r.image:28} {r.ticks:6d} {r.median_cycles:8.0f} {r.p99_cycles:8.0f} "
              f"{r.max_cycles:7d} {r.tick_period_cycles:8d} {r.cpu_load_pct:6.2f} "
              f"{r.main_loop_load_pct:6.2f} {r.worst_tick_pct:7.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
