/* Lockstep test application with a known CPU load: Timer1 (CTC, no prescaler) interrupts every
 * DUTY_PERIOD cycles; after each interrupt the main loop works for exactly DUTY_WORK cycles
 * (_delay_loop_2: 4 cycles per count) with PB5 high, then sleeps (idle) until the next one. The
 * harness's count of cycles asleep must give a load of DUTY_WORK / DUTY_PERIOD plus the few
 * cycles of the interrupt and the loop around the delay (tests/hil/test_lockstep_board.py). */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <stdint.h>
#include <util/delay_basic.h>

#define DUTY_PERIOD 16000u /* cycles: 1 ms at 16 MHz */
#define DUTY_WORK 4000u    /* cycles: 25 % */

static volatile uint8_t due;

ISR(TIMER1_COMPA_vect) { due = 1u; }

int main(void) {
    DDRB = (uint8_t)(1u << PB5);
    TCCR1A = 0;
    TCCR1B = (uint8_t)((1u << WGM12) | (1u << CS10)); /* CTC first: simavr warns otherwise */
    OCR1A = DUTY_PERIOD - 1u;
    TIMSK1 = (uint8_t)(1u << OCIE1A);
    set_sleep_mode(SLEEP_MODE_IDLE);
    sei();
    for (;;) {
        cli();
        while (!due) {
            sleep_enable();
            sei();
            sleep_cpu();
            sleep_disable();
            cli();
        }
        due = 0u;
        sei();
        PORTB = (uint8_t)(1u << PB5);
        _delay_loop_2(DUTY_WORK / 4u);
        PORTB = 0;
    }
}
