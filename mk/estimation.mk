# mk/estimation.mk — state estimation on the ground node (issue 20).
# bench-estimation-tick: estimator cost on the ground tick path, µs (make bench; docs/benchmarks.md);
# bench-estimation: benefit over 20 seeds, none / kf / ukf (about 20 min on one free core, so not
# part of make bench; figures in docs/estimation.md).

.PHONY: bench-estimation bench-estimation-tick
bench-estimation-tick: binding firmware-node
	$(VPY) bench/estimation/bench_tick.py

bench-estimation: binding firmware-node
	$(VPY) bench/estimation/bench_benefit.py --conditions noise,ge,ge_up --estimators none,kf,ukf \
	  --json build/bench/estimation_benefit.json

BENCH_TARGETS += bench-estimation-tick
