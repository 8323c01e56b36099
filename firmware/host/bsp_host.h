/**
 * @file bsp_host.h
 * @brief Host board of the plant-side firmware (firmware/host/bsp_host.c): an implementation of
 *        wnc_bsp.h whose clock, tick interrupt, UART bytes, ADC inputs and PWM outputs belong to
 *        a simulator (the co-simulation, a C test), like ArduPilot's SITL HAL. With it the
 *        board's own main loop (wnc_main.h) runs on the host.
 *
 * Lockstep: nothing happens on its own. The simulator sets the clock (bsp_host_set_now()), raises
 * the tick interrupt (bsp_host_irq_tick()), puts received bytes into a stream's ring
 * (bsp_host_rx_push()), sets ADC readings, then calls wnc_main_poll(); afterwards it collects the
 * transmitted bytes (bsp_host_tx_take()) and the PWM duties. bsp_idle() returns at once (the
 * simulator decides when the next interrupt comes).
 *
 * Several boards can live in one process (one bsp_host_t each, caller-owned, no heap): the
 * wnc_bsp.h functions act on the board chosen with bsp_host_select() (a default board until
 * then). Not thread-safe: one simulator thread drives all boards.
 */
#ifndef BSP_HOST_H
#define BSP_HOST_H

#include <stddef.h>
#include <stdint.h>

#include "wnc_bsp.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Bytes per receive ring and per transmit buffer of each stream (a UART's worth, >= 2 frames). */
#define BSP_HOST_FIFO_BYTES 512u
/** ADC channels and PWM channels of the host board. */
#define BSP_HOST_ADC_CHANNELS 16u
#define BSP_HOST_PWM_CHANNELS 16u
/** Full-scale PWM value of the host board (a 12-bit timer). */
#define BSP_HOST_PWM_TOP 4095u

/** Bytes of one direction of one UART, oldest first (buf[head] .. buf[head + len - 1]). */
typedef struct bsp_host_fifo {
    uint8_t buf[BSP_HOST_FIFO_BYTES];
    uint16_t head; /**< index of the oldest byte */
    uint16_t len;  /**< bytes held */
} bsp_host_fifo_t;

/** Host board state (caller-owned; bsp_host_init()). Fields read-only for the simulator. */
typedef struct bsp_host {
    uint32_t now;                 /**< clock, ticks (set by the simulator) */
    uint32_t sub_ticks;           /**< tick period the firmware asked for in bsp_init() (0: none) */
    uint32_t inits;               /**< bsp_init() calls */
    uint32_t kicks;               /**< bsp_watchdog_kick() calls (a main-loop pass each) */
    uint32_t idles;               /**< bsp_idle() calls */
    uint32_t ticks_taken;         /**< tick interrupts consumed by bsp_take_tick() */
    uint32_t debug_pulses;        /**< rising edges of the debug pin (tick work started) */
    uint32_t adc_reads;           /**< bsp_adc_read() calls */
    uint8_t tick;                 /**< tick interrupt pending */
    uint8_t shared;               /**< 1: one UART carries both streams (as on the Uno) */
    uint8_t debug_level;          /**< debug pin level */
    bsp_host_fifo_t rx[2];        /**< received bytes per UART (index 0 only if shared) */
    bsp_host_fifo_t tx[2];        /**< transmitted bytes per UART, until bsp_host_tx_take() */
    uint16_t adc[BSP_HOST_ADC_CHANNELS]; /**< ADC readings (counts) */
    uint16_t pwm[BSP_HOST_PWM_CHANNELS]; /**< PWM duties last written (<= BSP_HOST_PWM_TOP) */
    bsp_counters_t cnt;           /**< bytes lost: receive ring full / transmit buffer full */
} bsp_host_t;

/**
 * Reset a board: clock 0, no interrupt pending, empty UARTs, ADC readings and duties 0.
 * @param shared 1: radio and bench bytes share one UART (the firmware then demultiplexes them,
 *        as on the Uno); 0: two UARTs (as on the Mega and the PIC32).
 * Does nothing if b is NULL.
 */
void bsp_host_init(bsp_host_t *b, uint8_t shared);

/** Make `b` the board the wnc_bsp.h functions act on (NULL: the default board). */
void bsp_host_select(bsp_host_t *b);

/** Set the board's clock to `now` ticks (the simulator's time; wraps like a hardware counter). */
void bsp_host_set_now(bsp_host_t *b, uint32_t now);

/** Raise the periodic tick interrupt (bsp_take_tick() returns 1 once). */
void bsp_host_irq_tick(bsp_host_t *b);

/**
 * Bytes arriving on `stream` (BSP_RADIO or BSP_BENCH; both name one UART if shared).
 * @return bytes queued; the rest (receive ring full, or stream out of range) is dropped and
 *         counted in cnt.rx_overflow, as a UART ring would. Cost: linear in n.
 */
size_t bsp_host_rx_push(bsp_host_t *b, uint8_t stream, const uint8_t *bytes, size_t n);

/**
 * Take up to `cap` of the bytes the firmware transmitted on `stream`, oldest first.
 * @return bytes copied to buf (0 if none, or b/buf NULL). Cost: linear in the bytes copied.
 */
size_t bsp_host_tx_take(bsp_host_t *b, uint8_t stream, uint8_t *buf, size_t cap);

/** Set the reading of ADC `channel` (ignored if channel >= BSP_HOST_ADC_CHANNELS). */
void bsp_host_set_adc(bsp_host_t *b, uint8_t channel, uint16_t counts);

/** Duty last written to PWM `channel` (0 if never written or channel out of range). */
uint16_t bsp_host_pwm(const bsp_host_t *b, uint8_t channel);

#ifdef __cplusplus
}
#endif
#endif /* BSP_HOST_H */
