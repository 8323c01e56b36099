/* wnc_hil — see wnc_hil.h. */
#include "wnc_hil.h"

#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "avr_extint.h"
#include "avr_ioport.h"
#include "avr_uart.h"
#include "sim_avr.h"
#include "sim_cycle_timers.h"
#include "sim_elf.h"

enum { N_UARTS = 4, QCAP = 1u << 16, MAX_PINS = 8, EVCAP = 1u << 16 };

/* AVR instruction set manual: SLEEP is 0x9588. */
#define AVR_SLEEP_OPCODE 0x9588u

typedef struct {
    uint8_t bytes[QCAP];
    uint64_t cycles[QCAP];
    size_t head, len;
} byteq_t;

typedef struct {
    wnc_hil_t *h;
    int index;
    int present;
    int accepts; /* XON seen, no XOFF since */
    avr_irq_t *in_irq;
    byteq_t rx; /* host -> MCU */
    byteq_t tx; /* MCU -> host */
} uart_t;

typedef struct {
    wnc_hil_t *h;
    uint8_t id;
} pin_t;

struct wnc_hil {
    avr_t *avr;
    uart_t uart[N_UARTS];
    pin_t pins[MAX_PINS];
    size_t n_pins;
    uint64_t ev_cycle[EVCAP];
    uint8_t ev_pin[EVCAP], ev_level[EVCAP];
    size_t ev_head, ev_len;
    int crashed;
    uint64_t sleep_cycles; /* cycles spent asleep since load */
    uint64_t irq_entries, irq_wakeups; /* interrupt entries since load; of them, from sleep */
    avr_flashaddr_t vectors_end;       /* byte address after the last interrupt vector */
    uint64_t *prof; /* cycles spent at each flash word address, or NULL: profiling off */
    size_t prof_words;
};

static int q_push(byteq_t *q, uint8_t b, uint64_t cycle) {
    if (q->len == QCAP) return 0;
    size_t at = (q->head + q->len) % QCAP;
    q->bytes[at] = b;
    q->cycles[at] = cycle;
    q->len++;
    return 1;
}

static void on_out(struct avr_irq_t *irq, uint32_t value, void *param) {
    (void)irq;
    uart_t *u = param;
    if (!q_push(&u->tx, (uint8_t)value, u->h->avr->cycle))
        fprintf(stderr, "wnc_hil: UART%d output queue full, byte dropped\n", u->index);
}

static void on_xon(struct avr_irq_t *irq, uint32_t value, void *param) {
    (void)irq; (void)value;
    ((uart_t *)param)->accepts = 1;
}

static void on_xoff(struct avr_irq_t *irq, uint32_t value, void *param) {
    (void)irq; (void)value;
    ((uart_t *)param)->accepts = 0;
}

static void on_pin(struct avr_irq_t *irq, uint32_t value, void *param) {
    (void)irq;
    pin_t *p = param;
    wnc_hil_t *h = p->h;
    if (h->ev_len == EVCAP) return; /* oldest kept: the host reads them regularly */
    size_t at = (h->ev_head + h->ev_len) % EVCAP;
    h->ev_cycle[at] = h->avr->cycle;
    h->ev_pin[at] = p->id;
    h->ev_level[at] = (uint8_t)(value != 0);
    h->ev_len++;
}

/* simavr's default sleep callback ("raw" mode) usleep()s for every sleep of the MCU, pacing the
 * simulation to real time from below; in lockstep the cycle counter is the only time, and a
 * real-time caller paces itself (hil/live_uno.py), so a sleep costs no host time. */
static void no_host_sleep(avr_t *avr, avr_cycle_count_t how_long) {
    (void)avr;
    (void)how_long;
}

wnc_hil_t *wnc_hil_open(const char *elf_path, const char *mcu, uint32_t freq_hz) {
    if (!elf_path) return NULL;
    elf_firmware_t fw;
    memset(&fw, 0, sizeof fw);
    /* simavr 1.6 prints "Loaded N .text ..." on stdout while reading the ELF, whatever the log
     * level; stdout belongs to the host program (`wnc ... --json`), so fd 1 goes to /dev/null. */
    fflush(stdout);
    int saved = dup(1), devnull = open("/dev/null", O_WRONLY);
    if (saved >= 0 && devnull >= 0) dup2(devnull, 1);
    int rd = elf_read_firmware(elf_path, &fw);
    fflush(stdout);
    if (saved >= 0) {
        dup2(saved, 1);
        close(saved);
    }
    if (devnull >= 0) close(devnull);
    if (rd != 0) {
        fprintf(stderr, "wnc_hil: cannot read ELF %s\n", elf_path);
        return NULL;
    }
    const char *name = mcu ? mcu : fw.mmcu;
    avr_t *avr = avr_make_mcu_by_name(name);
    if (!avr) {
        fprintf(stderr, "wnc_hil: unknown MCU '%s'\n", name);
        return NULL;
    }
    wnc_hil_t *h = calloc(1, sizeof *h);
    if (!h) return NULL;
    h->avr = avr;
    avr_init(avr);
    avr->sleep = no_host_sleep;
    avr->log = LOG_WARNING;
    fw.frequency = freq_hz ? freq_hz : (fw.frequency ? fw.frequency : 16000000u);
    /* A board powered at 5 V with AVcc tied to Vcc and AREF decoupled (Arduino): the ADC
     * model needs the voltages (mV). */
    if (!fw.vcc) fw.vcc = 5000;
    if (!fw.avcc) fw.avcc = 5000;
    if (!fw.aref) fw.aref = 5000;
    avr_load_firmware(avr, &fw);
    /* simavr 1.6 polls a level-triggered external interrupt pin every cycle or two ("strict"
     * level triggering, a cycle timer) while the pin is low, as unconnected pins are here:
     * 14 M extra steps per simulated second on the Uno, 30x its cost. The images enable no
     * external interrupt (firmware/avr: no EIMSK), so a level is never sampled: turn it off. */
    for (uint8_t i = 0; i < EXTINT_COUNT; i++) avr_extint_set_strict_lvl_trig(avr, i, 0);
    /* The vector table ends after the highest vector the MCU model registered. */
    for (int v = 0; v < avr->interrupts.vector_count; v++) {
        const avr_int_vector_t *iv = avr->interrupts.vector[v];
        if (!iv) continue;
        avr_flashaddr_t end = (avr_flashaddr_t)(iv->vector + 1u) * avr->vector_size;
        if (end > h->vectors_end) h->vectors_end = end;
    }
    for (int i = 0; i < N_UARTS; i++) {
        uart_t *u = &h->uart[i];
        u->h = h;
        u->index = i;
        uint32_t flags = 0;
        /* Probe: the ioctl fails for UARTs the MCU does not have. */
        if (avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0' + i), &flags) != 0) continue;
        u->present = 1;
        flags &= ~(uint32_t)AVR_UART_FLAG_STDIO; /* raw bytes, no echo to our stdout */
        avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0' + i), &flags);
        u->in_irq = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0' + i), UART_IRQ_INPUT);
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0' + i), UART_IRQ_OUTPUT),
                                on_out, u);
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0' + i), UART_IRQ_OUT_XON),
                                on_xon, u);
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0' + i), UART_IRQ_OUT_XOFF),
                                on_xoff, u);
    }
    return h;
}

void wnc_hil_close(wnc_hil_t *h) {
    if (!h) return;
    avr_terminate(h->avr);
    free(h->prof);
    free(h);
}

uint32_t wnc_hil_freq_hz(const wnc_hil_t *h) { return h ? h->avr->frequency : 0; }

uint64_t wnc_hil_cycle(const wnc_hil_t *h) { return h ? h->avr->cycle : 0; }

uint64_t wnc_hil_sleep_cycles(const wnc_hil_t *h) { return h ? h->sleep_cycles : 0; }

uint64_t wnc_hil_irq_entries(const wnc_hil_t *h, uint64_t *from_sleep) {
    if (from_sleep) *from_sleep = h ? h->irq_wakeups : 0;
    return h ? h->irq_entries : 0;
}

static void feed(uart_t *u) {
    while (u->present && u->rx.len > 0 && u->accepts) {
        uint8_t b = u->rx.bytes[u->rx.head];
        u->rx.head = (u->rx.head + 1) % QCAP;
        u->rx.len--;
        avr_raise_irq(u->in_irq, b);
    }
}

/* A cycle timer at the target of wnc_hil_run_until(): simavr's sleep skips to the next cycle
 * timer (up to 1 ms at the Uno's tick), so without it a sleeping MCU would overshoot the
 * target and take the host's next bytes late. It does nothing: the MCU sleeps on. */
static avr_cycle_count_t at_target(avr_t *avr, avr_cycle_count_t when, void *param) {
    (void)avr;
    (void)when;
    (void)param;
    return 0;
}

int wnc_hil_run_until(wnc_hil_t *h, uint64_t cycle) {
    if (!h) return WNC_HIL_ERR_ARG;
    if (!h->crashed && h->avr->cycle < cycle)
        avr_cycle_timer_register(h->avr, cycle - h->avr->cycle, at_target, h);
    while (!h->crashed && h->avr->cycle < cycle) {
        for (int i = 0; i < N_UARTS; i++) feed(&h->uart[i]);
        /* Each step's cycles are work or sleep. simavr 1.6 adds the sleep until the next timer
         * event to the step that executes SLEEP, so a step at a SLEEP opcode is 1 cycle of work
         * (the instruction) and sleep for the rest; a step that starts asleep is sleep. simavr
         * charges no cycles for an interrupt's entry: entries are counted instead (a step that
         * ends at a vector it did not start in), and the caller adds the datasheet's response
         * time (wnc_hil_irq_entries()). The profile charges work to the step's start address. */
        avr_flashaddr_t pc = h->avr->pc;
        uint64_t c0 = h->avr->cycle;
        int asleep = h->avr->state == cpu_Sleeping;
        int at_sleep = !asleep && pc + 1u <= h->avr->flashend &&
                       (h->avr->flash[pc] | (h->avr->flash[pc + 1u] << 8)) == AVR_SLEEP_OPCODE;
        int state = avr_run(h->avr);
        uint64_t dc = h->avr->cycle - c0, slept = 0;
        if (asleep) {
            slept = dc;
        } else if (at_sleep) {
            slept = dc > 1u ? dc - 1u : 0u;
        }
        h->sleep_cycles += slept;
        avr_flashaddr_t pc_after = h->avr->pc;
        if (pc_after != 0u && pc_after < h->vectors_end && !(pc < h->vectors_end)) {
            h->irq_entries++;
            if (asleep || at_sleep) h->irq_wakeups++;
        }
        if (h->prof) {
            if (pc / 2u < h->prof_words) h->prof[pc / 2u] += dc - slept;
            h->prof[h->prof_words] += slept;
        }
        if (state == cpu_Crashed || state == cpu_Done) h->crashed = 1;
    }
    avr_cycle_timer_cancel(h->avr, at_target, h);
    return h->crashed ? WNC_HIL_ERR_CRASHED : WNC_HIL_OK;
}

static uart_t *uart_of(wnc_hil_t *h, char uart) {
    if (!h || uart < '0' || uart >= '0' + N_UARTS) return NULL;
    uart_t *u = &h->uart[uart - '0'];
    return u->present ? u : NULL;
}

int wnc_hil_uart_send(wnc_hil_t *h, char uart, const uint8_t *data, size_t len) {
    uart_t *u = uart_of(h, uart);
    if (!u || (!data && len)) return WNC_HIL_ERR_ARG;
    if (u->rx.len + len > QCAP) return WNC_HIL_ERR_FULL;
    for (size_t i = 0; i < len; i++) q_push(&u->rx, data[i], h->avr->cycle);
    return (int)len;
}

size_t wnc_hil_uart_pending(const wnc_hil_t *h, char uart) {
    uart_t *u = uart_of((wnc_hil_t *)h, uart);
    return u ? u->rx.len : 0;
}

size_t wnc_hil_uart_recv(wnc_hil_t *h, char uart, uint8_t *data, uint64_t *cycles, size_t cap) {
    uart_t *u = uart_of(h, uart);
    if (!u || !data) return 0;
    size_t n = 0;
    while (n < cap && u->tx.len > 0) {
        data[n] = u->tx.bytes[u->tx.head];
        if (cycles) cycles[n] = u->tx.cycles[u->tx.head];
        u->tx.head = (u->tx.head + 1) % QCAP;
        u->tx.len--;
        n++;
    }
    return n;
}

int wnc_hil_watch_pin(wnc_hil_t *h, char port, uint8_t bit) {
    if (!h || bit > 7 || h->n_pins == MAX_PINS) return WNC_HIL_ERR_ARG;
    avr_irq_t *irq = avr_io_getirq(h->avr, AVR_IOCTL_IOPORT_GETIRQ(port), bit);
    if (!irq) return WNC_HIL_ERR_ARG;
    pin_t *p = &h->pins[h->n_pins];
    p->h = h;
    p->id = (uint8_t)h->n_pins;
    h->n_pins++;
    avr_irq_register_notify(irq, on_pin, p);
    return WNC_HIL_OK;
}

size_t wnc_hil_pin_events(wnc_hil_t *h, uint64_t *cycles, uint8_t *pin_ids, uint8_t *levels,
                          size_t cap) {
    if (!h || !cycles || !pin_ids || !levels) return 0;
    size_t n = 0;
    while (n < cap && h->ev_len > 0) {
        cycles[n] = h->ev_cycle[h->ev_head];
        pin_ids[n] = h->ev_pin[h->ev_head];
        levels[n] = h->ev_level[h->ev_head];
        h->ev_head = (h->ev_head + 1) % EVCAP;
        h->ev_len--;
        n++;
    }
    return n;
}

int wnc_hil_profile_start(wnc_hil_t *h) {
    if (!h) return WNC_HIL_ERR_ARG;
    size_t words = ((size_t)h->avr->flashend + 1u) / 2u;
    if (!h->prof) {
        h->prof = calloc(words + 1u, sizeof *h->prof); /* + 1: the sleep entry */
        if (!h->prof) return WNC_HIL_ERR_ARG;
        h->prof_words = words;
    } else {
        memset(h->prof, 0, (words + 1u) * sizeof *h->prof);
    }
    return WNC_HIL_OK;
}

size_t wnc_hil_profile_read(const wnc_hil_t *h, uint64_t *cycles, size_t cap) {
    if (!h || !h->prof || !cycles) return 0;
    size_t n = cap < h->prof_words + 1u ? cap : h->prof_words + 1u;
    memcpy(cycles, h->prof, n * sizeof *cycles);
    return n;
}
