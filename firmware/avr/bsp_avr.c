/*
 * Board support for ATmega328P (Arduino Uno) and ATmega2560 (Arduino Mega 2560); see wnc_bsp.h.
 *
 * Time base: Timer1 in CTC mode at F_CPU/64 (4 us at 16 MHz) with OCR1A = T_sub - 1, so its
 * compare interrupt is the periodic tick and tick_base + TCNT1 is the free-running time.
 * UARTs: interrupt-driven rings. Uno: one USART0 for radio and bench (bsp_streams_shared() = 1).
 * Mega: radio on USART1, bench on USART0 (the USB side). Baud rates from the node description,
 * without U2X (exact at 250 kbaud and 16 MHz; simavr 1.6 also ignores U2X).
 * PWM: 8-bit fast PWM on Timer0 (OC0A = PD6/D6, OC0B = PD5/D5) and Timer2 (OC2A = PB3/D11,
 * OC2B = PD3/D3) on the Uno; Timer0 and Timer2 on the Mega (OC0A = PB7, OC0B = PG5, OC2A = PB4,
 * OC2B = PH6). Debug pin (high during the tick work): PB5 (Uno D13); on the Mega PB7 is OC0A,
 * so PB6 (D12). Awake pin (low while the CPU sleeps in bsp_idle, so its duty is the CPU load):
 * PB4 (Uno D12) / PB5 (Mega D11).
 *
 * Receive path: every UART byte wakes the CPU (any interrupt ends the idle sleep), but the main
 * loop runs only when a frame has ended, when a ring is half full, or at the tick: bsp_idle()
 * goes back to sleep after other wake-ups (transmitted bytes, bytes in the middle of a frame).
 * The RX interrupt follows the frame lengths of the shared UART's two framings (MAVLink 2 and
 * bench, see wnc_bench.h: start byte and length field, as wnc_demux_push() does) and flags the
 * last byte of a frame. So the bytes of a frame are decoded in one batch right after it, and the
 * arrival instant the receiver sees (bsp_now() at the drain) is the end of the frame plus a
 * constant wake-up latency, instead of one main-loop pass per byte. (A timeout on Timer1's
 * compare B after the last byte was tried first: simavr 1.6 re-configures the timer on every
 * OCR1B write in CTC mode, and under HIL traffic the tick interrupt then stopped.)
 * A frame that ends less than DEFER_TICKS before the next tick is decoded after the tick work,
 * so that the main loop is asleep at every tick and the tick work (which sends the uplink frame
 * first) starts at a constant delay after the timer interrupt.
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <avr/wdt.h>
#include <string.h>
#include <util/atomic.h>

#include "wnc_app_config.h"
#include "wnc_bench.h"
#include "wnc_bsp.h"
#include "wnc_codec.h"

#ifndef F_CPU
#error "F_CPU must be defined"
#endif
#if (F_CPU / 64ul) != WNC_APP_TICK_HZ
#error "WNC_APP_TICK_HZ must be F_CPU/64 on AVR (Timer1 prescaler 64)"
#endif

/* Bytes per ring: > two frames of either kind; a power of two (index mask). A node with slot
 * groups (WNC_MAX_GROUP > 1) sends longer radio frames (45 B for a group of 6), which with the
 * bench reports of a tick (3 x 13 B on the Uno's shared UART) do not fit 64 B. */
#if WNC_MAX_GROUP > 1
#define RING 128u
#else
#define RING 64u
#endif
#if (RING & (RING - 1u)) != 0u || RING > 256u
#error "RING must be a power of two <= 256"
#endif
/* Single producer, single consumer: only the interrupt handler writes `head` of a receive ring
 * and `tail` of a transmit ring, only the main loop the other index; both are single bytes (read
 * and written atomically on AVR), so neither side needs to disable interrupts to copy. */
typedef struct {
    volatile uint8_t buf[RING];
    volatile uint8_t head, tail; /* head: next write, tail: next read */
} ring_t;

/* Time of the last tick, ticks * T_sub modulo 2^32: the tick interrupt adds T_sub, so that
 * bsp_now() adds TCNT1 instead of multiplying a tick count by T_sub (a 32-bit multiply, ~50
 * cycles, in every one of its calls: one per tick and one per received batch; issue 16). */
static volatile uint32_t tick_base;
/* The two wake-up flags live in GPIOR0, an I/O register that sbi, cbi, sbic and sbis reach:
 * the idle loop re-checks them after every interrupt (one per UART byte each way), and a bit
 * test there costs 1-2 cycles where a RAM flag took a load and a compare (issue 16: ~4 cycles
 * per wake-up, some 50 wake-ups per tick). Set only by the interrupt handlers with sbi (atomic),
 * cleared by the main loop with cbi. */
#define FLAG_TICK 0    /* GPIOR0 bit: a tick is due (Timer1 compare A) */
#define FLAG_RX_WAKE 1 /* GPIOR0 bit: a frame ended (or a ring is half full) */
static uint16_t sub_ticks_cfg;
/* A frame that ends less than DEFER_TICKS before the next tick is decoded after the tick work
 * (file comment). 600 us covers the decode of a batch (a downlink frame plus bench frames). */
#define DEFER_TICKS ((uint16_t)(600ul * WNC_APP_TICK_HZ / 1000000ul))
static uint16_t defer_from;      /* TCNT1 from which a ready batch waits for the tick */
/* Overflow counts. The receive one is written in the RX interrupt, so it is 8 bit (a wider
 * increment there makes every byte's handler save more registers); it saturates at 255. */
static volatile uint8_t rx_overflow;
static volatile uint32_t tx_overflow;

#if defined(__AVR_ATmega2560__)
#define N_UART 2u /* index 0: radio on USART1, index 1: bench on USART0 */
#define DEBUG_DDR DDRB
#define DEBUG_PORT PORTB
#define DEBUG_BIT PB6
#define AWAKE_BIT PB5
#else
#define N_UART 1u /* Uno: index 0 serves both streams */
#define DEBUG_DDR DDRB
#define DEBUG_PORT PORTB
#define DEBUG_BIT PB5
#define AWAKE_BIT PB4
#endif

static ring_t rx_ring[N_UART], tx_ring[N_UART];

static uint8_t uart_of(uint8_t stream) { return (N_UART == 1u) ? 0u : stream; }

static uint16_t ubrr_for(uint32_t baud) { return (uint16_t)((F_CPU / (16ul * baud)) - 1ul); }

/* Frame-boundary tracker of one UART, run in the RX interrupt (same length rules as
 * wnc_demux_push(): MAVLink 2 = STX, len, incompat flags, 10 + len + 2 bytes, + 13 if signed;
 * bench = STX, two id bytes, dlc, 5 + dlc bytes). Bytes outside frames end a "frame" of one byte.
 * Most bytes are inside a frame body, where the handler only counts down `left`. */
enum { TRK_HUNT, TRK_MAV_LEN, TRK_MAV_FLAGS, TRK_BENCH_ID0, TRK_BENCH_ID1, TRK_BENCH_DLC, TRK_BODY };
typedef struct {
    uint16_t left; /* bytes of the frame after the current one (TRK_BODY); a signed MAVLink 2
                      frame has up to 10 + 255 + 2 + 13 bytes */
    uint8_t st;
} frame_track_t;

static frame_track_t track[N_UART];

/* The UART handlers are in assembly (issue 16): one interrupt per byte each way is the largest
 * single share of the node's CPU load, and avr-gcc's handlers saved 9 (RX) and 7 (UDRE)
 * registers, cleared r1 and reloaded indices they had in registers: 84 and 55 cycles a byte
 * before the interrupt response. These use r24, r25, r30, r31 and SREG only (never r0 or r1, which
 * the interrupted code may hold mid-multiply) and keep the T flag of the saved SREG as "wake the
 * main loop". Their C meaning, which the bench and HIL tests check end to end:
 *
 *   RX: b = UDR; next = (head + 1) & mask;
 *       if (next != tail) { buf[head] = b; head = next; } else { rx_overflow++ (saturating at
 *       255); wake; }  (buf[head] is written in both cases: the free slot, never read before
 *       head moves on)
 *       if (((next - tail) & mask) >= RING / 2) wake;
 *       tracker step on b (states above; a frame's end or a byte outside frames: wake);
 *       if (wake) GPIOR0 |= 1 << FLAG_RX_WAKE;
 *   UDRE: if (tail != head) { UDR = buf[tail]; tail = (tail + 1) & mask; } else UDRIE = 0;
 */
#define RX_ISR_ASM(u, udr)                                                                        \
    __asm__ __volatile__(                                                                         \
        "push r24\n\t"                                                                            \
        "in r24, __SREG__\n\t"                                                                    \
        "push r24\n\t"                                                                            \
        "push r25\n\t"                                                                            \
        "push r30\n\t"                                                                            \
        "push r31\n\t"                                                                            \
        "clt\n\t"                                                                                 \
        "lds r25, %[udr_]\n\t"                                                                    \
        "lds r24, %[head]\n\t"                                                                    \
        "mov r30, r24\n\t"                                                                        \
        "ldi r31, 0\n\t"                                                                          \
        "subi r30, lo8(-(%[buf]))\n\t"                                                            \
        "sbci r31, hi8(-(%[buf]))\n\t"                                                            \
        "st Z, r25\n\t"                                                                           \
        "inc r24\n\t"                                                                             \
        "andi r24, %[mask]\n\t"                                                                   \
        "lds r30, %[tail]\n\t"                                                                    \
        "cp r24, r30\n\t"                                                                         \
        "breq 2f\n\t"                                                                             \
        "sts %[head], r24\n\t"                                                                    \
        "sub r24, r30\n\t"                                                                        \
        "andi r24, %[mask]\n\t"                                                                   \
        "cpi r24, %[half]\n\t"                                                                    \
        "brlo 3f\n\t"                                                                             \
        "set\n\t"                                                                                 \
        "rjmp 3f\n"                                                                               \
        "2:\n\t" /* full: the byte is dropped */                                                  \
        "set\n\t"                                                                                 \
        "lds r24, %[ovf]\n\t"                                                                     \
        "cpi r24, 0xFF\n\t"                                                                       \
        "breq 3f\n\t"                                                                             \
        "inc r24\n\t"                                                                             \
        "sts %[ovf], r24\n"                                                                       \
        "3:\n\t" /* tracker */                                                                    \
        "lds r24, %[st]\n\t"                                                                      \
        "cpi r24, %[s_body]\n\t"                                                                  \
        "brne 4f\n\t"                                                                             \
        "lds r30, %[left]\n\t"                                                                    \
        "lds r31, %[left]+1\n\t"                                                                  \
        "sbiw r30, 1\n\t"                                                                         \
        "sts %[left]+1, r31\n\t"                                                                  \
        "sts %[left], r30\n\t"                                                                    \
        "brne 8f\n\t" /* flags of sbiw */                                                         \
        "ldi r24, %[s_hunt]\n\t"                                                                  \
        "sts %[st], r24\n\t"                                                                      \
        "rjmp 7f\n"                                                                               \
        "4:\n\t"                                                                                  \
        "cpi r24, %[s_hunt]\n\t"                                                                  \
        "brne 5f\n\t"                                                                             \
        "cpi r25, %[mav_stx]\n\t"                                                                 \
        "ldi r24, %[s_mav_len]\n\t"                                                               \
        "breq 6f\n\t"                                                                             \
        "cpi r25, %[bench_stx]\n\t"                                                               \
        "ldi r24, %[s_bench_id0]\n\t"                                                             \
        "breq 6f\n\t"                                                                             \
        "rjmp 7f\n" /* a byte outside frames */                                                   \
        "5:\n\t"                                                                                  \
        "cpi r24, %[s_mav_len]\n\t"                                                               \
        "brne 9f\n\t"                                                                             \
        "mov r30, r25\n\t"                                                                        \
        "ldi r31, 0\n\t"                                                                          \
        "adiw r30, %[len_add]\n\t"                                                                \
        "sts %[left]+1, r31\n\t"                                                                  \
        "sts %[left], r30\n\t"                                                                    \
        "ldi r24, %[s_mav_flags]\n\t"                                                             \
        "rjmp 6f\n"                                                                               \
        "9:\n\t"                                                                                  \
        "cpi r24, %[s_mav_flags]\n\t"                                                             \
        "brne 10f\n\t"                                                                            \
        "ldi r24, %[s_body]\n\t"                                                                  \
        "sbrs r25, 0\n\t"                                                                         \
        "rjmp 6f\n\t"                                                                             \
        "lds r30, %[left]\n\t"                                                                    \
        "lds r31, %[left]+1\n\t"                                                                  \
        "adiw r30, %[sig_len]\n\t"                                                                \
        "sts %[left]+1, r31\n\t"                                                                  \
        "sts %[left], r30\n\t"                                                                    \
        "rjmp 6f\n"                                                                               \
        "10:\n\t"                                                                                 \
        "cpi r24, %[s_bench_dlc]\n\t"                                                             \
        "brne 11f\n\t"                                                                            \
        "ldi r30, 1\n\t"                                                                          \
        "ldi r31, 0\n\t"                                                                          \
        "cpi r25, %[dlc_lim]\n\t"                                                                 \
        "brsh 12f\n\t"                                                                            \
        "add r30, r25\n"                                                                          \
        "12:\n\t"                                                                                 \
        "sts %[left]+1, r31\n\t"                                                                  \
        "sts %[left], r30\n\t"                                                                    \
        "ldi r24, %[s_body]\n\t"                                                                  \
        "rjmp 6f\n"                                                                               \
        "11:\n\t" /* the bench id bytes */                                                        \
        "inc r24\n"                                                                               \
        "6:\n\t"                                                                                  \
        "sts %[st], r24\n\t"                                                                      \
        "rjmp 8f\n"                                                                               \
        "7:\n\t"                                                                                  \
        "set\n"                                                                                   \
        "8:\n\t"                                                                                  \
        "brtc 13f\n\t"                                                                            \
        "sbi %[gpior], %[wake_bit]\n"                                                             \
        "13:\n\t"                                                                                 \
        "pop r31\n\t"                                                                             \
        "pop r30\n\t"                                                                             \
        "pop r25\n\t"                                                                             \
        "pop r24\n\t"                                                                             \
        "out __SREG__, r24\n\t"                                                                   \
        "pop r24\n\t"                                                                             \
        "reti\n\t"                                                                                \
        :                                                                                         \
        : [udr_] "i"(&(udr)), [buf] "i"(&rx_ring[u].buf[0]), [head] "i"(&rx_ring[u].head),       \
          [tail] "i"(&rx_ring[u].tail), [left] "i"(&track[u].left), [st] "i"(&track[u].st),     \
          [ovf] "i"(&rx_overflow), [mask] "M"(RING - 1u), [gpior] "I"(_SFR_IO_ADDR(GPIOR0)),      \
          [wake_bit] "I"(FLAG_RX_WAKE),                                                          \
          [half] "M"(RING / 2u), [s_hunt] "M"(TRK_HUNT), [s_mav_len] "M"(TRK_MAV_LEN),            \
          [s_mav_flags] "M"(TRK_MAV_FLAGS), [s_bench_id0] "M"(TRK_BENCH_ID0),                     \
          [s_bench_dlc] "M"(TRK_BENCH_DLC), [s_body] "M"(TRK_BODY),                               \
          [mav_stx] "M"(WNC_MAVLINK_STX), [bench_stx] "M"(WNC_BENCH_STX),                         \
          [len_add] "I"(WNC_MAVLINK_HEADER_LEN + 2u - 3u), [sig_len] "I"(WNC_MAVLINK_SIGNATURE_LEN), \
          [dlc_lim] "M"(WNC_BENCH_MAX_DLC + 1u))

#define UDRE_ISR_ASM(u, udr, ucsrb, udrie)                                                        \
    __asm__ __volatile__(                                                                         \
        "push r24\n\t"                                                                            \
        "in r24, __SREG__\n\t"                                                                    \
        "push r24\n\t"                                                                            \
        "push r30\n\t"                                                                            \
        "push r31\n\t"                                                                            \
        "lds r30, %[tail]\n\t"                                                                    \
        "lds r24, %[head]\n\t"                                                                    \
        "cp r30, r24\n\t"                                                                         \
        "breq 1f\n\t"                                                                             \
        "ldi r31, 0\n\t"                                                                          \
        "subi r30, lo8(-(%[buf]))\n\t"                                                            \
        "sbci r31, hi8(-(%[buf]))\n\t"                                                            \
        "ld r24, Z\n\t"                                                                           \
        "sts %[udr_], r24\n\t"                                                                    \
        "subi r30, lo8((%[buf]) - 1)\n\t" /* back to the index, plus one */                       \
        "andi r30, %[mask]\n\t"                                                                   \
        "sts %[tail], r30\n\t"                                                                    \
        "rjmp 2f\n"                                                                               \
        "1:\n\t"                                                                                  \
        "lds r24, %[ucsrb_]\n\t"                                                                  \
        "andi r24, %[no_udrie]\n\t"                                                               \
        "sts %[ucsrb_], r24\n"                                                                    \
        "2:\n\t"                                                                                  \
        "pop r31\n\t"                                                                             \
        "pop r30\n\t"                                                                             \
        "pop r24\n\t"                                                                             \
        "out __SREG__, r24\n\t"                                                                   \
        "pop r24\n\t"                                                                             \
        "reti\n\t"                                                                                \
        :                                                                                         \
        : [udr_] "i"(&(udr)), [ucsrb_] "i"(&(ucsrb)), [buf] "i"(&tx_ring[u].buf[0]),            \
          [head] "i"(&tx_ring[u].head), [tail] "i"(&tx_ring[u].tail), [mask] "M"(RING - 1u),     \
          [no_udrie] "M"(0xFFu & ~(1u << (udrie))))

#if defined(__AVR_ATmega2560__)
ISR(USART1_RX_vect, ISR_NAKED) { RX_ISR_ASM(0, UDR1); }
ISR(USART0_RX_vect, ISR_NAKED) { RX_ISR_ASM(1, UDR0); }
ISR(USART1_UDRE_vect, ISR_NAKED) { UDRE_ISR_ASM(0, UDR1, UCSR1B, UDRIE1); }
ISR(USART0_UDRE_vect, ISR_NAKED) { UDRE_ISR_ASM(1, UDR0, UCSR0B, UDRIE0); }
static void uart_kick(uint8_t u) {
    if (u == 0u) UCSR1B |= (uint8_t)(1u << UDRIE1);
    else UCSR0B |= (uint8_t)(1u << UDRIE0);
}
#else
ISR(USART_RX_vect, ISR_NAKED) { RX_ISR_ASM(0, UDR0); }
ISR(USART_UDRE_vect, ISR_NAKED) { UDRE_ISR_ASM(0, UDR0, UCSR0B, UDRIE0); }
static void uart_kick(uint8_t u) {
    (void)u;
    UCSR0B |= (uint8_t)(1u << UDRIE0);
}
#endif

ISR(TIMER1_COMPA_vect) {
    tick_base += sub_ticks_cfg;
    GPIOR0 |= (uint8_t)(1u << FLAG_TICK);
}

void bsp_init(uint32_t sub_ticks) {
    MCUSR = 0;
    wdt_enable(WDTO_250MS);
    sub_ticks_cfg = (uint16_t)sub_ticks;
    defer_from = (uint16_t)((sub_ticks > DEFER_TICKS) ? (sub_ticks - DEFER_TICKS) : 0u);
    /* Timer1: CTC on OCR1A, prescaler 64. */
    TCCR1A = 0;
    TCCR1B = (uint8_t)((1u << WGM12) | (1u << CS11) | (1u << CS10));
    OCR1A = (uint16_t)(sub_ticks - 1u);
    TIMSK1 = (uint8_t)(1u << OCIE1A);
    /* UARTs, 8N1, RX interrupt. */
    UBRR0 = ubrr_for(N_UART == 1u ? WNC_APP_RADIO_BAUD : WNC_APP_BENCH_BAUD);
    UCSR0A = 0;
    UCSR0C = (uint8_t)((1u << UCSZ01) | (1u << UCSZ00));
    UCSR0B = (uint8_t)((1u << RXEN0) | (1u << TXEN0) | (1u << RXCIE0));
#if defined(__AVR_ATmega2560__)
    UBRR1 = ubrr_for(WNC_APP_RADIO_BAUD);
    UCSR1A = 0;
    UCSR1C = (uint8_t)((1u << UCSZ11) | (1u << UCSZ10));
    UCSR1B = (uint8_t)((1u << RXEN1) | (1u << TXEN1) | (1u << RXCIE1));
#endif
    /* ADC: AVcc reference, prescaler 128 (125 kHz at 16 MHz). */
    ADMUX = (uint8_t)(1u << REFS0);
    ADCSRA = (uint8_t)((1u << ADEN) | (1u << ADPS2) | (1u << ADPS1) | (1u << ADPS0));
    /* PWM: Timer0 and Timer2, fast PWM 8 bit, non-inverting, prescaler 64 (976 Hz). */
    TCCR0A = (uint8_t)((1u << COM0A1) | (1u << COM0B1) | (1u << WGM01) | (1u << WGM00));
    TCCR0B = (uint8_t)((1u << CS01) | (1u << CS00));
    TCCR2A = (uint8_t)((1u << COM2A1) | (1u << COM2B1) | (1u << WGM21) | (1u << WGM20));
    TCCR2B = (uint8_t)(1u << CS22);
    OCR0A = OCR0B = OCR2A = OCR2B = 0;
#if defined(__AVR_ATmega2560__)
    DDRB |= (uint8_t)((1u << PB7) | (1u << PB4));
    DDRG |= (uint8_t)(1u << PG5);
    DDRH |= (uint8_t)(1u << PH6);
#else
    DDRD |= (uint8_t)((1u << PD6) | (1u << PD5) | (1u << PD3));
    DDRB |= (uint8_t)(1u << PB3);
#endif
    DEBUG_DDR |= (uint8_t)((1u << DEBUG_BIT) | (1u << AWAKE_BIT));
    DEBUG_PORT |= (uint8_t)(1u << AWAKE_BIT);
    SMCR = 0; /* sleep mode idle (SM2..0 = 000): timers and UARTs keep running */
    sei();
}

uint32_t bsp_now(void) {
    uint32_t n;
    uint16_t t;
    uint8_t pending;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        n = tick_base;
        t = TCNT1;
        pending = (uint8_t)(TIFR1 & (1u << OCF1A));
        if (pending) t = TCNT1; /* the counter wrapped after the read: re-read after the wrap */
    }
    if (pending) n += sub_ticks_cfg;
    return n + t;
}

uint8_t bsp_take_tick(void) {
    uint8_t f;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        f = (uint8_t)(GPIOR0 & (1u << FLAG_TICK));
        GPIOR0 &= (uint8_t)~(1u << FLAG_TICK);
    }
    return f;
}

uint8_t bsp_streams_shared(void) { return N_UART == 1u; }

/* The copies below write and read the ring without `volatile`: a compiler barrier keeps them
 * before the volatile store of the index that publishes them (GCC may move non-volatile
 * accesses across a volatile one; the AVR itself does not reorder memory accesses). */
#define COMPILER_BARRIER() __asm__ __volatile__("" ::: "memory")

/* Copy n bytes out of / into a ring from index `at`, in at most two runs (the wrap). The ring's
 * bytes in that range belong to the caller's side until it publishes the new index (SPSC), so
 * dropping `volatile` for the copy is safe; the index reads and writes stay volatile. */
static void ring_copy_out(const ring_t *r, uint8_t at, uint8_t *dst, uint8_t n) {
    uint8_t first = (uint8_t)(RING - at) < n ? (uint8_t)(RING - at) : n;
    memcpy(dst, (const uint8_t *)&r->buf[at], first);
    memcpy(dst + first, (const uint8_t *)&r->buf[0], (size_t)(n - first));
}

static void ring_copy_in(ring_t *r, uint8_t at, const uint8_t *src, uint8_t n) {
    uint8_t first = (uint8_t)(RING - at) < n ? (uint8_t)(RING - at) : n;
    memcpy((uint8_t *)&r->buf[at], src, first);
    memcpy((uint8_t *)&r->buf[0], src + first, (size_t)(n - first));
}

size_t bsp_read(uint8_t stream, uint8_t *buf, size_t cap) {
    ring_t *r = &rx_ring[uart_of(stream)];
    /* A due tick comes first: the main loop's drain stops between chunks, so that a batch of
     * received bytes delays the tick work by at most one chunk (the bytes stay in the ring). */
    if (GPIOR0 & (1u << FLAG_TICK)) return 0;
    const uint8_t t = r->tail;
    uint8_t n = (uint8_t)((uint8_t)(r->head - t) & (RING - 1u)); /* later bytes: next call */
    if (n > cap) n = (uint8_t)cap;
    ring_copy_out(r, t, buf, n);
    COMPILER_BARRIER(); /* the copy is done before the slots are handed back */
    r->tail = (uint8_t)((uint8_t)(t + n) & (RING - 1u));
    return n;
}

size_t bsp_write(uint8_t stream, const uint8_t *buf, size_t n) {
    uint8_t u = uart_of(stream);
    ring_t *r = &tx_ring[u];
    const uint8_t h = r->head;
    /* Free space: one slot stays empty (head == tail means empty); space the UART frees after
     * this read is used by the next call. */
    uint8_t room = (uint8_t)((uint8_t)((uint8_t)(r->tail - h) - 1u) & (RING - 1u));
    uint8_t k = room;
    if (n < (size_t)room) k = (uint8_t)n;
    ring_copy_in(r, h, buf, k);
    COMPILER_BARRIER(); /* the bytes are in the ring before the handler may send them */
    r->head = (uint8_t)((uint8_t)(h + k) & (RING - 1u));
    if (k < n) tx_overflow += (uint32_t)(n - k);
    if (k > 0u) uart_kick(u);
    return k;
}

/* End of an ADC conversion: only wakes the CPU from the idle sleep in bsp_adc_read(). */
EMPTY_INTERRUPT(ADC_vect)

uint16_t bsp_adc_read(uint8_t channel) {
#if defined(__AVR_ATmega2560__)
    ADCSRB = (uint8_t)((channel & 0x08u) ? (1u << MUX5) : 0u);
#endif
    ADMUX = (uint8_t)((1u << REFS0) | (channel & 0x07u));
    ADCSRA |= (uint8_t)((1u << ADIE) | (1u << ADSC));
    /* The conversion takes 13 ADC clocks = 1664 CPU cycles: the CPU sleeps (idle mode: timers
     * and UARTs keep running, their interrupts are served) instead of polling, with the awake
     * pin low, so the CPU load counts only the work. The tick work's debug pin stays high. */
    cli();
    while (ADCSRA & (1u << ADSC)) {
        DEBUG_PORT &= (uint8_t)~(1u << AWAKE_BIT);
        sleep_enable();
        sei(); /* the instruction after sei runs before any interrupt: no lost wake-up */
        sleep_cpu();
        sleep_disable();
        cli();
        DEBUG_PORT |= (uint8_t)(1u << AWAKE_BIT);
    }
    sei();
    return ADC;
}

uint16_t bsp_pwm_top(void) { return 255u; }

void bsp_pwm_write(uint8_t channel, uint16_t duty) {
    uint8_t d = (uint8_t)(duty > 255u ? 255u : duty);
    switch (channel) {
    case 0: OCR0A = d; break;
    case 1: OCR0B = d; break;
    case 2: OCR2A = d; break;
    case 3: OCR2B = d; break;
    default: break;
    }
}

void bsp_watchdog_kick(void) { wdt_reset(); }

/* Not inlined (the image is built with -flto): hil.profile charges the wake-up checks to this
 * symbol (tests/hil/test_tick_cost_tools.py counts them with the interrupt handlers). */
__attribute__((noinline)) void bsp_idle(void) {
    /* Sleep until the tick or the end of a frame (see the file comment). Other wake-ups (a
     * transmitted byte, a byte inside a frame) only re-check the two flags and sleep again.
     * The awake pin stays low during that check (a few cycles, like the interrupt handlers it
     * follows), so that the pin has two edges per main-loop pass, not per interrupt. (Leaving
     * the sleep enable bit set for good would save four instructions per wake-up; tried: in
     * simavr 1.6 the image then lost ticks and its load doubled. Not understood, so not done.)
     * SMCR is written whole rather than read, modified and written (sleep_enable()): it holds
     * only the sleep mode, idle = 0 (bsp_init()), and the enable bit; 4 cycles less per wake-up
     * of a UART byte. */
    cli();
    DEBUG_PORT &= (uint8_t)~(1u << AWAKE_BIT);
    while (!(GPIOR0 & (1u << FLAG_TICK)) &&
           (!(GPIOR0 & (1u << FLAG_RX_WAKE)) || TCNT1 >= defer_from)) {
        SMCR = (uint8_t)(1u << SE);
        sei(); /* the instruction after sei runs before any interrupt: no lost wake-up */
        sleep_cpu();
        SMCR = 0u;
        cli();
    }
    GPIOR0 &= (uint8_t)~(1u << FLAG_RX_WAKE);
    DEBUG_PORT |= (uint8_t)(1u << AWAKE_BIT); /* after the waking ISR: not in the pin's duty */
    sei();
}

void bsp_debug_pin(uint8_t level) {
    if (level) DEBUG_PORT |= (uint8_t)(1u << DEBUG_BIT);
    else DEBUG_PORT &= (uint8_t)~(1u << DEBUG_BIT);
}

bsp_counters_t bsp_counters(void) {
    bsp_counters_t c;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        c.rx_overflow = rx_overflow;
        c.tx_overflow = tx_overflow;
    }
    return c;
}
