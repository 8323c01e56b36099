/*
 * bench_sign_avr.c — AVR cycles per signed frame (MAVLink 2 signing, issue 12), measured in
 * simavr by tests/c/simavr_run.c (region markers; region 0 measures the marker overhead). Built
 * with WNC_WITH_SIGNING=1 and the AVR port (SHA-256 round constants in flash) for the atmega328p
 * (Uno) and the atmega2560 (Mega), mk/core.mk `bench-sign-avr`. Workload: one command frame of a
 * 2-command link (a WNC_SLOT, 12-byte payload: the longest frame, 37 B signed), as the downlink of
 * the quadrotor node carries; each frame is encoded and then fed whole to a decoder.
 */
#include <avr/interrupt.h>
#include <avr/sleep.h>
#include <stdint.h>
#include <string.h>

#include "avr_console.h"
#include "wnc.h"

#ifndef BENCH_MCU
#define BENCH_MCU "atmega328p"
#endif
AVR_MCU(F_CPU, BENCH_MCU);
AVR_MCU_SIMAVR_CONSOLE(&GPIOR0);

#define N_FRAMES 20u

static wnc_dec_t dec_signed;
static wnc_dec_t dec_plain;

int main(void)
{
    static const uint8_t key[32] = {0x42, 1, 2, 3, 4, 5, 6, 7, 8, 9};
    wnc_signing_t tx_sign;
    wnc_signing_t rx_sign;
    wnc_frame_t f;
    wnc_frame_t g;
    uint8_t buf[WNC_FRAME_MAX_LEN];
    size_t len = 0u;
    unsigned long accepted = 0u;
    uint8_t i;
    int rc = 0;
    stdout = &avr_console;
    memset(&tx_sign, 0, sizeof tx_sign);
    memset(&rx_sign, 0, sizeof rx_sign);
    tx_sign.secret_key = key;
    tx_sign.timestamp = 1000u;
    tx_sign.link_id = 2u;
    rx_sign.secret_key = key;
    wnc_dec_init(&dec_signed);
    wnc_dec_set_signing(&dec_signed, &rx_sign);
    wnc_dec_init(&dec_plain);
    memset(&f, 0, sizeof f);
    f.kind = (uint8_t)WNC_FRAME_SLOT;
    f.link_id = 2u;
    f.n_slots = 2u;
    f.sysid = 255u;
    f.compid = 190u;
    printf_P(PSTR("bench_sign_avr: %s 16 MHz, %u signed WNC_SLOT frames (%u B each)\n"), BENCH_MCU,
             N_FRAMES, (unsigned)(WNC_FRAME_MAX_UNSIGNED_LEN + WNC_MAVLINK_SIGNATURE_LEN));
    printf_P(PSTR("regions: 0 empty (marker overhead), 1 wnc_encode_signed, 2 wnc_encode, "
                  "3 wnc_dec_push_bytes signed frame (accepted), 4 same frame unsigned\n"));
    for (i = 0u; i < N_FRAMES; ++i) {
        size_t used = 0u;
        f.cycle = i;
        f.slot = (uint8_t)(i & 1u);
        f.value = 6.0f + (float)i * 0.01f;
        f.seq = i;
        AVR_MARK_START(0);
        AVR_MARK_END(0);
        AVR_MARK_START(1);
        rc = wnc_encode_signed(&f, &tx_sign, buf, sizeof buf, &len);
        AVR_MARK_END(1);
        if (rc != WNC_OK) break;
        AVR_MARK_START(3);
        used = wnc_dec_push_bytes(&dec_signed, buf, len, &g, &rc);
        AVR_MARK_END(3);
        if (rc == 1 && used == len) accepted++;
        AVR_MARK_START(2);
        (void)wnc_encode(&f, buf, sizeof buf, &len);
        AVR_MARK_END(2);
        AVR_MARK_START(4);
        (void)wnc_dec_push_bytes(&dec_plain, buf, len, &g, &rc);
        AVR_MARK_END(4);
    }
    printf_P(PSTR("bench_sign_avr: signed frames accepted %lu of %u, bad_signature %lu\n"),
             accepted, N_FRAMES, (unsigned long)dec_signed.cnt.bad_signature);
    cli();
    sleep_cpu();
    for (;;) {
    }
}
