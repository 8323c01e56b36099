"""Flat cycle profile of a firmware image in simavr: where the CPU time of a tick goes.

The image runs in the benchmark loop of :mod:`hil.bench_run` (as for :mod:`hil.tick_cost`);
after the warm-up, every simulated step charges its work cycles to the flash address it started
at, and the addresses are grouped by the ELF's function symbols (``avr-nm``). Cycles asleep are
left out, so the shares are of the awake cycles, interrupt handlers included, plus one row for
the interrupt response the simulator does not charge (4 cycles per entry, 4 more from sleep).
With link-time optimisation most static functions are inlined into their callers, so a row is
a function *as linked* (``main`` holds the inlined tick work); the soft-float and libc helpers
keep their own rows.

``python -m hil.profile [--board uno] [--plant bench6x3] [--real] [--seconds 3] [--top 25]``
"""

from __future__ import annotations

import argparse
import json
import subprocess
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from hil.bench_run import run_bench

#: Row of the interrupt response cycles (not simulated; see
#: :attr:`hil.bench_run.BenchRun.irq_response_cycles`).
IRQ_RESPONSE_ROW = "(interrupt response)"

__all__ = ["IRQ_RESPONSE_ROW", "Profile", "ProfileRow", "function_symbols", "measure_profile"]


@dataclass(frozen=True)
class ProfileRow:
    """Cycles charged to one function of the image.

    Parameters
    ----------
    name : str
        Symbol name (``"?"`` for addresses outside every sized symbol).
    cycles : int
        Awake cycles spent in it over the measured span.
    share_pct : float
        ``cycles`` over all awake cycles, in percent.
    per_tick : float
        ``cycles`` per tick period T_s / r_p.
    """

    name: str
    cycles: int
    share_pct: float
    per_tick: float


@dataclass(frozen=True)
class Profile:
    """A flat profile of one image over a span of ticks.

    Parameters
    ----------
    image : str
        Image name (the ELF's stem).
    ticks : float
        Measured span in tick periods.
    awake_cycles_per_tick : float
        Awake cycles (instructions and interrupt entries, not sleep) per tick period.
    cpu_load_pct : float
        Awake cycles over all cycles of the span, in percent (interrupt handlers included).
    rows : list of ProfileRow
        Functions by decreasing cycles.
    """

    image: str
    ticks: float
    awake_cycles_per_tick: float
    cpu_load_pct: float
    rows: list[ProfileRow]


def function_symbols(elf: Path) -> list[tuple[int, int, str]]:
    """Sized text symbols of an AVR ELF as ``(byte address, size, name)``, by address.

    Parameters
    ----------
    elf : pathlib.Path
        Firmware image.

    Returns
    -------
    list of tuple

    Raises
    ------
    FileNotFoundError
        If ``avr-nm`` is not installed (``make setup``).
    """
    out = subprocess.run(["avr-nm", "-S", "-n", "--defined-only", str(elf)],
                         check=True, capture_output=True, text=True).stdout  # fmt: skip
    syms = []
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[2] in "tTwW":
            syms.append((int(parts[0], 16), int(parts[1], 16), parts[3]))
    return syms


def measure_profile(board: str = "uno", plant: str = "bench6x3", seconds: float = 3.0,
                    hil: bool = True, warmup_s: float = 1.0) -> Profile:  # fmt: skip
    """Run the image in the ideal loop and profile it after ``warmup_s``.

    Parameters
    ----------
    board : str
        Board name (``"uno"`` or ``"mega2560"``).
    plant : str
        Node config name (``firmware/config/<plant>.toml``) the image was built for.
    seconds : float
        Simulated run time, in s (must exceed ``warmup_s``).
    hil : bool
        Profile the board-in-the-loop image rather than the real-hardware one.
    warmup_s : float
        Simulated time left out at the start, in s (link lock, recovery from the safe state).

    Returns
    -------
    Profile

    Raises
    ------
    ValueError
        If ``seconds <= warmup_s``.
    FileNotFoundError
        If the image, the simavr library or the AVR binutils are missing.
    """
    run = run_bench(board, plant, seconds, hil, warmup_s, profile=True)
    hist = run.node.board.profile().astype(np.int64)[:-1]  # the last entry: cycles asleep
    awake = int(hist.sum())
    span = run.span_cycles
    ticks = span / (run.cfg.sub_s * run.node.board.freq_hz)
    elf = run.elf
    rows: dict[str, int] = {}
    covered = np.zeros(hist.size, dtype=bool)
    syms = function_symbols(elf)
    # Some libm assembly routines declare sizes that run into the next function (__mulsf3x over
    # memcpy): a symbol ends at the next sized symbol at the latest.
    starts = [a for a, _, _ in syms]
    for j, (addr, size, name) in enumerate(syms):
        end = addr + size
        nxt = next((a for a in starts[j + 1 :] if a > addr), end)
        lo, hi = addr // 2, min((min(end, nxt) + 1) // 2, hist.size)
        if lo >= hi or covered[lo:hi].all():
            continue
        c = int(hist[lo:hi][~covered[lo:hi]].sum())
        covered[lo:hi] = True
        if c:
            rows[name] = rows.get(name, 0) + c
    rest = int(hist[~covered].sum())
    if rest:
        rows["?"] = rest
    # The interrupt response (push PC, jump to the vector; longer from sleep) takes cycles on
    # the part that simavr does not charge to any address: its own row, from the datasheet.
    response = run.irq_response_cycles
    if response:
        rows[IRQ_RESPONSE_ROW] = response
        awake += response
    ordered = sorted(rows.items(), key=lambda kv: -kv[1])
    return Profile(
        image=elf.stem,
        ticks=ticks,
        awake_cycles_per_tick=awake / ticks,
        cpu_load_pct=100.0 * awake / span,
        rows=[ProfileRow(n, c, 100.0 * c / awake, c / ticks) for n, c in ordered],
    )


def main(argv: list[str] | None = None) -> None:
    """Command line: print the flat profile of one image.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name (``sys.argv[1:]`` when ``None``).
    """
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--board", default="uno", choices=["uno", "mega2560"])
    ap.add_argument("--plant", default="bench6x3")
    ap.add_argument("--real", action="store_true", help="the real-hardware image (ADC, PWM)")
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--top", type=int, default=25)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    prof = measure_profile(args.board, args.plant, args.seconds, hil=not args.real)
    if args.json:
        print(json.dumps(asdict(prof), indent=2))
        return
    print(f"{prof.image}: {prof.awake_cycles_per_tick:.0f} awake cycles per tick "
          f"({prof.cpu_load_pct:.1f} % CPU, interrupts included) "
          f"over {prof.ticks:.0f} ticks")  # fmt: skip
    print(f"{'function':32s} {'cycles/tick':>12s} {'share %':>8s}")
    for r in prof.rows[: args.top]:
        print(f"{r.name:32s} {r.per_tick:12.0f} {r.share_pct:8.1f}")


if __name__ == "__main__":
    main()
