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
