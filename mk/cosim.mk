# mk/cosim.mk — closed-loop co-simulation (emulator/cosim, issue 5 items 2-5).
# demo-run: the quadrotor climbing manoeuvre and the crane steps end to end (make demo);
# bench-cosim: real-time factor and profile of the co-simulation (make bench).
# Both need the C binding (binding) and the host build of the firmware app (firmware-node).

.PHONY: demo-run bench-cosim
demo-run: binding firmware-node
	$(VPY) -m scenarios.demo out/demo

bench-cosim: binding firmware-node
	$(VPY) bench/cosim/bench_cosim.py

DEMO_TARGETS  += demo-run
BENCH_TARGETS += bench-cosim
