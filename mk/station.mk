# mk/station.mk — the live ground station (`wnc station run`, `wnc node emulate`, issue 17).
# Pure Python: tests in tests/station/ (a 12 s three-process run); the 60 s acceptance run
# (station, radio bridge, emulated node over ptys) is a benchmark.

.PHONY: bench-station

bench-station: $(SETUP_STAMP)
	$(VPY) bench/station/bench_station.py

BENCH_TARGETS += bench-station
