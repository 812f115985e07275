/* hil_prof.c - where the busy cycles go: per function (flash partitioned by symbol, see
 * hil_elf.c), per loop stage (the firmware's fc_stage byte) and per interrupt vector (simavr's
 * "running" IRQ), so every busy cycle is counted exactly once in each table. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hil.h"
#include "loop_stage.h"

bool hil_prof_on;
uint64_t *hil_prof_pc;
uint64_t hil_prof_stage[HIL_STAGES];
uint64_t hil_prof_vec[HIL_VECTORS];
uint64_t hil_prof_total, hil_prof_in_tick;
uint64_t hil_prof_tick[HIL_PROF_KEYS];  /* the tick running now, by key */
uint64_t hil_prof_worst[HIL_PROF_KEYS]; /* the tick with the longest latency, by key */
uint64_t hil_prof_key_max[HIL_PROF_KEYS]; /* each key's largest share of one tick */
uint64_t hil_prof_worst_len;
long hil_stage_addr = -1;
volatile uint8_t hil_cur_vec;

_Static_assert((int)FC_STAGE_COUNT < (int)HIL_STAGES, "the last stage slot counts unknown marks");

#define FC_STAGE_LABEL(name, label) label,
static const char *const stage_names[] = { FC_STAGE_LIST(FC_STAGE_LABEL) };
#undef FC_STAGE_LABEL

/* ATmega2560 interrupt vectors (datasheet table 14-1), as avr-libc numbers them. */
static const char *const vec_names[HIL_VECTORS] = {
    "RESET", "INT0", "INT1", "INT2", "INT3", "INT4", "INT5", "INT6", "INT7", "PCINT0",
    "PCINT1", "PCINT2", "WDT", "TIMER2_COMPA", "TIMER2_COMPB", "TIMER2_OVF", "TIMER1_CAPT",
    "TIMER1_COMPA", "TIMER1_COMPB", "TIMER1_COMPC", "TIMER1_OVF", "TIMER0_COMPA",
    "TIMER0_COMPB", "TIMER0_OVF", "SPI_STC", "USART0_RX", "USART0_UDRE", "USART0_TX",
    "ANALOG_COMP", "ADC", "EE_READY", "TIMER3_CAPT", "TIMER3_COMPA", "TIMER3_COMPB",
    "TIMER3_COMPC", "TIMER3_OVF", "USART1_RX", "USART1_UDRE", "USART1_TX", "TWI", "SPM_READY",
    "TIMER4_CAPT", "TIMER4_COMPA", "TIMER4_COMPB", "TIMER4_COMPC", "TIMER4_OVF", "TIMER5_CAPT",
    "TIMER5_COMPA", "TIMER5_COMPB", "TIMER5_COMPC", "TIMER5_OVF", "USART2_RX", "USART2_UDRE",
    "USART2_TX", "USART3_RX", "USART3_UDRE", "USART3_TX",
};

void hil_prof_init(void)
{
    hil_prof_pc = calloc(hil_avr->flashend / 2 + 1, sizeof *hil_prof_pc);
    hil_stage_addr = hil_sym_addr("fc_stage");
}

void hil_prof_clear(void)
{
    memset(hil_prof_pc, 0, (hil_avr->flashend / 2 + 1) * sizeof *hil_prof_pc);
    memset(hil_prof_stage, 0, sizeof hil_prof_stage);
    memset(hil_prof_vec, 0, sizeof hil_prof_vec);
    hil_prof_total = hil_prof_in_tick = 0;
    memset(hil_prof_tick, 0, sizeof hil_prof_tick);
    memset(hil_prof_worst, 0, sizeof hil_prof_worst);
    memset(hil_prof_key_max, 0, sizeof hil_prof_key_max);
    hil_prof_worst_len = 0;
}

void hil_prof_tick_end(uint64_t len)
{
    for (int i = 0; i < HIL_PROF_KEYS; i++)
        if (hil_prof_tick[i] > hil_prof_key_max[i])
            hil_prof_key_max[i] = hil_prof_tick[i];
    if (len > hil_prof_worst_len) {
        hil_prof_worst_len = len;
        memcpy(hil_prof_worst, hil_prof_tick, sizeof hil_prof_worst);
    }
    memset(hil_prof_tick, 0, sizeof hil_prof_tick);
}

/* The window's own figures first, so a reader can check the tables against them:
 * total = cycles attributed, busy = cycles elapsed minus cycles asleep since stats_reset,
 * in_tick = attributed while a loop tick ran, tick_sum = the ticks' measured latencies. */
static int prof_header(char *out, size_t cap)
{
    uint64_t elapsed = hil_avr->cycle - hil_lt.since;
    return snprintf(out, cap, "ok total=%llu busy=%llu in_tick=%llu tick_sum=%llu ticks=%llu",
                    (unsigned long long)hil_prof_total,
                    (unsigned long long)(elapsed - hil_lt.idle_total),
                    (unsigned long long)hil_prof_in_tick, (unsigned long long)hil_lt.tick_sum,
                    (unsigned long long)hil_lt.ticks);
}

/* "name=cycles" per function, largest first, top N (0 = all that ran). */
int hil_prof_funcs(char *out, size_t cap, size_t top)
{
    size_t nr = hil_range_count() + 1; /* + below the first symbol */
    uint64_t *acc = calloc(nr, sizeof *acc);
    for (uint32_t w = 0; w <= hil_avr->flashend / 2; w++)
        if (hil_prof_pc[w])
            acc[hil_range_of(2 * w)] += hil_prof_pc[w];
    int k = prof_header(out, cap);
    for (size_t r = 0; top == 0 || r < top; r++) {
        size_t best = nr;
        for (size_t i = 0; i < nr; i++)
            if (acc[i] && (best == nr || acc[i] > acc[best]))
                best = i;
        if (best == nr || k > (int)cap - 160)
            break;
        k += snprintf(out + k, cap - (size_t)k, " %s=%llu", hil_range_name(best),
                      (unsigned long long)acc[best]);
        acc[best] = 0;
    }
    free(acc);
    return k;
}

/* "stage:<label>=cycles/max/worst" for each loop stage, "isr:<VECTOR>=..." for each vector that
 * ran (labels use '_' for spaces): cycles in the window, the most in one tick, and the share of
 * the tick with the longest latency (worst_tick=its length). */
int hil_prof_stages(char *out, size_t cap)
{
    int k = prof_header(out, cap);
    for (int i = 0; i < HIL_STAGES; i++) {
        if (!hil_prof_stage[i] && i >= FC_STAGE_COUNT)
            continue;
        char label[32];
        snprintf(label, sizeof label, "%s", i < FC_STAGE_COUNT ? stage_names[i] : "unmarked");
        for (char *c = label; *c; c++)
            if (*c == ' ')
                *c = '_';
        k += snprintf(out + k, cap - (size_t)k, " stage:%s=%llu/%llu/%llu", label,
                      (unsigned long long)hil_prof_stage[i],
                      (unsigned long long)hil_prof_key_max[i],
                      (unsigned long long)hil_prof_worst[i]);
    }
    for (int v = 1; v < HIL_VECTORS; v++)
        if (hil_prof_vec[v])
            k += snprintf(out + k, cap - (size_t)k, " isr:%s=%llu/%llu/%llu", vec_names[v],
                          (unsigned long long)hil_prof_vec[v],
                          (unsigned long long)hil_prof_key_max[HIL_STAGES + v],
                          (unsigned long long)hil_prof_worst[HIL_STAGES + v]);
    k += snprintf(out + k, cap - (size_t)k, " worst_tick=%llu",
                  (unsigned long long)hil_prof_worst_len);
    return k;
}

bool hil_prof_dump(const char *path)
{
    FILE *fp = fopen(path, "w");
    if (!fp)
        return false;
    for (uint32_t w = 0; w <= hil_avr->flashend / 2; w++) {
        if (hil_prof_pc[w])
            fprintf(fp, "%x %llu\n", (unsigned)(2 * w), (unsigned long long)hil_prof_pc[w]);
    }
    return fclose(fp) == 0;
}
