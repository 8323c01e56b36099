# mk/station.mk — the live ground station (`wnc station run`, `wnc node emulate`, issue 17).
# Pure Python: tests in tests/station/ (a 12 s three-process run); the 60 s acceptance run
# (station, radio bridge, emulated node over ptys) is a benchmark.

.PHONY: bench-station

bench-station: $(SETUP_STAMP)
	$(VPY) bench/station/bench_station.py

BENCH_TARGETS += bench-station

# The switching supervisor and the state estimators in the live station (issues 18, 20):
# `--mode switching` (ρ_0 → ρ_2 through the bank, ~25 s) and `--mode climb --estimator E`.
.PHONY: bench-station-modes

bench-station-modes: $(SETUP_STAMP)
	$(VPY) bench/station/bench_station_modes.py --mode switching
	for e in none kf ukf; do $(VPY) bench/station/bench_station_modes.py --mode climb --estimator $$e || exit 1; done

BENCH_TARGETS += bench-station-modes

# The simulated Uno's pacing loop alone (hil/live_uno.py): CPU and frame timing per lead.
.PHONY: bench-uno-pacing

bench-uno-pacing: $(SETUP_STAMP)
	for l in 2 1; do $(VPY) bench/station/bench_uno_pacing.py --lead-ms $$l || exit 1; done

BENCH_TARGETS += bench-uno-pacing
