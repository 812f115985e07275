/* hil_run.c - the run loop and what it measures: loop ticks, awake time per frame, the stack's
 * low-water mark, resets.
 *
 * simavr's avr_run executes one instruction (or, asleep, jumps to the next cycle timer), so the
 * loop lives here. Its per-instruction bookkeeping is kept to a few compares; the profiler's
 * extra work runs only while it is on (two copies of the loop, chosen once per run). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "avr_extint.h"
#include "sim_elf.h"

#include "hil.h"

avr_t *hil_avr;
hil_timing_t hil_lt;
uint16_t hil_sp_min = 0xFFFF;
uint64_t hil_resets, hil_instr;
static bool at_reset = true;

void hil_timing_reset(void)
{
    hil_lt.ticks = hil_lt.tick_sum = hil_lt.tick_max = hil_lt.overruns = 0;
    hil_lt.frames = hil_lt.awake_sum = hil_lt.awake_max = 0;
    hil_lt.since = hil_avr->cycle;
    hil_lt.idle_total = 0;
    hil_esc_stats_reset();
    if (hil_prof_pc)
        hil_prof_clear(); /* one window for the timing and the profile */
}

void hil_frame_edge(uint64_t now)
{
    hil_timing_t *lt = &hil_lt;
    if (lt->loop_seen && lt->frame_start) {
        uint64_t len = now - lt->frame_start;
        uint64_t awake = len > lt->frame_idle ? len - lt->frame_idle : 0;
        lt->frames++;
        lt->awake_sum += awake;
        if (awake > lt->awake_max)
            lt->awake_max = awake;
    }
    lt->frame_start = now;
    lt->frame_idle = 0;
    if (lt->loop_seen) {
        if (lt->tick_pending)
            lt->overruns++; /* the previous tick is still running: it keeps its start */
        else
            lt->tick_start = now;
        lt->tick_pending = true;
    }
}

/* simavr 1.6 polls a low INTn pin every cycle while ISCn selects level triggering (the reset
 * value), enabled or not. PE4/PE5 (INT4/INT5) are ESC outputs, low for most of each frame: the
 * poll is a cycle timer due every cycle, so a sleeping CPU could never skip ahead and every
 * cycle cost an ioctl walk (measured: 0.9x real time for a plain avr_run loop on this image,
 * 41x without). The firmware uses no external interrupts; level polling goes off after each
 * reset (avr_reset turns it back on). */
void hil_extint_poll_off(void)
{
    for (uint8_t i = 0; i < 8; i++)
        avr_extint_set_strict_lvl_trig(hil_avr, i, 0);
}

static void sleep_noop(avr_t *a, avr_cycle_count_t howlong)
{
    (void)a;
    (void)howlong; /* no wall-clock sleeping: run as fast as the host allows */
}

/* Sees the interrupt vector that runs (simavr raises it on entry and on RETI). */
static void vec_notify(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    hil_cur_vec = (uint8_t)(value < HIL_VECTORS ? value : 0);
}

void hil_run_init(void)
{
    hil_avr->sleep = sleep_noop;
    hil_extint_poll_off();
    avr_irq_register_notify(hil_avr->interrupts.irq + AVR_INT_IRQ_RUNNING, vec_notify, NULL);
}

/* A cycle timer at the end of a run: simavr skips sleeping time in one jump up to the next
 * timer, so without it a run could overshoot by up to a frame. */
static avr_cycle_count_t run_end_timer(avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)a;
    (void)when;
    (void)param;
    return 0;
}

/* The CPU executed SLEEP at cycle c0. The tick ends at the first sleep in hal_tick_wait (the
 * loop marks that stage); a sleep inside the tick's own waits does not end it. */
static void went_to_sleep(uint64_t c0)
{
    hil_timing_t *lt = &hil_lt;
    if (hil_stage_addr >= 0 && hil_avr->data[hil_stage_addr] != 0)
        return;
    if (!lt->loop_seen) {
        lt->loop_seen = true;
    } else if (lt->tick_pending) {
        uint64_t d = c0 + 1 - lt->tick_start;
        lt->ticks++;
        lt->tick_sum += d;
        lt->tick_last = d;
        if (d > lt->tick_max)
            lt->tick_max = d;
        if (hil_prof_on)
            hil_prof_tick_end(d);
    }
    lt->tick_pending = false;
}

#define RUN_LOOP(PROFILE)                                                                      \
    while (avr->cycle < end) {                                                                 \
        int before = avr->state;                                                               \
        uint64_t c0 = avr->cycle;                                                              \
        avr_flashaddr_t pc0 = avr->pc;                                                         \
        uint8_t vec = hil_cur_vec;                                                             \
        uint8_t stage = PROFILE && hil_stage_addr >= 0 ? avr->data[hil_stage_addr] : 0;        \
        avr->run(avr);                                                                         \
        hil_instr++;                                                                           \
        uint64_t d = avr->cycle - c0, busy;                                                    \
        if (before == cpu_Sleeping) {                                                          \
            /* asleep up to the wake-up */                                                     \
            hil_lt.frame_idle += d;                                                            \
            hil_lt.idle_total += d;                                                            \
            busy = 0;                                                                          \
        } else if (avr->state == cpu_Sleeping) {                                               \
            /* the call that executes SLEEP also jumps over the sleeping time: only the       \
             * instruction's own cycle is busy */                                              \
            busy = 1;                                                                          \
            hil_lt.frame_idle += d - 1;                                                        \
            hil_lt.idle_total += d - 1;                                                        \
        } else {                                                                               \
            busy = d;                                                                          \
        }                                                                                      \
        if (PROFILE && busy) {                                                                 \
            if (pc0 < avr->flashend)                                                           \
                hil_prof_pc[pc0 >> 1] += busy;                                                 \
            unsigned key = vec ? HIL_STAGES + vec : (stage < HIL_STAGES ? stage : HIL_STAGES - 1); \
            if (vec)                                                                           \
                hil_prof_vec[vec] += busy;                                                     \
            else                                                                               \
                hil_prof_stage[key] += busy;                                                   \
            hil_prof_total += busy;                                                            \
            if (hil_lt.tick_pending) {                                                         \
                hil_prof_in_tick += busy;                                                      \
                hil_prof_tick[key] += busy;                                                    \
            }                                                                                  \
        }                                                                                      \
        if (busy == 1 && avr->state == cpu_Sleeping)                                           \
            went_to_sleep(c0);                                                                 \
        uint16_t sp = (uint16_t)(avr->data[0x5D] | (avr->data[0x5E] << 8));                    \
        if (sp < hil_sp_min && sp > 0x200)                                                     \
            hil_sp_min = sp;                                                                   \
        if (avr->pc == 0) {                                                                    \
            if (!at_reset) {                                                                   \
                hil_resets++;                                                                  \
                hil_extint_poll_off();                                                         \
            }                                                                                  \
            at_reset = true;                                                                   \
        } else {                                                                               \
            at_reset = false;                                                                  \
        }                                                                                      \
        if (avr->state == cpu_Done || avr->state == cpu_Crashed)                               \
            return avr->state;                                                                 \
    }

int hil_run_cycles(uint64_t n)
{
    /* Runs end at an instruction boundary, up to a few cycles late: the next run's end counts
     * from where this one was meant to end, so a lockstep driver's clock never drifts. */
    static uint64_t target;
    avr_t *avr = hil_avr;
    if (avr->cycle < target || avr->cycle > target + 64)
        target = avr->cycle; /* first run, or another avr (the --bare reference) */
    uint64_t end = target + n;
    target = end;
    if (end > avr->cycle + 1)
        avr_cycle_timer_register(avr, end - avr->cycle - 1, run_end_timer, NULL);
    if (hil_prof_on) {
        RUN_LOOP(1)
    } else {
        RUN_LOOP(0)
    }
    return avr->state;
}

const char *hil_state_name(int st)
{
    switch (st) {
    case cpu_Running: return "running";
    case cpu_Sleeping: return "sleeping";
    case cpu_Done: return "done";
    case cpu_Crashed: return "crashed";
    case cpu_Stopped: return "stopped";
    default: return "other";
    }
}

/* bytes of stack the paint says were used: from the lowest overwritten byte to RAMEND */
long hil_stack_paint_used(void)
{
    const hil_sym_t *hs = hil_sym_find("__heap_start");
    if (!hs)
        return -1;
    uint32_t a = hs->value - HIL_SRAM_BASE;
    while (a <= HIL_RAMEND && hil_avr->data[a] == HIL_STACK_PAINT)
        a++;
    return (long)(HIL_RAMEND + 1 - a);
}

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

/* Reference speed: simulated seconds per wall second of a plain avr_run loop on an image
 * (simavr with nothing of the harness) or, with `harness`, of this file's run loop with its
 * bookkeeping (profiler on or off as set) on the same image: their ratio is what the
 * bookkeeping costs. Measured in this process, before the board is built. */
double hil_run_bare(const char *elf, double seconds, bool harness)
{
    static elf_firmware_t fw;
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(elf, &fw) != 0)
        return -1.0;
    avr_t *avr = avr_make_mcu_by_name(fw.mmcu[0] ? fw.mmcu : "atmega2560");
    if (!avr)
        return -1.0;
    avr_init(avr);
    avr_load_firmware(avr, &fw);
    avr->log = 0;
    avr->sleep = sleep_noop;
    uint64_t end = (uint64_t)(seconds * HIL_F_CPU_HZ);
    double t0 = now_s();
    if (harness) {
        avr_t *board = hil_avr;
        hil_avr = avr;
        hil_run_init();
        if (!hil_prof_pc)
            hil_prof_init();
        hil_run_cycles(end);
        hil_avr = board;
    } else {
        while (avr->cycle < end) {
            int st = avr_run(avr);
            if (st == cpu_Done || st == cpu_Crashed)
                break;
        }
    }
    double wall = now_s() - t0;
    double rtf = wall > 0 ? (double)avr->cycle / HIL_F_CPU_HZ / wall : 0.0;
    avr_terminate(avr);
    free(avr);
    return rtf;
}
