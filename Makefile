# WNC — root Makefile.
#
# The two commands a user needs are `make demo` and `make test`; both bootstrap the machine
# themselves (Debian packages, then a .venv with pinned Python packages), idempotently.
# Each area of the product adds its own targets in mk/<area>.mk and registers them in the
# aggregate lists below, so that this file stays the single entry point without knowing details.

SHELL := /bin/bash
.DEFAULT_GOAL := help

PYTHON ?= python3
VENV   := .venv
VPY    := $(VENV)/bin/python
BUILD  := build

# Debian packages the build and tests need (cross compilers, simulators, Python headers for cffi).
# Installed with --no-install-recommends, so every package a build takes files from must be here
# or in the Depends closure of one that is (libc6-dev-mipsel-cross is only a Recommends of the MIPS
# compiler): tests/test_install_closure.py checks it against the files the builds really read.
# mk/ fragments may append (APT_PACKAGES += ...).
APT_PACKAGES := gcc libc6-dev make python3 python3-venv python3-dev pkg-config \
                gcc-avr avr-libc binutils-avr simavr libsimavr-dev libelf-dev \
                gcc-mipsel-linux-gnu libc6-dev-mipsel-cross qemu-user avrdude arduino-core-avr

# Host C compiler: make's built-in default `cc` becomes gcc (what the list above installs); a CC
# from the command line or the environment wins. Exported: the cffi builders read it too.
ifeq ($(origin CC),default)
CC := gcc
endif
export CC

# simavr's flags, deferred (=): pkg-config runs when a recipe needs them, after the apt step of the
# same run has installed libsimavr-dev (a parse-time := would be empty on a new machine).
SIMAVR_CFLAGS = $(shell pkg-config --cflags simavr 2>/dev/null)
SIMAVR_LIBS   = $(shell pkg-config --libs simavr 2>/dev/null) -lelf

# Aggregates that mk/*.mk fragments append to.
BUILD_TARGETS    :=
C_TEST_TARGETS   :=
FIRMWARE_TARGETS :=
BENCH_TARGETS    :=
DEMO_TARGETS     :=

SETUP_STAMP := $(VENV)/.setup-done

include $(sort $(wildcard mk/*.mk))

.PHONY: help setup apt python-check doctor build test test-c test-py demo firmware bench lint clean \
        distclean

help:
	@echo "WNC — wireless networked control with constant, known delays"
	@echo "  make demo      run the main job on the embedded default (sets the machine up first)"
	@echo "  make test      run the whole test suite (C on host/qemu-mipsel/simavr, pytest)"
	@echo "  make firmware  build the core and firmware for host, AVR and PIC32; print sizes"
	@echo "  make bench     run the benchmarks (figures go to docs/benchmarks.md by hand)"
	@echo "  make setup     only bootstrap: Debian packages and .venv"
	@echo "  make doctor    check every toolchain the build uses; say what is missing and how to install it"
	@echo "  make lint      ruff and mypy over the Python sources"

# ---------------------------------------------------------------------------------------------
# Bootstrap. apt runs only when a package is missing; the venv is rebuilt only when the pinned
# requirements or pyproject change.
# The doctor runs last: a machine that is still broken stops here with one line per missing item
# instead of a compiler error later.
DOCTOR = $(PYTHON) -m ground.doctor --cc "$(CC)" --python "$(PYTHON)" --venv $(VENV) \
         --optiboot-dir $(OPTIBOOT_DIR)

setup: apt $(SETUP_STAMP)
	@$(DOCTOR) --setup

doctor:
	@$(DOCTOR)

# Print a make variable (tests read the build's own flags and package list: make -s print-CC).
print-%:
	@:$(info $($*))

apt:
	@command -v dpkg-query >/dev/null && command -v apt-get >/dev/null || { \
	  echo "setup: this bootstrap uses Debian's dpkg and apt-get, which this machine lacks;" \
	       "install the equivalents of: $(APT_PACKAGES)"; exit 1; }
	@missing=""; for p in $(APT_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "setup: installing Debian packages:$$missing"; \
	  SUDO=""; if [ "$$(id -u)" != 0 ]; then \
	    command -v sudo >/dev/null || { echo "setup: installing Debian packages needs root:" \
	      "run 'make setup' as root, or install sudo"; exit 1; }; SUDO=sudo; fi; \
	  $$SUDO apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends $$missing; \
	fi

python-check:
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else 1)' 2>/dev/null || { \
	  echo "setup: WNC needs Python >= 3.11 (tomllib); '$(PYTHON)' is" \
	       "$$($(PYTHON) -V 2>&1 || echo 'not a Python that runs'). Run make with PYTHON=python3.11 or newer."; \
	  exit 1; }

$(SETUP_STAMP): requirements.lock pyproject.toml | apt python-check
	@test -x $(VPY) || $(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install -q --disable-pip-version-check --no-deps -r requirements.lock
	$(VPY) -m pip install -q --disable-pip-version-check --no-deps --no-build-isolation -e .
	@touch $@

# ---------------------------------------------------------------------------------------------
build: setup $(BUILD_TARGETS)

test: build
	@$(MAKE) --no-print-directory test-c
	@$(MAKE) --no-print-directory test-py

test-c: build $(C_TEST_TARGETS)

# One BLAS thread per process: on 2 shared cores a multi-threaded BLAS makes the small eigenvalue
# problems of the delay analysis several times slower (oversubscription), never faster.
test-py: build
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(VPY) -m pytest -q

demo: build $(DEMO_TARGETS)

firmware: setup $(FIRMWARE_TARGETS)

bench: build $(BENCH_TARGETS)

lint: setup
	$(VENV)/bin/ruff check ground emulator hil plants scenarios tests bench
	$(VENV)/bin/mypy

clean:
	rm -rf $(BUILD)

distclean: clean
	rm -rf $(VENV)
