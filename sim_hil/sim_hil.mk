# sim_hil/sim_hil.mk - the simavr harness; included by firmware/avr.mk (AVR_ROOT, AVR_* set there).
#   build/sim_hil/megafc_hil       host program on libsimavr (+ vbus, the virtual I2C bus, for the TWI slave)
#   build/sim_hil/megafc_board     an emulated Mega 2560: stock bootloader, pty UART0 (make flash-emulated)
#   build/sim_hil/busy_loop.elf    reference image for `megafc_hil --bare`
#   build/sim_hil/fc_layout.txt    fc_t fields as avr-gcc lays them out (name off size kind: ASCII f/i/u), enums (=NAME value)

HIL_BUILD := $(AVR_ROOT)/build/sim_hil
HIL_BIN := $(HIL_BUILD)/megafc_hil
HIL_LAYOUT := $(HIL_BUILD)/fc_layout.txt
HIL_CC ?= cc
HIL_CFLAGS := -O2 -g -std=gnu99 -Wall -Wextra -Werror $(shell pkg-config --cflags simavr 2>/dev/null) \
	-I$(AVR_SRC_DIR)
HIL_LIBS := $(shell pkg-config --libs simavr 2>/dev/null || echo -lsimavr) -lelf
HIL_SRCS := $(addprefix $(AVR_ROOT)/sim_hil/,megafc_hil.c hil_cmd.c hil_elf.c hil_periph.c \
	hil_prof.c hil_run.c uart_pace.c) $(AVR_SRC_DIR)/sim/vbus.c
HIL_HDRS := $(AVR_ROOT)/sim_hil/hil.h $(AVR_ROOT)/sim_hil/uart_pace.h $(AVR_SRC_DIR)/sim/vbus.h \
	$(AVR_SRC_DIR)/loop_stage.h
HIL_BUSY := $(HIL_BUILD)/busy_loop.elf

BOARD_BIN := $(HIL_BUILD)/megafc_board

.PHONY: sim-hil board
board: $(BOARD_BIN)

# The emulated Mega of the flash path (bootloader, pty serial port, persistent flash/EEPROM).
BOARD_SRCS := $(addprefix $(AVR_ROOT)/sim_hil/,mega_board.c uart_pace.c)
$(BOARD_BIN): $(BOARD_SRCS) $(AVR_ROOT)/sim_hil/uart_pace.h
	@mkdir -p $(dir $@)
	$(HIL_CC) $(HIL_CFLAGS) $(BOARD_SRCS) -o $@ $(HIL_LIBS)

sim-hil: $(HIL_BIN) $(HIL_LAYOUT) $(AVR_ELF) $(HIL_BUSY)

$(HIL_BIN): $(HIL_SRCS) $(HIL_HDRS)
	@mkdir -p $(dir $@)
	$(HIL_CC) $(HIL_CFLAGS) $(HIL_SRCS) -o $@ $(HIL_LIBS)

# the reference image of `megafc_hil --bare` (simavr's speed without the harness)
$(HIL_BUSY): $(AVR_ROOT)/sim_hil/busy_loop.c
	@mkdir -p $(dir $@)
	$(AVR_CC) -mmcu=$(AVR_MCU) -Os $(FC_WARN) $< -o $@

# The layout comes from avr-gcc itself (1-byte alignment, 2-byte pointers): offsetof() values are
# emitted as assembler comments, the Linux asm-offsets trick, and scraped into a text file.
$(HIL_BUILD)/fc_layout.s: $(AVR_ROOT)/sim_hil/fc_layout.c $(AVR_SRC_DIR)/fc.h $(AVR_FLAGS_STAMP)
	@mkdir -p $(dir $@)
	$(AVR_CC) $(AVR_CFLAGS) -MF $@.d -S $< -o $@
$(HIL_LAYOUT): $(HIL_BUILD)/fc_layout.s
	sed -n -e 's/^[^@]*@@LAYOUT \([A-Za-z0-9_.]*\) \([0-9]*\) \([0-9]*\) \([0-9]*\).*/\1 \2 \3 \4/p' \
	  -e 's/^[^@]*@@ENUM \([A-Za-z0-9_]*\) \(-\{0,1\}[0-9]*\).*/=\1 \2/p' $< > $@


-include $(HIL_BUILD)/fc_layout.s.d
