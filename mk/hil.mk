# Board-in-the-loop tools: the simulated Arduino board with its bootloader (bootsim), the
# bootloader images it runs, and the test image used by the flash test.

HIL_BUILD     := $(BUILD)/hil
BOOTSIM       := $(HIL_BUILD)/bootsim
# Where arduino-core-avr put optiboot's sources, asked of dpkg when a recipe needs it (deferred: the
# package may be installed by the apt step of this very run); Debian 12's path if dpkg is silent.
OPTIBOOT_DIR   = $(or $(patsubst %/optiboot.c,%,$(firstword $(shell dpkg -L arduino-core-avr \
                   2>/dev/null | grep '/optiboot/optiboot.c$$'))),$(OPTIBOOT_DEBIAN))
OPTIBOOT_DEBIAN := /usr/share/arduino/hardware/arduino/avr/bootloaders/optiboot
OPTIBOOT_HEX  := $(HIL_BUILD)/optiboot_atmega328.hex
BANNER_HEX    := $(HIL_BUILD)/banner_atmega328p.hex
ECHO_ELF      := $(HIL_BUILD)/echo_atmega328p.elf
DUTY_ELF      := $(HIL_BUILD)/duty_atmega328p.elf
LIBWNCHIL     := $(HIL_BUILD)/libwnchil.so

# Deferred (=): SIMAVR_* run pkg-config when a recipe needs them (see the Makefile).
HIL_CFLAGS = -std=gnu99 -O2 -Wall -Wextra -Werror $(SIMAVR_CFLAGS)
HIL_LIBS   = $(SIMAVR_LIBS) -lutil

$(BOOTSIM): hil/simavr/bootsim.c | apt
	@mkdir -p $(@D)
	$(CC) $(HIL_CFLAGS) $< -o $@ $(HIL_LIBS)

# Optiboot from Debian's arduino-core-avr source with the Uno's settings (115200 baud, 16 MHz,
# boot section 0x7E00) but LED_START_FLASHES=0: the packaged .hex (with 3 flashes) is 532 B and
# does not fit the 512-B boot section. Flags are those of optiboot's own Makefile.
$(OPTIBOOT_HEX): | apt
	@mkdir -p $(@D)
	avr-gcc -Os -fno-inline-small-functions -fno-split-wide-types -mshort-calls -mmcu=atmega328p \
	  -DF_CPU=16000000L -DBAUD_RATE=115200 -DLED_START_FLASHES=0 -I$(OPTIBOOT_DIR) \
	  -Wl,--section-start=.text=0x7e00 -Wl,--section-start=.version=0x7ffe -Wl,--relax \
	  -Wl,--gc-sections -nostartfiles -nostdlib $(OPTIBOOT_DIR)/optiboot.c -o $(HIL_BUILD)/optiboot.elf
	@size=$$(avr-size -A $(HIL_BUILD)/optiboot.elf | awk '$$1==".text"{print $$2}'); \
	  test $$size -le 512 || { echo "optiboot is $$size B > 512 B boot section"; exit 1; }
	avr-objcopy -O ihex $(HIL_BUILD)/optiboot.elf $@

$(BANNER_HEX): tests/hil/apps/banner.c | apt
	@mkdir -p $(@D)
	avr-gcc -mmcu=atmega328p -DF_CPU=16000000UL -Os -Wall -Wextra -Werror $< \
	  -o $(HIL_BUILD)/banner_atmega328p.elf
	avr-objcopy -O ihex -R .eeprom $(HIL_BUILD)/banner_atmega328p.elf $@

$(LIBWNCHIL): hil/simavr/wnc_hil.c hil/simavr/wnc_hil.h | apt
	@mkdir -p $(@D)
	$(CC) $(HIL_CFLAGS) -fPIC -shared $< -o $@ $(HIL_LIBS)

$(ECHO_ELF): tests/hil/apps/echo.c | apt
	@mkdir -p $(@D)
	avr-gcc -mmcu=atmega328p -DF_CPU=16000000UL -Os -Wall -Wextra -Werror $< -o $@

$(DUTY_ELF): tests/hil/apps/duty.c | apt
	@mkdir -p $(@D)
	avr-gcc -mmcu=atmega328p -DF_CPU=16000000UL -Os -Wall -Wextra -Werror $< -o $@

.PHONY: hil-tools
hil-tools: $(BOOTSIM) $(OPTIBOOT_HEX) $(BANNER_HEX) $(LIBWNCHIL) $(ECHO_ELF) $(DUTY_ELF)

BUILD_TARGETS += hil-tools
