# mk/authkeys.mk — the link key (MAVLink 2 signing secret of the command link, issue 12).
# (Named so that it sorts before mk/firmware.mk, whose rules name $(WNC_KEY_FILE) as a prerequisite.)
#
# One key file, made once by `wnc keys new` (mode 0600, format: ground/protocol/link_key.py) and
# kept outside build/ (keys/, git-ignored), so `make clean` does not re-key flashed boards. The
# generated configuration headers compile it into the images that verify signed commands (Mega
# 2560, PIC32, the emulated node of the co-simulation); the ground station reads the same file.
# WNC_KEY_FILE (environment or command line) names another file; the build never overwrites one.

WNC_KEY_FILE ?= keys/link.key
# Absolute: tests and tools that change directory read the same file.
override WNC_KEY_FILE := $(abspath $(WNC_KEY_FILE))
export WNC_KEY_FILE

# Made only when missing (no prerequisite that could make it "out of date" and re-key it).
$(WNC_KEY_FILE): | $(SETUP_STAMP)
	$(VPY) -m ground.cli.main keys new $@

.PHONY: link-key
link-key: $(WNC_KEY_FILE)
BUILD_TARGETS += link-key
