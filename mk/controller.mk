# mk/controller.mk — delay-system analysis and the metaheuristic (ground/controller, issue 4).
# bench-controller: quadrotor cost evaluations/s and the ch. 6 design run time (one core).
# CONTROLLER_DESIGN_SECONDS caps the full §6.3.2 search (bounded run + extrapolation beyond).

CONTROLLER_DESIGN_SECONDS ?= 300

.PHONY: bench-controller
bench-controller:
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 \
	  $(VPY) bench/controller/bench_search.py --design-seconds $(CONTROLLER_DESIGN_SECONDS)

BENCH_TARGETS += bench-controller

# Runtime controller tick (median/p99 µs, crane and quadrotor): bench/controller/bench_runtime.py.
bench-controller-runtime:
	$(VPY) bench/controller/bench_runtime.py
BENCH_TARGETS += bench-controller-runtime

# Issue 14: large-n delay margin (frequency sweep, n = 32 and 64, one core) and the seeded
# exact-answer campaign (>= 2000 scalar and 2×2 cases; fails on a silent wrong answer).
.PHONY: bench-controller-margin bench-controller-campaign
bench-controller-margin:
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 \
	  $(VPY) bench/controller/bench_margin_large.py
bench-controller-campaign:
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 \
	  $(VPY) bench/controller/bench_campaign.py
BENCH_TARGETS += bench-controller-margin bench-controller-campaign
