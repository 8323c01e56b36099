"""Python handle on one simulated AVR board running in lockstep (``build/hil/libwnchil.so``).

The C side is ``hil/simavr/wnc_hil.{h,c}``; see its header for the contract. cffi's ABI mode is
enough here: the library has a small, plain-C interface and is a host tool, not product code
shared with the boards.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cffi
import numpy as np
from numpy.typing import NDArray

__all__ = ["LIB_PATH", "AvrBoard", "BoardCrashError", "PinEdge"]

LIB_PATH = Path(__file__).resolve().parents[1] / "build" / "hil" / "libwnchil.so"

_CDEF = """
typedef struct wnc_hil wnc_hil_t;
wnc_hil_t *wnc_hil_open(const char *elf_path, const char *mcu, uint32_t freq_hz);
void wnc_hil_close(wnc_hil_t *h);
uint32_t wnc_hil_freq_hz(const wnc_hil_t *h);
uint64_t wnc_hil_cycle(const wnc_hil_t *h);
uint64_t wnc_hil_sleep_cycles(const wnc_hil_t *h);
uint64_t wnc_hil_irq_entries(const wnc_hil_t *h, uint64_t *from_sleep);
int wnc_hil_run_until(wnc_hil_t *h, uint64_t cycle);
int wnc_hil_uart_send(wnc_hil_t *h, char uart, const uint8_t *data, size_t len);
size_t wnc_hil_uart_pending(const wnc_hil_t *h, char uart);
size_t wnc_hil_uart_recv(wnc_hil_t *h, char uart, uint8_t *data, uint64_t *cycles, size_t cap);
int wnc_hil_watch_pin(wnc_hil_t *h, char port, uint8_t bit);
size_t wnc_hil_pin_events(wnc_hil_t *h, uint64_t *cycles, uint8_t *pin_ids, uint8_t *levels,
                          size_t cap);
int wnc_hil_profile_start(wnc_hil_t *h);
size_t wnc_hil_profile_read(const wnc_hil_t *h, uint64_t *cycles, size_t cap);
"""

_ffi = cffi.FFI()
_ffi.cdef(_CDEF)
_lib: Any = None  # the cdef'd functions exist only on the loaded library (cffi ABI mode)


def _load() -> Any:
    global _lib
    if _lib is None:
        if not LIB_PATH.exists():
            raise FileNotFoundError(f"{LIB_PATH} is missing; build it with `make hil-tools`")
        _lib = _ffi.dlopen(str(LIB_PATH))
    return _lib


class BoardCrashError(RuntimeError):
    """The firmware crashed (bad opcode, stack overflow) or stopped."""


@dataclass(frozen=True)
class PinEdge:
    """An edge of a watched pin: cycle, watch index, new level."""

    cycle: int
    pin: int
    level: int


class AvrBoard:
    """One MCU running a firmware ELF; the caller advances time explicitly.

    Parameters
    ----------
    elf : pathlib.Path
        Firmware image.
    mcu : str, optional
        simavr MCU name (default: from the ELF's ``.mmcu`` section).
    freq_hz : int
        Clock frequency.
    """

    _CHUNK = 4096

    def __init__(self, elf: Path, mcu: str | None = None, freq_hz: int = 16_000_000) -> None:
        lib = _load()
        self._lib = lib
        handle = lib.wnc_hil_open(str(elf).encode(), mcu.encode() if mcu else _ffi.NULL, freq_hz)
        if handle == _ffi.NULL:
            raise FileNotFoundError(f"cannot load {elf} on {mcu or 'its .mmcu MCU'}")
        self._h = _ffi.gc(handle, lib.wnc_hil_close)
        self.freq_hz = int(lib.wnc_hil_freq_hz(self._h))
        self._buf = _ffi.new("uint8_t[]", self._CHUNK)
        self._cyc = _ffi.new("uint64_t[]", self._CHUNK)
        self._pin = _ffi.new("uint8_t[]", self._CHUNK)
        self._lvl = _ffi.new("uint8_t[]", self._CHUNK)
        self._n_watched = 0

    @property
    def cycle(self) -> int:
        """Cycles executed since load."""
        return int(self._lib.wnc_hil_cycle(self._h))

    @property
    def time_s(self) -> float:
        """Simulated time since load, from the cycle counter."""
        return self.cycle / self.freq_hz

    @property
    def sleep_cycles(self) -> int:
        """Cycles spent asleep since load (the rest of :attr:`cycle` is CPU work, ISRs included)."""
        return int(self._lib.wnc_hil_sleep_cycles(self._h))

    @property
    def irq_entries(self) -> tuple[int, int]:
        """Interrupt entries since load, and how many of them woke the MCU from sleep.

        simavr charges no cycles for an entry; the part spends at least 4, 4 more from sleep.
        """
        from_sleep = _ffi.new("uint64_t *")
        n = self._lib.wnc_hil_irq_entries(self._h, from_sleep)
        return int(n), int(from_sleep[0])

    def run_until_cycle(self, cycle: int) -> None:
        """Run until the cycle counter reaches ``cycle``; :class:`BoardCrashError` on a crash."""
        if self._lib.wnc_hil_run_until(self._h, cycle) != 0:
            raise BoardCrashError(f"firmware crashed or stopped at cycle {self.cycle}")

    def run_until(self, t_s: float) -> None:
        """Run until simulated time ``t_s`` (rounded to the nearest cycle)."""
        self.run_until_cycle(round(t_s * self.freq_hz))

    def uart_send(self, data: bytes, uart: str = "0") -> None:
        """Queue ``data`` for the MCU's UART receiver (fed as the UART accepts bytes).

        Parameters
        ----------
        data : bytes
            Bytes to deliver; they enter the receiver from the next run on.
        uart : str
            UART number as one character, ``"0"`` … ``"3"``.

        Raises
        ------
        ValueError
            If the queue is full or the UART does not exist (nothing is partially accepted
            silently: the error names the C return code).
        """
        n = self._lib.wnc_hil_uart_send(self._h, uart.encode(), data, len(data))
        if n != len(data):
            raise ValueError(f"UART{uart}: {len(data)} bytes not accepted (code {n})")

    def uart_pending(self, uart: str = "0") -> int:
        """Bytes queued by :meth:`uart_send` not yet handed to simavr's UART model (which buffers
        up to 64 more and delivers them to the firmware one per byte time)."""
        return int(self._lib.wnc_hil_uart_pending(self._h, uart.encode()))

    def uart_recv(self, uart: str = "0") -> tuple[bytes, NDArray[np.uint64]]:
        """Bytes the firmware transmitted since the last call, and the cycle of each.

        Parameters
        ----------
        uart : str
            UART number as one character, ``"0"`` … ``"3"``.

        Returns
        -------
        data : bytes
            Everything transmitted since the previous call (drained in chunks of 4096).
        cycles : ndarray of uint64, shape (len(data),)
            CPU cycle at which each byte was transmitted.
        """
        out, cycles = bytearray(), []
        while True:
            n = self._lib.wnc_hil_uart_recv(
                self._h, uart.encode(), self._buf, self._cyc, self._CHUNK
            )
            if n == 0:
                break
            out += _ffi.buffer(self._buf, n)
            raw = memoryview(_ffi.buffer(self._cyc, 8 * n))
            cycles.append(np.frombuffer(raw, dtype=np.uint64).copy())
        return bytes(out), (np.concatenate(cycles) if cycles else np.zeros(0, np.uint64))

    def watch_pin(self, port: str, bit: int) -> int:
        """Record edges of ``P<port><bit>``; returns the pin's index in :meth:`pin_edges`."""
        if self._lib.wnc_hil_watch_pin(self._h, port.encode(), bit) != 0:
            raise ValueError(f"cannot watch pin P{port}{bit}")
        self._n_watched += 1
        return self._n_watched - 1

    def pin_edges(self) -> list[PinEdge]:
        """Edges recorded since the last call, in order."""
        edges: list[PinEdge] = []
        while True:
            n = self._lib.wnc_hil_pin_events(self._h, self._cyc, self._pin, self._lvl, self._CHUNK)
            if n == 0:
                return edges
            edges += [
                PinEdge(int(self._cyc[i]), int(self._pin[i]), int(self._lvl[i])) for i in range(n)
            ]

    def profile_start(self) -> None:
        """Start (or restart from zero) the flat cycle profile; see :meth:`profile`."""
        if self._lib.wnc_hil_profile_start(self._h) != 0:
            raise MemoryError("cannot allocate the profile table")

    def profile(self) -> NDArray[np.uint64]:
        """Cycles charged to each flash word address since :meth:`profile_start`.

        Returns
        -------
        numpy.ndarray of uint64
            Index w: cycles of the steps that started at byte address 2 w (instructions and
            interrupt entries); the last entry: cycles asleep. Empty if profiling was never
            started.
        """
        words = (1 << 17) + 1  # 256 KiB, the largest AVR flash, and the sleep entry
        out = _ffi.new("uint64_t[]", words)
        n = self._lib.wnc_hil_profile_read(self._h, out, words)
        return np.frombuffer(memoryview(_ffi.buffer(out, 8 * n)), dtype=np.uint64).copy()
