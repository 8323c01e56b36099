# mk/crane.mk — tower crane plant (thesis ch. 3, plants/crane).
# The numpy model plants/crane/_generated.py is committed; `make crane-codegen`
# regenerates it from the sympy derivation (derive.py). It is deliberately not a BUILD_TARGET;
# tests/plants/test_crane_codegen.py fails if the committed file differs from a fresh derivation.

.PHONY: crane-codegen crane-accuracy

crane-codegen: $(SETUP_STAMP)
	$(VPY) -m plants.crane.derive

# §3.2.3 accuracy level (64 scenarios, ~15 s on an idle core), relative and absolute bounds.
crane-accuracy: $(SETUP_STAMP)
	$(VENV)/bin/wnc plant accuracy crane
	$(VENV)/bin/wnc plant accuracy crane --absolute

# The C right-hand side (plants/crane/_rhs.c, written by crane-codegen) as a cffi extension,
# plants/crane/_crane_c*.so, which Crane.f uses for one state at a time (the co-simulation).
CRANE_C_STAMP := $(BUILD)/crane/.stamp

ifeq ($(wildcard plants/crane/_crane_c*.so),)
.PHONY: $(CRANE_C_STAMP)
endif

$(CRANE_C_STAMP): plants/crane/_rhs.c plants/crane/_build.py $(SETUP_STAMP)
	@mkdir -p $(@D)
	$(VPY) -m plants.crane._build
	@touch $@

.PHONY: crane-c
crane-c: $(CRANE_C_STAMP)

BUILD_TARGETS += crane-c
