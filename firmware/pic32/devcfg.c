/*
 * Configuration words of the PIC32MK1024MCM100 in the image (lower boot alias, 0xBFC03FC0..CF;
 * physical 0x1FC03FC0 in the .hex, like XC32's config sections). The fields and their settings
 * are named in pic32mk_regs.h after Microchip's configuration.data; the words are
 *   DEVCFG3 0xDFFFFFFF  DEVCFG2 0xFFFABB98  DEVCFG1 0x7F68FFF9  DEVCFG0 0xFFFFFFFB
 * (tests/firmware/test_pic32_vendor.py recomputes them from the vendor facts and reads them back
 * from every image). DEVCP, DEVSIGN and SEQ are not written: they stay erased.
 */
#include <stdint.h>

#include "pic32mk_regs.h"

/* Lowest address first: DEVCFG3, DEVCFG2, DEVCFG1, DEVCFG0. */
const uint32_t pic32_devcfg[4] __attribute__((section(".devcfg"), used)) = {
    PIC32_DEVCFG3_WORD, PIC32_DEVCFG2_WORD, PIC32_DEVCFG1_WORD, PIC32_DEVCFG0_WORD};
