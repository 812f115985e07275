# firmware/avr.mk - the ATmega2560 image (and the simavr harness that runs it).
#
# Included by the top-level Makefile; also works alone from the repo root:
#   make -f firmware/avr.mk firmware        ELF + HEX in build/avr/, size report, budget check
#   make -f firmware/avr.mk flash [PORT=/dev/ttyACM0]
#   make -f firmware/avr.mk sim-hil         build/sim_hil/megafc_hil (libsimavr harness)
# Sources: $(FC_SRCS) from firmware/sources.mk + hal/avr/*.c + main_avr.c + crypto/sha256_avr.S.

AVR_ROOT := $(patsubst %/,%,$(dir $(abspath $(dir $(lastword $(MAKEFILE_LIST))))))
include $(AVR_ROOT)/firmware/sources.mk

AVR_SRC_DIR := $(AVR_ROOT)/firmware/src
# A test build of another parameter table (tests/param_variants.py) sets both:
#   make -f firmware/avr.mk firmware AVR_BUILD=build/avr_X AVR_EXTRA_INC=-Ibuild/variants/X
AVR_BUILD ?= $(AVR_ROOT)/build/avr
AVR_EXTRA_INC ?=
AVR_ELF := $(AVR_BUILD)/megafc.elf
AVR_HEX := $(AVR_BUILD)/megafc.hex

AVR_CC := avr-gcc
AVR_OBJCOPY := avr-objcopy
AVR_SIZE := avr-size
AVR_MCU := atmega2560
AVR_F_CPU := 16000000UL
# Budgets: the goals of issue 9, 64 KB of flash and 3,072 B of static SRAM, checked as they
# are (the image stands at 65,490 B and 3,048 B; README, Benchmarks: what each cut bought).
# The on-board compass calibration (AVR_ONBOARD_MAGCAL=1: 75,654 B / 3,709 B, 10 KB and 661 B
# more) is checked against 76 KB / 3,840 B. Flash stays far below the 248 KB the bootloader
# leaves; at least 4.6 KB of the 8 KB SRAM stay for the stack (4 KB with the compass
# calibration).
AVR_ONBOARD_MAGCAL ?= 0
ifeq ($(AVR_ONBOARD_MAGCAL),0)
AVR_FLASH_MAX := 65536
AVR_SRAM_MAX := 3072
else
AVR_FLASH_MAX := 77824
AVR_SRAM_MAX := 3840
endif

# simavr's avr_mcu_section.h (tags the ELF with MCU and voltages); only its own folder is put on
# the path, after the system folders, so no other host header can be picked up by avr-gcc.
AVR_SIMAVR_INC := $(shell pkg-config --variable=includedir simavr 2>/dev/null)
AVR_MMCU_INC := $(if $(AVR_SIMAVR_INC),-idirafter $(AVR_SIMAVR_INC)/simavr/avr)

# -mcall-prologues: register saves and restores through one shared routine instead of inline
# push/pop sequences in every function: 2.8 KB less flash for about 1,000 cycles on the worst
# 4 ms tick (measured in simavr, `make bench`).
# -mstrict-X: X only as a pointer the way the hardware addresses with it: 574 B less flash and
# ~150 cycles less on the armed tick.
# -mrelax (compiler and linker: call/jmp -> rcall/rjmp where the target is near): 1,302 B less
# flash and ~130 cycles less on the armed hover. An earlier image built this way never armed in
# the calibrated-compass HIL hover: not a relaxation fault but a firmware timing dependency that
# the shifted timing exposed (the IMU's staged re-initialisation read WHO_AM_I while the
# magnetometer's background read held the bus, took the BUSY for a bus error and retried 2 s
# later in the same phase; arming saw the IMU fault). fc.c no longer starts a magnetometer read
# while the IMU is being re-initialised; see the README (Benchmarks).
# -fira-algorithm=priority: the register allocator's priority colouring instead of Chaitin-Briggs
# (GCC's default): 182 B less flash; armed hover 34,026 / 29,411 cycles against 34,392 / 29,458
# (the stages move both ways by ~100-180 cycles: control and sensor read up, receiver and
# estimate down). Not for telemetry/ and config/ (AVR_SIZE_FLAGS below): there it saved 114 B
# more but cost ~40-60 cycles on the MAVLink stage's heaviest ticks and ~15 on its mean.
# -fira-region=one saves 82 B, -fno-jump-tables 24 B: left off.
# -fshort-enums: an enum takes the smallest integer type that holds its values (one byte for
# every enum here): 900 B less flash, 17 B less SRAM. Only the AVR objects are built this way;
# the harness reads fc_t's layout from this same compiler and these flags (sim_hil.mk).
# FC_ONBOARD_MAGCAL: the on-board compass calibration (MAVLink DO_START_MAG_CAL, 10.2 KB of
# flash, 661 B of SRAM, measured) does not fit next to everything else in 64 KB; `make firmware
# AVR_ONBOARD_MAGCAL=1` builds it in (see the README).
AVR_CFLAGS := -mmcu=$(AVR_MCU) -DF_CPU=$(AVR_F_CPU) -DFC_ONBOARD_MAGCAL=$(AVR_ONBOARD_MAGCAL) \
	-Os -g -mcall-prologues -mrelax -mstrict-X -fira-algorithm=priority -fshort-enums \
	$(FC_CSTD) $(FC_WARN) \
	-ffunction-sections -fdata-sections $(AVR_EXTRA_INC) -I$(AVR_SRC_DIR) \
	-isystem $(AVR_ROOT)/build/mavlink \
	$(AVR_MMCU_INC) -MMD -MP
AVR_LDFLAGS := -mmcu=$(AVR_MCU) -mrelax -Wl,--gc-sections \
	-Wl,--undefined=_mmcu,--section-start=.mmcu=0x910000

AVR_SRCS = $(addprefix $(AVR_SRC_DIR)/,$(FC_SRCS)) \
	$(sort $(wildcard $(AVR_SRC_DIR)/hal/avr/*.c)) $(AVR_SRC_DIR)/main_avr.c \
	$(AVR_SRC_DIR)/crypto/sha256_avr.S
AVR_OBJS = $(patsubst $(AVR_SRC_DIR)/%.S,$(AVR_BUILD)/obj/%.o,$(patsubst $(AVR_SRC_DIR)/%.c,$(AVR_BUILD)/obj/%.o,$(AVR_SRCS)))

# (AVR_SIZE_FLAGS: see the telemetry/ and config/ rules below.)
AVR_SIZE_FLAGS := -fno-gcse -fno-move-loop-invariants -fno-tree-loop-ivcanon -fira-algorithm=CB

# Objects and the harness's layout depend on the flags: a stamp rewritten only when they change
# (a flag change such as AVR_ONBOARD_MAGCAL or -fshort-enums left stale objects, and an image
# that mixed one- and two-byte enums did not arm).
AVR_FLAGS_STAMP := $(AVR_BUILD)/flags.stamp
AVR_FLAGS_NOW := $(AVR_CC) $(AVR_CFLAGS) $(AVR_SIZE_FLAGS) $(AVR_LDFLAGS)
AVR_FLAGS_OLD := $(shell cat $(AVR_FLAGS_STAMP) 2>/dev/null)
ifneq ($(strip $(AVR_FLAGS_NOW)),$(strip $(AVR_FLAGS_OLD)))
$(shell mkdir -p $(AVR_BUILD) && printf '%s\n' '$(strip $(AVR_FLAGS_NOW))' > $(AVR_FLAGS_STAMP))
endif

.PHONY: firmware flash avr-size

firmware: $(AVR_HEX) avr-size

$(AVR_BUILD)/obj/%.o: $(AVR_SRC_DIR)/%.c $(AVR_FLAGS_STAMP)
	@mkdir -p $(dir $@)
	$(AVR_CC) $(AVR_CFLAGS) -c $< -o $@

# The AVR's SHA-256 rounds (MAVLink signing) are assembly, crypto/sha256_avr.S: 35,784 cycles
# a block and 732 B, against 43,134 and 1,152 B for the C form at -O2 (built so by a rule here).
$(AVR_BUILD)/obj/%.o: $(AVR_SRC_DIR)/%.S $(AVR_FLAGS_STAMP)
	@mkdir -p $(dir $@)
	$(AVR_CC) $(AVR_CFLAGS) -c $< -o $@

# The link and the parameter table run a few hundred cycles a tick: these passes save flash
# there (~700 B) for about 100 cycles on the armed hover; on the flight code they cost ~300.
$(AVR_BUILD)/obj/telemetry/%.o: AVR_CFLAGS += $(AVR_SIZE_FLAGS)
$(AVR_BUILD)/obj/config/%.o: AVR_CFLAGS += $(AVR_SIZE_FLAGS)

# The parameter names packed 6 bits a character, and the rows' literals shared, for flash
# (config/param.c): made from the compiler's own expansion of PARAM_LIST on the firmware's
# include path (a test build's AVR_EXTRA_INC table is packed as its own).
AVR_GEN := $(AVR_BUILD)/gen
AVR_PARAM_NAMES := $(AVR_GEN)/param_names_packed.h
$(AVR_PARAM_NAMES): $(AVR_ROOT)/firmware/tools/param_names.py $(AVR_FLAGS_STAMP) \
		$(wildcard $(AVR_SRC_DIR)/config/param_list.h $(patsubst -I%,%/config/param_list.h,$(AVR_EXTRA_INC)))
	@mkdir -p $(dir $@)
	printf '#include "config/param_list.h"\n#define PARAM_NAME_ROW(id, t, d, l, h, r) PARAM_NAME id PARAM_LIT d PARAM_LIT l PARAM_LIT h\nPARAM_LIST(PARAM_NAME_ROW)\n' \
	  | $(AVR_CC) -E -P -x c $(AVR_EXTRA_INC) -I$(AVR_SRC_DIR) - \
	  | python3 $(AVR_ROOT)/firmware/tools/param_names.py $@.tmp && mv $@.tmp $@
$(AVR_BUILD)/obj/config/param.o: $(AVR_PARAM_NAMES)
$(AVR_BUILD)/obj/config/param.o: AVR_CFLAGS += -I$(AVR_GEN)

# The STATUSTEXT texts in their encoded form (telemetry/gen_text.py), next to the MAVLink headers.
# -MMD leaves -isystem headers out of the dependency files, so they are named here; the script
# rewrites the header only when it changes.
AVR_TEXT_GEN := $(AVR_ROOT)/build/mavlink/mav_text_gen.h
$(AVR_TEXT_GEN): $(AVR_SRC_DIR)/telemetry/gen_text.py $(AVR_SRC_DIR)/telemetry/mav_text.c \
		$(AVR_SRC_DIR)/telemetry/mav_setup.c
	@python3 $< $(dir $@)
$(AVR_BUILD)/obj/telemetry/mav_text.o $(AVR_BUILD)/obj/telemetry/mav_setup.o: $(AVR_TEXT_GEN)

$(AVR_ELF): $(AVR_OBJS)
	$(AVR_CC) $(AVR_LDFLAGS) $^ -o $@ -Wl,-Map,$(AVR_BUILD)/megafc.map

# Only what goes into flash: .mmcu (simavr tags at 0x910000) must not reach the bootloader.
$(AVR_HEX): $(AVR_ELF)
	$(AVR_OBJCOPY) -O ihex -j .text -j .data $< $@.tmp
	@python3 $(AVR_ROOT)/firmware/tools/hex_check.py $@.tmp $(AVR_BOOT_START) || { rm -f $@.tmp; exit 1; }
	@mv $@.tmp $@

# Flash = .text + .data (initialisers), static SRAM = .data + .bss + .noinit.
avr-size: $(AVR_ELF)
	@$(AVR_SIZE) -A $< | awk -v fmax=$(AVR_FLASH_MAX) -v smax=$(AVR_SRAM_MAX) ' \
	  $$1==".text"{t=$$2} $$1==".data"{d=$$2} $$1==".bss"{b=$$2} $$1==".noinit"{n=$$2} \
	  END { f=t+d; s=d+b+n; \
	    printf "megafc.elf: flash %d B (%.1f%% of %d budget), static SRAM %d B (.data %d + .bss %d + .noinit %d; %.1f%% of %d budget)\n", \
	      f, 100*f/fmax, fmax, s, d, b, n, 100*s/smax, smax; \
	    if (f > fmax) { print "error: flash over budget"; exit 1 } \
	    if (s > smax) { print "error: static SRAM over budget"; exit 1 } }'

# The Mega's stock stk500v2 bootloader: -c wiring (stk500v2 with the DTR reset), 115200 baud,
# -D because the bootloader erases each page as it writes it (a chip erase would also clear
# EEPROM on a board without EESAVE). avrdude verifies what it wrote by reading it back.
PORT ?= /dev/ttyACM0
FLASH_HEX ?= $(AVR_HEX)
AVR_BOOT_START := 0x3E000
# flash.sh checks the port first and bounds avrdude with a timeout (a missing board made avrdude
# spin forever), with advice on what to do.
flash: $(FLASH_HEX)
	@python3 $(AVR_ROOT)/firmware/tools/hex_check.py $(FLASH_HEX) $(AVR_BOOT_START)
	@sh $(AVR_ROOT)/firmware/flash.sh $(PORT) $(FLASH_HEX)

-include $(AVR_OBJS:.o=.d)

# ---- sim_hil: the libsimavr harness ------------------------------------------------------------
include $(AVR_ROOT)/sim_hil/sim_hil.mk
