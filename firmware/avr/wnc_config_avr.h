/* Core configuration of the AVR builds (WNC_CONFIG_HEADER, see firmware/core/wnc_config.h):
 * avr-libc's _crc_ccitt_update() is the X.25 CRC of MAVLink's crc_accumulate() (same polynomial,
 * reflected, same update of the running value) as inline assembly, about a third of the cycles of
 * the C version per byte. */
#ifndef WNC_CONFIG_AVR_H
#define WNC_CONFIG_AVR_H

#include <avr/pgmspace.h>
#include <util/crc16.h>

#define WNC_CRC16_STEP(crc, byte) ((crc) = _crc_ccitt_update((crc), (byte)))

/* The core's constant tables (SHA-256 round constants of the signing code) stay in flash and are
 * read with LPM: 256 B of RAM saved on a signing build (wnc_config.h, WNC_ROM). */
#define WNC_ROM PROGMEM
#define WNC_ROM_U32(p) pgm_read_dword(p)
/* No slot groups unless the build asks for them (-DWNC_MAX_GROUP=n, the firmware of a grouped
 * node: mk/firmware.mk takes n from its node description): the group code costs about 600 B of
 * the core's 6 KB flash budget on the atmega328p, which a thesis-layout node does not need. */
#ifndef WNC_MAX_GROUP
#define WNC_MAX_GROUP 1
#endif

#endif /* WNC_CONFIG_AVR_H */
