/*
 * test_rx_burst.c — the receiver's lock on bursty links (wnc_rx.h, timing model): scripted
 * arrival patterns on the quadrotor uplink's time base (n_s = 6, r_p = 2, T_s = 2500 ticks:
 * 10 ms at the boards' 250 kHz, C = 17500 ticks). Every frame of cycle c, copy k, leaves at its
 * nominal instant N = c C + k T_sub of the transmitter and arrives D_FLOOR ticks later on the
 * receiver's clock, plus the lateness of its cycle (a burst of MAC retransmissions delays every
 * frame of a run of cycles). The receiver's clock may run fast or slow (ppm) or step.
 *
 * The driver is event-driven: before each arrival it calls wnc_rx_tick() exactly at every
 * release instant that has come (what a caller ticking at every receiver tick does, to the
 * tick), so each release instant R_c is compared with the nominal one, the end of cycle c's
 * completion slot on the receiver's clock plus D_FLOOR: R_c - nominal is the error of the lock.
 */
#include <string.h>

#include "wnc_rx.h"
#include "wnc_test.h"

#define C_TICKS 17500u
#define SUB_TICKS 1250u
#define FRAMES_PER_CYCLE 14u /* (n_s + 1) r_p */
#define D_FLOOR 300u
#define OFF_RX ((uint32_t)0xFFFF0000ul) /* receiver clock at the transmitter's cycle 0 (wraps during runs) */
#define RISE ((C_TICKS >> WNC_RX_RISE_SHIFT) + 1u) /* bound on the rise per cycle (wnc_rx.h) */
#define NONE 0xFFFFFFFFul
#define HIST 8u
#define PENDING 16u
#define MAX_REL 128u

static const wnc_link_cfg_t burst_cfg = {2500u, 6u, 2u, 5u, 1u, 1u, 0u, {0u}};

typedef struct {
    uint32_t cycles;     /* cycles sent */
    int32_t ppm;         /* receiver clock rate minus the transmitter's, parts per million */
    uint32_t late_from;  /* every frame of cycles [late_from, late_to) arrives late_ticks later */
    uint32_t late_to;    /* (NONE: to the end) */
    uint32_t late_ticks;
    uint32_t step_cycle; /* the receiver clock steps by step_ticks at this cycle (NONE: off) */
    int32_t step_ticks;
} script_t;

typedef struct {
    uint32_t released;
    uint32_t complete;
    uint32_t held;
    uint32_t no_done;
    uint32_t value_errors;
    uint32_t order_errors; /* releases out of sequence without a resync in between */
    int16_t dev[MAX_REL];  /* R_c - nominal release instant, by release (the first MAX_REL) */
    uint8_t cyc[MAX_REL];  /* cycle of that release (modulo 256) */
    uint32_t prev_cycle;   /* cycle of the previous release */
    uint32_t prev_resyncs; /* resyncs at the previous release */
    uint32_t warm;         /* lo/hi: releases of cycles >= warm (no resync before) */
    int32_t lo;
    int32_t hi;
    wnc_rx_counters_t cnt;
} script_res_t;

typedef struct {
    uint32_t arrive;
    uint32_t cycle;
    uint8_t k;
} pending_t;

static wnc_rx_t brx;
static script_res_t res;
static uint32_t nominal[HIST]; /* nominal release instant of cycle c, at [c % HIST] */
static float last_complete[WNC_MAX_SIGNALS];
static uint8_t have_last;

static float value_of(uint32_t cycle, uint32_t i)
{
    return (float)((cycle % 1000u) * 8u + i);
}

static int32_t sdiff(uint32_t a, uint32_t b)
{
    return (int32_t)(a - b); /* the test targets are two's complement */
}

/* Release every cycle whose instant has come by `now`, each exactly at its instant. */
static void release_until(uint32_t now)
{
    uint32_t r;
    wnc_rx_out_t out;
    uint32_t i;
    while ((wnc_rx_next_release(&brx, &r) == 1) && (sdiff(now, r) >= 0)) {
        int32_t dev;
        CHECK(wnc_rx_tick(&brx, r - 1u, &out) == 0); /* never before its instant */
        if (wnc_rx_tick(&brx, r, &out) != 1) {
            CHECK(0);
            return;
        }
        if ((res.released > 0u) && (brx.cnt.resyncs == res.prev_resyncs) &&
            (out.cycle != res.prev_cycle + 1u)) {
            res.order_errors++;
        }
        dev = sdiff(out.t_release, nominal[out.cycle % HIST]);
        if (res.released < MAX_REL) {
            res.dev[res.released] = (int16_t)dev;
            res.cyc[res.released] = (uint8_t)out.cycle;
        }
        if ((out.cycle >= res.warm) && (brx.cnt.resyncs == 0u)) {
            res.lo = (dev < res.lo) ? dev : res.lo;
            res.hi = (dev > res.hi) ? dev : res.hi;
        }
        res.released++;
        res.prev_cycle = out.cycle;
        res.prev_resyncs = brx.cnt.resyncs;
        if ((out.flags & WNC_RX_FLAG_NO_DONE) != 0u) {
            res.no_done++;
        }
        if ((out.flags & WNC_RX_FLAG_COMPLETE) != 0u) {
            res.complete++;
            for (i = 0u; i < burst_cfg.n_signals; ++i) {
                res.value_errors += (out.value[i] != value_of(out.cycle, i));
            }
            memcpy(last_complete, out.value, sizeof last_complete);
            have_last = 1u;
        } else if ((out.flags & WNC_RX_FLAG_HELD) != 0u) {
            res.held++;
            res.value_errors += (!have_last ||
                                 (memcmp(last_complete, out.value, sizeof last_complete) != 0));
        }
    }
}

static void deliver(const pending_t *p)
{
    wnc_frame_t f;
    const uint32_t slot = (uint32_t)p->k / 2u;
    release_until(p->arrive);
    memset(&f, 0, sizeof f);
    f.kind = (slot == burst_cfg.n_signals) ? (uint8_t)WNC_FRAME_DONE : (uint8_t)WNC_FRAME_SLOT;
    f.cycle = p->cycle;
    f.slot = (slot == burst_cfg.n_signals) ? 0u : (uint8_t)slot;
    f.repeat = (uint8_t)(p->k % 2u);
    f.n_slots = burst_cfg.n_signals;
    f.n_values = 1u;
    f.link_id = burst_cfg.link_id;
    f.value[0] = (slot == burst_cfg.n_signals) ? 0.0f : value_of(p->cycle, slot);
    (void)wnc_rx_push_frame(&brx, p->arrive, &f);
}

static void run_script(const script_t *s)
{
    static pending_t q[PENDING];
    uint32_t nq = 0u;
    uint32_t c;
    uint32_t k;
    uint32_t drift = 0u; /* receiver ticks gained (or lost, modulo 2^32) by drift */
    int32_t acc = 0;     /* drift remainder in 1e-6 ticks */
    uint32_t step = 0u;
    memset(&res, 0, sizeof res);
    res.warm = (uint32_t)WNC_RX_LOCK_WINDOW + 1u;
    res.lo = 0x7FFFFFFFl;
    res.hi = -0x7FFFFFFFl;
    memset(nominal, 0, sizeof nominal);
    have_last = 0u;
    CHECK(wnc_rx_init(&brx, &burst_cfg, 0u) == WNC_OK);
    for (c = 0u; c <= s->cycles; ++c) {
        for (k = 0u; k < FRAMES_PER_CYCLE; ++k) {
            const uint32_t n_tx = c * C_TICKS + k * SUB_TICKS;
            const int late = (c >= s->late_from) && ((s->late_to == NONE) || (c < s->late_to));
            uint32_t sent;
            uint32_t i;
            if ((c > 0u) || (k > 0u)) {
                acc += (int32_t)SUB_TICKS * s->ppm;
                while (acc >= 1000000l) {
                    acc -= 1000000l;
                    drift++;
                }
                while (acc <= -1000000l) {
                    acc += 1000000l;
                    drift--;
                }
            }
            if ((k == 0u) && (s->step_cycle != NONE) && (c == s->step_cycle)) {
                step = (uint32_t)s->step_ticks;
            }
            sent = OFF_RX + n_tx + drift + step;
            if (k == 0u) {
                /* The end of cycle c - 1's completion slot on the receiver's clock. */
                nominal[(c - 1u) % HIST] = sent + D_FLOOR;
            }
            /* Deliver, in arrival order, what has arrived by the time this frame leaves. */
            for (;;) {
                uint32_t best = NONE;
                for (i = 0u; i < nq; ++i) {
                    if ((sdiff(sent, q[i].arrive) >= 0) &&
                        ((best == NONE) || (sdiff(q[i].arrive, q[best].arrive) < 0))) {
                        best = i;
                    }
                }
                if (best == NONE) {
                    break;
                }
                deliver(&q[best]);
                q[best] = q[--nq];
            }
            if ((c < s->cycles) && (nq < PENDING)) {
                q[nq].arrive = sent + D_FLOOR + (late ? s->late_ticks : 0u);
                q[nq].cycle = c;
                q[nq].k = (uint8_t)k;
                nq++;
            }
        }
    }
    res.cnt = brx.cnt;
}

/* Release errors of the releases whose cycle is in [from, to): min and max. */
static void dev_range(uint32_t from, uint32_t to, int32_t *lo, int32_t *hi)
{
    uint32_t i;
    *lo = 0x7FFFFFFFl;
    *hi = -0x7FFFFFFFl;
    for (i = 0u; (i < res.released) && (i < MAX_REL); ++i) {
        if ((res.cyc[i] >= from) && (res.cyc[i] < to)) {
            *lo = (res.dev[i] < *lo) ? res.dev[i] : *lo;
            *hi = (res.dev[i] > *hi) ? res.dev[i] : *hi;
        }
    }
}

static script_t base_script(void)
{
    script_t s;
    memset(&s, 0, sizeof s);
    s.cycles = 40u;
    s.late_from = NONE;
    s.late_to = NONE;
    s.step_cycle = NONE;
    return s;
}

/* A burst of 8 cycles whose every frame is late (before the fix, the min-filter believed the
 * offset had jumped and moved every later release by the lateness). */
static void check_bursts(void)
{
    script_t s = base_script();
    int32_t lo;
    int32_t hi;
    const int32_t bound = 8 * (int32_t)RISE; /* 8 late cycles, at most RISE each */
    /* Late by 2600 ticks (> 2 T_sub): the completion copies miss their release, the values
     * do not. The releases stay on the grid: exact outside the burst, and inside it off by at
     * most the bounded rise (< T_sub = one receiver tick of the boards). */
    s.late_from = 12u;
    s.late_to = 20u;
    s.late_ticks = 2600u;
    run_script(&s);
    CHECK(res.released + 1u >= s.cycles && res.order_errors == 0u && res.cnt.resyncs == 0u);
    CHECK(res.value_errors == 0u && res.complete == res.released);
    CHECK(res.no_done >= 1u && res.no_done <= 8u); /* until the bounded rise lets one in */
    dev_range(1u, 12u, &lo, &hi);
    CHECK(lo == 0 && hi == 0);
    dev_range(21u, s.cycles, &lo, &hi); /* one normal cycle proves the offset again */
    CHECK(lo == 0 && hi == 0);
    dev_range(12u, 21u, &lo, &hi);
    CHECK(lo >= 0 && hi <= bound && bound < (int32_t)SUB_TICKS);
    WT_PRINTF("rx burst: 8 cycles 2600 ticks late: releases on the grid before and after, "
              "within %ld..%ld ticks inside (bound %ld, T_sub %lu); %lu cycles without "
              "completion frame\n",
              (long)lo, (long)hi, (long)bound, (unsigned long)SUB_TICKS,
              (unsigned long)res.no_done);
    /* Late by 6000 ticks: value slot 5 misses its release too, so the burst's cycles are
     * incomplete and handled by the incomplete-cycle policy (held), not by a moved release. */
    s.late_ticks = 6000u;
    run_script(&s);
    CHECK(res.order_errors == 0u && res.cnt.resyncs == 0u && res.value_errors == 0u);
    CHECK(res.held == 8u && res.cnt.incomplete == 8u && res.cnt.late > 0u);
    dev_range(1u, 12u, &lo, &hi);
    CHECK(lo == 0 && hi == 0);
    dev_range(12u, 21u, &lo, &hi);
    CHECK(lo >= 0 && hi <= bound);
    dev_range(21u, s.cycles, &lo, &hi);
    CHECK(lo == 0 && hi == 0);
}

/* A lasting rise of the delay floor (or an offset step) that does not contradict the cycle
 * numbers is followed at exactly the bounded rate, RISE ticks per cycle: the cycles in between
 * are incomplete (late copies), and once caught up the releases are on the new grid. */
static void check_floor_step(void)
{
    script_t s = base_script();
    uint32_t i;
    uint32_t at_rate = 0u;
    int32_t lo;
    int32_t hi;
    /* The window fills with late cycles, then the climb of 6000 / RISE cycles, then 10 more. */
    s.cycles = 10u + (uint32_t)WNC_RX_LOCK_WINDOW + 6000u / RISE + 10u;
    s.late_from = 10u;
    s.late_ticks = 6000u; /* slot 5 late until the estimate has risen by 1000 ticks */
    run_script(&s);
    CHECK(res.order_errors == 0u && res.cnt.resyncs == 0u && res.value_errors == 0u);
    for (i = 1u; (i < res.released) && (i < MAX_REL); ++i) {
        const int32_t up = res.dev[i] - res.dev[i - 1u];
        CHECK(up <= (int32_t)RISE && up >= 0);
        at_rate += (up == (int32_t)RISE);
    }
    CHECK(at_rate >= 6000u / RISE - 1u);
    CHECK(res.cnt.incomplete > 10u && res.held == res.cnt.incomplete);
    CHECK(s.cycles <= MAX_REL);
    dev_range(s.cycles - 6u, s.cycles, &lo, &hi);
    CHECK(lo == 6000 && hi == 6000);
    WT_PRINTF("rx floor step +6000 ticks: followed at %lu ticks per cycle (%lu cycles at the "
              "bound), %lu cycles held meanwhile\n", (unsigned long)RISE,
              (unsigned long)at_rate, (unsigned long)res.cnt.incomplete);
}

/* Clock drift within the bound is tracked: the release error stays within the min-filter's
 * lag, (WNC_RX_LOCK_WINDOW + 1) C |ppm| + 2 ticks, over a long run, with no resync. */
static void check_drift(int32_t ppm)
{
    script_t s = base_script();
    const uint32_t appm = (uint32_t)((ppm < 0) ? -ppm : ppm);
    const int32_t lag =
        (int32_t)(((uint32_t)WNC_RX_LOCK_WINDOW + 1u) * (C_TICKS / 100u) * appm / 10000u) + 2;
    int32_t lo;
    int32_t hi;
    s.cycles = 60u + 10u * WT_SCALE; /* 260 cycles (18 s) on the host */
    s.ppm = ppm;
    run_script(&s);
    CHECK(res.order_errors == 0u && res.cnt.resyncs == 0u && res.value_errors == 0u);
    CHECK(res.complete == res.released && res.cnt.late == 0u);
    lo = res.lo;
    hi = res.hi;
    CHECK(res.released + 1u >= s.cycles && lo >= -lag && hi <= lag);
    WT_PRINTF("rx drift %ld ppm over %lu cycles: release error %ld..%ld ticks (lag bound %ld)\n",
              (long)ppm, (unsigned long)s.cycles, (long)lo, (long)hi, (long)lag);
}

/* A step of the receiver's clock by several cycles contradicts the cycle numbers: the receiver
 * re-locks (resyncs) and releases on the new grid again. */
static void check_clock_step(int32_t step_ticks)
{
    script_t s = base_script();
    int32_t lo;
    int32_t hi;
    s.step_cycle = 15u;
    s.step_ticks = step_ticks;
    run_script(&s);
    CHECK(res.cnt.resyncs == 1u && res.value_errors == 0u);
    dev_range(25u, s.cycles, &lo, &hi);
    CHECK(lo == 0 && hi == 0);
}

void test_rx_burst(void)
{
    check_bursts();
    check_floor_step();
    check_drift(400);  /* +-200 ppm on both clocks */
    check_drift(-400);
    check_drift(2000); /* +-1000 ppm: margin */
    check_drift(-2000);
    check_clock_step(5 * (int32_t)C_TICKS + 777);
    check_clock_step(-3 * (int32_t)C_TICKS - 777);
}
