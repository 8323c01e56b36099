/*
 * Intrusive host test of the PIC32 BSP logic (firmware/pic32/bsp_pic32.c is #included).
 *
 * The registers become a fake register file: plain cells for reads/writes; writes to the
 * SET/CLR/INV shadows are logged in order and folded into their register after each BSP call
 * (fold()), as the hardware applies them; a few registers behave like the peripheral (UART RX
 * FIFO, UART TX register, CAN FIFO user addresses). CP0 Count/Compare, di/ei and wait are test
 * variables. What this checks is the BSP's own arithmetic and bookkeeping, against independent
 * computations: bsp_now() = (Count - Count_at_init) / 240 exactly (64-bit reference), across the
 * Count wrap, the 2^32-tick wrap and late interrupts; Compare always on the tick grid; ring
 * overflow accounting; bench frames <-> CAN message objects; ADC scaling and channel validity;
 * PWM clipping; WDT key; pins; the ADC calibration copy. A fake core timer (Count advancing while
 * the handler runs, the timer request raised only when Count crosses Compare) checks the guard
 * against a Compare written behind Count.
 * With a file name as argument it also writes every register address the BSP touched (plain,
 * CLR/SET/INV shadow, 16-bit) there; tests/firmware/test_pic32_vendor.py checks each against
 * Microchip's device pack. The addresses and bits themselves are checked there, not here.
 */
#define PIC32_HOST_TEST 1

#include <stdint.h>
#include <stdio.h>
#include <string.h>

/* ---- fake register file ------------------------------------------------------------------ */
#define N_CELLS 512u
#define N_LOG 512u
static uint32_t cell_addr[N_CELLS], cell_val[N_CELLS];
static unsigned n_cells;
static uint32_t log_addr[N_LOG], log_val[N_LOG];
static unsigned n_log;
static uint16_t wdt_key;
static uint32_t shadow_seen[64], reg16_seen[8]; /* every shadow / 16-bit address used */
static unsigned n_shadow_seen, n_reg16_seen;

static void note(uint32_t *set, unsigned *n, unsigned cap, uint32_t a) {
    for (unsigned i = 0; i < *n; i++) {
        if (set[i] == a) return;
    }
    if (*n < cap) set[(*n)++] = a;
}

/* UART6 peripheral model */
static uint8_t uart_rx_q[512];
static unsigned uart_rx_n, uart_rx_pos;
static uint32_t uart_tx_out[512]; /* one slot per UTXREG write, in order */
static unsigned uart_tx_n;
static uint32_t uart_rx_cell;

static volatile uint32_t *cell(uint32_t a) {
    for (unsigned i = 0; i < n_cells; i++) {
        if (cell_addr[i] == a) return &cell_val[i];
    }
    if (n_cells == N_CELLS) {
        printf("FAIL: fake register file full\n");
        return &cell_val[0];
    }
    cell_addr[n_cells] = a;
    cell_val[n_cells] = 0u;
    return &cell_val[n_cells++];
}

static void set_usta_rxda(void);

static volatile uint32_t *fake_reg(uint32_t a);
static volatile uint32_t *fake_shadow(uint32_t a) {
    note(shadow_seen, &n_shadow_seen, 64u, a);
    if (n_log == N_LOG) return &log_val[0];
    log_addr[n_log] = a;
    log_val[n_log] = 0u;
    return &log_val[n_log++];
}

#define PIC32_REG(a) (*fake_reg((uint32_t)(a)))
static volatile uint16_t *fake_reg16(uint32_t a) {
    note(reg16_seen, &n_reg16_seen, 8u, a);
    return &wdt_key;
}
#define PIC32_REG16(a) (*fake_reg16((uint32_t)(a)))
#define PIC32_CLR(a) (*fake_shadow((uint32_t)(a) + 0x4u))
#define PIC32_SET(a) (*fake_shadow((uint32_t)(a) + 0x8u))
#define PIC32_INV(a) (*fake_shadow((uint32_t)(a) + 0xCu))

/* CAN message objects: TX writes go to tx_obj; RX reads pop rx_objs (FIFO not-empty cleared on
 * the last one, like the hardware after the final UINC). */
static uint32_t tx_obj[4];
static uint32_t rx_objs[8][4];
static unsigned rx_n, rx_pos;
static volatile uint32_t *fake_can_obj(uint32_t ua);
#define PIC32_CAN_OBJ(ua) fake_can_obj(ua)

/* CP0 and CPU primitives. A fake core timer: Count is a variable the test advances. With
 * `timer_model` on, Count also advances by `read_lag` at every read and by `write_lag` before a
 * Compare write lands (time the handler spends), and the timer request is raised only when
 * Count crosses Compare, as on the MIPS32 core: a Compare written behind Count stays silent
 * until Count wraps. Writing Compare clears the request. */
static uint32_t count_now, compare_val;
static uint8_t timer_model, ct_request;
static uint32_t read_lag, write_lag;
static uint32_t irq_enabled_flag;
static unsigned waits;
static void count_advance(uint32_t d);
static inline uint32_t cp0_count(void) {
    uint32_t c = count_now;
    if (timer_model) count_advance(read_lag);
    return c;
}
static inline void cp0_set_compare(uint32_t v) {
    if (timer_model) count_advance(write_lag);
    compare_val = v;
    ct_request = 0u;
}
static inline uint32_t irq_save(void) {
    uint32_t s = irq_enabled_flag;
    irq_enabled_flag = 0u;
    return s;
}
static inline void irq_restore(uint32_t s) { irq_enabled_flag = s; }
static inline void cpu_ei(void) { irq_enabled_flag = 1u; }
static inline void cpu_wait(void) { waits++; }

#include "../../../firmware/pic32/bsp_pic32.c"

static volatile uint32_t *fake_reg(uint32_t a) {
    if (a == PIC32_U6TXREG) { /* every access is one write: one transmitted byte */
        (void)cell(a);     /* recorded as touched */
        return &uart_tx_out[uart_tx_n < 511u ? uart_tx_n++ : 511u];
    }
    if (a == PIC32_U6RXREG) {
        (void)cell(a);
        uart_rx_cell = uart_rx_pos < uart_rx_n ? uart_rx_q[uart_rx_pos++] : 0u;
        set_usta_rxda();
        return &uart_rx_cell;
    }
    return cell(a);
}

static void set_usta_rxda(void) {
    volatile uint32_t *sta = cell(PIC32_U6STA);
    if (uart_rx_pos < uart_rx_n) *sta |= PIC32_U6STA_URXDA;
    else *sta &= ~PIC32_U6STA_URXDA;
}

static volatile uint32_t *fake_can_obj(uint32_t ua) {
    (void)ua;
    if (ua == 0x100u) return tx_obj;
    if (rx_pos < rx_n) {
        volatile uint32_t *o = rx_objs[rx_pos++];
        if (rx_pos == rx_n) *cell(PIC32_CFD1FIFOSTA2) = 0u;
        return o;
    }
    return rx_objs[0];
}

/* Apply the logged shadow writes in order (CLR = and-not, SET = or, INV = xor). */
static void fold(void) {
    for (unsigned i = 0; i < n_log; i++) {
        uint32_t base = log_addr[i] & ~0xFu;
        volatile uint32_t *r = cell(base);
        switch (log_addr[i] & 0xFu) {
        case 0x4u: *r &= ~log_val[i]; break;
        case 0x8u: *r |= log_val[i]; break;
        default: *r ^= log_val[i]; break;
        }
    }
    n_log = 0;
}

static uint32_t reg(uint32_t a) { return *cell(a); }
static void set_flag(const irq_t *q) { *cell(q->ifs) |= q->flag; }

/* Advance the fake Count by d; raise the core-timer request (and its IFS0 flag) if Count
 * crosses Compare on the way (Compare in (old, old + d], modulo 2^32). */
static void count_advance(uint32_t d) {
    uint32_t old = count_now;
    count_now += d;
    if (d && (uint32_t)(compare_val - old - 1u) < d) {
        ct_request = 1u;
        set_flag(&IRQ_CT);
    }
}

static int failures;
#define CHECK(c)                                                               \
    do {                                                                       \
        if (!(c)) {                                                            \
            printf("FAIL %s:%d: %s\n", __FILE__, __LINE__, #c);                \
            failures++;                                                        \
        }                                                                      \
    } while (0)

/* UART TX: with UTXBF = 0 (room in the hardware FIFO) one interrupt drains the whole ring. */
static void uart_tx_drain(void) {
    *cell(PIC32_U6STA) &= ~PIC32_U6STA_UTXBF;
    set_flag(&IRQ_U6TX);
    pic32_isr_dispatch();
    fold();
}

static void test_time_base(void) {
    const uint32_t sub = 1250u; /* T_s / r_p = 5 ms at 250 kHz */
    const uint32_t period = sub * 240u;
    count_now = 0xFFFF0000u; /* the Count wraps after 65536 counts */
    *cell(PIC32_ANSELA) = 0xFFFFFFFFu; /* reset: every analog-capable pin analog */
    *cell(PIC32_ANSELE) = 0xFFFFFFFFu;
    *cell(PIC32_DEVADC7) = 0x1234ABCDu; /* the factory calibration word */
    bsp_init(sub);
    fold();
    CHECK(irq_enabled_flag == 1u);
    CHECK(reg(PIC32_IEC0) & PIC32_IEC0_CTIE);           /* core timer enabled */
    CHECK(reg(PIC32_IEC5) & PIC32_IEC5_U6RXIE);         /* radio receive enabled */
    CHECK(reg(PIC32_IEC5) & PIC32_IEC5_CAN1IE);         /* bench receive enabled */
    CHECK((reg(PIC32_IPC41) & PIC32_IPC41_CAN1IP) == 1u << PIC32_IPC41_CAN1IP_POS);
    CHECK((reg(PIC32_IPC41) & PIC32_IPC41_U6RXIP) == 1u << PIC32_IPC41_U6RXIP_POS);
    CHECK((reg(PIC32_IPC0) & PIC32_IPC0_CTIP) == 1u << PIC32_IPC0_CTIP_POS);
    CHECK(!(reg(PIC32_ANSELA) & (PIC32_ANSELA_ANSA4 | PIC32_ANSELA_ANSA15))); /* digital */
    CHECK(!(reg(PIC32_ANSELE) & (PIC32_ANSELE_ANSE0 | PIC32_ANSELE_ANSE14)));
    CHECK((reg(PIC32_ANSELA) | PIC32_ANSELA_ANSA4 | PIC32_ANSELA_ANSA15) == 0xFFFFFFFFu);
    CHECK(reg(PIC32_U6RXR) == PIC32_PPS_U6RX_CODE && reg(PIC32_C1RXR) == PIC32_PPS_C1RX_CODE);
    CHECK(reg(PIC32_RPA4R) == PIC32_PPS_U6TX_CODE && reg(PIC32_RPE0R) == PIC32_PPS_C1TX_CODE);
    CHECK(reg(PIC32_CFGCON) & PIC32_CFGCON_IOLOCK); /* PPS locked again */
    CHECK(reg(PIC32_ADC7CFG) == 0x1234ABCDu);        /* calibration copied */
    CHECK((reg(PIC32_CFD1NBTCFG) >> PIC32_CFD1NBTCFG_BRP_POS) + 1u ==
          PIC32_CAN_CLK_HZ / (CAN_BITRATE * CAN_TQ_PER_BIT));
    CHECK(PIC32_CAN_CLK_HZ / ((reg(PIC32_CFD1NBTCFG) >> PIC32_CFD1NBTCFG_BRP_POS) + 1u) /
              (1u + ((reg(PIC32_CFD1NBTCFG) >> PIC32_CFD1NBTCFG_TSEG1_POS) & 0xFFu) + 1u +
               ((reg(PIC32_CFD1NBTCFG) >> PIC32_CFD1NBTCFG_TSEG2_POS) & 0x7Fu) + 1u) ==
          500000u); /* 500 kbit/s from the register fields, at the assumed CAN clock */
    CHECK(compare_val == (uint32_t)(0xFFFF0000u + period));
    /* Start near the 2^32-tick wrap: tick_count such that n * sub wraps within 10 ticks. */
    const uint32_t k0 = (uint32_t)((0x100000000ull - 10ull * sub) / sub);
    tick_count = k0;
    uint64_t c64 = 0xFFFF0000u; /* unwrapped Count */
    const uint64_t c0 = c64;
    uint32_t last = bsp_now(), lcg = 12345u;
    unsigned ticks_seen = 0, late = 0;
    uint8_t holding = 0u;
    for (unsigned step = 0; step < 20000u; step++) {
        lcg = lcg * 1103515245u + 12345u;
        c64 += 1u + (lcg >> 16) % 40000u; /* 1 .. 40000 counts per step */
        count_now = (uint32_t)c64;
        /* The compare interrupt is raised when Count passes Compare; every 7th time it is
         * serviced only later (up to ~2.5 periods), to exercise bsp_now() while pending and
         * the catch-up of the handler. */
        uint8_t due = (int32_t)(count_now - compare_val) >= 0;
        if (due) set_flag(&IRQ_CT);
        if (due && step % 7u == 0u) holding = 1u; /* service this one > 2 periods late */
        uint8_t hold = holding && (uint32_t)(count_now - compare_val) < 2u * period;
        if (due && !hold) {
            holding = 0u;
            uint32_t ticks_before = tick_count;
            pic32_isr_dispatch();
            fold();
            if (tick_count - ticks_before > 1u) late++;
            CHECK((int32_t)(compare_val - count_now) > 0);              /* next one in the future */
            CHECK((uint32_t)(compare_val - (uint32_t)c0) % period == 0u); /* on the tick grid */
            CHECK(!(reg(PIC32_IFS0) & PIC32_IFS0_CTIF));                /* flag cleared */
            ticks_seen += bsp_take_tick();
            CHECK(bsp_take_tick() == 0u); /* consumed */
        }
        uint32_t now = bsp_now();
        uint32_t ref = (uint32_t)((uint64_t)k0 * sub + (c64 - c0) / 240u);
        CHECK(now == ref);
        CHECK((int32_t)(now - last) >= 0); /* monotonic across both wraps */
        last = now;
    }
    if ((int32_t)(count_now - compare_val) >= 0) { /* service what is pending, then count */
        set_flag(&IRQ_CT);
        pic32_isr_dispatch();
        fold();
    }
    CHECK((uint64_t)(tick_count - k0) == (c64 - c0) / period); /* no tick lost or doubled */
    CHECK((uint32_t)(tick_count * sub) < (uint32_t)(k0 * sub)); /* n * sub wrapped */
    printf("time base: %u ticks, %u serviced late (catch-up), %u steps\n", ticks_seen, late, 20000u);
    CHECK(late > 0u && ticks_seen > 500u);
}

static void test_uart(void) {
    uint8_t out[300];
    for (unsigned i = 0; i < sizeof out; i++) out[i] = (uint8_t)(i * 7u + 1u);
    size_t q = bsp_write(BSP_RADIO, out, sizeof out);
    fold();
    CHECK(q == RING);
    CHECK(bsp_counters().tx_overflow == sizeof out - RING);
    CHECK(reg(PIC32_IEC5) & PIC32_IEC5_U6TXIE);
    uart_tx_drain();
    CHECK(uart_tx_n == RING);
    unsigned same = 0;
    for (unsigned i = 0; i < RING; i++) same += uart_tx_out[i] == out[i];
    CHECK(same == RING);
    CHECK(!(reg(PIC32_IEC5) & PIC32_IEC5_U6TXIE)); /* drained: off */

    for (unsigned i = 0; i < 300u; i++) uart_rx_q[i] = (uint8_t)(255u - i);
    uart_rx_n = 300u;
    uart_rx_pos = 0u;
    set_usta_rxda();
    set_flag(&IRQ_U6RX);
    uint32_t rx_before = bsp_counters().rx_overflow;
    pic32_isr_dispatch();
    fold();
    uint8_t in[400];
    size_t n = bsp_read(BSP_RADIO, in, sizeof in);
    CHECK(n == RING && memcmp(in, uart_rx_q, RING) == 0);
    CHECK(bsp_counters().rx_overflow - rx_before == 300u - RING);
    CHECK(bsp_read(BSP_RADIO, in, sizeof in) == 0u);
    CHECK(bsp_streams_shared() == 0u);
}

static void test_can(void) {
    /* Application -> CAN: one bench frame per bsp_write, object checked word by word. */
    *cell(PIC32_CFD1FIFOUA1) = 0x100u;
    *cell(PIC32_CFD1FIFOSTA1) = PIC32_CFD1FIFOSTA1_TFNRFNIF;
    wnc_bench_frame_t f = {0x201u, 6u, {1, 2, 3, 4, 5, 6, 0, 0}};
    uint8_t bytes[WNC_BENCH_MAX_LEN];
    size_t nb = wnc_bench_encode(&f, bytes, sizeof bytes);
    *cell(PIC32_CFD1FIFOCON1) = 0u;
    CHECK(bsp_write(BSP_BENCH, bytes, nb) == nb);
    fold();
    CHECK(tx_obj[0] == 0x201u && tx_obj[1] == 6u);
    CHECK(tx_obj[2] == 0x04030201u && tx_obj[3] == 0x00000605u);
    CHECK((reg(PIC32_CFD1FIFOCON1) & (PIC32_CFD1FIFOCON1_UINC | PIC32_CFD1FIFOCON1_TXREQ)) ==
          (PIC32_CFD1FIFOCON1_UINC | PIC32_CFD1FIFOCON1_TXREQ));
    /* FIFO full: the whole frame is dropped and counted. */
    *cell(PIC32_CFD1FIFOSTA1) = 0u;
    uint32_t tx_before = bsp_counters().tx_overflow;
    CHECK(bsp_write(BSP_BENCH, bytes, nb) == 0u);
    CHECK(bsp_counters().tx_overflow - tx_before == nb);

    /* CAN -> application: a standard frame, an extended one (ignored), an FD one (ignored). */
    uint32_t std_obj[4] = {0x105u, 8u, 0xDDCCBBAAu, 0x44332211u};
    uint32_t ext_obj[4] = {0x105u, 8u | PIC32_CFD_OBJ_IDE, 0u, 0u};
    uint32_t fd_obj[4] = {0x106u, 8u | PIC32_CFD_OBJ_FDF, 0u, 0u};
    memcpy(rx_objs[0], std_obj, sizeof std_obj);
    memcpy(rx_objs[1], ext_obj, sizeof ext_obj);
    memcpy(rx_objs[2], fd_obj, sizeof fd_obj);
    rx_n = 3u;
    rx_pos = 0u;
    *cell(PIC32_CFD1FIFOSTA2) = PIC32_CFD1FIFOSTA2_TFNRFNIF;
    set_flag(&IRQ_CAN1);
    pic32_isr_dispatch();
    fold();
    CHECK(rx_pos == 3u);
    uint8_t in[64];
    size_t n = bsp_read(BSP_BENCH, in, sizeof in);
    CHECK(n == 13u);
    wnc_bench_dec_t d;
    wnc_bench_dec_init(&d);
    wnc_bench_frame_t g;
    int got = 0;
    for (size_t i = 0; i < n; i++) got += wnc_bench_dec_push(&d, in[i], &g);
    CHECK(got == 1 && g.id == 0x105u && g.dlc == 8u);
    const uint8_t want[8] = {0xAA, 0xBB, 0xCC, 0xDD, 0x11, 0x22, 0x33, 0x44};
    CHECK(memcmp(g.data, want, 8) == 0);
    CHECK(!(reg(PIC32_IFS5) & PIC32_IFS5_CAN1IF));
}

static void test_adc_pwm_wdt_idle(void) {
    *cell(PIC32_ADCDSTAT1) = 1u << 3;
    *cell(PIC32_ADCDATA0 + 3u * PIC32_ADCDATA_STRIDE) = 0xABCu;
    CHECK(bsp_adc_read(3) == (0xABCu >> 2));
    CHECK((reg(PIC32_ADCCON3) & PIC32_ADCCON3_ADINSEL) == 3u);
    CHECK(reg(PIC32_ADCCON3) & PIC32_ADCCON3_RQCNVRT);
    /* AN45 exists (ADCDSTAT2 bit 13); AN28..AN32, AN42..AN44 and AN54.. do not: 0, no request. */
    *cell(PIC32_ADCDSTAT2) = 1u << (45u - 32u);
    *cell(PIC32_ADCDATA0 + 45u * PIC32_ADCDATA_STRIDE) = 0x800u;
    CHECK(bsp_adc_read(45) == (0x800u >> 2));
    CHECK((reg(PIC32_ADCCON3) & PIC32_ADCCON3_ADINSEL) == 45u);
    const uint8_t absent[] = {28, 29, 30, 31, 32, 42, 43, 44, 54, 63, 64, 200};
    unsigned refused = 0;
    for (unsigned i = 0; i < sizeof absent; i++) {
        *cell(PIC32_ADCCON3) = 0u;
        refused += bsp_adc_read(absent[i]) == 0u && reg(PIC32_ADCCON3) == 0u;
    }
    CHECK(refused == sizeof absent);
    unsigned valid = 0; /* every channel the part has is accepted: 28 + 9 + 9 */
    for (unsigned ch = 0; ch < 64u; ch++) {
        uint32_t st = 0u;
        valid += adc_ready_bit((uint8_t)ch, &st) != 0u;
    }
    CHECK(valid == 46u);
    CHECK(bsp_pwm_top() == 3000u);
    bsp_pwm_write(1, 5000u);
    CHECK(reg(PIC32_OC2RS) == 3000u);
    bsp_pwm_write(0, 1234u);
    CHECK(reg(PIC32_OC1RS) == 1234u);
    bsp_pwm_write(3, 7u);
    CHECK(reg(PIC32_OC4RS) == 7u);
    bsp_pwm_write(4, 1u); /* no fifth channel: ignored */
    wdt_key = 0u;
    bsp_watchdog_kick();
    CHECK(wdt_key == 0x5743u);
    /* Idle: no wait while a tick or a byte is pending; interrupts on afterwards. */
    unsigned w0 = waits;
    tick_flag = 1u;
    bsp_idle();
    CHECK(waits == w0 && irq_enabled_flag == 1u);
    tick_flag = 0u;
    bsp_idle();
    CHECK(waits == w0 + 1u && irq_enabled_flag == 1u);
    bsp_debug_pin(1);
    fold();
    CHECK(reg(PIC32_LATD) & PIC32_LATD_LATD5);
    bsp_debug_pin(0);
    fold();
    CHECK(!(reg(PIC32_LATD) & PIC32_LATD_LATD5));
}

/* Run the fake core timer from the current Count to `until` in steps of `step` counts,
 * servicing the core-timer interrupt whenever its flag is raised. @return the Count at the
 * first tick accounted during the run, or `until` + 1 if there was none. */
static uint32_t run_timer(uint32_t until, uint32_t step) {
    uint32_t first = until + 1u;
    uint8_t seen = 0u;
    while ((int32_t)(until - count_now) > 0) {
        count_advance(step);
        if (reg(PIC32_IFS0) & PIC32_IFS0_CTIF) {
            uint32_t before = tick_count, at = count_now;
            pic32_isr_dispatch();
            fold();
            if (tick_count != before && !seen) {
                seen = 1u;
                first = at;
            }
        }
    }
    return first;
}

/* The guard: a handler delayed until the next tick is a few counts away writes Compare behind
 * Count (the write lands `write_lag` counts after its last read of Count). The next tick must
 * still come within one period, no tick lost or counted twice. */
static void test_core_timer_race(void) {
    const uint32_t sub = 1250u, period = sub * 240u;
    timer_model = 0u;
    count_now = 0x7FFF0000u;
    core_timer_init(sub);
    fold();
    const uint32_t c0 = count_now;
    timer_model = 1u;
    read_lag = 3u;  /* counts per instruction sequence between two reads of Count */
    write_lag = 0u;
    (void)run_timer(c0 + 3u * period + 100u, 97u); /* three ordinary ticks */
    CHECK(tick_count == 3u);
    /* Request raised at Compare = B + P, handler held off until the tick after is 5 away. */
    const uint32_t b_next = compare_val; /* B + P */
    while ((int32_t)(count_now - (b_next + period - 5u)) < 0) count_advance(1u);
    CHECK(reg(PIC32_IFS0) & PIC32_IFS0_CTIF);
    write_lag = 20u; /* the Compare write lands after Count has passed the value written */
    uint32_t ticks_before = tick_count;
    pic32_isr_dispatch();
    fold();
    write_lag = 0u;
    const uint32_t returned_at = count_now;
    CHECK(tick_count - ticks_before == 2u);            /* both elapsed ticks accounted */
    CHECK((int32_t)(compare_val - count_now) > 0);      /* Compare ahead of Count again */
    CHECK((uint32_t)(compare_val - c0) % period == 0u); /* on the tick grid */
    uint32_t next_at = run_timer(returned_at + 2u * period, 50u);
    CHECK((uint32_t)(next_at - returned_at) <= period); /* the next tick within one period */
    CHECK(tick_count == (count_now - c0) / period);     /* no tick lost or doubled */
    /* A spurious entry (flag set, Count short of the next tick) accounts nothing. */
    (void)bsp_take_tick();
    ticks_before = tick_count;
    set_flag(&IRQ_CT);
    pic32_isr_dispatch();
    fold();
    CHECK(tick_count == ticks_before && bsp_take_tick() == 0u);
    printf("core timer race: next tick %u counts after the late handler (period %u)\n",
           (unsigned)(next_at - returned_at), (unsigned)period);
    timer_model = 0u;
}

/* Every register address the BSP touched, for the vendor check (one per line:
 * "reg|shadow|reg16 0xADDRESS"). @return 0 on success. */
static int dump_addresses(const char *path) {
    FILE *f = fopen(path, "w");
    if (!f) return 1;
    for (unsigned i = 0; i < n_cells; i++) fprintf(f, "reg 0x%08X\n", (unsigned)cell_addr[i]);
    for (unsigned i = 0; i < n_shadow_seen; i++) {
        fprintf(f, "shadow 0x%08X\n", (unsigned)shadow_seen[i]);
    }
    for (unsigned i = 0; i < n_reg16_seen; i++) {
        fprintf(f, "reg16 0x%08X\n", (unsigned)reg16_seen[i]);
    }
    return fclose(f) != 0;
}

int main(int argc, char **argv) {
    test_time_base();
    test_uart();
    test_can();
    test_adc_pwm_wdt_idle();
    test_core_timer_race();
    if (argc > 1 && dump_addresses(argv[1])) {
        printf("FAIL: cannot write %s\n", argv[1]);
        failures++;
    }
    if (failures) {
        printf("test_bsp_host: %d failures\n", failures);
        return 1;
    }
    printf("test_bsp_host: all checks passed\n");
    return 0;
}
