/* Host board: wnc_bsp.h on the host, driven by a simulator (see bsp_host.h). */
#include "bsp_host.h"

#include <string.h>

#include "wnc_common.h"

/* The ring index arithmetic below wraps with a mask; the length fits the uint16_t fields. */
WNC_STATIC_ASSERT((BSP_HOST_FIFO_BYTES & (BSP_HOST_FIFO_BYTES - 1u)) == 0u, host_fifo_pow2);
WNC_STATIC_ASSERT(BSP_HOST_FIFO_BYTES <= 0x8000u, host_fifo_fits_u16);
#define FIFO_MASK (BSP_HOST_FIFO_BYTES - 1u)

static bsp_host_t default_board;
static bsp_host_t *cur = &default_board;

/* UART index of a stream: both streams are UART 0 on a shared board. */
static uint8_t uart(const bsp_host_t *b, uint8_t stream) { return b->shared ? 0u : stream; }

/* Copies in at most two runs (the ring wraps once at most): the co-simulation moves about 100
 * bytes per node tick through these rings, a visible share of its node time byte by byte. */
static size_t fifo_put(bsp_host_fifo_t *f, const uint8_t *bytes, size_t n) {
    const size_t k = n < BSP_HOST_FIFO_BYTES - f->len ? n : BSP_HOST_FIFO_BYTES - f->len;
    const size_t tail = (size_t)(f->head + f->len) & FIFO_MASK;
    const size_t first = k < BSP_HOST_FIFO_BYTES - tail ? k : BSP_HOST_FIFO_BYTES - tail;
    memcpy(&f->buf[tail], bytes, first);
    memcpy(&f->buf[0], bytes + first, k - first);
    f->len = (uint16_t)(f->len + k);
    return k;
}

static size_t fifo_get(bsp_host_fifo_t *f, uint8_t *buf, size_t cap) {
    const size_t k = cap < f->len ? cap : f->len;
    const size_t first = k < BSP_HOST_FIFO_BYTES - f->head ? k : BSP_HOST_FIFO_BYTES - f->head;
    memcpy(buf, &f->buf[f->head], first);
    memcpy(buf + first, &f->buf[0], k - first);
    f->head = (uint16_t)((f->head + k) & FIFO_MASK);
    f->len = (uint16_t)(f->len - k);
    return k;
}

/* ---- simulator side (bsp_host.h) ---- */

void bsp_host_init(bsp_host_t *b, uint8_t shared) {
    if (!b) return;
    memset(b, 0, sizeof *b);
    b->shared = shared ? 1u : 0u;
}

void bsp_host_select(bsp_host_t *b) { cur = b ? b : &default_board; }

void bsp_host_set_now(bsp_host_t *b, uint32_t now) {
    if (b) b->now = now;
}

void bsp_host_irq_tick(bsp_host_t *b) {
    if (b) b->tick = 1u;
}

size_t bsp_host_rx_push(bsp_host_t *b, uint8_t stream, const uint8_t *bytes, size_t n) {
    if (!b || !bytes) return 0;
    size_t k = stream <= BSP_BENCH ? fifo_put(&b->rx[uart(b, stream)], bytes, n) : 0u;
    b->cnt.rx_overflow += (uint32_t)(n - k);
    return k;
}

size_t bsp_host_tx_take(bsp_host_t *b, uint8_t stream, uint8_t *buf, size_t cap) {
    if (!b || !buf || stream > BSP_BENCH) return 0;
    return fifo_get(&b->tx[uart(b, stream)], buf, cap);
}

void bsp_host_set_adc(bsp_host_t *b, uint8_t channel, uint16_t counts) {
    if (b && channel < BSP_HOST_ADC_CHANNELS) b->adc[channel] = counts;
}

uint16_t bsp_host_pwm(const bsp_host_t *b, uint8_t channel) {
    return (b && channel < BSP_HOST_PWM_CHANNELS) ? b->pwm[channel] : 0u;
}

/* ---- firmware side (wnc_bsp.h), on the selected board ---- */

void bsp_init(uint32_t sub_ticks) {
    /* The timer is the simulator's (bsp_host_irq_tick()); the period is kept so that it can
     * check that its ticks come every T_sub of the firmware's configuration. */
    cur->sub_ticks = sub_ticks;
    cur->inits++;
}

uint32_t bsp_now(void) { return cur->now; }

uint8_t bsp_take_tick(void) {
    if (!cur->tick) return 0u;
    cur->tick = 0u;
    cur->ticks_taken++;
    return 1u;
}

uint8_t bsp_streams_shared(void) { return cur->shared; }

size_t bsp_read(uint8_t stream, uint8_t *buf, size_t cap) {
    /* As on the boards: nothing while a tick is due, so the main loop turns to the tick. */
    if (!buf || stream > BSP_BENCH || cur->tick) return 0;
    return fifo_get(&cur->rx[uart(cur, stream)], buf, cap);
}

size_t bsp_write(uint8_t stream, const uint8_t *buf, size_t n) {
    if (!buf || stream > BSP_BENCH) return 0;
    size_t k = fifo_put(&cur->tx[uart(cur, stream)], buf, n);
    cur->cnt.tx_overflow += (uint32_t)(n - k);
    return k;
}

uint16_t bsp_adc_read(uint8_t channel) {
    cur->adc_reads++;
    return channel < BSP_HOST_ADC_CHANNELS ? cur->adc[channel] : 0u;
}

uint16_t bsp_pwm_top(void) { return BSP_HOST_PWM_TOP; }

void bsp_pwm_write(uint8_t channel, uint16_t duty) {
    if (channel < BSP_HOST_PWM_CHANNELS) {
        cur->pwm[channel] = duty > BSP_HOST_PWM_TOP ? (uint16_t)BSP_HOST_PWM_TOP : duty;
    }
}

void bsp_watchdog_kick(void) { cur->kicks++; }

void bsp_idle(void) { cur->idles++; }

void bsp_debug_pin(uint8_t level) {
    if (level && !cur->debug_level) cur->debug_pulses++;
    cur->debug_level = level ? 1u : 0u;
}

bsp_counters_t bsp_counters(void) { return cur->cnt; }
