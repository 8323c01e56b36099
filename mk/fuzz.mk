# mk/fuzz.mk — coverage-guided fuzzers of the core and the application (tests/fuzz, issue 12):
# libFuzzer from Debian's clang, ASan + UBSan (clang's, with float->int overflow checks),
# -fno-sanitize-recover=all. Targets: decoder (unsigned and WNC_WITH_SIGNING=1), receiver,
# reconstruction, and the application's byte handlers once per node configuration.
#
#   make fuzz                 each target for FUZZ_SECONDS (default 600) or FUZZ_RUNS executions,
#                             then coverage per source file over the corpus (llvm-cov)
#   make fuzz-smoke           each target for FUZZ_SMOKE_SECONDS (default 5) from its seeds
#                             (part of make test: a harness that breaks fails the suite)
#   make bench-fuzz           CPU time per execution of each target (bench/fuzz/bench_fuzz.py)
# Corpora live in build/fuzz/<target>/corpus, seeded at build time by the harness's own
# fuzz_seed() (the project's encoders); findings are written to build/fuzz/<target>/crash-*.

APT_PACKAGES += clang-14 libclang-rt-14-dev llvm-14

FUZZ_CC       := clang-14
FUZZ_PROFDATA := llvm-profdata-14
FUZZ_COV      := llvm-cov-14
FUZZ_B        := $(BUILD)/fuzz
FUZZ_SECONDS  ?= 600
FUZZ_RUNS     ?= -1
FUZZ_SMOKE_SECONDS ?= 5
FUZZ_NODES    := $(basename $(notdir $(wildcard firmware/config/*.toml)))
FUZZ_TARGETS  := decoder decoder_signed receiver recon $(addprefix app_,$(FUZZ_NODES))

FUZZ_WARN  := -std=c99 -Wall -Wextra -Werror -pedantic -Wconversion
FUZZ_INC   := -Itests/fuzz -Itests/c -I$(CORE_DIR) -I$(MAVLINK_DIR) -DWNC_CONFIG_HEADER='"fuzz_config.h"'
FUZZ_SAN   := -g -O1 -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all
FUZZ_COVF  := -fprofile-instr-generate -fcoverage-mapping
# The harness (its oracles, checks and the reference parser) keeps edge coverage but not the
# comparison hooks (trace-cmp): those hooks on every comparison of the per-byte checks took
# about 40 % of an execution of the decoder fuzzer (perf, docs/benchmarks.md "Fuzzing"); the
# code under test keeps all of -fsanitize=fuzzer's instrumentation.
FUZZ_HARNESS_COV := -fsanitize=fuzzer-no-link -fno-sanitize-coverage=trace-cmp
# The same for SHA-256 (edges kept): its comparisons are loop counters and message-schedule
# indices that no mutation can steer through a hash, and their hooks were a third of an
# execution of the signed decoder fuzzer.
FUZZ_SHA   := $(CORE_DIR)/wnci_sha256.c
FUZZ_DEPS  := tests/fuzz/fuzz_common.h tests/fuzz/fuzz_config.h tests/c/wnc_ref_mavlink.h \
              tests/c/wnc_test_dec.h $(CORE_SRCS) $(CORE_HDRS) \
              $(MAVLINK_STAMP)
FUZZ_APP_SRCS := firmware/app/wnc_app.c firmware/app/wnc_bench.c

# Per target: harness source, extra flags, extra sources, extra prerequisites.
fuzz_src_decoder          := tests/fuzz/fuzz_decoder.c
fuzz_src_decoder_signed   := tests/fuzz/fuzz_decoder.c
fuzz_flags_decoder_signed := -DWNC_WITH_SIGNING=1 -DWNC_SIGN_STREAMS=16
fuzz_src_receiver         := tests/fuzz/fuzz_receiver.c
fuzz_src_recon            := tests/fuzz/fuzz_recon.c
# Longest input per target (bytes): long enough for many frames or operations, short enough for
# a useful number of executions per second under ASan. The app harness: 1024 (was 2048) holds
# its longest seed (683 B), one raw run of MAX_OP_BYTES = 600 bytes and dozens of command frames
# and ticks besides; at 2048 an execution cost 1.5 times the CPU (make bench-fuzz).
fuzz_maxlen_decoder        := 512
fuzz_maxlen_decoder_signed := 384
fuzz_maxlen_receiver       := 1024
fuzz_maxlen_recon          := 512
$(foreach n,$(FUZZ_NODES),\
  $(eval fuzz_src_app_$(n) := tests/fuzz/fuzz_app.c)\
  $(eval fuzz_flags_app_$(n) := -Ifirmware/app -I$(BUILD)/firmware/$(n))\
  $(eval fuzz_extra_app_$(n) := $(FUZZ_APP_SRCS))\
  $(eval fuzz_maxlen_app_$(n) := 1024)\
  $(eval fuzz_oracle_app_$(n) := $(FUZZ_B)/app_$(n)/oracle.o)\
  $(eval fuzz_deps_app_$(n) := $(FUZZ_APP_SRCS) $(wildcard firmware/app/*.h) \
                               $(BUILD)/firmware/$(n)/wnc_app_config.h))

# $(1) target: the fuzzer, its coverage build, the seed writer, the seeded corpus.
define fuzz_target
$(FUZZ_B)/$(1)/harness.o: $(fuzz_src_$(1)) $(FUZZ_DEPS) $(fuzz_deps_$(1)) | apt
	@mkdir -p $$(@D)
	$(FUZZ_CC) $(FUZZ_WARN) $(FUZZ_SAN) $(FUZZ_HARNESS_COV) $(FUZZ_INC) $(fuzz_flags_$(1)) \
	  -c $(fuzz_src_$(1)) -o $$@
$(FUZZ_B)/$(1)/sha256.o: $(FUZZ_SHA) $(FUZZ_DEPS) | apt
	@mkdir -p $$(@D)
	$(FUZZ_CC) $(FUZZ_WARN) $(FUZZ_SAN) $(FUZZ_HARNESS_COV) $(FUZZ_INC) $(fuzz_flags_$(1)) \
	  -c $(FUZZ_SHA) -o $$@
$(FUZZ_B)/$(1)/fuzz: $(FUZZ_B)/$(1)/harness.o $(FUZZ_B)/$(1)/sha256.o $(fuzz_oracle_$(1)) \
                     $(FUZZ_DEPS) $(fuzz_deps_$(1))
	$(FUZZ_CC) $(FUZZ_WARN) $(FUZZ_SAN) -fsanitize=fuzzer $(FUZZ_INC) $(fuzz_flags_$(1)) \
	  $$< $(FUZZ_B)/$(1)/sha256.o $(fuzz_oracle_$(1)) $(fuzz_extra_$(1)) \
	  $(filter-out $(FUZZ_SHA),$(CORE_SRCS)) -lm -o $$@
# (With the sanitizers too: it links the same sanitized oracle copy as the fuzzer.)
$(FUZZ_B)/$(1)/fuzz_cov: $(fuzz_src_$(1)) $(fuzz_oracle_$(1)) $(FUZZ_DEPS) $(fuzz_deps_$(1)) | apt
	@mkdir -p $$(@D)
	$(FUZZ_CC) $(FUZZ_WARN) $(FUZZ_SAN) -fsanitize=fuzzer $(FUZZ_COVF) $(FUZZ_INC) \
	  $(fuzz_flags_$(1)) $(fuzz_src_$(1)) $(fuzz_oracle_$(1)) $(fuzz_extra_$(1)) $(CORE_SRCS) \
	  -lm -o $$@
$(FUZZ_B)/$(1)/seeds: tests/fuzz/seed_main.c $(fuzz_src_$(1)) $(fuzz_oracle_$(1)) $(FUZZ_DEPS) \
                      $(fuzz_deps_$(1)) | apt
	@mkdir -p $$(@D)
	$(FUZZ_CC) $(FUZZ_WARN) $(FUZZ_SAN) $(FUZZ_INC) $(fuzz_flags_$(1)) tests/fuzz/seed_main.c \
	  $(fuzz_src_$(1)) $(fuzz_oracle_$(1)) $(fuzz_extra_$(1)) $(CORE_SRCS) -lm -o $$@
$(FUZZ_B)/$(1)/.seeded: $(FUZZ_B)/$(1)/seeds
	@mkdir -p $(FUZZ_B)/$(1)/corpus
	@$$< $(FUZZ_B)/$(1)/corpus
	@touch $$@
endef
$(foreach t,$(FUZZ_TARGETS),$(eval $(call fuzz_target,$(t))))

# The app harness's second, uninstrumented copy of the code (tests/fuzz/oracle_obj.sh).
$(FUZZ_B)/app_%/oracle.o: tests/fuzz/oracle_obj.sh tests/fuzz/fuzz_oracle.h $(FUZZ_DEPS) \
                          $(FUZZ_APP_SRCS) $(wildcard firmware/app/*.h) \
                          $(BUILD)/firmware/%/wnc_app_config.h | apt
	@mkdir -p $(@D)
	sh tests/fuzz/oracle_obj.sh $@ $(FUZZ_CC) $(FUZZ_APP_SRCS) $(CORE_SRCS) -- \
	  $(FUZZ_WARN) $(FUZZ_SAN) $(FUZZ_INC) -Ifirmware/app -I$(BUILD)/firmware/$*

FUZZ_BUILT := $(foreach t,$(FUZZ_TARGETS),$(FUZZ_B)/$(t)/fuzz $(FUZZ_B)/$(t)/.seeded)
# "target:max_len" pairs for the shell loops below.
FUZZ_PLAN  := $(foreach t,$(FUZZ_TARGETS),$(t):$(fuzz_maxlen_$(t)))

.PHONY: fuzz-build fuzz fuzz-smoke fuzz-coverage
fuzz-build: $(FUZZ_BUILT)

# One target after the other (2 shared cores); each log ends with libFuzzer's final stats.
fuzz: $(FUZZ_BUILT) $(foreach t,$(FUZZ_TARGETS),$(FUZZ_B)/$(t)/fuzz_cov)
	@set -e; for p in $(FUZZ_PLAN); do t=$${p%%:*}; \
	  echo "== fuzz $$t (max $(FUZZ_SECONDS) s, runs $(FUZZ_RUNS), max_len $${p##*:})"; \
	  $(FUZZ_B)/$$t/fuzz -max_total_time=$(FUZZ_SECONDS) -runs=$(FUZZ_RUNS) -max_len=$${p##*:} \
	    -print_final_stats=1 -artifact_prefix=$(FUZZ_B)/$$t/ $(FUZZ_B)/$$t/corpus \
	    > $(FUZZ_B)/$$t/fuzz.log 2>&1 || { tail -n 40 $(FUZZ_B)/$$t/fuzz.log; exit 1; }; \
	done
	@$(MAKE) --no-print-directory fuzz-coverage
	@$(VPY) tests/fuzz/fuzz_report.py $(foreach t,$(FUZZ_TARGETS),$(FUZZ_B)/$(t))

# Coverage per source file: every corpus input run once by the coverage build.
fuzz-coverage: $(foreach t,$(FUZZ_TARGETS),$(FUZZ_B)/$(t)/fuzz_cov $(FUZZ_B)/$(t)/.seeded)
	@set -e; for t in $(FUZZ_TARGETS); do \
	  d=$(FUZZ_B)/$$t; rm -f $$d/cov.profraw; \
	  LLVM_PROFILE_FILE=$$d/cov.profraw $$d/fuzz_cov -runs=0 $$d/corpus > $$d/cov_run.log 2>&1; \
	  $(FUZZ_PROFDATA) merge -sparse $$d/cov.profraw -o $$d/cov.profdata; \
	  $(FUZZ_COV) report $$d/fuzz_cov -instr-profile=$$d/cov.profdata \
	    $(CORE_SRCS) $(FUZZ_APP_SRCS) > $$d/coverage.txt; \
	done

fuzz-smoke: $(FUZZ_BUILT)
	@set -e; for p in $(FUZZ_PLAN); do t=$${p%%:*}; \
	  $(FUZZ_B)/$$t/fuzz -max_total_time=$(FUZZ_SMOKE_SECONDS) -max_len=$${p##*:} -print_final_stats=1 \
	    -artifact_prefix=$(FUZZ_B)/$$t/ $(FUZZ_B)/$$t/corpus > $(FUZZ_B)/$$t/smoke.log 2>&1 || \
	    { tail -n 40 $(FUZZ_B)/$$t/smoke.log; echo "fuzz smoke FAILED: $$t"; exit 1; }; \
	  printf "fuzz smoke %-18s %s\n" $$t \
	    "$$(grep -E '^stat::number_of_executed_units' $(FUZZ_B)/$$t/smoke.log | awk '{print $$2}') runs, no finding"; \
	done

C_TEST_TARGETS += fuzz-smoke

# CPU time per execution of each target from its seeds (bench/fuzz/bench_fuzz.py; figures in
# docs/benchmarks.md "Fuzzing"). FUZZ_BENCH_RUNS executions per target.
FUZZ_BENCH_RUNS ?= 20000
.PHONY: bench-fuzz
bench-fuzz: $(FUZZ_BUILT) $(SETUP_STAMP)
	$(VPY) bench/fuzz/bench_fuzz.py --runs $(FUZZ_BENCH_RUNS) $(FUZZ_B) $(FUZZ_PLAN)

BENCH_TARGETS += bench-fuzz
