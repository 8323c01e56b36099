/*
 * wnc_hil — one AVR board in lockstep with a host timeline (libsimavr).
 *
 * The host owns time: it asks the board to run up to a cycle count, hands it the UART bytes
 * that arrive before that instant, and collects what the firmware wrote, stamped with the
 * cycle at which each byte left the UART. Nothing runs between calls, so results depend only on
 * the inputs, not on host speed (lockstep, as ArduPilot's SITL).
 *
 * Host-side tool, not firmware: it uses libsimavr, which allocates; the firmware it runs does
 * not. Not thread-safe; one handle per thread.
 */
#ifndef WNC_HIL_H
#define WNC_HIL_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct wnc_hil wnc_hil_t;

/** Result codes. */
enum {
    WNC_HIL_OK = 0,
    WNC_HIL_ERR_ARG = -1,     /**< bad argument (NULL, unknown UART, capacity 0) */
    WNC_HIL_ERR_LOAD = -2,    /**< ELF unreadable or MCU unknown */
    WNC_HIL_ERR_CRASHED = -3, /**< the firmware crashed (bad opcode, stack) or stopped */
    WNC_HIL_ERR_FULL = -4     /**< input queue full: bytes not accepted */
};

/**
 * Load an ELF image on a fresh MCU.
 * @param elf_path  firmware ELF (as avr-gcc writes it)
 * @param mcu       simavr MCU name, e.g. "atmega328p"; NULL: the .mmcu section of the ELF
 * @param freq_hz   clock; 0: the ELF's .mmcu value or 16 MHz
 * @return handle, or NULL (message on stderr) if the file or MCU cannot be loaded.
 */
wnc_hil_t *wnc_hil_open(const char *elf_path, const char *mcu, uint32_t freq_hz);

/** Release the board. NULL is accepted. */
void wnc_hil_close(wnc_hil_t *h);

/** Clock frequency in Hz. */
uint32_t wnc_hil_freq_hz(const wnc_hil_t *h);

/** Current cycle count since load. */
uint64_t wnc_hil_cycle(const wnc_hil_t *h);

/**
 * Cycles the MCU has spent asleep (SLEEP until an interrupt) since load; the rest of
 * wnc_hil_cycle() is CPU work, interrupt handlers included. 0 for a NULL handle.
 */
uint64_t wnc_hil_sleep_cycles(const wnc_hil_t *h);

/**
 * Interrupt entries since load (steps that end at an interrupt vector they did not start in,
 * the reset vector excepted); @p from_sleep (may be NULL) receives how many of them woke the
 * MCU from sleep. simavr 1.6 charges no cycles for the entry itself: on the part it takes at
 * least 4 cycles, 4 more from sleep (datasheets, "Interrupt Response Time"), which a caller
 * computing a CPU load adds (hil/bench_run.py). 0 for a NULL handle.
 */
uint64_t wnc_hil_irq_entries(const wnc_hil_t *h, uint64_t *from_sleep);

/**
 * Run the firmware until the cycle counter reaches @p cycle (or just past it: one instruction).
 * Queued UART input is fed as the UART accepts it (XON/XOFF of simavr's UART model).
 * @return WNC_HIL_OK, or WNC_HIL_ERR_CRASHED once the firmware crashed or stopped.
 * Cost: proportional to the simulated cycles.
 */
int wnc_hil_run_until(wnc_hil_t *h, uint64_t cycle);

/**
 * Queue bytes for UART @p uart ('0'..'3'); they enter the MCU's receiver from the next run on.
 * @return number of bytes queued (all of them), or WNC_HIL_ERR_FULL / WNC_HIL_ERR_ARG.
 */
int wnc_hil_uart_send(wnc_hil_t *h, char uart, const uint8_t *data, size_t len);

/**
 * Bytes queued for UART @p uart that have not entered the MCU's receiver yet (0 for an unknown
 * UART or a NULL handle).
 */
size_t wnc_hil_uart_pending(const wnc_hil_t *h, char uart);

/**
 * Take the bytes UART @p uart has transmitted since the last call, with the cycle of each.
 * @param cycles  may be NULL
 * @return number of bytes copied (<= cap); the rest stay queued.
 */
size_t wnc_hil_uart_recv(wnc_hil_t *h, char uart, uint8_t *data, uint64_t *cycles, size_t cap);

/**
 * Record the cycle of every edge of pin @p bit of port @p port ('B', 'C', 'D' ...), e.g. a
 * pin the firmware raises during its tick, to measure cycles per tick.
 * @return WNC_HIL_OK or WNC_HIL_ERR_ARG (no such port, or too many watched pins).
 */
int wnc_hil_watch_pin(wnc_hil_t *h, char port, uint8_t bit);

/**
 * Take recorded edges: cycle, pin id (index of the watch call, from 0) and new level.
 * @return number of edges copied (<= cap).
 */
size_t wnc_hil_pin_events(wnc_hil_t *h, uint64_t *cycles, uint8_t *pin_ids, uint8_t *levels,
                          size_t cap);

/**
 * Start (or restart from zero) a flat cycle profile: from now on, every simulated step adds its
 * cycles to the flash word address it started at (interrupt entries to the interrupted
 * instruction), and the cycles spent asleep to one extra entry after the last flash word.
 * Costs one table of 8 bytes per flash word.
 * @return WNC_HIL_OK, or WNC_HIL_ERR_ARG (NULL handle, out of host memory).
 */
int wnc_hil_profile_start(wnc_hil_t *h);

/**
 * Copy the profile: @p cycles[w] = cycles charged to word address w (byte address 2 w), and
 * cycles[flash words] = cycles asleep.
 * @return number of entries copied (<= cap; flash words + 1 when cap is large enough),
 *         0 if profiling was never started.
 */
size_t wnc_hil_profile_read(const wnc_hil_t *h, uint64_t *cycles, size_t cap);

#ifdef __cplusplus
}
#endif
#endif /* WNC_HIL_H */
