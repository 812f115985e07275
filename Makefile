# megafc - one flight core, three places: the board (avr-gcc), the host (SIL via cffi) and simavr.
#
#   make sil        set up, fly the hover scenario in SIL, write out/hover.json and out/hover.png
#   make test       set up, run every test
#   make firmware   ATmega2560 ELF + HEX with size report      make flash PORT=/dev/ttyACM0
#   make native     the cffi extension of the megafc package    make bench   speed and size figures
#   make flash-emulated   make flash against an emulated Mega (stock bootloader), then its HEARTBEAT
#   make fuzz SECONDS=N   libFuzzer targets (clang 14, ASan + UBSan): executions, coverage, crashes
#   make lint       ruff, and mypy over host/                   make sim-hil the simavr harness
#
# Set-up is part of every target: Debian packages (as root, only when missing) and a venv in
# .venv with the host package installed editable.
# (help prints the block above: from line 3 to the first line that is not a comment)

ROOT := $(patsubst %/,%,$(dir $(abspath $(lastword $(MAKEFILE_LIST)))))
VENV := $(ROOT)/.venv
PY := $(VENV)/bin/python
OUT := $(ROOT)/out
APT_PKGS := gcc-avr avr-libc binutils-avr avrdude simavr libsimavr-dev libelf-dev pkg-config make gcc \
	arduino-core-avr

.DEFAULT_GOAL := help
.PHONY: help setup deps venv native sil test bench lint clean flash-emulated

help:
	@sed -n '3,/^[^#]/p' $(ROOT)/Makefile | sed -n '/^#/p' | grep -v '^# (help' | sed 's/^# \{0,1\}//'

include $(ROOT)/firmware/avr.mk
include $(ROOT)/firmware/fuzz/fuzz.mk

setup: deps venv

# Installs the toolchain on a fresh Debian machine; a no-op once everything is there.
deps:
	@missing=""; for p in $(APT_PKGS); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  if [ "$$(id -u)" != 0 ]; then SUDO=sudo; else SUDO=; fi; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing >/dev/null; \
	fi

$(VENV)/.stamp: $(ROOT)/host/pyproject.toml $(ROOT)/host/setup.py
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip setuptools wheel
	# the lab extra too, so its tests (the MPC on OSQP) run in CI, not skip
	$(PY) -m pip install -q -e "$(ROOT)/host[test,lab]"
	# MAVProxy, the independent ground station of the end-to-end tests: without its
	# dependencies (they pull in vtk and opencv); the modules the tests use need none of them.
	$(PY) -m pip install -q --no-deps "MAVProxy>=1.8"
	@touch $@

venv: $(VENV)/.stamp

# Rebuilds the extension in place after a firmware change (pip's editable install built it once).
native: venv
	$(PY) $(ROOT)/host/megafc/sil/build.py

sil: setup native
	@mkdir -p $(OUT)
	$(PY) -m megafc sil --scenario hover --preset thesis --seed 1 \
	  --report $(OUT)/hover.json --plot $(OUT)/hover.png

# The fuzz smoke (tests/test_fuzz_smoke.py) needs clang 14 and libFuzzer: fuzz-deps installs them.
test: setup fuzz-deps native lint
	$(PY) -m pytest $(ROOT)/tests -q

bench: setup native firmware
	$(PY) -m megafc bench

# avrdude programs an emulated Mega (stock bootloader) with `make flash`, then its HEARTBEAT.
flash-emulated: setup firmware board
	$(PY) -m megafc flash-emulated

lint: venv
	$(VENV)/bin/ruff check $(ROOT)/host $(ROOT)/tests $(ROOT)/sim_hil $(ROOT)/firmware
	cd $(ROOT)/host && $(VENV)/bin/mypy

clean:
	rm -rf $(ROOT)/build $(OUT) $(ROOT)/host/megafc/_fc*.so
