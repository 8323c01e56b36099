# mk/cosim.mk — closed-loop co-simulation (emulator/cosim, issue 5 items 2-5).
# demo-run: the quadrotor climbing manoeuvre and the crane steps end to end (make demo);
# bench-cosim: real-time factor and profile of the co-simulation (make bench).
# Both need the C binding (binding) and the host build of the firmware app (firmware-node).

.PHONY: demo-run bench-cosim bench-node
demo-run: binding firmware-node
	$(VPY) -m scenarios.demo out/demo

bench-cosim: binding firmware-node
	$(VPY) bench/cosim/bench_cosim.py

# The emulated plant-side node alone: CPU time per 5 ms step (firmware main loop on the host board).
bench-node: firmware-node
	$(VPY) bench/cosim/bench_node.py

DEMO_TARGETS  += demo-run
BENCH_TARGETS += bench-cosim bench-node
