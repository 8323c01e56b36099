/**
 * @file wnc_main.h
 * @brief The board main loop of the plant-side firmware, portable: it reaches the board only
 *        through wnc_bsp.h, so the same loop runs on the AVR and PIC32 boards (main.c) and on the
 *        host board of the co-simulation (firmware/host/bsp_host.c), as ArduPilot's SITL runs
 *        the vehicle's own scheduler on the host.
 *
 * A board's main() is wnc_main_init() once, then wnc_main_poll() for ever. One poll is one pass
 * of the loop: kick the watchdog; if the tick interrupt fired (bsp_take_tick()), do the tick work
 * (sensors at a cycle start, uplink frame, downlink release and reconstruction, actuators or bench
 * report) and then service the UARTs; otherwise service the UARTs and sleep (bsp_idle()).
 *
 * WNC_APP_HIL=1 builds the board-in-the-loop variant: sensors arrive and actuator values leave
 * over the bench link instead of ADC and PWM. Not re-entrant; one wnc_app_t per board.
 */
#ifndef WNC_MAIN_H
#define WNC_MAIN_H

#include "wnc_app.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Linkage of the two functions: external by default (the host board's builds link wnc_main.c).
 * The boards' main.c defines it as `static` and includes wnc_main.c, so that the compiler inlines
 * the loop into main() with the application's static address (see main.c). */
#ifndef WNC_MAIN_LINKAGE
#define WNC_MAIN_LINKAGE
#endif

/**
 * Start the board and the application: bsp_init() with the sub-slot period T_s / r_p, then
 * wnc_app_init() at bsp_now(); in the ADC/PWM variant the commands are switched to PWM units and
 * the safe values are written to the PWM outputs at once.
 * @param app caller-owned application state (static storage on the boards: it is large).
 * @return WNC_OK; WNC_E_ARG if app is NULL; otherwise the error of wnc_app_init() or
 *         wnc_app_set_output_units() (invalid generated configuration: the outputs were not
 *         written, they keep their reset state; do not call wnc_main_poll()).
 */
WNC_MAIN_LINKAGE int wnc_main_init(wnc_app_t *app);

/**
 * One pass of the main loop (see the file comment). Cost: the tick work if a tick is due
 * (O(n_c + WNC_RX_LOCK_WINDOW), wnc_app_downlink()), plus the received bytes, in chunks of 32.
 * @pre wnc_main_init(app) returned WNC_OK.
 */
WNC_MAIN_LINKAGE void wnc_main_poll(wnc_app_t *app);

#ifdef __cplusplus
}
#endif
#endif /* WNC_MAIN_H */
