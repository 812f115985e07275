# firmware/fuzz/fuzz.mk - libFuzzer targets (Debian clang 14, ASan + UBSan), included by the
# top-level Makefile.
#   make fuzz [SECONDS=N]    every target in turn for N seconds in total (default 120), one core:
#                            executions, coverage of telemetry/, crashes (kept in build/fuzz/crashes)
#   make fuzz-smoke          the CI smoke of `make test` (>= 100,000 executions, fails on a finding)
# Targets: mavlink (byte stream: parser, gate, handlers; -DMAV_PARSE_CHECK runs the generated
# MAVLink parser beside the firmware's own on every byte and stops at a difference), rx (receiver edges), eeprom (loaders),
# lockstep (firmware + small plant). Crash inputs worth keeping go to tests/fuzz_regressions/<t>/,
# which every run replays first.

FUZZ_ROOT := $(patsubst %/,%,$(dir $(abspath $(dir $(lastword $(MAKEFILE_LIST))))))
include $(FUZZ_ROOT)/sources.mk
FUZZ_SRC := $(FUZZ_ROOT)/src
FUZZ_DIR := $(FUZZ_ROOT)/fuzz
FUZZ_BUILD := $(abspath $(FUZZ_ROOT)/../build/fuzz)
FUZZ_CC := clang-14
FUZZ_TARGETS := mavlink rx eeprom lockstep
FUZZ_APT_PKGS := clang-14 libclang-rt-14-dev libfuzzer-14-dev llvm-14
FUZZ_SAN := -fsanitize=address,undefined -fno-sanitize-recover=all
FUZZ_CFLAGS := -g -O1 $(FC_CSTD) $(FC_WARN) -DMAV_PARSE_CHECK -I$(FUZZ_SRC) -isystem $(abspath $(FUZZ_ROOT)/../build/mavlink) \
	$(FUZZ_SAN) -fsanitize=fuzzer-no-link -MMD -MP
FUZZ_LIB_SRCS := $(addprefix $(FUZZ_SRC)/,$(FC_SRCS)) $(FUZZ_SRC)/hal/native/hal_native.c \
	$(FUZZ_SRC)/sim/vbus.c
FUZZ_LIB_OBJS := $(patsubst $(FUZZ_SRC)/%.c,$(FUZZ_BUILD)/obj/%.o,$(FUZZ_LIB_SRCS))
FUZZ_BINS := $(addprefix $(FUZZ_BUILD)/fuzz_,$(FUZZ_TARGETS))
SECONDS ?= 120

.PHONY: fuzz fuzz-build fuzz-smoke fuzz-deps

fuzz-deps:
	@missing=""; for p in $(FUZZ_APT_PKGS); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  if [ "$$(id -u)" != 0 ]; then SUDO=sudo; else SUDO=; fi; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing >/dev/null; \
	fi

$(FUZZ_BUILD)/obj/%.o: $(FUZZ_SRC)/%.c
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -c $< -o $@

$(FUZZ_BUILD)/fuzz_%.o: $(FUZZ_DIR)/fuzz_%.c
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -I$(FUZZ_DIR) -c $< -o $@

$(FUZZ_BUILD)/fuzz_%: $(FUZZ_BUILD)/fuzz_%.o $(FUZZ_LIB_OBJS)
	$(FUZZ_CC) $(FUZZ_SAN) -fsanitize=fuzzer $^ -lm -o $@

fuzz-build: fuzz-deps venv
	@$(PY) $(FUZZ_SRC)/telemetry/gen_mavlink.py $(abspath $(FUZZ_ROOT)/../build/mavlink) --quiet
	@$(MAKE) --no-print-directory -s -f $(FUZZ_DIR)/fuzz.mk $(FUZZ_BINS)

fuzz: fuzz-build
	$(PY) $(FUZZ_DIR)/run.py --seconds $(SECONDS)

fuzz-smoke: fuzz-build
	$(PY) $(FUZZ_DIR)/run.py --smoke

-include $(FUZZ_LIB_OBJS:.o=.d) $(FUZZ_BINS:=.d)
