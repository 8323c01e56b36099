# mk/sweep.mk — parameter sweeps on Dask (scenarios/sweep, issue 19).
# bench-sweep: a 64-point quadrotor sweep on a LocalCluster of 1 and of 2 workers (wall ratio).

.PHONY: bench-sweep
bench-sweep: binding firmware-node
	$(VPY) bench/sweep/bench_sweep.py

BENCH_TARGETS += bench-sweep
