"""The load case the firmware's CPU budget is measured on, run on a simulated board.

One image in the ideal loop (:mod:`emulator.node.ideal_loop`: uplink and downlink frames every
T_s / r_p) with the commands of :func:`bench_command`; the statistics start after a warm-up
(receiver lock, recovery from the safe state), marked by :class:`WarmupMark`. Shared by
:mod:`hil.tick_cost` (cycles per tick, CPU load) and :mod:`hil.profile` (where the cycles go).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from emulator.node.ideal_loop import run_loop
from ground.node.interface import NodeOutput
from ground.protocol.node_config import NodeConfig, load_node_config
from hil.board_node import BoardNode, firmware_elf

__all__ = [
    "IRQ_RESPONSE_CYCLES",
    "IRQ_WAKEUP_CYCLES",
    "BenchRun",
    "WarmupMark",
    "bench_command",
    "run_bench",
]

#: Interrupt response of the AVR core (push PC, jump to the vector table), in cycles; the
#: datasheets' minimum (section "Interrupt Response Time" of the ATmega328P and ATmega2560
#: datasheets).
IRQ_RESPONSE_CYCLES = 4
#: Extra response when the interrupt wakes the MCU from sleep, in cycles (same section).
IRQ_WAKEUP_CYCLES = 4


def bench_command(cfg: NodeConfig) -> Callable[[float], list[float]]:
    """Commands the ground sends in a benchmark run: one sinusoid per command.

    Amplitude 80 % of the half range around the centre of ``[min, max]``, frequencies 0.7, 0.9,
    1.27 ... Hz: the commands never saturate, and their samples have non-zero first and second
    differences, so every multiply of the reconstruction does full work (a ramp, whose second
    difference is exactly 0, lets the soft-float multiply take its zero shortcut).

    Parameters
    ----------
    cfg : NodeConfig
        The node description (command ranges).

    Returns
    -------
    callable
        ``command(t_s) -> list`` of the command values at ``t_s``.
    """
    mid = np.array([(c.min + c.max) / 2 for c in cfg.commands])
    amp = np.array([0.4 * (c.max - c.min) for c in cfg.commands])
    freq_hz = 0.7 + 0.2 * np.arange(len(cfg.commands)) ** 1.5
    return lambda t: list(mid + amp * np.sin(2 * np.pi * freq_hz * t + 0.3))


class WarmupMark:
    """A node wrapper that notes the board's counters when the loop passes ``t0_s``.

    Parameters
    ----------
    node : BoardNode
        The node under test.
    t0_s : float
        End of the warm-up, in s of simulated time.
    profile : bool
        Also start the board's flat cycle profile at ``t0_s``.
    """

    def __init__(self, node: BoardNode, t0_s: float, profile: bool = False) -> None:
        self._node = node
        self._t0_s = t0_s
        self._profile = profile
        self.cycle: int | None = None
        """Board cycle at the end of the warm-up (``None`` before)."""
        self.sleep_cycles: int | None = None
        """Board cycles asleep at the end of the warm-up (``None`` before)."""
        self.irq_entries: tuple[int, int] | None = None
        """Interrupt entries (all, from sleep) at the end of the warm-up (``None`` before)."""

    def __getattr__(self, name: str) -> object:
        return getattr(self._node, name)

    @property
    def time_s(self) -> float:
        """The node's current instant, in s."""
        return self._node.time_s

    def radio_in(self, frame: bytes) -> None:
        """Pass radio bytes to the node.

        Parameters
        ----------
        frame : bytes
            Bytes arriving now.
        """
        self._node.radio_in(frame)

    def sensors_in(self, values: list[float] | tuple[float, ...]) -> None:
        """Pass sensor values to the node.

        Parameters
        ----------
        values : sequence of float
            One value per measured signal.
        """
        self._node.sensors_in(values)

    def advance(self, t_s: float) -> NodeOutput:
        """Advance the node to ``t_s`` (see :class:`~ground.node.interface.PlantSideNode`)."""
        if self.cycle is None and t_s >= self._t0_s:
            out = self._node.advance(self._t0_s)
            board = self._node.board
            if self._profile:
                board.profile_start()
            self.cycle, self.sleep_cycles = board.cycle, board.sleep_cycles
            self.irq_entries = board.irq_entries
            if t_s > self._t0_s:  # the rest of the step, after the mark: one output for both
                rest = self._node.advance(t_s)
                out.radio += rest.radio
                out.actuators += rest.actuators
                out.status = rest.status if rest.status is not None else out.status
            return out
        return self._node.advance(t_s)


@dataclass(frozen=True)
class BenchRun:
    """A finished benchmark run.

    Parameters
    ----------
    cfg : NodeConfig
        The node description.
    elf : pathlib.Path
        The image that ran.
    node : BoardNode
        The node (its board holds the pin edges and the profile).
    start_cycle, start_sleep_cycles : int
        Board cycle and cycles asleep at the end of the warm-up.
    start_irq_entries : tuple of int
        Interrupt entries (all, from sleep) at the end of the warm-up.
    """

    cfg: NodeConfig
    elf: Path
    node: BoardNode
    start_cycle: int
    start_sleep_cycles: int
    start_irq_entries: tuple[int, int]

    @property
    def span_cycles(self) -> int:
        """Cycles from the end of the warm-up to the end of the run."""
        return self.node.board.cycle - self.start_cycle

    @property
    def irq_entries(self) -> tuple[int, int]:
        """Interrupt entries after the warm-up: all of them, and those that woke the MCU."""
        n, w = self.node.board.irq_entries
        return n - self.start_irq_entries[0], w - self.start_irq_entries[1]

    @property
    def irq_response_cycles(self) -> int:
        """Cycles the part spends entering interrupts after the warm-up, which simavr does not
        charge: 4 per entry and 4 more per wake-up from sleep (ATmega328P/2560 datasheets,
        "Interrupt Response Time"; idle sleep has no start-up time)."""
        n, w = self.irq_entries
        return IRQ_RESPONSE_CYCLES * n + IRQ_WAKEUP_CYCLES * w

    @property
    def cpu_load_pct(self) -> float:
        """Cycles awake over all cycles after the warm-up, in percent: interrupt handlers
        included, and the interrupt response the simulator leaves out
        (:attr:`irq_response_cycles`, taken from the sleep)."""
        asleep = self.node.board.sleep_cycles - self.start_sleep_cycles
        return 100.0 * (self.span_cycles - asleep + self.irq_response_cycles) / self.span_cycles


def run_bench(board: str, plant: str, seconds: float, hil: bool, warmup_s: float,
              watch: Sequence[tuple[str, int]] = (),
              profile: bool = False) -> BenchRun:  # fmt: skip
    """Run one image in the benchmark loop.

    Parameters
    ----------
    board : str
        Board name (``"uno"`` or ``"mega2560"``).
    plant : str
        Node config name (``firmware/config/<plant>.toml``) the image was built for.
    seconds : float
        Simulated run time, in s (must exceed ``warmup_s``).
    hil : bool
        Run the board-in-the-loop image (sensor frames over the bench link) rather than the
        real-hardware one (which reads its ADCs).
    warmup_s : float
        Simulated time at the start left out of the statistics, in s.
    watch : list of (str, int)
        Pins ``(port, bit)`` whose edges the board records (indices in this order).
    profile : bool
        Profile the cycles after the warm-up (:meth:`hil.avr_board.AvrBoard.profile`).

    Returns
    -------
    BenchRun

    Raises
    ------
    ValueError
        If ``seconds <= warmup_s``.
    FileNotFoundError
        If the image or the simavr library has not been built (``make firmware-app``,
        ``make hil-tools``).
    """
    if seconds <= warmup_s:
        raise ValueError(f"seconds ({seconds}) must exceed warmup_s ({warmup_s})")
    cfg = load_node_config(plant)
    elf = firmware_elf(board, plant, hil=hil)
    node = BoardNode(cfg, board, elf)
    for port, bit in watch:
        node.board.watch_pin(port, bit)
    mark = WarmupMark(node, warmup_s, profile=profile)
    # A real image reads its ADCs; only the board-in-the-loop image gets sensor frames.
    run_loop(mark, cfg, seconds, bench_command(cfg), sensors=hil)
    assert mark.cycle is not None and mark.sleep_cycles is not None  # seconds > warmup_s
    assert mark.irq_entries is not None
    return BenchRun(cfg, elf, node, mark.cycle, mark.sleep_cycles, mark.irq_entries)
