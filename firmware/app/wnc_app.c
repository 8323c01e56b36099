/* Plant-side application logic; see wnc_app.h. */
#include "wnc_app.h"

#include <string.h>

#include "wnc_bsp.h"

/* Consecutive complete command cycles needed to leave the safe state: the delayed quadratic
 * interpolation uses the last three samples, which must all be fresh. */
#define WNC_APP_FRESH_TO_RECOVER 3u

/* Width, in command ranges beyond [min, max], of the band released samples are clipped to
 * before the reconstruction (wnc_app_downlink()): wide enough never to change a sample a
 * controller could mean, narrow enough that the interpolation of such samples stays finite. */
#define WNC_APP_SAMPLE_BAND 1000.0f

static const float adc_scale[WNC_APP_N_MEASURED] = WNC_APP_ADC_SCALE;
static const float adc_offset[WNC_APP_N_MEASURED] = WNC_APP_ADC_OFFSET;
static const float cmd_min[WNC_APP_N_COMMANDS] = WNC_APP_CMD_MIN;
static const float cmd_max[WNC_APP_N_COMMANDS] = WNC_APP_CMD_MAX;
static const float cmd_safe[WNC_APP_N_COMMANDS] = WNC_APP_CMD_SAFE;

static const wnc_link_cfg_t uplink_cfg = {
    WNC_APP_SLOT_TICKS, WNC_APP_N_MEASURED, WNC_APP_REPEATS, WNC_APP_UPLINK_ID,
    WNC_APP_SYSID, WNC_APP_COMPID,
    WNC_APP_UPLINK_N_GROUPS, WNC_APP_UPLINK_GROUP_LEN};
static const wnc_link_cfg_t downlink_cfg = {
    WNC_APP_SLOT_TICKS, WNC_APP_N_COMMANDS, WNC_APP_REPEATS, WNC_APP_DOWNLINK_ID,
    WNC_APP_SYSID, WNC_APP_COMPID,
    WNC_APP_DOWNLINK_N_GROUPS, WNC_APP_DOWNLINK_GROUP_LEN};

#define DOWNLINK_CYCLE_TICKS ((uint32_t)(WNC_APP_DOWNLINK_SLOTS + 1u) * WNC_APP_SLOT_TICKS)
/* The tick T_s / r_p: the step of the forward differences (wnc_app_downlink()). */
#define TICK_TICKS ((uint32_t)(WNC_APP_SLOT_TICKS / WNC_APP_REPEATS))

int wnc_app_init(wnc_app_t *app, uint32_t now) {
    if (!app) return WNC_E_ARG;
    memset(app, 0, sizeof *app);
    int rc = wnc_tx_init(&app->tx, &uplink_cfg, now, 0u);
    if (rc != WNC_OK) return rc;
    rc = wnc_rx_init(&app->rx, &downlink_cfg, WNC_APP_GUARD_TICKS);
    if (rc != WNC_OK) return rc;
    rc = wnc_recon_init(&app->recon, WNC_APP_N_COMMANDS, DOWNLINK_CYCLE_TICKS);
    if (rc != WNC_OK) return rc;
    wnc_bench_dec_init(&app->bench);
    app->step_h = (float)TICK_TICKS * app->recon.inv_period;
    app->step_2h = 2.0f * app->step_h;
    app->step_hh3 = app->step_h * (app->step_h - 3.0f);
    app->step_e = 2.0f * app->step_h * app->step_h;
    app->safe = 1u;
    for (uint8_t i = 0; i < WNC_APP_N_COMMANDS; i++) {
        const float band = WNC_APP_SAMPLE_BAND * (cmd_max[i] - cmd_min[i]);
        app->out_gain[i] = 1.0f;
        app->sample_lo[i] = cmd_min[i] - band;
        app->sample_hi[i] = cmd_max[i] + band;
    }
    memcpy(app->out_min, cmd_min, sizeof app->out_min);
    memcpy(app->out_max, cmd_max, sizeof app->out_max);
    memcpy(app->out_safe, cmd_safe, sizeof app->out_safe);
    memcpy(app->command, cmd_safe, sizeof app->command);
    return WNC_OK;
}

#if WNC_WITH_SIGNING
int wnc_app_set_signing_key(wnc_app_t *app, const uint8_t *key) {
    if (!app) return WNC_E_ARG;
    memset(&app->sign, 0, sizeof app->sign);
    if (!key) {
        memset(app->key, 0, sizeof app->key);
        wnc_dec_set_signing(&app->rx.dec, NULL);
        return WNC_OK;
    }
    memcpy(app->key, key, sizeof app->key);
    app->sign.secret_key = app->key;
    wnc_dec_set_signing(&app->rx.dec, &app->sign);
    return WNC_OK;
}
#endif

/* Float tests on the bit pattern (IEEE-754 binary32, wnc_codec.c checks sizeof(float) == 4):
 * integer operations instead of soft-float routines on AVR (a float subtraction and comparison
 * cost ~150 cycles, these a few; issue 16: they run for every command at every release and
 * twice per command at every tick). */
static uint32_t f32_bits(float x) {
    /* A union, not memcpy: the PIC32 build has -fno-builtin, where memcpy is a call (C99
     * allows reading another member of a union: 6.5.2.3, footnote 82 of TC3). */
    union {
        float f;
        uint32_t u;
    } v;
    v.f = x;
    return v.u;
}

/* Finite: not NaN, not +-inf (exponent field not all ones). */
static int finite_bits(uint32_t b) { return (b & 0x7F800000ul) != 0x7F800000ul; }
static int finite_f(float x) { return finite_bits(f32_bits(x)); }

/* An unsigned key that orders like the values for every non-NaN float (sign-magnitude to
 * offset binary): a < b iff key(a) < key(b), except -0 just below +0 (equal as values). */
static uint32_t f32_key(float x) {
    const uint32_t b = f32_bits(x);
    return (b & 0x80000000ul) ? ~b : (b | 0x80000000ul);
}

int wnc_app_set_output_units(wnc_app_t *app, const float gain[WNC_APP_N_COMMANDS],
                             const float offset[WNC_APP_N_COMMANDS]) {
    if (!app || !gain || !offset || app->cnt.ticks != 0u) return WNC_E_ARG;
    for (uint8_t i = 0; i < WNC_APP_N_COMMANDS; i++) {
        if (!finite_f(gain[i]) || !(gain[i] > 0.0f) || !finite_f(offset[i])) return WNC_E_ARG;
        /* The limits in output units must be finite too (gain 1e38 on a range of 10 is inf). */
        if (!finite_f(gain[i] * cmd_min[i] + offset[i]) ||
            !finite_f(gain[i] * cmd_max[i] + offset[i])) {
            return WNC_E_ARG;
        }
    }
    for (uint8_t i = 0; i < WNC_APP_N_COMMANDS; i++) {
        app->out_gain[i] = gain[i];
        app->out_offset[i] = offset[i];
        app->out_min[i] = gain[i] * cmd_min[i] + offset[i];
        app->out_max[i] = gain[i] * cmd_max[i] + offset[i];
        app->out_safe[i] = gain[i] * cmd_safe[i] + offset[i];
    }
    memcpy(app->command, app->out_safe, sizeof app->command);
    return WNC_OK;
}

int wnc_app_on_radio_bytes(wnc_app_t *app, uint32_t now, const uint8_t *bytes, size_t n) {
    if (!app || !bytes) return 0;
    int got = wnc_rx_push_bytes(&app->rx, now, bytes, n);
    return got > 0 ? got : 0;
}

/* Sensor frames SENSORS_0..SENSORS_last arrive in order and fill a staging vector; the vector
 * becomes the measured one only with its last frame, so that the transmitter, which samples at
 * any tick, never holds values of two sensor instants (a vector split across frames). */
static void on_bench_frame(wnc_app_t *app, const wnc_bench_frame_t *f) {
    uint16_t k = (uint16_t)(f->id - WNC_APP_BENCH_SENSOR_BASE_ID);
    if (f->id < WNC_APP_BENCH_SENSOR_BASE_ID || 2u * k >= WNC_APP_N_MEASURED) return;
    for (uint8_t j = 0; j < 2u && 2u * k + j < WNC_APP_N_MEASURED; j++) {
        if (f->dlc >= 4u * (j + 1u)) app->bench_stage[2u * k + j] = wnc_bench_get_f32(f->data + 4u * j);
    }
    if (2u * k + 2u >= WNC_APP_N_MEASURED) {
        memcpy(app->measured, app->bench_stage, sizeof app->measured);
        app->cnt.bench_in++;
    }
}

int wnc_app_on_bytes(wnc_app_t *app, uint8_t stream, uint32_t now, const uint8_t *bytes, size_t n) {
    if (!app || !bytes || stream > BSP_BENCH) return 0;
    int stored = 0;
    size_t run = 0; /* start of the current run of radio bytes: handed to the core at once */
    wnc_demux_t *m = &app->demux[stream];
    for (size_t i = 0; i < n; i++) {
        wnc_route_t r = wnc_demux_push(m, bytes[i]);
        if (r == WNC_ROUTE_RADIO && m->pos >= 3u && m->pos < m->need) {
            /* From the third byte on (length and signing flag read), the rest of this radio
             * frame is radio too: skip the per-byte demultiplexer for it, advancing its state as
             * wnc_demux_push() would (tests/c/test_app_demux.c checks the equivalence). */
            size_t rest = (size_t)(m->need - m->pos);
            if (rest > n - 1u - i) rest = n - 1u - i;
            m->pos = (uint16_t)(m->pos + rest);
            if (m->pos >= m->need) m->pos = 0;
            i += rest;
            continue;
        }
        if (r != WNC_ROUTE_RADIO) {
            if (i > run) {
                int got = wnc_rx_push_bytes(&app->rx, now, &bytes[run], i - run);
                if (got > 0) stored += got;
            }
            run = i + 1u;
        }
        if (r == WNC_ROUTE_BENCH) {
            wnc_bench_frame_t f;
            if (wnc_bench_dec_push(&app->bench, bytes[i], &f)) on_bench_frame(app, &f);
            /* Likewise for the rest of a bench frame once its dlc is read (4th byte). */
            if (m->pos >= 4u && m->pos < m->need) {
                size_t rest = (size_t)(m->need - m->pos);
                if (rest > n - 1u - i) rest = n - 1u - i;
                for (size_t j = 1u; j <= rest; j++) {
                    if (wnc_bench_dec_push(&app->bench, bytes[i + j], &f)) on_bench_frame(app, &f);
                }
                m->pos = (uint16_t)(m->pos + rest);
                if (m->pos >= m->need) m->pos = 0;
                i += rest;
                run = i + 1u;
            }
        }
    }
    if (n > run) {
        int got = wnc_rx_push_bytes(&app->rx, now, &bytes[run], n - run);
        if (got > 0) stored += got;
    }
    return stored;
}

void wnc_app_set_measured(wnc_app_t *app, const float *values) {
    if (app && values) memcpy(app->measured, values, sizeof app->measured);
}

float wnc_app_scale_adc(uint8_t i, uint16_t counts) {
    return i < WNC_APP_N_MEASURED ? adc_offset[i] + adc_scale[i] * (float)counts : 0.0f;
}

/* u clipped to [lo, hi] (lo <= hi, not NaN); NaN gives lo (the downlink never reconstructs
 * from a non-finite sample; wnc_app_pwm_duty() may be given one). Compared by f32_key(): the
 * result equals the float comparisons' except that u = -0 with lo = +0 gives +0. */
static float clip(float u, float lo, float hi) {
    if ((f32_bits(u) & 0x7FFFFFFFul) > 0x7F800000ul) return lo; /* NaN */
    const uint32_t k = f32_key(u);
    if (k < f32_key(lo)) return lo;
    return k > f32_key(hi) ? hi : u;
}

uint16_t wnc_app_pwm_duty(uint8_t i, float u, uint16_t top) {
    if (i >= WNC_APP_N_COMMANDS) return 0;
    float x = (clip(u, cmd_min[i], cmd_max[i]) - cmd_min[i]) / (cmd_max[i] - cmd_min[i]);
    return (uint16_t)(x * (float)top + 0.5f);
}

/* Forward differences of the delayed quadratic (wnc_recon.h) in its local time s = dt / T:
 * g(s) = phi_k + (s - 2) d + (s - 2)(s - 1) D2h, so over a step h
 * g(s + h) - g(s) = h d + h (2 s + h - 3) D2h and that difference grows by 2 h^2 D2h per step.
 * Start the steps at `now`, whose evaluation is u (in the interval: not clamped). */
static void step_start(wnc_app_t *app, uint32_t now, const float *u) {
    const wnc_recon_t *r = &app->recon;
    const float h = app->step_h;
    const float s0 = (float)(now - r->t_last) * r->inv_period;
    /* h (2 s0 + h - 3) as 2h s0 + h (h - 3), with the constants of h set at init: 1 multiply and
     * 1 addition per release instead of 6 operations (~550 AVR cycles; issue 16). */
    const float c = app->step_2h * s0 + app->step_hh3;
    const float e = app->step_e;
    for (uint8_t i = 0; i < WNC_APP_N_COMMANDS; i++) {
        app->step_u[i] = u[i];
        app->step_d1[i] = h * r->coef[1][i] + c * r->coef[2][i];
        app->step_d2[i] = e * r->coef[2][i];
    }
    app->t_step = now;
    app->step_ok = 1u;
}

/* The commands at `now` stepped from t_step, if now is the next tick and still inside the
 * reconstruction interval [t_k, t_k + T] (beyond it the evaluation clamps s): 1 and u written,
 * else 0 (the caller evaluates). Ticks on a jittered clock (now off by a count) evaluate. */
static int recon_step(wnc_app_t *app, uint32_t now, float *u) {
    if (!app->step_ok || (uint32_t)(now - app->t_step) != TICK_TICKS ||
        (uint32_t)(now - app->recon.t_last) > app->recon.period_ticks) {
        return 0;
    }
    for (uint8_t i = 0; i < WNC_APP_N_COMMANDS; i++) {
        u[i] = app->step_u[i] + app->step_d1[i];
        app->step_d1[i] += app->step_d2[i];
        app->step_u[i] = u[i];
    }
    app->t_step = now;
    app->cnt.recon_steps++;
    return 1;
}

void wnc_app_uplink(wnc_app_t *app, uint32_t now, uint8_t *frame, size_t *frame_len) {
    if (!frame_len) return;
    *frame_len = 0;
    if (!app || !frame) return;
    app->cnt.ticks++;
    (void)wnc_tx_tick(&app->tx, now, app->measured, frame, WNC_FRAME_MAX_LEN, frame_len);
}

int wnc_app_tick(wnc_app_t *app, uint32_t now, uint8_t *frame, size_t *frame_len) {
    wnc_app_uplink(app, now, frame, frame_len);
    return wnc_app_downlink(app, now);
}

int wnc_app_downlink(wnc_app_t *app, uint32_t now) {
    if (!app) return 1;
    wnc_rx_out_t out;
    if (wnc_rx_tick(&app->rx, now, &out) == 1) {
        uint8_t good = (out.flags & WNC_RX_FLAG_COMPLETE) != 0u;
        float v[WNC_APP_N_COMMANDS];
        for (uint8_t i = 0; good && i < WNC_APP_N_COMMANDS; i++) {
            /* A non-finite command (NaN, +-inf) makes the cycle a bad one, like an incomplete
             * cycle: not reconstructed, and the outputs go safe (wnc_app.h). Finite samples far
             * outside the range (a ground sending 1e37) are brought into a wide band, so that
             * neither the conversion to output units nor the interpolation overflows to inf. */
            float x = out.value[i];
            if (!finite_f(x)) {
                app->cnt.bad_commands++;
                good = 0u;
            } else {
                x = clip(x, app->sample_lo[i], app->sample_hi[i]);
            }
            v[i] = app->out_gain[i] * x + app->out_offset[i];
        }
        if (good) {
            (void)wnc_recon_push(&app->recon, out.t_release, v);
            app->step_ok = 0u; /* a new polynomial */
            app->t_last_complete = out.t_release;
            app->have_complete = 1u;
            if (app->fresh < WNC_APP_FRESH_TO_RECOVER) app->fresh++;
        } else {
            app->fresh = 0;
        }
    }
    uint8_t stale = !app->have_complete ||
                    (uint32_t)(now - app->t_last_complete) >
                        (uint32_t)WNC_APP_SAFE_AFTER_CYCLES * DOWNLINK_CYCLE_TICKS;
    if (stale) app->fresh = 0;
    uint8_t safe = stale || app->fresh < WNC_APP_FRESH_TO_RECOVER;
    if (safe && !app->safe) app->cnt.safe_entries++;
    app->safe = safe;

    float u[WNC_APP_N_COMMANDS];
    int rc = 0;
    if (safe) {
        app->step_ok = 0u;
        rc = WNC_E_NOTREADY;
    } else if (!recon_step(app, now, u)) {
        rc = wnc_recon_eval(&app->recon, WNC_RECON_DQI, now, u);
        if (rc == 0) step_start(app, now, u);
        else app->step_ok = 0u; /* stale (s clamped) or not ready: evaluate every tick */
    }
    if (rc < 0) {
        memcpy(app->command, app->out_safe, sizeof app->command);
        return 1;
    }
    for (uint8_t i = 0; i < WNC_APP_N_COMMANDS; i++) {
        app->command[i] = clip(u[i], app->out_min[i], app->out_max[i]);
    }
    return 0;
}

size_t wnc_app_bench_report(const wnc_app_t *app, uint32_t now, uint8_t *buf, size_t cap) {
    if (!app || !buf) return 0;
    size_t len = 0;
    wnc_bench_frame_t f;
    for (uint8_t k = 0; 2u * k < WNC_APP_N_COMMANDS; k++) {
        f.id = (uint16_t)(WNC_APP_BENCH_ACTUATOR_BASE_ID + k);
        f.dlc = 0;
        for (uint8_t j = 0; j < 2u && 2u * k + j < WNC_APP_N_COMMANDS; j++) {
            wnc_bench_put_f32(f.data + 4u * j, app->command[2u * k + j]);
            f.dlc = (uint8_t)(f.dlc + 4u);
        }
        size_t n = wnc_bench_encode(&f, buf + len, cap - len);
        if (n == 0) return 0;
        len += n;
    }
    f.id = WNC_APP_BENCH_STATUS_ID;
    f.dlc = 8;
    uint32_t inc = app->rx.cnt.incomplete;
    /* Low byte of the release counter: the host unwraps it (a release every cycle, a report
     * every tick) and so knows the tick at which each command vector was released. */
    f.data[0] = (uint8_t)(app->rx.cnt.released & 0xFFu);
    f.data[1] = (uint8_t)((app->safe ? 1u : 0u) | (app->have_complete ? 2u : 0u));
    f.data[2] = (uint8_t)(inc & 0xFFu);
    f.data[3] = (uint8_t)((inc >> 8) & 0xFFu);
    for (uint8_t i = 0; i < 4u; i++) f.data[4u + i] = (uint8_t)(now >> (8u * i));
    size_t n = wnc_bench_encode(&f, buf + len, cap - len);
    return n ? len + n : 0;
}
