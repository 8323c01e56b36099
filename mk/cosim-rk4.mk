# mk/cosim-rk4.mk — the co-simulation engine's RK4 step in C (emulator/cosim/_rk4.c, issue 19):
# the cffi extension emulator/cosim/_rk4_c*.so (make build) and its host test under ASan+UBSan
# (make test-c). The engine uses it for plants with a C right-hand side (the crane's generated
# plants/crane/_rhs.c) and for the quadrotor (emulator/cosim/_quadrotor_rhs.c).

COSIM_RK4_STAMP := $(BUILD)/cosim/.stamp

ifeq ($(wildcard emulator/cosim/_rk4_c*.so),)
.PHONY: $(COSIM_RK4_STAMP)
endif

$(COSIM_RK4_STAMP): emulator/cosim/_rk4.c emulator/cosim/_quadrotor_rhs.c emulator/cosim/_rk4.h \
                    emulator/cosim/_build.py \
                    $(SETUP_STAMP)
	@mkdir -p $(@D)
	$(VPY) -m emulator.cosim._build
	@touch $@

.PHONY: cosim-rk4 test-c-cosim
cosim-rk4: $(COSIM_RK4_STAMP)

COSIM_RK4_TEST := $(BUILD)/cosim/test_rk4
$(COSIM_RK4_TEST): tests/c/cosim/test_rk4.c emulator/cosim/_rk4.c emulator/cosim/_rk4.h
	@mkdir -p $(@D)
	$(CC) -std=c99 -Wall -Wextra -Werror -pedantic -Wconversion -ffp-contract=off -g -O1 \
	  -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer \
	  -Iemulator/cosim tests/c/cosim/test_rk4.c emulator/cosim/_rk4.c -lm -o $@

test-c-cosim: $(COSIM_RK4_TEST)
	$(COSIM_RK4_TEST) > $(BUILD)/cosim/test_rk4.log; rc=$$?; cat $(BUILD)/cosim/test_rk4.log; \
	  test $$rc -eq 0
	@tail -n 1 $(BUILD)/cosim/test_rk4.log | grep -Eq '^[0-9]+ passed, 0 failed$$'

BUILD_TARGETS  += cosim-rk4
C_TEST_TARGETS += test-c-cosim
