# mk/plants.mk — plant batch-simulation benchmark (issue 3): the delay simulator
# (plants/simulator.py) vs a solve_ivp loop, open loop, crane and quadrotor, batch 1 and
# 400, measured in the same run. Figures go to docs/benchmarks.md, section "Plant batch simulation".

.PHONY: bench-plants
bench-plants: $(SETUP_STAMP)
	$(VPY) bench/plants/bench_batch.py

BENCH_TARGETS += bench-plants
