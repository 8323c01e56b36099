/* main() of the AVR and PIC32 boards: the portable main loop of wnc_main.h, for ever. The host
 * board (firmware/host/bsp_host.c) has no main(): the co-simulation calls wnc_main_poll().
 *
 * wnc_main.c is compiled here, in main()'s translation unit, with internal linkage: called once
 * each, the two functions are inlined into main(), and `app` is accessed at its static address,
 * so the image has the code and the tick cost of one function (a separate wnc_main_poll() costs
 * the AVR a stack frame per pass and pointer arithmetic for the far fields of `app`: +0.4 % CPU
 * load on the Uno, hil/tick_cost.py). The board builds therefore do not compile wnc_main.c. */
#define WNC_MAIN_LINKAGE static
#include "wnc_main.c"

int main(void) {
    static wnc_app_t app; /* static storage: keeps the large state off the small AVR stack */
    if (wnc_main_init(&app) != WNC_OK) {
        for (;;) {
            /* Invalid generated configuration: outputs stay at their reset (off) state and the
             * watchdog is not kicked, so the board keeps resetting visibly. */
        }
    }
    for (;;) {
        wnc_main_poll(&app);
    }
}
