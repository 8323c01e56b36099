/*
 * test_rx.c — receiver: deterministic release instant, drift, drops, duplicates, incomplete
 * cycles, resynchronisation. A small co-simulation runs a transmitter and a receiver on two
 * clocks with independent rate errors; the true time advances in steps of 1/8 tick; frames travel
 * through a channel with a delay floor, random jitter (below one sub-slot) and random drops that
 * leave at least one copy per slot (the conditions of wnc_rx.h).
 */
#include <string.h>

#include "wnc_rx.h"
#include "wnc_tx.h"
#include "wnc_test.h"

#define STEPS_PER_TICK 8u
#define NONE 0xFFFFFFFFul
#define QUEUE 8u
#define HIST 16u
/* Longest frame in flight: a signed WNC_SLOT (simulate) or a 3-value WNC_GROUP (check_groups);
 * not WNC_FRAME_MAX_LEN, which grows with WNC_MAX_GROUP (RAM: the atmega328p has 2 KB). */
#define FLIGHT_LEN (WNC_MAVLINK_HEADER_LEN + WNC_SLOT_PAYLOAD_LEN + 2u + WNC_MAVLINK_SIGNATURE_LEN)

/* Link of the benchmark / brief: n_s = 6, r_p = 2, T_s = 10 ticks (10 ms at 1 ms ticks). */
static const wnc_link_cfg_t link_cfg = {10u, 6u, 2u, 5u, 1u, 1u, 0u, {0u}};

typedef struct {
    int32_t ppm_tx;          /* transmitter clock rate error, parts per million */
    int32_t ppm_rx;          /* receiver clock rate error */
    uint32_t off_tx;         /* transmitter tick counter at true time 0 */
    uint32_t off_rx;         /* receiver tick counter at true time 0 */
    uint32_t floor_steps;    /* network delay floor, in steps */
    uint32_t jitter_steps;   /* uniform extra delay in [0, jitter_steps) steps */
    uint32_t drop_pct;       /* drop probability of a copy (>= 1 copy per slot kept) */
    uint32_t dup;            /* 1: deliver every frame twice */
    uint32_t kill_cycle;     /* drop every copy of slot kill_slot in this cycle (NONE: off) */
    uint32_t kill_slot;
    uint32_t kill_done_cycle; /* drop every completion copy in this cycle (NONE: off) */
    uint32_t restart_cycle;  /* transmitter restarts with cycle 0 here (NONE: off) */
    uint32_t guard_ticks;
    uint32_t first_cycle;    /* cycle counter of the transmitter's first cycle */
    uint32_t cycles;         /* simulated cycles */
} sim_cfg_t;

typedef struct {
    uint32_t released;
    uint32_t complete;
    uint32_t value_errors;
    uint32_t held;
    uint32_t no_done_flags;
    uint32_t delay_min; /* sample-to-release delay in steps, after warm-up */
    uint32_t delay_max;
    uint32_t delayed;   /* releases in the statistics */
    uint32_t delivered; /* frames delivered to the receiver */
    uint32_t kill_flags;      /* flags of the release of kill_cycle */
    uint32_t kill_done_flags; /* flags of the release of kill_done_cycle */
    wnc_rx_counters_t rx;
    wnc_dec_counters_t dec;
} sim_res_t;

typedef struct {
    uint32_t arrive;
    uint8_t len;
    uint8_t bytes[FLIGHT_LEN];
} flight_t;

static float value_of(uint32_t cycle, uint32_t i)
{
    return (float)((cycle % 1000u) * 8u + i);
}

/* Advance a drifting clock by one true step: ticks += (1e6 + ppm) / (8 * 1e6) per step. */
static void clock_step(uint32_t *ticks, uint32_t *acc, int32_t ppm)
{
    const uint32_t den = (uint32_t)STEPS_PER_TICK * (uint32_t)1000000ul;
    *acc += (uint32_t)(1000000l + ppm);
    while (*acc >= den) {
        *acc -= den;
        ++*ticks;
    }
}

/* One transmitter and receiver for simulate() and check_groups() (the atmega328p has 2 KB). */
static wnc_tx_t tx;
static wnc_rx_t rx;

static void simulate(const sim_cfg_t *c, sim_res_t *res)
{
    static flight_t q[QUEUE];
    static uint32_t sample_step[HIST];
    static uint32_t sample_cycle[HIST];
    static float last_complete[WNC_MAX_SIGNALS];
    uint8_t nq = 0u;
    uint32_t tx_now = c->off_tx;
    uint32_t rx_now = c->off_rx;
    uint32_t acc_tx = 0u;
    uint32_t acc_rx = 0u;
    uint32_t s;
    uint32_t steps = c->cycles * 70u * STEPS_PER_TICK;
    uint32_t cycles_seen = 0u;
    uint32_t slot_kept = 0u;
    uint8_t have_last = 0u;
    uint8_t restarted = 0u;
    const uint32_t frames_per_cycle = ((uint32_t)link_cfg.n_signals + 1u) * link_cfg.repeats;
    float sample[WNC_MAX_SIGNALS];
    uint8_t buf[WNC_FRAME_MAX_LEN];
    size_t len = 0u;
    wnc_rx_out_t out;
    uint32_t i;
    memset(res, 0, sizeof *res);
    res->delay_min = NONE;
    res->kill_flags = NONE;
    res->kill_done_flags = NONE;
    CHECK(wnc_tx_init(&tx, &link_cfg, tx_now, c->first_cycle) == WNC_OK);
    CHECK(wnc_rx_init(&rx, &link_cfg, c->guard_ticks) == WNC_OK);
    for (s = 0u; s < steps; ++s) {
        clock_step(&tx_now, &acc_tx, c->ppm_tx);
        clock_step(&rx_now, &acc_rx, c->ppm_rx);
        if (!restarted && (c->restart_cycle != NONE) && (tx.cycle == c->restart_cycle) && (tx.slot == 0u) && (tx.rep == 0u)) {
            CHECK(wnc_tx_init(&tx, &link_cfg, tx_now, 0u) == WNC_OK);
            cycles_seen = 0u;
            restarted = 1u;
        }
        for (i = 0u; i < link_cfg.n_signals; ++i) {
            sample[i] = value_of(tx.cycle, i);
        }
        if (wnc_tx_tick(&tx, tx_now, sample, buf, sizeof buf, &len) == 1) {
            /* Index of the frame just sent (tx.slot/rep already name the next one). */
            uint32_t next = (uint32_t)tx.slot * link_cfg.repeats + tx.rep;
            uint32_t k = (next == 0u) ? frames_per_cycle - 1u : next - 1u;
            uint32_t cyc = (next == 0u) ? tx.cycle - 1u : tx.cycle;
            uint32_t slot = k / 2u;
            uint32_t rep = k % 2u;
            int drop = (wt_below(100u) < c->drop_pct);
            if (tx.cnt.cycles != cycles_seen) {
                cycles_seen = tx.cnt.cycles;
                sample_step[tx.held_cycle % HIST] = s;
                sample_cycle[tx.held_cycle % HIST] = tx.held_cycle;
            }
            if (rep == 0u) {
                slot_kept = 0u;
            }
            if ((rep == 1u) && (slot_kept == 0u)) {
                drop = 0; /* keep >= 1 copy per slot */
            }
            /* (NONE = 0xFFFFFFFF is also a valid cycle number: test the switch explicitly.) */
            if (((c->kill_cycle != NONE) && (cyc == c->kill_cycle) && (slot == c->kill_slot)) ||
                ((c->kill_done_cycle != NONE) && (cyc == c->kill_done_cycle) &&
                 (slot == link_cfg.n_signals))) {
                drop = 1;
            }
            if (!drop && (nq + 1u < QUEUE)) {
                slot_kept = 1u;
                q[nq].arrive = s + c->floor_steps + wt_below(c->jitter_steps);
                CHECK(len <= FLIGHT_LEN);
                q[nq].len = (uint8_t)len;
                memcpy(q[nq].bytes, buf, len);
                nq++;
            }
        }
        /* Deliver due frames (in any order: the queue is not sorted by arrival). */
        for (i = 0u; i < nq;) {
            if ((int32_t)(s - q[i].arrive) >= 0) {
                wnc_rx_push_bytes(&rx, rx_now, q[i].bytes, q[i].len);
                res->delivered++;
                if (c->dup) {
                    wnc_rx_push_bytes(&rx, rx_now, q[i].bytes, q[i].len);
                    res->delivered++;
                }
                q[i] = q[--nq];
            } else {
                ++i;
            }
        }
        if (wnc_rx_tick(&rx, rx_now, &out) == 1) {
            res->released++;
            if ((c->kill_cycle != NONE) && (out.cycle == c->kill_cycle)) {
                res->kill_flags = out.flags;
            }
            if ((c->kill_done_cycle != NONE) && (out.cycle == c->kill_done_cycle)) {
                res->kill_done_flags = out.flags;
            }
            if ((out.flags & WNC_RX_FLAG_NO_DONE) != 0u) {
                res->no_done_flags++;
            }
            if ((out.flags & WNC_RX_FLAG_COMPLETE) != 0u) {
                res->complete++;
                for (i = 0u; i < link_cfg.n_signals; ++i) {
                    if (out.value[i] != value_of(out.cycle, i)) {
                        res->value_errors++;
                    }
                }
                memcpy(last_complete, out.value, sizeof last_complete);
                have_last = 1u;
            } else if ((out.flags & WNC_RX_FLAG_HELD) != 0u) {
                res->held++;
                if (!have_last || (memcmp(last_complete, out.value, sizeof last_complete) != 0)) {
                    res->value_errors++;
                }
            }
            /* Delay statistics after the lock window has filled (and not across a restart). */
            if ((res->released > (uint32_t)WNC_RX_LOCK_WINDOW + 2u) &&
                (sample_cycle[out.cycle % HIST] == out.cycle) && (rx.cnt.resyncs == 0u)) {
                uint32_t dly = s - sample_step[out.cycle % HIST];
                res->delay_min = (dly < res->delay_min) ? dly : res->delay_min;
                res->delay_max = (dly > res->delay_max) ? dly : res->delay_max;
                res->delayed++;
            }
        }
    }
    res->rx = rx.cnt;
    res->dec = rx.dec.cnt;
}

static sim_cfg_t base_cfg(void)
{
    sim_cfg_t c;
    memset(&c, 0, sizeof c);
    c.off_tx = 123456u;
    c.off_rx = 0xFFFFF000ul; /* receiver tick counter wraps during the run */
    c.floor_steps = 3u * STEPS_PER_TICK;
    c.kill_cycle = NONE;
    c.kill_done_cycle = NONE;
    c.restart_cycle = NONE;
    c.cycles = 12u + 4u * WT_SCALE;
    return c;
}

/* Expected sample-to-release delay in steps: C (in transmitter ticks, converted to true time)
 * + guard + delay floor (wnc_rx.h). */
static uint32_t expected_delay(const sim_cfg_t *c)
{
    uint32_t cyc = 70u * STEPS_PER_TICK;
    int32_t corr = (int32_t)((int32_t)cyc * -c->ppm_tx / 1000000l);
    return (uint32_t)((int32_t)cyc + corr) + c->guard_ticks * STEPS_PER_TICK + c->floor_steps;
}

/* Allowed spread: one receiver tick + 2 steps of simulator quantisation (sample read and
 * release each land on the first step of a tick) + the min-filter's drift lag
 * WNC_RX_LOCK_WINDOW * C * |ppm_rx - ppm_tx| (wnc_rx.h). */
static uint32_t allowed_spread(const sim_cfg_t *c)
{
    int32_t dppm = c->ppm_rx - c->ppm_tx;
    uint32_t lag;
    dppm = (dppm < 0) ? -dppm : dppm;
    lag = ((uint32_t)WNC_RX_LOCK_WINDOW * 70u * STEPS_PER_TICK * (uint32_t)dppm + 999999u) /
          1000000u;
    return STEPS_PER_TICK + 2u + lag;
}

static void check_deterministic(int32_t ppm_tx, int32_t ppm_rx)
{
    sim_cfg_t c = base_cfg();
    static sim_res_t clean;
    static sim_res_t lossy;
    uint32_t exp;
    c.ppm_tx = ppm_tx;
    c.ppm_rx = ppm_rx;
    exp = expected_delay(&c);
    /* Clean channel: no jitter, no loss. */
    simulate(&c, &clean);
    CHECK(clean.value_errors == 0u);
    CHECK(clean.complete == clean.released && clean.released + 1u >= c.cycles);
    CHECK(clean.delayed > 4u);
    CHECK(clean.delay_max - clean.delay_min <= allowed_spread(&c));
    /* Early by at most the spread allowance (quantisation + the min-filter's drift lag). */
    CHECK(clean.delay_min + allowed_spread(&c) >= exp && clean.delay_min <= exp + STEPS_PER_TICK + 2u);
    /* Lossy channel: jitter up to 4 ticks (< T_sub = 5), half the copies dropped (>= 1 per
     * slot). The release delay must not change: independent of which copies arrived. */
    c.jitter_steps = 4u * STEPS_PER_TICK;
    c.drop_pct = 50u;
    simulate(&c, &lossy);
    CHECK(lossy.value_errors == 0u);
    CHECK(lossy.complete == lossy.released);
    CHECK(lossy.rx.incomplete == 0u && lossy.rx.late == 0u);
    CHECK(lossy.delay_max - lossy.delay_min <= allowed_spread(&c));
    CHECK(lossy.delay_min + STEPS_PER_TICK + 2u >= clean.delay_min);
    CHECK(lossy.delay_max <= clean.delay_max + STEPS_PER_TICK + 2u);
    WT_PRINTF("rx: ppm tx %ld rx %ld: release delay %lu..%lu steps clean, %lu..%lu lossy "
              "(expected %lu, 8 steps = 1 tick)\n",
              (long)ppm_tx, (long)ppm_rx, (unsigned long)clean.delay_min,
              (unsigned long)clean.delay_max, (unsigned long)lossy.delay_min,
              (unsigned long)lossy.delay_max, (unsigned long)exp);
}

static void check_policies(void)
{
    sim_cfg_t c = base_cfg();
    static sim_res_t r; /* static: the atmega328p has 2 KB of RAM */
    wnc_frame_t f;
    wnc_rx_out_t out;
    uint32_t t;
    /* Incomplete cycle: hold the last complete vector, flag it, count it, same instant. */
    c.jitter_steps = 2u * STEPS_PER_TICK;
    c.kill_cycle = c.cycles - 4u;
    c.kill_slot = 3u;
    c.kill_done_cycle = c.cycles - 2u;
    simulate(&c, &r);
    CHECK(r.value_errors == 0u);
    CHECK(r.rx.incomplete == 1u && r.held == 1u);
    CHECK(r.kill_flags == WNC_RX_FLAG_HELD);
    /* Missing completion frame: the values are all there, released and flagged. */
    CHECK(r.kill_done_flags == (WNC_RX_FLAG_COMPLETE | WNC_RX_FLAG_NO_DONE));
    CHECK(r.rx.no_done == 1u && r.no_done_flags == 1u);
    CHECK(r.delay_max - r.delay_min <= allowed_spread(&c));
    /* Duplicates: every frame twice; every count adds up, nothing lost. */
    c = base_cfg();
    c.dup = 1u;
    simulate(&c, &r);
    CHECK(r.value_errors == 0u && r.complete == r.released);
    CHECK(r.rx.duplicates > r.delivered / 2u);
    CHECK(r.rx.frames_ok + r.rx.duplicates + r.rx.late + r.rx.ahead == r.delivered);
    /* Transmitter restart (cycle counter back to 0): one re-lock, then correct vectors again. */
    c = base_cfg();
    c.cycles += 20u;
    c.restart_cycle = 16u;
    simulate(&c, &r);
    CHECK(r.rx.resyncs == 1u);
    CHECK(r.value_errors == 0u);
    CHECK(r.complete + 3u >= r.released && r.released + 4u >= c.cycles);
    /* Cycle counter wrapping 2^32 - 1 -> 0 mid-run: (c mod 2^32) C = c C (mod 2^32), so the
     * locked clock continues; same delays, no resync, all complete. */
    c = base_cfg();
    c.first_cycle = 0xFFFFFFFFul - 8u;
    c.ppm_tx = 200;
    c.ppm_rx = -200;
    simulate(&c, &r);
    CHECK(r.value_errors == 0u && r.complete == r.released && r.rx.resyncs == 0u);
    CHECK(r.rx.late == 0u && r.rx.ahead == 0u);
    CHECK(r.delay_max - r.delay_min <= allowed_spread(&c));
    /* Direct frame API: wrong link, bad slot, late frame, next-cycle frame before release. */
    CHECK(wnc_rx_init(&rx, &link_cfg, 0u) == WNC_OK);
    CHECK(wnc_rx_next_release(&rx, &t) == 0);
    memset(&f, 0, sizeof f);
    f.kind = WNC_FRAME_SLOT;
    f.n_slots = 6u;
    f.link_id = 9u;
    CHECK(wnc_rx_push_frame(&rx, 0u, &f) == 0);
    CHECK(rx.cnt.wrong_link == 1u && !rx.locked);
    f.link_id = 5u;
    f.n_slots = 5u;
    CHECK(wnc_rx_push_frame(&rx, 0u, &f) == WNC_REJ_SLOT_RANGE);
    f.n_slots = 6u;
    f.repeat = 2u;
    CHECK(wnc_rx_push_frame(&rx, 0u, &f) == WNC_REJ_SLOT_RANGE);
    CHECK(rx.cnt.bad_slot == 2u);
    f.repeat = 0u;
    f.cycle = 10u;
    CHECK(wnc_rx_push_frame(&rx, 1000u, &f) == 1); /* locks: e = 1000 - 700 = 300 */
    CHECK(wnc_rx_next_release(&rx, &t) == 1 && t == 11u * 70u + 300u);
    CHECK(wnc_rx_push_frame(&rx, 1001u, &f) == 0 && rx.cnt.duplicates == 1u);
    f.cycle = 11u; /* next cycle, stored in the second buffer */
    f.value[0] = 7.0f;
    CHECK(wnc_rx_push_frame(&rx, 1075u, &f) == 1);
    CHECK(wnc_rx_tick(&rx, t - 1u, &out) == 0);
    CHECK(wnc_rx_tick(&rx, t, &out) == 1);
    CHECK(out.cycle == 10u && out.flags == (WNC_RX_FLAG_NO_VECTOR | WNC_RX_FLAG_NO_DONE));
    CHECK(out.t_release == t && out.value[0] == 0.0f);
    f.cycle = 10u; /* old cycle: late */
    CHECK(wnc_rx_push_frame(&rx, t + 1u, &f) == 0 && rx.cnt.late == 1u);
    CHECK(wnc_rx_push_frame(NULL, 0u, &f) == WNC_E_ARG);
    CHECK(wnc_rx_tick(&rx, 0u, NULL) == WNC_E_ARG);
    CHECK(wnc_rx_push_bytes(&rx, 0u, NULL, 3u) == WNC_E_ARG);
    CHECK(wnc_rx_init(&rx, &link_cfg, 70u) == WNC_E_ARG); /* guard >= C */
}

/* Slot groups {2, 3, 1} of n_s = 6 (r_p = 2, T_s = 10 ticks: a cycle of 4 slots, 40 ticks).
 * Frames travel with a delay of 3 ticks; in every slot one random copy is dropped or not; in
 * cycle KILL every copy of group 1 is dropped. The receiver releases every cycle at
 * (c + 1) 40 + 3 exactly, complete vectors with the cycle's values, and the held vector of the
 * cycle before at KILL (never values of two cycles). Bad frames: a WNC_SLOT for a group of
 * three, a WNC_GROUP with the wrong count, a WNC_GROUP for the group of one. */
static void check_groups(void)
{
    static const wnc_link_cfg_t cfg = {10u, 6u, 2u, 5u, 1u, 1u, 3u, {2u, 3u, 1u}};
    enum { CYCLES = 12u, KILL = 7u, DELAY = 3u };
    static uint8_t q[DELAY + 1u][FLIGHT_LEN];
    static size_t qlen[DELAY + 1u];
    float sample[6];
    uint8_t buf[WNC_FRAME_MAX_LEN];
    size_t len = 0u;
    wnc_rx_out_t out;
    wnc_frame_t f;
    uint32_t t;
    uint32_t i;
    uint32_t released = 0u;
    uint32_t wrong = 0u;
    uint8_t drop_rep = 0u;
    CHECK(wnc_tx_init(&tx, &cfg, 0u, 0u) == WNC_OK);
    CHECK(wnc_rx_init(&rx, &cfg, 0u) == WNC_OK);
    memset(qlen, 0, sizeof qlen);
    for (t = 0u; t < CYCLES * 40u; ++t) {
        uint32_t cyc = t / 40u;
        uint32_t slot = (t % 40u) / 10u;
        for (i = 0u; i < 6u; ++i) {
            sample[i] = value_of(tx.cycle, i);
        }
        /* Deliver what was sent DELAY ticks ago. */
        if (qlen[t % (DELAY + 1u)] > 0u) {
            (void)wnc_rx_push_bytes(&rx, t, q[t % (DELAY + 1u)], qlen[t % (DELAY + 1u)]);
            qlen[t % (DELAY + 1u)] = 0u;
        }
        if (wnc_tx_tick(&tx, t, sample, buf, sizeof buf, &len) == 1) {
            uint32_t rep = (t % 10u) / 5u;
            if (rep == 0u) {
                drop_rep = (uint8_t)wt_below(3u); /* 0, 1: drop that copy; 2: keep both */
            }
            CHECK(len <= FLIGHT_LEN);
            if ((rep != drop_rep) && !((cyc == KILL) && (slot == 1u)) && (len <= FLIGHT_LEN)) {
                memcpy(q[(t + DELAY) % (DELAY + 1u)], buf, len);
                qlen[(t + DELAY) % (DELAY + 1u)] = len;
            }
        }
        if (wnc_rx_tick(&rx, t, &out) == 1) {
            released++;
            CHECK(out.t_release == (out.cycle + 1u) * 40u + DELAY && t == out.t_release);
            for (i = 0u; i < 6u; ++i) {
                uint32_t from = (out.cycle == KILL) ? KILL - 1u : out.cycle;
                wrong += (out.value[i] != value_of(from, i));
            }
            if (out.cycle == KILL) {
                CHECK(out.flags == WNC_RX_FLAG_HELD);
            } else {
                CHECK(out.flags == WNC_RX_FLAG_COMPLETE);
            }
        }
    }
    CHECK(released == CYCLES - 1u && wrong == 0u);
    CHECK(rx.cnt.incomplete == 1u && rx.cnt.bad_slot == 0u && rx.dec.cnt.bad_crc == 0u);
    /* Frames that do not carry exactly their group are rejected. */
    memset(&f, 0, sizeof f);
    f.link_id = 5u;
    f.n_slots = 3u;
    f.cycle = rx.cur;
    f.kind = WNC_FRAME_SLOT;
    f.slot = 1u; /* group of three */
    f.n_values = 1u;
    CHECK(wnc_rx_push_frame(&rx, t, &f) == WNC_REJ_SLOT_RANGE);
    f.kind = WNC_FRAME_GROUP;
    f.n_values = 2u;
    CHECK(wnc_rx_push_frame(&rx, t, &f) == WNC_REJ_SLOT_RANGE);
    f.slot = 2u; /* the group of one travels as WNC_SLOT */
    f.n_values = 1u;
    CHECK(wnc_rx_push_frame(&rx, t, &f) == WNC_REJ_SLOT_RANGE);
    f.slot = 3u; /* no such group */
    CHECK(wnc_rx_push_frame(&rx, t, &f) == WNC_REJ_SLOT_RANGE);
    f.n_slots = 6u; /* the thesis layout's n_slots */
    f.slot = 0u;
    f.n_values = 2u;
    CHECK(wnc_rx_push_frame(&rx, t, &f) == WNC_REJ_SLOT_RANGE);
    CHECK(rx.cnt.bad_slot == 5u);
    f.n_slots = 3u;
    f.cycle = rx.cur + 1u; /* a cycle not sent yet: its group 0 is stored */
    CHECK(wnc_rx_push_frame(&rx, t, &f) == 1);
}

void test_rx(void)
{
    wt_seed(12345u);
    check_deterministic(0, 0);
    check_deterministic(200, -200);
    check_deterministic(-200, 200);
    check_deterministic(1000, -1000); /* margin beyond the required +-200 ppm */
    check_policies();
}

/* A suite of its own: on the atmega328p it does not fit in one ELF with test_rx(). */
void test_rx_groups(void)
{
    wt_seed(54321u);
    check_groups();
}
