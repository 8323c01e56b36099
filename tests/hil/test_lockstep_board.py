"""The lockstep board harness (hil/simavr/wnc_hil.c) with two small test firmwares.

Checks what the board-in-the-loop relies on: bytes cross the UART at the simulated baud rate,
nothing happens between host calls, runs are reproducible to the cycle, pin edges are stamped;
and what the CPU-load figures rely on: cycles asleep, interrupt entries and the profile.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hil.avr_board import AvrBoard
from hil.profile import function_symbols

ECHO = Path(__file__).resolve().parents[2] / "build" / "hil" / "echo_atmega328p.elf"
F_CPU_HZ = 16_000_000
BAUD = 250_000
CYCLES_PER_BIT = F_CPU_HZ // BAUD
# A real 8N1 byte is 10 bits; simavr 1.6's UART model spends 11 bit times per byte (measured;
# it also ignores U2X, which is why the firmware runs the UART without it).
CYCLES_PER_BYTE = 11 * CYCLES_PER_BIT


def _exchange(payload: bytes) -> tuple[bytes, np.ndarray, list[int]]:
    board = AvrBoard(ECHO, "atmega328p", F_CPU_HZ)
    board.watch_pin("B", 5)
    board.run_until(0.001)  # firmware initialises its UART and PB5
    board.pin_edges()  # drop the edge of the DDR set-up
    board.uart_send(payload)
    board.run_until(0.001 + 3 * len(payload) * CYCLES_PER_BYTE / F_CPU_HZ)
    data, cycles = board.uart_recv()
    return data, cycles, [e.cycle for e in board.pin_edges()]


def test_echo_through_uart_in_lockstep() -> None:
    payload = bytes(range(40))
    data, cycles, edges = _exchange(payload)
    assert data == bytes(b + 1 for b in payload)
    gaps = np.diff(cycles.astype(np.int64))
    # Back-to-back bytes leave the UART one frame time apart (simavr's UART model), never
    # faster than a real 10-bit frame.
    assert np.all(gaps >= 10 * CYCLES_PER_BIT), gaps
    assert np.all(np.abs(gaps - CYCLES_PER_BYTE) <= CYCLES_PER_BIT), gaps
    assert len(edges) == 2 * len(payload)  # one high and one low edge per handled byte


def test_runs_are_reproducible_to_the_cycle() -> None:
    a = _exchange(b"lockstep")
    b = _exchange(b"lockstep")
    assert a[0] == b[0]
    assert np.array_equal(a[1], b[1])
    assert a[2] == b[2]


def test_nothing_runs_between_calls() -> None:
    board = AvrBoard(ECHO, "atmega328p", F_CPU_HZ)
    board.run_until(0.002)
    before = board.cycle
    board.uart_send(b"x")
    assert board.cycle == before
    assert board.uart_recv()[0] == b""


DUTY = ECHO.with_name("duty_atmega328p.elf")
DUTY_PERIOD, DUTY_WORK = 16_000, 4_000  # cycles, as in tests/hil/apps/duty.c


def test_sleep_accounting_gives_the_known_load() -> None:
    # The duty application works exactly DUTY_WORK cycles per DUTY_PERIOD (pin high) and sleeps
    # otherwise; around the work come the timer interrupt (vector jump, handler, reti) and the
    # loop around the sleep and the delay: 57 cycles with avr-gcc 5.4 -Os, counted instruction
    # by instruction from its disassembly (simavr charges no interrupt response). Counting a
    # sleep as work would add ~12 000 per period; losing work would go below 0.
    board = AvrBoard(DUTY, "atmega328p", F_CPU_HZ)
    board.watch_pin("B", 5)
    board.run_until(0.002)  # set-up, first periods
    c0, s0, (n0, w0) = board.cycle, board.sleep_cycles, board.irq_entries
    board.profile_start()
    board.pin_edges()
    board.run_until(0.102)  # 100 periods
    span = board.cycle - c0
    awake = span - (board.sleep_cycles - s0)
    edges = board.pin_edges()
    rises = [e.cycle for e in edges if e.level == 1]
    falls = [e.cycle for e in edges if e.level == 0]
    work = np.array(falls[-90:]) - np.array(rises[-90:])
    assert np.all(np.abs(work - DUTY_WORK) <= 4), work  # the delay loop itself: exact
    periods = span / DUTY_PERIOD
    overhead = awake / periods - DUTY_WORK
    assert 20 <= overhead <= 120, overhead
    # One timer interrupt per period, each waking the MCU from sleep.
    n, w = board.irq_entries
    assert abs((n - n0) - periods) <= 1 and (w - w0) == (n - n0), (n - n0, w - w0, periods)
    # The profile puts the work where it is: the delay loop in main, the handler in its vector
    # (14 instructions, 26 cycles per entry), nothing else of size.
    prof = board.profile().astype(np.int64)
    per_period = {
        name: prof[addr // 2 : (addr + size) // 2].sum() / periods
        for addr, size, name in function_symbols(DUTY)
        if name in ("main", "__vector_11")
    }
    assert DUTY_WORK <= per_period["main"] <= DUTY_WORK + overhead, per_period
    assert per_period["__vector_11"] == pytest.approx(26, abs=1), per_period
