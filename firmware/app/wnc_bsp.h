/**
 * @file wnc_bsp.h
 * @brief Board-support interface of the plant-side firmware (one implementation per board:
 *        firmware/avr/, firmware/pic32/, firmware/host/), in the spirit of ArduPilot's HAL.
 *
 * The application (wnc_app.c, main.c) reaches hardware only through these functions, so the same
 * application runs on every board and on the host. Time is a free-running 32-bit tick counter at
 * WNC_APP_TICK_HZ (wraps; the core's arithmetic is wrap-safe). A periodic interrupt every
 * T_sub = T_s / r_p raises a flag that bsp_take_tick() consumes.
 *
 * Unless stated otherwise, functions are called from the main loop only (not re-entrant, not
 * from interrupts) and cannot fail (void) or return counts.
 */
#ifndef WNC_BSP_H
#define WNC_BSP_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Stream ids of bsp_read()/bsp_write(). On boards with one UART both name the same port. */
enum { BSP_RADIO = 0, BSP_BENCH = 1 };

/** Initialise clocks, the tick timer (period `sub_ticks` ticks), UARTs, ADC, PWM, watchdog. */
void bsp_init(uint32_t sub_ticks);

/** Free-running time in ticks (WNC_APP_TICK_HZ). Callable from interrupts. Cost: constant. */
uint32_t bsp_now(void);

/** 1 if a periodic tick happened since the last call (then cleared), else 0. Cost: constant. */
uint8_t bsp_take_tick(void);

/** 1 if the two streams share one UART (then bench and radio bytes are interleaved). */
uint8_t bsp_streams_shared(void);

/**
 * Copy up to `cap` received bytes of `stream` into `buf` (interrupt-filled ring buffer).
 * @return number of bytes copied (0 if none). Bytes lost to a full ring are counted by the BSP.
 */
size_t bsp_read(uint8_t stream, uint8_t *buf, size_t cap);

/**
 * Queue `n` bytes for transmission on `stream` (interrupt-drained ring buffer).
 * @return number of bytes queued (< n if the ring is full: the rest is dropped and counted).
 */
size_t bsp_write(uint8_t stream, const uint8_t *buf, size_t n);

/** Raw ADC reading of `channel` (10 bits on AVR). Blocking for one conversion. */
uint16_t bsp_adc_read(uint8_t channel);

/** Full-scale PWM value (duty = value / bsp_pwm_top()). */
uint16_t bsp_pwm_top(void);

/** Set the duty of PWM `channel` (values above bsp_pwm_top() are clipped). */
void bsp_pwm_write(uint8_t channel, uint16_t duty);

/** Restart the hardware watchdog (a hung main loop resets the board into the safe state). */
void bsp_watchdog_kick(void);

/** Sleep until the next interrupt (any UART byte or the tick). */
void bsp_idle(void);

/** Drive the debug pin (high during the tick work: the HIL harness measures cycles per tick). */
void bsp_debug_pin(uint8_t level);

/** Counters of bytes lost in the BSP's rings (never decremented). */
typedef struct bsp_counters {
    uint32_t rx_overflow; /**< received bytes dropped: ring full (AVR: saturates at 255) */
    uint32_t tx_overflow; /**< bytes not queued: ring full */
} bsp_counters_t;

/** Copy of the BSP counters. */
bsp_counters_t bsp_counters(void);

#ifdef __cplusplus
}
#endif
#endif /* WNC_BSP_H */
