/* hil.h - what the parts of the simavr harness share (one process, one thread, one board).
 *
 *   hil_elf.c     ELF symbols: lookup by name, flash address -> function (non-overlapping ranges)
 *   hil_periph.c  virtual peripherals: ESC capture, receiver pulses, UART0, ADC0, TWI slave glue
 *   hil_run.c     the run loop: loop-tick and frame timing, stack low-water mark, resets
 *   hil_prof.c    the profiler: cycles per flash word, per loop stage and per interrupt vector
 *   hil_cmd.c     the command table (text lines) and the binary tick exchange
 *   megafc_hil.c  main: load the image, wire the peripherals, serve stdin/stdout
 */
#ifndef HIL_H
#define HIL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "sim_avr.h"

#define HIL_F_CPU_HZ 16000000u
#define HIL_CYCLES_PER_US (HIL_F_CPU_HZ / 1000000u)
#define HIL_FRAME_CYCLES 64000u /* 4 ms tick budget */
#define HIL_SRAM_BASE 0x800000u
#define HIL_RAMEND 0x21FFu
#define HIL_STACK_PAINT 0xC5u
#define HIL_NESC 4
#define HIL_NRC 5

extern avr_t *hil_avr;

/* ---- hil_elf.c ---- */
typedef struct {
    char *name;
    uint32_t value, size;
    bool func;
} hil_sym_t;

int hil_elf_load(const char *path);
const hil_sym_t *hil_sym_find(const char *name);
long hil_sym_addr(const char *name); /* SRAM address of a data symbol, -1 if none */
long hil_resolve_addr(const char *s);  /* "fc", "fc+12", "0x428" -> SRAM address or -1 */
/* Flash symbols as a partition of the flash: range i is [start(i), start(i + 1)). */
size_t hil_range_count(void);
size_t hil_range_of(uint32_t byte_addr); /* index, or hil_range_count() below the first */
const char *hil_range_name(size_t i);

/* ---- hil_periph.c ---- */
typedef struct {
    int level;
    uint64_t rise;
    uint64_t width, period; /* cycles, last complete */
    /* window since the last esc_stats */
    uint32_t n;
    uint64_t wmin, wmax, pmin, pmax;
    /* since stats_reset: largest deviation of a period from the 4 ms frame */
    uint64_t dev_max;
    uint32_t periods;
} hil_esc_t;
extern hil_esc_t hil_esc[HIL_NESC];

void hil_periph_init(bool twi_fast, bool twi_trace);
void hil_esc_stats_reset(void);
void hil_rc_set(unsigned ch, uint32_t width_us);
int hil_rc_period(uint32_t us);
void hil_adc_set(uint32_t millivolts);
long hil_uart_rx(const uint8_t *b, size_t n); /* queued bytes after, -1 when full */
size_t hil_uart_tx_take(uint8_t *out, size_t max);
uint64_t hil_uart_tx_total(void);
uint64_t hil_twi_bytes(void);

/* ---- hil_run.c ---- */
typedef struct {
    bool loop_seen;       /* the firmware reached its loop once */
    bool tick_pending;    /* a frame started and the tick has not ended yet */
    uint64_t frame_start; /* cycle of the last M1 rising edge = Timer3 wrap */
    uint64_t tick_start;
    uint64_t frame_idle; /* cycles asleep since frame_start */
    /* per tick: frame start -> end of the loop's work (its latency, ISRs included) */
    uint64_t ticks, tick_sum, tick_max, tick_last, overruns;
    /* per frame: cycles awake of the 64000 (everything the CPU did: loop + all ISRs) */
    uint64_t frames, awake_sum, awake_max;
    /* since stats_reset: every cycle, asleep or not, and the asleep part */
    uint64_t since, idle_total;
} hil_timing_t;
extern hil_timing_t hil_lt;
extern uint16_t hil_sp_min;
extern uint64_t hil_resets, hil_instr;

void hil_run_init(void);
void hil_frame_edge(uint64_t now); /* from the M1 capture */
void hil_timing_reset(void);
int hil_run_cycles(uint64_t n);
long hil_stack_paint_used(void);
const char *hil_state_name(int st);
void hil_extint_poll_off(void);
double hil_run_bare(const char *elf, double seconds, bool harness); /* real-time factor */

/* ---- hil_prof.c ---- */
enum { HIL_STAGES = 16, HIL_VECTORS = 57, HIL_PROF_KEYS = HIL_STAGES + HIL_VECTORS };
extern bool hil_prof_on;
extern uint64_t *hil_prof_pc;          /* cycles per flash word */
extern uint64_t hil_prof_stage[HIL_STAGES];
extern uint64_t hil_prof_vec[HIL_VECTORS];
extern uint64_t hil_prof_total, hil_prof_in_tick;
extern uint64_t hil_prof_tick[HIL_PROF_KEYS]; /* this tick's cycles: stages, then vectors */
extern long hil_stage_addr;            /* SRAM address of fc_stage, -1 without one */
extern volatile uint8_t hil_cur_vec;   /* interrupt vector running now, 0 = none */

void hil_prof_init(void);
void hil_prof_clear(void);
void hil_prof_tick_end(uint64_t len); /* a tick of this latency ended */
int hil_prof_funcs(char *out, size_t cap, size_t top);
int hil_prof_stages(char *out, size_t cap);
bool hil_prof_dump(const char *path);

/* ---- hil_cmd.c ---- */
int hil_serve(void); /* stdin -> stdout until quit or EOF */

#endif
