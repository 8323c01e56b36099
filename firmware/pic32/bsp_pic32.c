/*
 * Board support for the PIC32MK1024MCM100 (see wnc_bsp.h, bsp_pic32.h, docs/pic32.md).
 *
 * Time base: MIPS core timer, CP0 Count at SYSCLK/2 = 60 MHz; the Compare interrupt (vector 0)
 * is the periodic tick every sub_ticks * 240 counts, advanced from the previous Compare value so
 * that ticks never drift, and re-checked against Count after every Compare write (a Compare
 * written behind Count would match again only after the 2^32-count wrap, ~71 s).
 * Interrupts: EVIC in single-vector mode, one entry (crt0.S) that calls pic32_isr_dispatch(),
 * which polls the enabled flags; all sources at priority 1, no nesting.
 * Radio: UART6 8N1, interrupt-driven rings (the MCM Curiosity Pro wires UART6 to its USB-UART
 * bridge). Bench link: CAN FD module 1 in classic CAN 2.0 mode (every bench frame has <= 8 data
 * bytes); FIFO 1 transmits, FIFO 2 receives (filter 0 accepts all), message RAM in system RAM.
 * The bench stream keeps the byte interface of wnc_bsp.h: bsp_write(BSP_BENCH) decodes the UART
 * bench framing of wnc_bench.h and sends one CAN frame per bench frame (id and data 1:1), and the
 * CAN receive interrupt encodes each received frame back into that framing in the bench RX ring.
 * So bsp_streams_shared() = 0 and the application is unchanged.
 * ADC: ADCHS shared core (ADC7) with its factory calibration (DEVADC7 -> ADC7CFG), software-
 * triggered single conversion on an input that exists (AN0-27, 33-41, 45-53); the 12-bit result
 * is returned as 10-bit counts (>> 2) so the node's TOML scaling is the same on every board.
 * PWM: OC1..OC4 in PWM mode on Timer 2 (PBCLK3 = 60 MHz, 20 kHz, top 3000).
 * Watchdog: enabled in software (WDTCON.ON); period from the WDTPS configuration word.
 * Every address, bit and vector is a literal of pic32mk_regs.h, which
 * tests/firmware/test_pic32_vendor.py checks against Microchip's device pack.
 */
#include "bsp_pic32.h"

#include "wnc_bench.h"
#include "wnc_bsp.h"
#include "wnc_common.h"

#define RING 256u /* bytes per ring (power of two): > ten frames of either kind */
WNC_STATIC_ASSERT((RING & (RING - 1u)) == 0u, ring_power_of_two);
typedef struct {
    volatile uint8_t buf[RING];
    volatile uint16_t head, tail; /* head: next write, tail: next read */
} ring_t;

/* CAN FD 1: FIFO 1 TX (8 objects), FIFO 2 RX (16 objects), 8-byte payloads, no TEF, no TXQ,
 * no time stamps: each object is 8 header bytes + 8 data bytes. */
#define CAN_RX_FIFO 2u /* the FIFO number filter 0 routes to (the PIC32_CFD1FIFO*2 registers) */
#define CAN_TX_DEPTH 8u
#define CAN_RX_DEPTH 16u
#define CAN_OBJ_WORDS 4u
#define CAN_BITRATE 500000ul
#define CAN_TQ_PER_BIT 20ul /* 1 sync + 15 (prop + phase 1) + 4 (phase 2): sample point 80 % */
#define CAN_TSEG1_TQ 15ul
#define CAN_TSEG2_TQ 4ul
#define CAN_SJW_TQ 4ul
#if (PIC32_CAN_CLK_HZ % (CAN_BITRATE * CAN_TQ_PER_BIT)) != 0
#error "CAN clock is not a multiple of bit rate x time quanta"
#endif
#define CAN_BRP (PIC32_CAN_CLK_HZ / (CAN_BITRATE * CAN_TQ_PER_BIT)) /* 12 at 120 MHz */
WNC_STATIC_ASSERT(1u + CAN_TSEG1_TQ + CAN_TSEG2_TQ == CAN_TQ_PER_BIT, can_tq_sum);
WNC_STATIC_ASSERT(CAN_BRP >= 1u && CAN_BRP <= 256u, can_brp_fits_nbtcfg);
#define CAN_MODE_MASK 0x7u /* OPMOD / REQOP are 3-bit fields */

#define PWM_HZ 20000ul
#define PWM_TOP ((uint16_t)(PIC32_PBCLK3_HZ / PWM_HZ)) /* 3000; duty = value / top */
#define PWM_CHANNELS 4u
#define ADC_READY_SPINS 100000u /* give up (return 0) rather than hang if the ADC never answers */
#define EVIC_PRIORITY 1u /* every source at priority 1, sub-priority 0: no nesting */

static volatile uint32_t tick_count;   /* periodic ticks since bsp_init */
static volatile uint32_t compare_base; /* Count value at the start of the current tick */
static volatile uint8_t tick_flag;
static uint32_t sub_ticks_cfg;
static uint32_t period_counts;
static volatile uint32_t rx_overflow, tx_overflow;
static ring_t radio_rx, radio_tx, bench_rx;
static wnc_bench_dec_t bench_tx_dec; /* bench bytes from the application -> CAN frames */
/* CAN message RAM, shared with the CAN module: accessed only through kseg1 (uncached). It lives
 * in its own 16-byte-aligned section outside .bss (pic32mk.ld), so crt0's .bss clear never
 * touches it through kseg0 and no cached variable shares a cache line with it. */
#define CAN_RAM_WORDS ((CAN_TX_DEPTH + CAN_RX_DEPTH) * CAN_OBJ_WORDS)
WNC_STATIC_ASSERT((CAN_RAM_WORDS * 4u) % 16u == 0u, can_ram_whole_cache_lines);
static uint32_t can_ram[CAN_RAM_WORDS] __attribute__((section(".can_ram"), aligned(16)));

/* Output compare channel n = 0..3 (OC1..OC4) and its duty register. */
static const uint32_t oc_con[PWM_CHANNELS] = {PIC32_OC1CON, PIC32_OC2CON, PIC32_OC3CON,
                                              PIC32_OC4CON};
static const uint32_t oc_r[PWM_CHANNELS] = {PIC32_OC1R, PIC32_OC2R, PIC32_OC3R, PIC32_OC4R};
static const uint32_t oc_rs[PWM_CHANNELS] = {PIC32_OC1RS, PIC32_OC2RS, PIC32_OC3RS, PIC32_OC4RS};

/* ---- CP0 and interrupt masking (MIPS32 architecture) ------------------------------------- */
/* tests/c/pic32/test_bsp_host.c includes this file with PIC32_HOST_TEST defined and supplies
 * these six primitives (and PIC32_REG / PIC32_CAN_OBJ) itself, to test the BSP logic on the host. */
#ifndef PIC32_HOST_TEST
static inline uint32_t cp0_count(void) {
    uint32_t v;
    __asm__ volatile("mfc0 %0, " CP0_COUNT : "=r"(v));
    return v;
}

static inline void cp0_set_compare(uint32_t v) {
    __asm__ volatile("mtc0 %0, " CP0_COMPARE "\n\tehb" : : "r"(v) : "memory");
}

/* Disable interrupts; return the previous Status (for irq_restore). */
static inline uint32_t irq_save(void) {
    uint32_t s;
    __asm__ volatile("di %0\n\tehb" : "=r"(s) : : "memory");
    return s;
}

static inline void irq_restore(uint32_t s) {
    if (s & CP0_STATUS_IE) __asm__ volatile("ei\n\tehb" : : : "memory");
}

static inline void cpu_ei(void) { __asm__ volatile("ei\n\tehb" : : : "memory"); }

static inline void cpu_wait(void) { __asm__ volatile("wait" : : : "memory"); }
#endif

/* ---- EVIC: one descriptor per interrupt source, every field a vendor literal -------------- */
typedef struct {
    uint32_t ifs, iec, ipc, off; /* flag, enable, priority and vector-offset registers */
    uint32_t flag, enable;       /* the source's bit in IFSn / IECn */
    uint32_t ipc_field;          /* its priority and sub-priority bits in IPCn */
    uint32_t ip_pos;             /* position of its priority field */
} irq_t;
/* Descriptor of source SRC: its bits in IFSw/IECw, its priority field in IPCp, vector offset
 * register OFFv (all names as the vendor header spells them). */
#define IRQ_DESC(w, p, v, SRC)                                                                     \
    {PIC32_IFS##w, PIC32_IEC##w, PIC32_IPC##p, PIC32_OFF##v, PIC32_IFS##w##_##SRC##IF,            \
     PIC32_IEC##w##_##SRC##IE, PIC32_IPC##p##_##SRC##IP | PIC32_IPC##p##_##SRC##IS,               \
     PIC32_IPC##p##_##SRC##IP_POS}
static const irq_t IRQ_CT = IRQ_DESC(0, 0, 000, CT);       /* vector 0 */
static const irq_t IRQ_U6RX = IRQ_DESC(5, 41, 165, U6RX);  /* vector 165 */
static const irq_t IRQ_U6TX = IRQ_DESC(5, 41, 166, U6TX);  /* vector 166 */
static const irq_t IRQ_CAN1 = IRQ_DESC(5, 41, 167, CAN1);  /* vector 167 */

/* Read-modify-write, for the registers whose CLR/SET aliases are not used (tests/firmware/
 * test_pic32_vendor.py allows a shadow only where the vendor header declares one). Callers
 * make sure no interrupt handler writes the same register meanwhile. */
static inline void reg_clear(uint32_t a, uint32_t m) { PIC32_REG(a) = PIC32_REG(a) & ~m; }
static inline void reg_set(uint32_t a, uint32_t m) { PIC32_REG(a) = PIC32_REG(a) | m; }

static void irq_setup(const irq_t *q) { /* during bsp_init, interrupts off */
    reg_clear(q->ipc, q->ipc_field);
    reg_set(q->ipc, EVIC_PRIORITY << q->ip_pos); /* sub-priority 0 */
    PIC32_REG(q->off) = 0x200u; /* single-vector mode ignores it; harmless otherwise */
    PIC32_CLR(q->ifs) = q->flag;
}

static inline void irq_enable(const irq_t *q) { PIC32_SET(q->iec) = q->enable; }
static inline void irq_disable(const irq_t *q) { PIC32_CLR(q->iec) = q->enable; }
static inline uint8_t irq_pending(const irq_t *q) {
    return (PIC32_REG(q->ifs) & q->flag) && (PIC32_REG(q->iec) & q->enable);
}
static inline void irq_clear(const irq_t *q) { PIC32_CLR(q->ifs) = q->flag; }

/* ---- rings (single producer, single consumer; indices wrap mod 2^16) ----------------------- */
static uint16_t ring_used(const ring_t *r) { return (uint16_t)(r->head - r->tail); }

static uint8_t ring_put(ring_t *r, uint8_t b) {
    if (ring_used(r) >= RING) return 0;
    r->buf[r->head & (RING - 1u)] = b;
    r->head = (uint16_t)(r->head + 1u);
    return 1;
}

static uint8_t ring_get(ring_t *r, uint8_t *b) {
    if (r->head == r->tail) return 0;
    *b = r->buf[r->tail & (RING - 1u)];
    r->tail = (uint16_t)(r->tail + 1u);
    return 1;
}

/* ---- interrupt service --------------------------------------------------------------------- */
static void core_timer_isr(void) {
    /* Flag first: a request raised while this runs stays pending and brings us back. */
    irq_clear(&IRQ_CT);
    uint32_t next = compare_base + period_counts;
    uint8_t ticked = 0u;
    for (;;) {
        /* Account every period that has elapsed (a late handler catches up on the tick grid);
         * a spurious entry (Count short of the next tick) accounts nothing. */
        while ((int32_t)(cp0_count() - next) >= 0) {
            compare_base = next;
            tick_count++;
            ticked = 1u;
            next += period_counts;
        }
        cp0_set_compare(next); /* also clears the core's timer request (MIPS32) */
        /* Count may have passed `next` between the read above and this write (a delayed
         * handler, a stalled bus): that match would come only after the 2^32-count wrap.
         * Re-read; if Count is not still short of `next`, account that tick and go on. */
        if ((int32_t)(cp0_count() - next) < 0) break;
    }
    if (ticked) tick_flag = 1u;
}

static void uart_rx_isr(void) {
    while (PIC32_REG(PIC32_U6STA) & PIC32_U6STA_URXDA) {
        uint8_t b = (uint8_t)PIC32_REG(PIC32_U6RXREG);
        if (!ring_put(&radio_rx, b)) rx_overflow++;
    }
    if (PIC32_REG(PIC32_U6STA) & PIC32_U6STA_OERR) {
        reg_clear(PIC32_U6STA, PIC32_U6STA_OERR); /* hardware FIFO overran (only here) */
        rx_overflow++;
    }
    irq_clear(&IRQ_U6RX);
}

static void uart_tx_isr(void) {
    uint8_t b;
    while (!(PIC32_REG(PIC32_U6STA) & PIC32_U6STA_UTXBF)) {
        if (!ring_get(&radio_tx, &b)) {
            irq_disable(&IRQ_U6TX); /* ring drained: bsp_write() re-enables */
            break;
        }
        PIC32_REG(PIC32_U6TXREG) = b;
    }
    irq_clear(&IRQ_U6TX);
}

static void can_rx_isr(void) {
    while (PIC32_REG(PIC32_CFD1FIFOSTA2) & PIC32_CFD1FIFOSTA2_TFNRFNIF) {
        const volatile uint32_t *obj = PIC32_CAN_OBJ(PIC32_REG(PIC32_CFD1FIFOUA2));
        uint32_t r0 = obj[0], r1 = obj[1];
        wnc_bench_frame_t f;
        f.id = (uint16_t)(r0 & 0x7FFu);
        f.dlc = (uint8_t)(r1 & PIC32_CFD_OBJ_DLC_MASK);
        uint8_t ok = !(r1 & (PIC32_CFD_OBJ_IDE | PIC32_CFD_OBJ_RTR | PIC32_CFD_OBJ_FDF)) &&
                     f.dlc <= WNC_BENCH_MAX_DLC;
        if (ok) {
            for (uint8_t i = 0; i < f.dlc; i++) {
                f.data[i] = (uint8_t)(obj[2u + (i >> 2)] >> (8u * (i & 3u)));
            }
        }
        PIC32_REG(PIC32_CFD1FIFOCON2) |= PIC32_CFD1FIFOCON2_UINC;
        if (!ok) continue; /* extended/remote/FD frames are not bench frames: ignored */
        uint8_t bytes[WNC_BENCH_MAX_LEN];
        size_t n = wnc_bench_encode(&f, bytes, sizeof bytes);
        if (RING - ring_used(&bench_rx) < n) {
            rx_overflow += (uint32_t)n; /* whole frame dropped: never a torn frame */
            continue;
        }
        for (size_t i = 0; i < n; i++) (void)ring_put(&bench_rx, bytes[i]);
    }
    if (PIC32_REG(PIC32_CFD1FIFOSTA2) & PIC32_CFD1FIFOSTA2_RXOVIF) {
        PIC32_REG(PIC32_CFD1FIFOSTA2) &= ~PIC32_CFD1FIFOSTA2_RXOVIF;
        rx_overflow++;
    }
    irq_clear(&IRQ_CAN1);
}

void pic32_isr_dispatch(void) {
    if (irq_pending(&IRQ_CT)) core_timer_isr();
    if (irq_pending(&IRQ_U6RX)) uart_rx_isr();
    if (irq_pending(&IRQ_U6TX)) uart_tx_isr();
    if (irq_pending(&IRQ_CAN1)) can_rx_isr();
}

void pic32_fatal_exception(uint32_t cause, uint32_t epc) {
    (void)cause;
    (void)epc;
    (void)irq_save();
    for (;;) {
        /* no watchdog kick: the WDT resets the board, outputs restart in the safe state */
    }
}

/* ---- initialisation ------------------------------------------------------------------------ */
static void syskey_unlock(void) {
    PIC32_REG(PIC32_SYSKEY) = 0u;
    PIC32_REG(PIC32_SYSKEY) = PIC32_SYSKEY_UNLOCK1;
    PIC32_REG(PIC32_SYSKEY) = PIC32_SYSKEY_UNLOCK2;
}

static void syskey_lock(void) { PIC32_REG(PIC32_SYSKEY) = 0u; }

static void pins_init(void) {
    syskey_unlock();
    PIC32_CLR(PIC32_OSCCON) = PIC32_OSCCON_SLPEN; /* WAIT = Idle: core timer and UARTs run */
    reg_clear(PIC32_CFGCON, PIC32_CFGCON_IOLOCK); /* CFGCON has no CLR/SET aliases */
    PIC32_REG(PIC32_U6RXR) = PIC32_PPS_U6RX_CODE;
    PIC32_REG(PIC32_C1RXR) = PIC32_PPS_C1RX_CODE;
    PIC32_REG(PIC32_RPA4R) = PIC32_PPS_U6TX_CODE;
    PIC32_REG(PIC32_RPE0R) = PIC32_PPS_C1TX_CODE;
    reg_set(PIC32_CFGCON, PIC32_CFGCON_IOLOCK);
    syskey_lock();
    /* All four pins have an analog function and leave reset analog (digital input buffer off):
     * make them digital, or the receivers never see a bit. */
    reg_clear(PIC32_ANSELA, PIC32_ANSELA_ANSA4 | PIC32_ANSELA_ANSA15);
    reg_clear(PIC32_ANSELE, PIC32_ANSELE_ANSE0 | PIC32_ANSELE_ANSE14);
    reg_clear(PIC32_TRISD, PIC32_TRISD_TRISD5); /* debug pin RD5: output (digital-only pin) */
}

static void uart_init(void) {
    /* BRGH = 1: baud = PBCLK2 / (4 (BRG + 1)); exact for 250 kbaud at 60 MHz (BRG = 59). */
    PIC32_REG(PIC32_U6MODE) = 0u;
    PIC32_REG(PIC32_U6BRG) =
        PIC32_U6BRG_BRG &
        (uint32_t)((PIC32_PBCLK2_HZ + 2ul * WNC_APP_RADIO_BAUD) / (4ul * WNC_APP_RADIO_BAUD) - 1ul);
    PIC32_REG(PIC32_U6STA) = PIC32_U6STA_URXEN | PIC32_U6STA_UTXEN; /* RX irq: any byte */
    PIC32_REG(PIC32_U6MODE) = PIC32_U6MODE_ON | PIC32_U6MODE_BRGH;  /* 8N1 */
    irq_setup(&IRQ_U6RX);
    irq_setup(&IRQ_U6TX);
    irq_enable(&IRQ_U6RX);
}

static void can_set_mode(uint32_t mode) {
    uint32_t con = PIC32_REG(PIC32_CFD1CON) & ~PIC32_CFD1CON_REQOP;
    PIC32_REG(PIC32_CFD1CON) = con | (mode << PIC32_CFD1CON_REQOP_POS);
    for (uint32_t spins = 0; spins < ADC_READY_SPINS; spins++) {
        uint32_t op = (PIC32_REG(PIC32_CFD1CON) & PIC32_CFD1CON_OPMOD) >> PIC32_CFD1CON_OPMOD_POS;
        if (op == mode) return;
    }
    /* No bus or no clock: leave the module as it is; bench frames are then dropped, counted. */
}

static void can_init(void) {
    PIC32_REG(PIC32_CFD1CON) |= PIC32_CFD1CON_ON;
    can_set_mode(PIC32_CFD_MODE_CONFIG);
    PIC32_REG(PIC32_CFD1NBTCFG) = ((CAN_BRP - 1ul) << PIC32_CFD1NBTCFG_BRP_POS) |
                                  ((CAN_TSEG1_TQ - 1ul) << PIC32_CFD1NBTCFG_TSEG1_POS) |
                                  ((CAN_TSEG2_TQ - 1ul) << PIC32_CFD1NBTCFG_TSEG2_POS) |
                                  ((CAN_SJW_TQ - 1ul) << PIC32_CFD1NBTCFG_SJW_POS);
    PIC32_REG(PIC32_CFD1FIFOBA) = PIC32_KVA_TO_PA(can_ram);
    uint32_t con = PIC32_REG(PIC32_CFD1CON);
    PIC32_REG(PIC32_CFD1CON) = con & ~(PIC32_CFD1CON_STEF | PIC32_CFD1CON_TXQEN);
    PIC32_REG(PIC32_CFD1FIFOCON1) =
        ((CAN_TX_DEPTH - 1u) << PIC32_CFD1FIFOCON1_FSIZE_POS) | PIC32_CFD1FIFOCON1_TXEN;
    PIC32_REG(PIC32_CFD1FIFOCON2) =
        ((CAN_RX_DEPTH - 1u) << PIC32_CFD1FIFOCON2_FSIZE_POS) | PIC32_CFD1FIFOCON2_TFNRFNIE;
    /* Filter 0: mask 0 (accept every id) -> FIFO 2. */
    PIC32_REG(PIC32_CFD1FLTOBJ0) = 0u;
    PIC32_REG(PIC32_CFD1MASK0) = 0u;
    PIC32_REG(PIC32_CFD1FLTCON0) =
        PIC32_CFD1FLTCON0_FLTEN0 | (CAN_RX_FIFO & PIC32_CFD1FLTCON0_F0BP);
    PIC32_REG(PIC32_CFD1INT) = PIC32_CFD1INT_RXIE;
    can_set_mode(PIC32_CFD_MODE_CLASSIC);
    irq_setup(&IRQ_CAN1);
    irq_enable(&IRQ_CAN1);
}

/* Queue one classic CAN frame in the TX FIFO. @return 1 if queued, 0 if the FIFO is full. */
static uint8_t can_send(const wnc_bench_frame_t *f) {
    if (!(PIC32_REG(PIC32_CFD1FIFOSTA1) & PIC32_CFD1FIFOSTA1_TFNRFNIF)) return 0;
    volatile uint32_t *obj = PIC32_CAN_OBJ(PIC32_REG(PIC32_CFD1FIFOUA1));
    uint32_t w[2] = {0u, 0u};
    for (uint8_t i = 0; i < f->dlc; i++) w[i >> 2] |= (uint32_t)f->data[i] << (8u * (i & 3u));
    obj[0] = (uint32_t)f->id & 0x7FFu;
    obj[1] = (uint32_t)f->dlc & PIC32_CFD_OBJ_DLC_MASK; /* classic data frame, SEQ 0 */
    obj[2] = w[0];
    obj[3] = w[1];
    volatile uint32_t *con = &PIC32_REG(PIC32_CFD1FIFOCON1);
    *con |= PIC32_CFD1FIFOCON1_UINC;
    *con |= PIC32_CFD1FIFOCON1_TXREQ;
    return 1;
}

static void core_timer_init(uint32_t sub_ticks) {
    sub_ticks_cfg = sub_ticks;
    period_counts = sub_ticks * (uint32_t)PIC32_COUNTS_PER_TICK;
    compare_base = cp0_count();
    tick_count = 0u;
    cp0_set_compare(compare_base + period_counts);
    irq_setup(&IRQ_CT);
    irq_enable(&IRQ_CT);
}

static void adc_init(void) {
    /* Shared ADC core 7: factory calibration first (DEVADC7 -> ADC7CFG, as Microchip's ADCHS
     * initialisation does for every core), default clocking (ADCCON2/ADCCON3 at reset values),
     * then enable, wait for the band gap and the core warm-up, then enable its digital part. */
    PIC32_REG(PIC32_ADC7CFG) = PIC32_REG(PIC32_DEVADC7);
    reg_set(PIC32_ADCCON1, PIC32_ADCCON1_ON);
    for (uint32_t s = 0; s < ADC_READY_SPINS; s++) {
        if (PIC32_REG(PIC32_ADCCON2) & PIC32_ADCCON2_BGVRRDY) break;
    }
    reg_set(PIC32_ADCANCON, PIC32_ADCANCON_ANEN7);
    for (uint32_t s = 0; s < ADC_READY_SPINS; s++) {
        if (PIC32_REG(PIC32_ADCANCON) & PIC32_ADCANCON_WKRDY7) break;
    }
    reg_set(PIC32_ADCCON3, PIC32_ADCCON3_DIGEN7);
}

static void pwm_init(void) {
    PIC32_REG(PIC32_T2CON) = 0u; /* prescaler 1, PBCLK3 */
    PIC32_REG(PIC32_TMR2) = 0u;
    PIC32_REG(PIC32_PR2) = (uint32_t)PWM_TOP - 1u;
    for (uint32_t n = 0; n < PWM_CHANNELS; n++) {
        PIC32_REG(oc_r[n]) = 0u;
        PIC32_REG(oc_rs[n]) = 0u;
        PIC32_REG(oc_con[n]) = PIC32_OC1CON_ON | (PIC32_OCM_PWM & PIC32_OC1CON_OCM); /* timer 2 */
    }
    PIC32_REG(PIC32_T2CON) = PIC32_T2CON_ON;
}

void bsp_init(uint32_t sub_ticks) {
    (void)irq_save();
    PIC32_CLR(PIC32_INTCON) = PIC32_INTCON_MVEC; /* single-vector mode */
    PIC32_SET(PIC32_WDTCON) = PIC32_WDTCON_ON;
    bsp_watchdog_kick();
    wnc_bench_dec_init(&bench_tx_dec);
    pins_init();
    uart_init();
    can_init();
    adc_init();
    pwm_init();
    core_timer_init(sub_ticks);
    cpu_ei();
}

/* ---- the portable interface ---------------------------------------------------------------- */
uint32_t bsp_now(void) {
    uint32_t s = irq_save();
    uint32_t n = tick_count, base = compare_base, c = cp0_count();
    irq_restore(s);
    /* c - base may exceed one period while the compare interrupt is pending: still exact. */
    return n * sub_ticks_cfg + (c - base) / (uint32_t)PIC32_COUNTS_PER_TICK;
}

uint8_t bsp_take_tick(void) {
    uint32_t s = irq_save();
    uint8_t f = tick_flag;
    tick_flag = 0u;
    irq_restore(s);
    return f;
}

uint8_t bsp_streams_shared(void) { return 0u; }

size_t bsp_read(uint8_t stream, uint8_t *buf, size_t cap) {
    ring_t *r = (stream == BSP_BENCH) ? &bench_rx : &radio_rx;
    size_t n = 0;
    while (n < cap) {
        uint32_t s = irq_save();
        uint8_t b;
        uint8_t got = ring_get(r, &b);
        irq_restore(s);
        if (!got) break;
        buf[n++] = b;
    }
    return n;
}

static size_t bench_write(const uint8_t *buf, size_t n) {
    size_t accepted = n;
    for (size_t i = 0; i < n; i++) {
        wnc_bench_frame_t f;
        if (wnc_bench_dec_push(&bench_tx_dec, buf[i], &f) && !can_send(&f)) {
            uint32_t lost = 5u + f.dlc; /* the frame's bytes on the UART framing */
            tx_overflow += lost;
            accepted = accepted > lost ? accepted - lost : 0u;
        }
    }
    return accepted;
}

size_t bsp_write(uint8_t stream, const uint8_t *buf, size_t n) {
    if (stream == BSP_BENCH) return bench_write(buf, n);
    size_t i = 0;
    for (; i < n; i++) {
        uint32_t s = irq_save();
        uint8_t ok = ring_put(&radio_tx, buf[i]);
        irq_restore(s);
        if (!ok) break;
    }
    if (i < n) tx_overflow += (uint32_t)(n - i);
    if (i > 0u) irq_enable(&IRQ_U6TX); /* TX interrupt while the UART FIFO has room */
    return i;
}

/* @return the channel's data-ready bit in ADCDSTAT1/2 (via *stat), 0 if ANx does not exist. */
static uint32_t adc_ready_bit(uint8_t channel, uint32_t *stat) {
    uint32_t bit;
    if (channel < 32u) {
        *stat = PIC32_ADCDSTAT1;
        bit = (1u << channel) & PIC32_ADCDSTAT1_ARDY_ALL;
    } else if (channel < 64u) {
        *stat = PIC32_ADCDSTAT2;
        bit = (1u << (channel - 32u)) & PIC32_ADCDSTAT2_ARDY_ALL;
    } else {
        bit = 0u;
    }
    return bit;
}

uint16_t bsp_adc_read(uint8_t channel) {
    uint32_t stat = 0u;
    uint32_t ready = adc_ready_bit(channel, &stat);
    if (!ready) return 0u; /* no such analog input on this part */
    uint32_t con3 = PIC32_REG(PIC32_ADCCON3) & ~PIC32_ADCCON3_ADINSEL;
    PIC32_REG(PIC32_ADCCON3) = con3 | channel | PIC32_ADCCON3_RQCNVRT;
    uint32_t data = PIC32_ADCDATA0 + PIC32_ADCDATA_STRIDE * (uint32_t)channel;
    for (uint32_t s = 0; s < ADC_READY_SPINS; s++) {
        if (PIC32_REG(stat) & ready) {
            return (uint16_t)((PIC32_REG(data) & 0xFFFu) >> (PIC32_ADC_BITS - 10u));
        }
    }
    return 0u; /* no conversion: report 0 counts rather than hang the control loop */
}

uint16_t bsp_pwm_top(void) { return PWM_TOP; }

void bsp_pwm_write(uint8_t channel, uint16_t duty) {
    if (channel >= PWM_CHANNELS) return;
    uint16_t d = duty > PWM_TOP ? PWM_TOP : duty;
    PIC32_REG(oc_rs[channel]) = d; /* d = top: always high */
}

void bsp_watchdog_kick(void) {
    /* A 16-bit write of the key to the WDTCLRKEY half of WDTCON. */
    PIC32_REG16(PIC32_WDTCON + PIC32_WDTCON_WDTCLRKEY_POS / 8u) = (uint16_t)PIC32_WDT_CLEAR_KEY;
}

void bsp_idle(void) {
    (void)irq_save();
    if (!tick_flag && radio_rx.head == radio_rx.tail && bench_rx.head == bench_rx.tail) {
        /* WAIT with Status.IE = 0: assumes the core leaves the wait state on a pending enabled
         * interrupt even while IE = 0 (implementation-dependent in MIPS32; to be confirmed on the
         * microAptiv, docs/pic32.md); the handler then runs after `ei` below, so a request that
         * arrives between the check and WAIT is not lost (ei; wait could sleep one tick). */
        cpu_wait();
    }
    cpu_ei();
}

void bsp_debug_pin(uint8_t level) {
    /* main loop only (no handler writes LATD) */
    if (level) reg_set(PIC32_LATD, PIC32_LATD_LATD5);
    else reg_clear(PIC32_LATD, PIC32_LATD_LATD5);
}

bsp_counters_t bsp_counters(void) {
    bsp_counters_t c;
    uint32_t s = irq_save();
    c.rx_overflow = rx_overflow;
    c.tx_overflow = tx_overflow;
    irq_restore(s);
    return c;
}
