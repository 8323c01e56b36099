# mk/core.mk — the C protocol core (firmware/core, issue 2 sections 2-3):
#   MAVLink C headers generated from wnc.xml, host static/shared libraries, the C unit tests on
#   host (ASan+UBSan), qemu-mipsel and simavr (atmega328p), sizes per target with the atmega328p
#   budget check, benchmarks (host ns, AVR cycles in simavr).
# Strict flags everywhere: -std=c99 -Wall -Wextra -Werror -pedantic -Wconversion.

CORE_DIR      := firmware/core
CORE_SRCS     := $(wildcard $(CORE_DIR)/*.c)
CORE_HDRS     := $(wildcard $(CORE_DIR)/*.h)
CORE_XML      := $(CORE_DIR)/mavlink/wnc.xml
MAVLINK_DIR   := $(BUILD)/mavlink
MAVLINK_STAMP := $(MAVLINK_DIR)/wnc/mavlink.h
CORE_B        := $(BUILD)/core
CORE_HOST_LIB := $(BUILD)/host

CORE_WARN     := -std=c99 -Wall -Wextra -Werror -pedantic -Wconversion
CORE_INC      := -I$(CORE_DIR) -I$(MAVLINK_DIR)
CORE_TEST_INC := $(CORE_INC) -I$(CORE_B) -Itests/c -DWNC_CONFIG_HEADER='"wnc_test_config.h"'
# Application suites (tests/c/test_app_*.c) need a node configuration: built apart (test-c-app).
APP_TEST_SRCS := $(wildcard tests/c/test_app_*.c)
CORE_TEST_SRCS := $(filter-out $(APP_TEST_SRCS),$(wildcard tests/c/test_*.c))
CORE_TEST_HDRS := tests/c/wnc_test.h tests/c/wnc_test_config.h tests/c/wnc_test_dec.h \
                  $(CORE_B)/wnc_vectors.h
CORE_VECTORS  := tests/vectors/frames.json

# Host: -O2, PIC for the shared library.
CORE_HOST_CFLAGS := $(CORE_WARN) -Wsign-conversion -O2 -fPIC $(CORE_INC)
# Host tests: sanitizers, no recovery (any UB aborts the run).
CORE_SAN_CFLAGS  := $(CORE_WARN) -g -O1 -fsanitize=address,undefined -fno-sanitize-recover=all \
                    -fno-omit-frame-pointer $(CORE_TEST_INC)
# MIPS32 little-endian Linux user mode for qemu-mipsel (same ISA family as the PIC32MK).
CORE_MIPS_CC     := mipsel-linux-gnu-gcc
CORE_MIPS_CFLAGS := $(CORE_WARN) -O2 -static $(CORE_TEST_INC)
# PIC32MK (microAptiv, MIPS32r2): freestanding objects, same arch flags as mk/pic32.mk
# (-mhard-float -mfpxx: the part has an FPU; FP ABI compatible with Debian's libgcc).
CORE_PIC32_CFLAGS := $(CORE_WARN) -march=m14kc -EL -mno-abicalls -fno-pic -G0 -mhard-float -mfpxx \
                     -Os -ffreestanding -ffunction-sections -fdata-sections $(CORE_INC)
# AVR: -Os, sections for --gc-sections; the simavr console/marker section kept out of flash.
CORE_AVR_CC      := avr-gcc
CORE_AVR_CFLAGS  := $(CORE_WARN) -Os -DF_CPU=16000000UL -ffunction-sections -fdata-sections
CORE_AVR_LDFLAGS := -Wl,--gc-sections -Wl,--undefined=_mmcu,--section-start=.mmcu=0x910000
# The AVR port of the core: its config header (WNC_CONFIG_HEADER) sets the CRC hook to avr-libc's
# assembly routine. The C tests keep their own config header, which includes this one on AVR.
CORE_AVR_PORT_HDR := firmware/avr/wnc_config_avr.h
CORE_AVR_PORT     := -Ifirmware/avr -DWNC_CONFIG_HEADER='"wnc_config_avr.h"'
# The AVR port compiles slot groups out by default (wnc_config_avr.h); the tests run with them.
CORE_AVR_TEST_PORT := -Ifirmware/avr -DWNC_TEST_PLATFORM_CONFIG='"wnc_config_avr.h"' -DWNC_MAX_GROUP=8
CORE_SIMAVR_RUN  := $(CORE_B)/simavr_run
# Test suites as separate ELFs (the whole test program, 55 KB, does not fit the 328p's 32 KB).
CORE_AVR_SUITES  := 1 2 3 4 5 6 7 8
CORE_AVR_TESTS   := $(foreach s,$(CORE_AVR_SUITES),$(CORE_B)/avr/wnc_tests_$(s).elf)

# Check that a test log ends with "N passed, 0 failed" (the line must exist and be last).
define core_check_log
	@tail -n 1 $(1) | grep -Eq '^[0-9]+ passed, 0 failed$$' || \
	  { echo "C tests FAILED ($(1)): last line: '$$(tail -n 1 $(1))'"; exit 1; }
endef

# ---------------------------------------------------------------------------------------------
# Generated C headers of the dialect (the Python binding includes the same directory).
$(MAVLINK_STAMP): $(CORE_XML) $(SETUP_STAMP)
	@rm -rf $(MAVLINK_DIR) && mkdir -p $(MAVLINK_DIR)
	$(VPY) -m pymavlink.tools.mavgen --lang=C --wire-protocol=2.0 -o $(MAVLINK_DIR) $(CORE_XML) >/dev/null
	@test -f $@

# pymavlink-encoded frame vectors as a C header (byte-for-byte checks on all targets).
$(CORE_B)/wnc_vectors.h: $(CORE_VECTORS) tests/c/gen_vectors.py $(SETUP_STAMP)
	@mkdir -p $(@D)
	$(VPY) tests/c/gen_vectors.py $(CORE_VECTORS) $@

# Host libraries: build/host/libwnc.a and build/host/libwnc.so.
$(CORE_HOST_LIB)/obj/%.o: $(CORE_DIR)/%.c $(CORE_HDRS) $(MAVLINK_STAMP)
	@mkdir -p $(@D)
	$(CC) $(CORE_HOST_CFLAGS) -c $< -o $@
CORE_HOST_OBJS := $(patsubst $(CORE_DIR)/%.c,$(CORE_HOST_LIB)/obj/%.o,$(CORE_SRCS))
$(CORE_HOST_LIB)/libwnc.a: $(CORE_HOST_OBJS)
	@rm -f $@
	ar rcs $@ $^
$(CORE_HOST_LIB)/libwnc.so: $(CORE_HOST_OBJS)
	$(CC) -shared -o $@ $^

.PHONY: core-mavlink core-host-lib test-c-host test-c-mips test-c-avr core-sizes bench-core
core-mavlink: $(MAVLINK_STAMP)
core-host-lib: $(CORE_HOST_LIB)/libwnc.a $(CORE_HOST_LIB)/libwnc.so $(CORE_HOST_LIB)/wnc_loopback

# Host example of the API (firmware/host): tx -> bytes -> rx -> DQI in one process.
$(CORE_HOST_LIB)/wnc_loopback: firmware/host/wnc_loopback.c $(CORE_HOST_LIB)/libwnc.a $(CORE_HDRS)
	$(CC) $(CORE_WARN) -O2 $(CORE_INC) $< $(CORE_HOST_LIB)/libwnc.a -o $@

# ---------------------------------------------------------------------------------------------
# C unit tests: the same sources on the three instruction sets.
$(CORE_B)/host/wnc_tests: $(CORE_SRCS) $(CORE_HDRS) $(CORE_TEST_SRCS) $(CORE_TEST_HDRS) $(MAVLINK_STAMP)
	@mkdir -p $(@D)
	$(CC) $(CORE_SAN_CFLAGS) $(CORE_SRCS) $(CORE_TEST_SRCS) -lm -o $@
# The signing code (WNC_WITH_SIGNING=1) is tested on the host too.
$(CORE_B)/host/wnc_tests_signing: $(CORE_SRCS) $(CORE_HDRS) $(CORE_TEST_SRCS) $(CORE_TEST_HDRS) $(MAVLINK_STAMP)
	@mkdir -p $(@D)
	$(CC) $(CORE_SAN_CFLAGS) -DWNC_WITH_SIGNING=1 $(CORE_SRCS) $(CORE_TEST_SRCS) -lm -o $@

# The largest configuration (n_s <= 31, r_p <= 255, window 16): the same tests must pass.
CORE_MAX_CONFIG := -DWNC_MAX_SIGNALS=31 -DWNC_MAX_REPEATS=255 -DWNC_RX_LOCK_WINDOW=16
$(CORE_B)/host/wnc_tests_maxcfg: $(CORE_SRCS) $(CORE_HDRS) $(CORE_TEST_SRCS) $(CORE_TEST_HDRS) $(MAVLINK_STAMP)
	@mkdir -p $(@D)
	$(CC) $(CORE_SAN_CFLAGS) $(CORE_MAX_CONFIG) $(CORE_SRCS) $(CORE_TEST_SRCS) -lm -o $@

# Cross-check against the reference MAVLink C library generated from wnc.xml (host only: it uses
# the generated helpers' global channel state), signed and unsigned frames.
$(CORE_B)/host/ref_mavlink: tests/c/ref_mavlink.c $(CORE_SRCS) $(CORE_HDRS) tests/c/wnc_test.h \
    tests/c/wnc_test_config.h tests/c/wnc_ref_mavlink.h $(MAVLINK_STAMP)
	@mkdir -p $(@D)
	$(CC) $(CORE_SAN_CFLAGS) -DWNC_WITH_SIGNING=1 $(CORE_SRCS) $< -o $@

test-c-host: $(CORE_B)/host/wnc_tests $(CORE_B)/host/wnc_tests_signing $(CORE_B)/host/ref_mavlink \
    $(CORE_B)/host/wnc_tests_maxcfg \
    $(CORE_HOST_LIB)/wnc_loopback
	@echo "== C tests, host (ASan+UBSan)"
	@$(CORE_B)/host/wnc_tests > $(CORE_B)/host/tests.log 2>&1; cat $(CORE_B)/host/tests.log
	$(call core_check_log,$(CORE_B)/host/tests.log)
	@echo "== C tests, host, WNC_WITH_SIGNING=1"
	@$(CORE_B)/host/wnc_tests_signing > $(CORE_B)/host/tests_signing.log 2>&1; \
	  tail -n 1 $(CORE_B)/host/tests_signing.log
	$(call core_check_log,$(CORE_B)/host/tests_signing.log)
	@echo "== C tests, host, largest configuration ($(CORE_MAX_CONFIG))"
	@$(CORE_B)/host/wnc_tests_maxcfg > $(CORE_B)/host/tests_maxcfg.log 2>&1; \
	  tail -n 1 $(CORE_B)/host/tests_maxcfg.log
	$(call core_check_log,$(CORE_B)/host/tests_maxcfg.log)
	@echo "== C tests, host: core codec vs the reference MAVLink C library (signed and unsigned)"
	@$(CORE_B)/host/ref_mavlink > $(CORE_B)/host/ref_mavlink.log 2>&1; tail -n 1 $(CORE_B)/host/ref_mavlink.log
	$(call core_check_log,$(CORE_B)/host/ref_mavlink.log)
	@echo "== host example: build/host/wnc_loopback (exit 0 = every release complete, on time)"
	@$(CORE_HOST_LIB)/wnc_loopback > $(CORE_B)/host/loopback.log || \
	  { cat $(CORE_B)/host/loopback.log; echo "wnc_loopback FAILED"; exit 1; }
	@tail -n 2 $(CORE_B)/host/loopback.log

$(CORE_B)/mips/wnc_tests: $(CORE_SRCS) $(CORE_HDRS) $(CORE_TEST_SRCS) $(CORE_TEST_HDRS) $(MAVLINK_STAMP) | apt
	@mkdir -p $(@D)
	$(CORE_MIPS_CC) $(CORE_MIPS_CFLAGS) $(CORE_SRCS) $(CORE_TEST_SRCS) -lm -o $@

test-c-mips: $(CORE_B)/mips/wnc_tests
	@echo "== C tests, qemu-mipsel (MIPS32 little-endian)"
	@qemu-mipsel $(CORE_B)/mips/wnc_tests > $(CORE_B)/mips/tests.log 2>&1; cat $(CORE_B)/mips/tests.log
	$(call core_check_log,$(CORE_B)/mips/tests.log)

$(CORE_SIMAVR_RUN): tests/c/simavr_run.c | apt
	@mkdir -p $(@D)
	$(CC) -std=gnu99 -O2 -Wall -Wextra -Werror $(SIMAVR_CFLAGS) $< $(SIMAVR_LIBS) -o $@

$(CORE_B)/avr/wnc_tests_%.elf: $(CORE_SRCS) $(CORE_HDRS) $(CORE_TEST_SRCS) $(CORE_TEST_HDRS) $(MAVLINK_STAMP) \
    $(CORE_AVR_PORT_HDR) | apt
	@mkdir -p $(@D)
	$(CORE_AVR_CC) -mmcu=atmega328p -DWT_MCU_NAME='"atmega328p"' -DWT_SUITE=$* $(CORE_AVR_CFLAGS) \
	  $(CORE_TEST_INC) $(CORE_AVR_TEST_PORT) $(SIMAVR_CFLAGS) $(CORE_SRCS) $(CORE_TEST_SRCS) \
	  $(CORE_AVR_LDFLAGS) -lm -o $@

test-c-avr: $(CORE_AVR_TESTS) $(CORE_SIMAVR_RUN)
	@echo "== C tests, simavr atmega328p @ 16 MHz (one ELF per suite)"
	@set -e; for s in $(CORE_AVR_SUITES); do \
	  log=$(CORE_B)/avr/tests_$$s.log; \
	  $(CORE_SIMAVR_RUN) -m atmega328p -f 16000000 --max-cycles 2000000000 \
	    $(CORE_B)/avr/wnc_tests_$$s.elf 2>/dev/null | grep -v '^Loaded ' > $$log || true; \
	  cat $$log; \
	  tail -n 1 $$log | grep -Eq '^[0-9]+ passed, 0 failed$$' || \
	    { echo "C tests FAILED (simavr suite $$s): last line: '$$(tail -n 1 $$log)'"; exit 1; }; \
	done

# Application tests (firmware/app with the core): host, ASan+UBSan, one build per node
# configuration (firmware/config/<node>.toml -> build/firmware/<node>/wnc_app_config.h, rule in
# mk/firmware.mk), the shared harness tests/c/test_main.c with -DWT_APP.
APP_TEST_NODES := $(basename $(notdir $(wildcard firmware/config/*.toml)))
APP_TEST_DEPS  := tests/c/test_main.c $(APP_TEST_SRCS) $(wildcard firmware/app/*.h) \
                  firmware/app/wnc_app.c firmware/app/wnc_bench.c $(CORE_SRCS) $(CORE_HDRS) \
                  tests/c/wnc_test.h tests/c/wnc_test_config.h $(MAVLINK_STAMP)
$(CORE_B)/app/%/wnc_app_tests: $(APP_TEST_DEPS) $(BUILD)/firmware/%/wnc_app_config.h
	@mkdir -p $(@D)
	gcc $(CORE_SAN_CFLAGS) -Wsign-conversion -DWT_APP -Ifirmware/app -I$(BUILD)/firmware/$* \
	  tests/c/test_main.c $(APP_TEST_SRCS) firmware/app/wnc_app.c firmware/app/wnc_bench.c \
	  $(CORE_SRCS) -lm -o $@

.PHONY: test-c-app
test-c-app: $(foreach n,$(APP_TEST_NODES),$(CORE_B)/app/$(n)/wnc_app_tests)
	@set -e; for n in $(APP_TEST_NODES); do \
	  log=$(CORE_B)/app/$$n/tests.log; \
	  echo "== C tests, application, node $$n (host, ASan+UBSan)"; \
	  $(CORE_B)/app/$$n/wnc_app_tests > $$log 2>&1 || true; cat $$log; \
	  tail -n 1 $$log | grep -Eq '^[0-9]+ passed, 0 failed$$' || \
	    { echo "C tests FAILED ($$log): last line: '$$(tail -n 1 $$log)'"; exit 1; }; \
	done

BUILD_TARGETS    += core-mavlink core-host-lib
C_TEST_TARGETS   += test-c-host test-c-mips test-c-avr test-c-app

# ---------------------------------------------------------------------------------------------
# Sizes per target (make firmware): core archives for host, AVR (atmega328p, atmega2560, -Os),
# PIC32MK (freestanding MIPS32r2 objects); atmega328p budget from the size probes.
CORE_AVR_SIZE_FLAGS := $(CORE_AVR_CFLAGS) -mcall-prologues -mrelax -fno-split-wide-types -mstrict-X \
                       -fno-tree-scev-cprop $(CORE_INC) $(CORE_AVR_PORT)
CORE_OBJ_NAMES := $(notdir $(CORE_SRCS:.c=.o))

$(CORE_B)/atmega328p/obj/%.o: $(CORE_DIR)/%.c $(CORE_HDRS) $(CORE_AVR_PORT_HDR) $(MAVLINK_STAMP) | apt
	@mkdir -p $(@D)
	$(CORE_AVR_CC) -mmcu=atmega328p $(CORE_AVR_SIZE_FLAGS) -c $< -o $@
$(CORE_B)/atmega2560/obj/%.o: $(CORE_DIR)/%.c $(CORE_HDRS) $(CORE_AVR_PORT_HDR) $(MAVLINK_STAMP) | apt
	@mkdir -p $(@D)
	$(CORE_AVR_CC) -mmcu=atmega2560 $(CORE_AVR_SIZE_FLAGS) -c $< -o $@
$(CORE_B)/pic32mk/obj/%.o: $(CORE_DIR)/%.c $(CORE_HDRS) $(MAVLINK_STAMP) | apt
	@mkdir -p $(@D)
	$(CORE_MIPS_CC) $(CORE_PIC32_CFLAGS) -c $< -o $@
$(CORE_B)/atmega328p-lto/obj/%.o: $(CORE_DIR)/%.c $(CORE_HDRS) $(CORE_AVR_PORT_HDR) $(MAVLINK_STAMP) | apt
	@mkdir -p $(@D)
	$(CORE_AVR_CC) -mmcu=atmega328p $(CORE_AVR_SIZE_FLAGS) -flto -c $< -o $@

$(CORE_B)/atmega328p/libwnc.a: $(addprefix $(CORE_B)/atmega328p/obj/,$(CORE_OBJ_NAMES))
	@rm -f $@; avr-ar rcs $@ $^
$(CORE_B)/atmega2560/libwnc.a: $(addprefix $(CORE_B)/atmega2560/obj/,$(CORE_OBJ_NAMES))
	@rm -f $@; avr-ar rcs $@ $^
$(CORE_B)/pic32mk/libwnc.a: $(addprefix $(CORE_B)/pic32mk/obj/,$(CORE_OBJ_NAMES))
	@rm -f $@; mipsel-linux-gnu-ar rcs $@ $^

CORE_PROBE_FLAGS = -mmcu=atmega328p $(CORE_AVR_SIZE_FLAGS) -Ibench/core $(SIMAVR_CFLAGS)
$(CORE_B)/probe/size_probe.elf: bench/core/size_probe.c bench/core/avr_console.h \
    $(addprefix $(CORE_B)/atmega328p-lto/obj/,$(CORE_OBJ_NAMES)) | apt
	@mkdir -p $(@D)
	$(CORE_AVR_CC) $(CORE_PROBE_FLAGS) -c $< -o $(@D)/size_probe.o
	$(CORE_AVR_CC) $(CORE_PROBE_FLAGS) -flto $(@D)/size_probe.o \
	  $(addprefix $(CORE_B)/atmega328p-lto/obj/,$(CORE_OBJ_NAMES)) $(CORE_AVR_LDFLAGS) -o $@
$(CORE_B)/probe/size_probe_empty.elf: bench/core/size_probe.c bench/core/avr_console.h | apt
	@mkdir -p $(@D)
	$(CORE_AVR_CC) $(CORE_PROBE_FLAGS) -DWNC_PROBE_EMPTY $< $(CORE_AVR_LDFLAGS) -o $@

core-sizes: $(CORE_HOST_LIB)/libwnc.a $(CORE_B)/atmega328p/libwnc.a $(CORE_B)/atmega2560/libwnc.a \
    $(CORE_B)/pic32mk/libwnc.a $(CORE_B)/probe/size_probe.elf $(CORE_B)/probe/size_probe_empty.elf \
    $(CORE_SIMAVR_RUN)
	@$(CORE_SIMAVR_RUN) $(CORE_B)/probe/size_probe.elf 2>/dev/null | grep -v '^Loaded ' \
	  > $(CORE_B)/probe/size_probe.log
	@echo "== Protocol core sizes (bytes)"
	@$(VPY) bench/core/core_sizes.py \
	  --archive "host x86-64 (-O2, libwnc.a)=size=$(CORE_HOST_LIB)/libwnc.a" \
	  --archive "atmega328p (-Os)=avr-size=$(CORE_B)/atmega328p/libwnc.a" \
	  --archive "atmega2560 (-Os)=avr-size=$(CORE_B)/atmega2560/libwnc.a" \
	  --archive "pic32mk microAptiv (-Os, hard-float)=mipsel-linux-gnu-size=$(CORE_B)/pic32mk/libwnc.a" \
	  --codec-obj $(CORE_B)/atmega328p/obj/wnc_codec.o \
	  --probe $(CORE_B)/probe/size_probe.elf --probe-empty $(CORE_B)/probe/size_probe_empty.elf \
	  --probe-log $(CORE_B)/probe/size_probe.log

FIRMWARE_TARGETS += core-sizes

# ---------------------------------------------------------------------------------------------
# Benchmarks (make bench): host ns per call (against build/host/libwnc.so), AVR cycles per call
# in simavr (atmega328p, 16 MHz, same flags as the size build), n_s = 6, r_p = 2.
$(CORE_B)/bench/bench_host: bench/core/bench_host.c bench/core/bench_common.h $(CORE_HOST_LIB)/libwnc.so
	@mkdir -p $(@D)
	$(CC) $(CORE_WARN) -O2 $(CORE_INC) -Ibench/core $< -L$(CORE_HOST_LIB) -l:libwnc.so \
	  -Wl,-rpath,$(abspath $(CORE_HOST_LIB)) -o $@
$(CORE_B)/bench/bench_avr.elf: bench/core/bench_avr.c bench/core/bench_common.h bench/core/avr_console.h \
    $(CORE_SRCS) $(CORE_HDRS) $(CORE_AVR_PORT_HDR) $(MAVLINK_STAMP) | apt
	@mkdir -p $(@D)
	$(CORE_AVR_CC) -mmcu=atmega328p $(CORE_AVR_SIZE_FLAGS) -Ibench/core $(SIMAVR_CFLAGS) $< \
	  $(CORE_SRCS) $(CORE_AVR_LDFLAGS) -o $@

bench-core: $(CORE_B)/bench/bench_host $(CORE_B)/bench/bench_avr.elf $(CORE_SIMAVR_RUN)
	@echo "== Protocol core benchmark, host"
	@$(CORE_B)/bench/bench_host
	@echo "== Protocol core benchmark, AVR cycles in simavr"
	@$(CORE_SIMAVR_RUN) $(CORE_B)/bench/bench_avr.elf 2>&1 | grep -v '^Loaded '

BENCH_TARGETS += bench-core

# The atmega328p budget (core flash <= 6 KB, node state <= 512 B) fails `make test`, not only
# `make firmware`: core_sizes.py exits 1 over budget.
.PHONY: test-core-budget
test-core-budget: core-sizes
C_TEST_TARGETS += test-core-budget

# ---------------------------------------------------------------------------------------------
# Cycles per signed frame on AVR (issue 12): encode and verify one 37-byte signed command frame,
# WNC_WITH_SIGNING=1 with the AVR port (SHA-256 constants in flash), atmega328p and atmega2560,
# in simavr. Part of `make bench`; figures in docs/benchmarks.md.
CORE_SIGN_AVR_ELFS := $(CORE_B)/bench/bench_sign_atmega328p.elf $(CORE_B)/bench/bench_sign_atmega2560.elf
$(CORE_B)/bench/bench_sign_%.elf: bench/core/bench_sign_avr.c bench/core/avr_console.h \
    $(CORE_SRCS) $(CORE_HDRS) $(CORE_AVR_PORT_HDR) $(MAVLINK_STAMP) | apt
	@mkdir -p $(@D)
	$(CORE_AVR_CC) -mmcu=$* -DBENCH_MCU='"$*"' -DWNC_WITH_SIGNING=1 $(CORE_AVR_SIZE_FLAGS) \
	  -Ibench/core $(SIMAVR_CFLAGS) $< $(CORE_SRCS) $(CORE_AVR_LDFLAGS) -o $@

.PHONY: bench-sign-avr
bench-sign-avr: $(CORE_SIGN_AVR_ELFS) $(CORE_SIMAVR_RUN)
	@for m in atmega328p atmega2560; do \
	  echo "== Signing, AVR cycles in simavr ($$m)"; \
	  $(CORE_SIMAVR_RUN) -m $$m -f 16000000 $(CORE_B)/bench/bench_sign_$$m.elf 2>&1 | grep -v '^Loaded '; \
	done
BENCH_TARGETS += bench-sign-avr
