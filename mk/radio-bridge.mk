# mk/radio-bridge.mk — real-time radio bridge (`wnc radio bridge`, issue 17 item 4).
# Pure Python: tests in tests/radio/test_bridge.py; the lateness benchmark runs 20 s.

.PHONY: bench-radio-bridge

bench-radio-bridge: $(SETUP_STAMP)
	$(VPY) bench/radio/bench_bridge.py

BENCH_TARGETS += bench-radio-bridge
