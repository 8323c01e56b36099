# mk/pic32.mk — the plant-side firmware for the PIC32MK1024MCM100 (firmware/pic32, docs/pic32.md).
#
# Per plant two images, like the AVR ones: build/firmware/pic32mk-<plant>.{elf,hex} (ADC sensors,
# PWM actuators) and pic32mk-<plant>-hil.{elf,hex} (sensors and actuators over the CAN bench link).
# Debian's mipsel-linux-gnu-gcc, freestanding: MIPS32r2 code for the microAptiv core (-march=m14kc),
# hard float on the part's FPU (-mhard-float -mfpxx: the FP ABI of Debian's libgcc, so -lgcc links
# cleanly; libgcc's soft-float entry points would use the FPU anyway), no PIC/abicalls, no small
# data (-G0), no libc (firmware/pic32/string.c). The .hex carries physical addresses (pic32mk.ld LMAs).
#
# Also: a Linux-user build of the same application logic for qemu-mipsel (tests/c/pic32), which
# shows that the portable code runs on the MIPS ISA (not the PIC32 peripherals).

PIC32_CC      := mipsel-linux-gnu-gcc
PIC32_OBJCOPY := mipsel-linux-gnu-objcopy
PIC32_SIZE    := mipsel-linux-gnu-size
PIC32_DIR     := firmware/pic32
PIC32_SRCS    := $(PIC32_DIR)/crt0.S $(PIC32_DIR)/bsp_pic32.c $(PIC32_DIR)/string.c \
                 $(PIC32_DIR)/devcfg.c
PIC32_HDRS    := $(wildcard $(PIC32_DIR)/*.h)
PIC32_LDS     := $(PIC32_DIR)/pic32mk.ld

PIC32_ARCH    := -march=m14kc -EL -mno-abicalls -fno-pic -G0 -mhard-float -mfpxx
# -fno-tree-loop-distribute-patterns: GCC must not turn string.c's loops back into memset calls.
# -ffp-contract=off: no fused multiply-add, so MIPS and host float results agree bit for bit.
PIC32_CFLAGS  := $(PIC32_ARCH) -std=c99 -Os -ffreestanding -fno-builtin \
                 -fno-tree-loop-distribute-patterns -fno-stack-protector \
                 -fno-asynchronous-unwind-tables -ffp-contract=off -ffunction-sections \
                 -fdata-sections -Wall -Wextra -Werror -pedantic -Wconversion \
                 -I$(PIC32_DIR) -Ifirmware/core -I$(BUILD)/mavlink -Ifirmware/app
PIC32_LDFLAGS := -nostdlib -static -no-pie -Wl,--gc-sections -Wl,--build-id=none -T $(PIC32_LDS)

# Authenticated commands (MAVLink 2 signing, issue 12) in the real images; the -hil images are
# bench fixtures driven by an unsigned ground station.
PIC32_SIGN := -DWNC_WITH_SIGNING=1

# $(1) plant, $(2) suffix ("" or -hil), $(3) WNC_APP_HIL value
define pic32_image
$(FW_BUILD)/pic32mk-$(1)$(2).elf: $(PIC32_SRCS) $(PIC32_HDRS) $(PIC32_LDS) $(FW_APP_DEPS) \
    $(FW_APP_HDRS) $(FW_CORE_SRCS) $(FW_CORE_HDRS) $(FW_BUILD)/$(1)/wnc_app_config.h \
    $(MAVLINK_STAMP) | apt
	$(PIC32_CC) $(PIC32_CFLAGS) -I$(FW_BUILD)/$(1) -DWNC_APP_HIL=$(3) $(PIC32_LDFLAGS) \
	  $(if $(filter 0,$(3)),$(PIC32_SIGN)) \
	  -Wl,-Map,$$(@:.elf=.map) $(PIC32_SRCS) $(FW_APP_SRCS) $(FW_CORE_SRCS) -lgcc -o $$@
# The same build sidecar as the AVR images (<stem>.image.json: MCU, plant, config hash, firmware
# version; hil/image.py), so a HIL output and `wnc flash` can name what the board runs.
$(FW_BUILD)/pic32mk-$(1)$(2).hex: $(FW_BUILD)/pic32mk-$(1)$(2).elf hil/image.py
	$(PIC32_OBJCOPY) -O ihex $$< $$@
	$(VPY) -m hil.image $$@ --board pic32mk --mcu pic32mk1024mcm100 --plant $(1) \
	  --config firmware/config/$(1).toml $(if $(2),--hil)
PIC32_IMAGES += $(FW_BUILD)/pic32mk-$(1)$(2).hex
endef

PIC32_IMAGES :=
$(foreach p,$(FW_PLANTS),$(eval $(call pic32_image,$(p),,0))$(eval $(call pic32_image,$(p),-hil,1)))

# Linux-user build of the application + core with a test main (tests/c/pic32/test_app_mips.c):
# the same source under qemu-mipsel and under the host gcc must print the same trace.
PIC32_APP_TEST_SRC := tests/c/pic32/test_app_mips.c
PIC32_APP_TEST_CFLAGS := -std=c99 -O2 -ffp-contract=off -Wall -Wextra -Werror -pedantic -Wconversion \
                         -Ifirmware/core -I$(BUILD)/mavlink -Ifirmware/app -I$(FW_BUILD)/quadrotor
$(BUILD)/pic32/test_app_mips: $(PIC32_APP_TEST_SRC) $(FW_APP_SRCS) $(FW_APP_HDRS) $(FW_CORE_SRCS) \
    $(FW_CORE_HDRS) $(FW_BUILD)/quadrotor/wnc_app_config.h $(MAVLINK_STAMP) | apt
	@mkdir -p $(@D)
	$(PIC32_CC) -march=m14kc -mhard-float -static $(PIC32_APP_TEST_CFLAGS) $(PIC32_APP_TEST_SRC) \
	  firmware/app/wnc_app.c firmware/app/wnc_bench.c $(FW_CORE_SRCS) -o $@
$(BUILD)/pic32/test_app_host: $(PIC32_APP_TEST_SRC) $(FW_APP_SRCS) $(FW_APP_HDRS) $(FW_CORE_SRCS) \
    $(FW_CORE_HDRS) $(FW_BUILD)/quadrotor/wnc_app_config.h $(MAVLINK_STAMP)
	@mkdir -p $(@D)
	$(CC) $(PIC32_APP_TEST_CFLAGS) $(PIC32_APP_TEST_SRC) firmware/app/wnc_app.c \
	  firmware/app/wnc_bench.c $(FW_CORE_SRCS) -o $@

# Intrusive host test of the BSP logic with a fake register file (tests/c/pic32/test_bsp_host.c).
$(BUILD)/pic32/test_bsp_host: tests/c/pic32/test_bsp_host.c $(PIC32_DIR)/bsp_pic32.c $(PIC32_HDRS) \
    firmware/app/wnc_bench.c $(FW_APP_HDRS) $(FW_CORE_HDRS) $(FW_BUILD)/quadrotor/wnc_app_config.h
	@mkdir -p $(@D)
	$(CC) $(PIC32_APP_TEST_CFLAGS) -I$(PIC32_DIR) tests/c/pic32/test_bsp_host.c firmware/app/wnc_bench.c -o $@

# The image's freestanding string functions against reference loops (host, functions renamed).
$(BUILD)/pic32/test_string_host: tests/c/pic32/test_string_host.c $(PIC32_DIR)/string.c
	@mkdir -p $(@D)
	$(CC) -std=c99 -O2 -fno-builtin -Wall -Wextra -Werror -pedantic -Wconversion $< -o $@

.PHONY: firmware-pic32 firmware-pic32-sizes test-pic32-app test-pic32-bsp
firmware-pic32: $(PIC32_IMAGES) $(BUILD)/pic32/test_app_mips $(BUILD)/pic32/test_app_host \
    $(BUILD)/pic32/test_bsp_host $(BUILD)/pic32/test_string_host

# Flash = every section stored in flash (boot vectors, EBASE vectors, text, rodata, .data image);
# static RAM = data + bss + CAN message RAM (the stack takes the rest of the 256 KB, at least 4 KB by pic32mk.ld).
firmware-pic32-sizes: firmware-pic32
	@echo "PIC32MK1024MCM100 images (build/firmware/): flash of 1048576 B + 16 KB boot, RAM of 262144 B"
	@printf "%-28s %8s %8s %8s %10s %10s\n" image text data bss flash_B ram_B
	@for f in $(PIC32_IMAGES:.hex=.elf); do \
	  $(PIC32_SIZE) -A $$f | awk -v n=$$(basename $$f .elf) \
	    '$$1==".text"||$$1==".rodata"||$$1==".vectors"||$$1==".reset"||$$1==".bev_excpt"{t+=$$2} \
	     $$1==".data"{d=$$2} $$1==".bss"||$$1==".can_ram"{b+=$$2} \
	     END{printf "%-28s %8d %8d %8d %10d %10d\n", n, t, d, b, t+d, d+b}'; \
	done

# The app logic on MIPS (qemu-mipsel, Linux user mode) must print exactly the host's trace.
test-pic32-app: $(BUILD)/pic32/test_app_mips $(BUILD)/pic32/test_app_host
	@qemu-mipsel $(BUILD)/pic32/test_app_mips > $(BUILD)/pic32/trace_mips.txt
	@$(BUILD)/pic32/test_app_host > $(BUILD)/pic32/trace_host.txt
	@cmp $(BUILD)/pic32/trace_mips.txt $(BUILD)/pic32/trace_host.txt && \
	  echo "test-pic32-app: MIPS trace == host trace ($$(wc -l < $(BUILD)/pic32/trace_host.txt) lines)"

test-pic32-bsp: $(BUILD)/pic32/test_bsp_host $(BUILD)/pic32/test_string_host
	@$(BUILD)/pic32/test_bsp_host
	@$(BUILD)/pic32/test_string_host

BUILD_TARGETS    += firmware-pic32
C_TEST_TARGETS   += test-pic32-app test-pic32-bsp
FIRMWARE_TARGETS += firmware-pic32-sizes

# Benchmark: instructions per tick on MIPS32, counted under qemu-mipsel (bench/pic32/tick_cost.py).
# Same code-generation flags as the image, linked as a static Linux-user program (--no-warn-mismatch:
# the non-abicalls objects next to glibc's abicalls ones are fine in a static, non-PIE executable).
# $(1) plant, $(2) suffix ("" or -signed), $(3) extra flags (the signed variant: signed commands,
# as the real image; issue 12).
define pic32_tick_cost
$(BUILD)/pic32/tick_cost-$(1)$(2): bench/pic32/tick_cost.c $(PIC32_DIR)/string.c $(FW_APP_SRCS) \
    $(FW_APP_HDRS) $(FW_CORE_SRCS) $(FW_CORE_HDRS) $(FW_BUILD)/$(1)/wnc_app_config.h \
    $(MAVLINK_STAMP) | apt
	@mkdir -p $$(@D)
	$(PIC32_CC) $(PIC32_CFLAGS) $(3) -I$(FW_BUILD)/$(1) -static -no-pie bench/pic32/tick_cost.c \
	  $(PIC32_DIR)/string.c firmware/app/wnc_app.c firmware/app/wnc_bench.c $(FW_CORE_SRCS) \
	  -Wl,--no-warn-mismatch -o $$@
PIC32_TICK_COST += $(BUILD)/pic32/tick_cost-$(1)$(2)
endef
PIC32_TICK_COST :=
$(foreach p,$(FW_PLANTS),$(eval $(call pic32_tick_cost,$(p),,))$(eval \
  $(call pic32_tick_cost,$(p),-signed,$(PIC32_SIGN))))

.PHONY: bench-pic32
bench-pic32: $(PIC32_TICK_COST)
	$(VPY) bench/pic32/tick_cost.py $(FW_PLANTS) $(addsuffix -signed,$(FW_PLANTS))

BENCH_TARGETS += bench-pic32
# `make firmware` prints the worst-case tick cost too (issue 6): the same benchmark, ~5 s.
FIRMWARE_TARGETS += bench-pic32
