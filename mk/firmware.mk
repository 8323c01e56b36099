# mk/firmware.mk — the plant-side firmware application (firmware/app) for the boards.
#
# Per plant, firmware/config/<plant>.toml generates build/firmware/<plant>/wnc_app_config.h (and
# the bench-link DBC); per board and plant, two images: the real one (ADC sensors, PWM actuators)
# and the board-in-the-loop one (-hil: sensors and actuators over the bench link).

FW_BUILD   := $(BUILD)/firmware
FW_PLANTS  := quadrotor crane bench6x3 pmsm
# AVR images also for the grouped node descriptions (issue 16: the CPU-load comparison on the
# Uno, the quadrotor with one group per direction on a board); images are named after the node
# description (hil.board_node.firmware_elf), not the plant.
FW_AVR_PLANTS := $(FW_PLANTS) bench6x3-grouped quadrotor-grouped
# The boards' sources: main.c compiles the main loop (wnc_main.c) into its own translation unit.
FW_APP_SRCS := $(filter-out firmware/app/wnc_main.c,$(wildcard firmware/app/*.c))
FW_APP_DEPS := $(wildcard firmware/app/*.c)
FW_APP_HDRS := $(wildcard firmware/app/*.h)
FW_CORE_SRCS := $(wildcard firmware/core/*.c)
FW_CORE_HDRS := $(wildcard firmware/core/*.h)

# Strict flags as for the core; -Wconversion too (the board code writes registers explicitly).
FW_AVR_CFLAGS := -std=c99 -Os -DF_CPU=16000000UL -Wall -Wextra -Werror -pedantic -Wconversion \
                 -ffunction-sections -fdata-sections -Ifirmware/core -I$(BUILD)/mavlink -Ifirmware/app \
                 $(CORE_AVR_PORT)
# Link-time optimisation over the whole image (issue 16): the core's small helpers (counters,
# byte getters, the board calls) are inlined across files; on the Uno bench6x3 image the CPU
# load fell from 18.85 % to 16.83 % and the flash by 3.3 kB (docs/benchmarks.md, issue 16).
FW_AVR_LDFLAGS := -Wl,--gc-sections -flto

fw_mcu_uno      := atmega328p
fw_mcu_mega2560 := atmega2560
# No MAVLink 2 signing on the AVR boards (issue 12): verifying one signed command frame costs
# ~114 000 cycles (7.1 ms at 16 MHz, `make bench-sign-avr`), more than the 5 ms tick that brings
# one such frame; the AVR builds rely on the radio module's 802.15.4 link-layer security
# (firmware/app/README.md says what that does and does not protect).

# The header carries the link key (mk/keys.mk): the signing images verify commands with it.
$(FW_BUILD)/%/wnc_app_config.h: firmware/config/%.toml ground/protocol/node_config.py \
    ground/protocol/link_key.py $(WNC_KEY_FILE) $(SETUP_STAMP)
	@mkdir -p $(@D)
	$(VPY) -m ground.protocol.node_config header $< $@ --key $(WNC_KEY_FILE)

# The core's compile-time group size of a node's AVR images (-DWNC_MAX_GROUP=<largest group>).
$(FW_BUILD)/%/core.flags: firmware/config/%.toml ground/protocol/node_config.py $(SETUP_STAMP)
	@mkdir -p $(@D)
	$(VPY) -m ground.protocol.node_config core-flags $< $@

$(FW_BUILD)/%/bench.dbc: firmware/config/%.toml ground/protocol/node_config.py $(SETUP_STAMP)
	@mkdir -p $(@D)
	$(VPY) -m ground.protocol.node_config dbc $< $@

# $(1) board, $(2) plant, $(3) suffix ("" or -hil), $(4) WNC_APP_HIL value
define fw_avr_image
$(FW_BUILD)/$(1)-$(2)$(3).elf: $(FW_APP_DEPS) $(FW_APP_HDRS) $(FW_CORE_SRCS) $(FW_CORE_HDRS) \
    firmware/avr/bsp_avr.c $(CORE_AVR_PORT_HDR) $(FW_BUILD)/$(2)/wnc_app_config.h mk/firmware.mk \
    $(FW_BUILD)/$(2)/core.flags $(MAVLINK_STAMP) | apt
	avr-gcc -mmcu=$(fw_mcu_$(1)) $(FW_AVR_CFLAGS) -I$(FW_BUILD)/$(2) -DWNC_APP_HIL=$(4) \
	  $$$$(cat $(FW_BUILD)/$(2)/core.flags) \
	  $(FW_APP_SRCS) firmware/avr/bsp_avr.c $(FW_CORE_SRCS) $(FW_AVR_LDFLAGS) -o $$@
# The image's sidecar (<stem>.image.json: MCU, board, plant, config hash, size) is what
# `wnc flash` checks the board against (hil/image.py).
$(FW_BUILD)/$(1)-$(2)$(3).hex: $(FW_BUILD)/$(1)-$(2)$(3).elf hil/image.py
	avr-objcopy -O ihex -R .eeprom $$< $$@
	$(VPY) -m hil.image $$@ --board $(1) --mcu $(fw_mcu_$(1)) --plant $(2) \
	  --config firmware/config/$(2).toml $(if $(3),--hil)
FW_AVR_IMAGES += $(FW_BUILD)/$(1)-$(2)$(3).hex
endef

FW_AVR_IMAGES :=
$(foreach b,uno mega2560,$(foreach p,$(FW_AVR_PLANTS),\
  $(eval $(call fw_avr_image,$(b),$(p),,0))$(eval $(call fw_avr_image,$(b),$(p),-hil,1))))

.PHONY: firmware-app firmware-app-sizes
firmware-app: $(FW_AVR_IMAGES) $(foreach p,$(FW_AVR_PLANTS),$(FW_BUILD)/$(p)/bench.dbc)

# Flash = text + data (initialised data is stored in flash), RAM = data + bss (static, no stack).
firmware-app-sizes: firmware-app
	@echo "firmware application images (build/firmware/): flash = text+data, static RAM = data+bss"
	@printf "%-28s %8s %8s %8s %10s %10s\n" image text data bss flash_B ram_B
	@for f in $(FW_AVR_IMAGES:.hex=.elf); do \
	  avr-size -A $$f | awk -v n=$$(basename $$f .elf) \
	    '$$1==".text"{t=$$2} $$1==".data"{d=$$2} $$1==".bss"{b=$$2} \
	     END{printf "%-28s %8d %8d %8d %10d %10d\n", n, t, d, b, t+d, d+b}'; \
	done

BUILD_TARGETS    += firmware-app
FIRMWARE_TARGETS += firmware-app-sizes

# The same main loop and application on the host board (firmware/host/bsp_host.c), for the
# co-simulation (emulator/node/_app_<node>*.so: wnc_main_poll() driven by the co-simulation), one
# per node description firmware/config/<node>.toml (several may share a plant: quadrotor and
# quadrotor-grouped); the module name is the description's name sanitised
# (emulator/node/image_name.py).
FW_HOST_BSP := firmware/host/bsp_host.c firmware/host/bsp_host.h
FW_NODES := $(sort $(basename $(notdir $(wildcard firmware/config/*.toml))))
# Explicit rules (not a pattern) so that FORCE can re-run them when an extension was deleted by
# hand while its stamp is still newer than the sources.
FW_NODE_STAMPS := $(foreach p,$(FW_NODES),$(BUILD)/node/$(p)/.stamp)
FW_NODE_FORCE := $(if $(filter $(words $(wildcard emulator/node/_app_*.so)),$(words $(FW_NODES))),,FORCE)
define fw_node_rule
$(BUILD)/node/$(1)/.stamp: $(FW_APP_DEPS) $(FW_APP_HDRS) $(FW_CORE_SRCS) $(FW_CORE_HDRS) \
    $(FW_HOST_BSP) emulator/node/_host_node.c emulator/node/_host_node.h \
    $(FW_BUILD)/$(1)/wnc_app_config.h $(MAVLINK_STAMP) emulator/node/_build.py \
    emulator/node/image_name.py $(SETUP_STAMP) $(FW_NODE_FORCE)
	$(VPY) -m emulator.node._build $(1)
	@touch $$@
endef
$(foreach p,$(FW_NODES),$(eval $(call fw_node_rule,$(p))))
.PHONY: FORCE
FORCE:

.PHONY: firmware-node
firmware-node: $(FW_NODE_STAMPS)
BUILD_TARGETS += firmware-node

# Worst-case and typical tick cost and CPU load of the benchmark node's images, in simavr
# (hil/tick_cost.py; r_p = 2, T_s = 10 ms, 6 measured, 3 reconstructed commands).
.PHONY: firmware-tick-cost bench-firmware
firmware-tick-cost: firmware-app hil-tools
	$(VPY) -m hil.tick_cost --plant bench6x3 2>/dev/null
FIRMWARE_TARGETS += firmware-tick-cost
bench-firmware: firmware-tick-cost
BENCH_TARGETS += bench-firmware

# The board main loop on the host board, both variants (tests/c/host/test_main_host.c), under
# ASan + UBSan: the real image's loop (ADC, PWM, two UARTs) and the board-in-the-loop one (bench
# link, one shared UART), each with the quadrotor node configuration.
FW_MAIN_TEST_SRCS := tests/c/host/test_main_host.c firmware/app/wnc_main.c firmware/app/wnc_app.c \
                     firmware/app/wnc_bench.c $(FW_HOST_BSP) $(FW_CORE_SRCS)
FW_MAIN_TEST_CFLAGS := $(CORE_SAN_CFLAGS) -Ifirmware/app -Ifirmware/host \
                       -I$(FW_BUILD)/quadrotor
$(BUILD)/host/test_main_host_%: $(FW_MAIN_TEST_SRCS) $(FW_APP_HDRS) $(FW_CORE_HDRS) \
    $(FW_BUILD)/quadrotor/wnc_app_config.h $(MAVLINK_STAMP)
	@mkdir -p $(@D)
	$(CC) $(FW_MAIN_TEST_CFLAGS) -DWNC_APP_HIL=$* $(filter %.c,$(FW_MAIN_TEST_SRCS)) -lm -o $@

.PHONY: test-main-host
test-main-host: $(BUILD)/host/test_main_host_0 $(BUILD)/host/test_main_host_1
	@set -e; for v in 0 1; do \
	  $(BUILD)/host/test_main_host_$$v > $(BUILD)/host/test_main_host_$$v.log 2>&1 || true; \
	  cat $(BUILD)/host/test_main_host_$$v.log; \
	  tail -n 1 $(BUILD)/host/test_main_host_$$v.log | grep -Eq '^[0-9]+ passed, 0 failed$$' || \
	    { echo "test-main-host FAILED (WNC_APP_HIL=$$v)"; exit 1; }; \
	done
C_TEST_TARGETS += test-main-host
