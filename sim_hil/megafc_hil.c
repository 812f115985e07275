/* megafc_hil.c - runs the real megafc AVR image in simavr 1.6 and drives it over a line protocol.
 *
 * The protocol (stdin -> stdout, one reply line per command) is documented in sim_hil/README.md.
 * Everything runs in this one thread: the firmware advances only inside a `run` command, so a
 * Python driver can step it in lockstep with a plant.
 *
 * What the harness models:
 *   ESC     edges on PE3/PE4/PE5/PH3 (M1..M4), stamped with avr->cycle -> widths and periods
 *   RC      PWM pulses on PB0..PB4, one 2.5 ms slot per channel inside a 50 Hz frame
 *   UART0   bytes both ways, the host->firmware side paced at the line's byte time
 *   ADC0    battery divider input in millivolts
 *   TWI     slave glue onto the lead's virtual register-file bus (firmware/src/hal/native/vbus)
 *   timing  busy cycles of every loop tick and of every 4 ms frame (see "Measuring" in README)
 *   stack   lowest SP seen (exact, per instruction) and the firmware's stack paint
 */
#include <errno.h>
#include <fcntl.h>
#include <gelf.h>
#include <libelf.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "avr_adc.h"
#include "avr_eeprom.h"
#include "avr_ioport.h"
#include "avr_twi.h"
#include "avr_uart.h"
#include "sim_avr.h"
#include "sim_elf.h"
#include "sim_irq.h"

#include "hal/native/vbus.h"

#define F_CPU_HZ 16000000u
#define CYCLES_PER_US (F_CPU_HZ / 1000000u)
#define FRAME_CYCLES 64000u /* 4 ms tick budget */
#define SRAM_BASE 0x800000u
#define RAMEND 0x21FFu
#define STACK_PAINT 0xC5u
#define NESC 4
#define NRC 5

static avr_t *avr;

/* ---- ELF symbols ------------------------------------------------------------------------------ */
typedef struct {
    char *name;
    uint32_t value, size;
} sym_t;
static sym_t *syms;
static size_t nsyms;

static int load_symbols(const char *path)
{
    if (elf_version(EV_CURRENT) == EV_NONE)
        return -1;
    int fd = open(path, O_RDONLY);
    if (fd < 0)
        return -1;
    Elf *e = elf_begin(fd, ELF_C_READ, NULL);
    Elf_Scn *scn = NULL;
    while (e && (scn = elf_nextscn(e, scn)) != NULL) {
        GElf_Shdr sh;
        if (!gelf_getshdr(scn, &sh) || sh.sh_type != SHT_SYMTAB)
            continue;
        Elf_Data *d = elf_getdata(scn, NULL);
        size_t n = sh.sh_entsize ? sh.sh_size / sh.sh_entsize : 0;
        syms = calloc(n ? n : 1, sizeof(*syms));
        for (size_t i = 0; d && i < n; i++) {
            GElf_Sym s;
            if (!gelf_getsym(d, (int)i, &s))
                continue;
            const char *nm = elf_strptr(e, sh.sh_link, s.st_name);
            if (!nm || !*nm)
                continue;
            syms[nsyms].name = strdup(nm);
            syms[nsyms].value = (uint32_t)s.st_value;
            syms[nsyms].size = (uint32_t)s.st_size;
            nsyms++;
        }
    }
    if (e)
        elf_end(e);
    close(fd);
    return 0;
}

static const sym_t *find_sym(const char *name)
{
    for (size_t i = 0; i < nsyms; i++)
        if (strcmp(syms[i].name, name) == 0)
            return &syms[i];
    return NULL;
}

/* "fc", "fc+12", "0x428" -> SRAM address (data space index); -1 when unknown. */
static long resolve_addr(const char *s)
{
    char buf[128];
    snprintf(buf, sizeof buf, "%s", s);
    long off = 0;
    char *plus = strchr(buf, '+');
    if (plus) {
        *plus = 0;
        off = strtol(plus + 1, NULL, 0);
    }
    char *end;
    long a = strtol(buf, &end, 0);
    if (*end) {
        const sym_t *sy = find_sym(buf);
        if (!sy)
            return -1;
        a = (long)(sy->value >= SRAM_BASE ? sy->value - SRAM_BASE : sy->value);
    }
    a += off;
    return (a >= 0 && a <= RAMEND) ? a : -1;
}

/* ---- ESC capture ------------------------------------------------------------------------------ */
typedef struct {
    int level;
    uint64_t rise, last_rise;
    uint64_t width, period; /* cycles, last complete */
    /* window since the last esc_stats */
    uint32_t n;
    uint64_t wmin, wmax, pmin, pmax;
} esc_t;
static esc_t esc[NESC];

/* ---- loop timing ------------------------------------------------------------------------------ */
static struct {
    bool loop_seen;        /* the firmware has slept once: it is in hal_tick_wait */
    bool tick_pending;     /* a frame started and the CPU has not gone back to sleep yet */
    uint64_t frame_start;  /* cycle of the last M1 rising edge = Timer3 wrap */
    uint64_t tick_start;
    uint64_t frame_idle;   /* cycles asleep since frame_start */
    /* per tick: frame start -> CPU asleep again (the loop's latency, ISRs included) */
    uint64_t ticks, tick_sum, tick_max, tick_last, overruns;
    /* per frame: cycles awake of the 64000 (everything the CPU did: loop + all ISRs) */
    uint64_t frames, awake_sum, awake_max;
} lt;

static void timing_reset(void)
{
    lt.ticks = lt.tick_sum = lt.tick_max = lt.overruns = 0;
    lt.frames = lt.awake_sum = lt.awake_max = 0;
}

static void frame_edge(uint64_t now)
{
    if (lt.loop_seen && lt.frame_start) {
        uint64_t len = now - lt.frame_start;
        uint64_t awake = len > lt.frame_idle ? len - lt.frame_idle : 0;
        lt.frames++;
        lt.awake_sum += awake;
        if (awake > lt.awake_max)
            lt.awake_max = awake;
    }
    lt.frame_start = now;
    lt.frame_idle = 0;
    if (lt.loop_seen) {
        if (lt.tick_pending)
            lt.overruns++; /* the previous tick is still running: it keeps its start */
        else
            lt.tick_start = now;
        lt.tick_pending = true;
    }
}

static void esc_notify(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    esc_t *e = &esc[(intptr_t)param];
    int v = value ? 1 : 0;
    if (v == e->level)
        return;
    e->level = v;
    uint64_t now = avr->cycle;
    if (v) {
        if (e->rise) {
            e->period = now - e->rise;
            if (e->n) {
                if (e->period < e->pmin)
                    e->pmin = e->period;
                if (e->period > e->pmax)
                    e->pmax = e->period;
            }
        }
        e->last_rise = e->rise;
        e->rise = now;
        if ((intptr_t)param == 0)
            frame_edge(now);
    } else if (e->rise) {
        e->width = now - e->rise;
        if (e->n == 0 || e->width < e->wmin)
            e->wmin = e->width;
        if (e->n == 0 || e->width > e->wmax)
            e->wmax = e->width;
        if (e->n == 0) {
            e->pmin = UINT64_MAX;
            e->pmax = 0;
        }
        e->n++;
    }
}

/* ---- RC pulse generator ----------------------------------------------------------------------- */
static struct {
    uint32_t width_us[NRC]; /* 0 = channel silent (held low) */
    uint32_t period_us;
    int level[NRC];
    avr_irq_t *pin[NRC];
} rc = { { 0, 0, 0, 0, 0 }, 20000, { 0 }, { 0 } }; /* silent until "rc" */

enum { RC_SLOT_US = 2500 };

static avr_cycle_count_t rc_timer(avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)a;
    int ch = (int)(intptr_t)param;
    uint64_t period = (uint64_t)rc.period_us * CYCLES_PER_US;
    if (rc.level[ch]) {
        /* fall, then wait for this channel's slot in the next frame */
        uint64_t w = (uint64_t)rc.width_us[ch] * CYCLES_PER_US;
        rc.level[ch] = 0;
        avr_raise_irq(rc.pin[ch], 0);
        return when + (period > w ? period - w : 1);
    }
    if (rc.width_us[ch] == 0)
        return when + period; /* silent: look again next frame */
    rc.level[ch] = 1;
    avr_raise_irq(rc.pin[ch], 1);
    return when + (uint64_t)rc.width_us[ch] * CYCLES_PER_US;
}

/* ---- UART0 bridge ----------------------------------------------------------------------------- */
static uint8_t tx_buf[1 << 16]; /* firmware -> host, until the next uart_tx */
static size_t tx_len;
static uint64_t tx_total, tx_lost;
static uint8_t rx_q[1 << 16]; /* host -> firmware, paced */
static size_t rx_head, rx_tail;
static bool rx_timer_on;
static avr_irq_t *uart_in;
/* 10 bits at the firmware's 117647 baud (UBRR 16, U2X): 8 * 17 * 10 cycles. */
#define UART_BYTE_CYCLES (8u * 17u * 10u)

static void uart_out(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    tx_total++;
    if (tx_len < sizeof tx_buf)
        tx_buf[tx_len++] = (uint8_t)value;
    else
        tx_lost++;
}

static avr_cycle_count_t uart_rx_timer(avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)a;
    (void)param;
    if (rx_tail == rx_head) {
        rx_timer_on = false;
        return 0;
    }
    avr_raise_irq(uart_in, rx_q[rx_tail]);
    rx_tail = (rx_tail + 1) % sizeof rx_q;
    return when + UART_BYTE_CYCLES;
}

/* ---- TWI slave glue onto vbus ----------------------------------------------------------------- */
static avr_irq_t *twi_in;
static uint64_t twi_step_start; /* cycle of the last byte/address put on the bus */
static bool twi_trace;
static uint8_t twi_addr; /* 7-bit address of the selected device, 0 = none */
static bool twi_first;
static uint64_t twi_bytes;

static void twi_out(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    avr_twi_msg_irq_t v;
    v.u.v = value;
    if (twi_trace)
        fprintf(stderr, "twi %llu msg %02x addr %02x data %02x\n", (unsigned long long)avr->cycle,
                v.u.twi.msg, v.u.twi.addr, v.u.twi.data);
    twi_step_start = avr->cycle;
    if (v.u.twi.msg & TWI_COND_STOP)
        twi_addr = 0;
    if (v.u.twi.msg & TWI_COND_START) {
        /* addresses arrive as 8-bit: 0xD0/0xD1 for 0x68 */
        uint8_t a7 = (uint8_t)(v.u.twi.addr >> 1);
        twi_addr = 0;
        if (vbus_start(a7)) {
            /* a repeated start keeps the device's register pointer; only a new write moves it */
            twi_addr = a7;
            twi_first = true;
            avr_raise_irq(twi_in, avr_twi_irq_msg(TWI_COND_ACK, v.u.twi.addr, 1));
        }
    }
    if (!twi_addr)
        return;
    if (v.u.twi.msg & TWI_COND_WRITE) {
        bool ok = vbus_byte_write(twi_addr, v.u.twi.data, twi_first);
        twi_first = false;
        twi_bytes++;
        avr_raise_irq(twi_in, avr_twi_irq_msg(TWI_COND_ACK, v.u.twi.addr, ok ? 1 : 0));
    }
    if (v.u.twi.msg & TWI_COND_READ) {
        uint8_t b = vbus_byte_read(twi_addr);
        twi_bytes++;
        avr_raise_irq(twi_in, avr_twi_irq_msg(TWI_COND_READ, v.u.twi.addr, b));
    }
}

/* Bus timing. simavr 1.6 ends a TWI byte after 9 "TWI cycles" of 1 us each (and SLA+W at once),
 * where real 400 kHz needs 9 SCL periods = 22.5 us. So the harness holds the TWI interrupt back
 * until the real bus time has passed: when simavr sets a status it clears TWIE for a moment (the
 * interrupt then stays un-pended; TWINT is still set), and a cycle timer restores TWIE and raises
 * the interrupt at the real end of the step. The firmware's TWI is interrupt-driven, so it sees
 * real timing. --twi-fast turns this off. */
static bool twi_fast;
static avr_twi_t *twi_mod;
static bool twi_held;
#define TWI_BYTE_CYCLES (9u * 40u) /* 9 SCL periods at 400 kHz: 16 MHz / (16 + 2 * 12) = 40 */
#define TWI_START_CYCLES 40u

static avr_cycle_count_t twi_release(avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)when;
    (void)param;
    twi_held = false;
    avr_regbit_set(a, twi_mod->twi.enable);
    avr_raise_interrupt(a, &twi_mod->twi);
    return 0;
}

static void twi_status(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    if (twi_trace)
        fprintf(stderr, "twi %llu status %02x\n", (unsigned long long)avr->cycle, value);
    if (twi_fast || !twi_mod || value == 0xF8 || !avr_regbit_get(avr, twi_mod->twi.enable))
        return;
    bool start = value == 0x08 || value == 0x10;
    uint64_t due = start ? avr->cycle + TWI_START_CYCLES : twi_step_start + TWI_BYTE_CYCLES;
    if (due <= avr->cycle)
        return;
    avr_regbit_clear(avr, twi_mod->twi.enable);
    twi_held = true;
    avr_cycle_timer_register(avr, due - avr->cycle, twi_release, NULL);
}

static avr_twi_t *find_twi(void)
{
    for (avr_io_t *io = avr->io_port; io; io = io->next)
        if (io->kind && strcmp(io->kind, "twi") == 0)
            return (avr_twi_t *)io; /* avr_io_t is the first member of avr_twi_t */
    return NULL;
}

/* ---- run loop --------------------------------------------------------------------------------- */
/* Profile: cycles spent per flash word while enabled (awake time only), reported per function. */
static uint64_t *prof;
static bool prof_on;

static uint16_t sp_min = 0xFFFF;
static uint64_t resets;
static bool at_reset = true;
static uint64_t instr;

static void sleep_noop(avr_t *a, avr_cycle_count_t howlong)
{
    (void)a;
    (void)howlong; /* no wall-clock sleeping: run as fast as the host allows */
}

static uint16_t read_sp(void)
{
    return (uint16_t)(avr->data[0x5D] | (avr->data[0x5E] << 8));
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

static int run_cycles(uint64_t n)
{
    uint64_t end = avr->cycle + n;
    if (n)
        avr_cycle_timer_register(avr, n > 1 ? n - 1 : n, run_end_timer, NULL);
    while (avr->cycle < end) {
        int before = avr->state;
        uint64_t c0 = avr->cycle;
        avr_flashaddr_t pc0 = avr->pc;
        int st = avr_run(avr);
        instr++;
        if (prof_on && before != cpu_Sleeping && pc0 < avr->flashend)
            prof[pc0 >> 1] += (avr->state == cpu_Sleeping) ? 1 : avr->cycle - c0;
        if (avr->state == cpu_Sleeping || before == cpu_Sleeping) {
            /* The call that executes SLEEP also skips the sleeping time up to the next timer:
             * only the SLEEP instruction's own cycle is busy. A call that starts asleep is idle
             * up to the wake-up. */
            uint64_t idle_from = before == cpu_Sleeping ? c0 : c0 + 1;
            if (avr->cycle > idle_from)
                lt.frame_idle += avr->cycle - idle_from;
        }
        if (avr->state == cpu_Sleeping && before != cpu_Sleeping) {
            if (!lt.loop_seen) {
                lt.loop_seen = true;
            } else if (lt.tick_pending) {
                uint64_t d = c0 + 1 - lt.tick_start;
                lt.ticks++;
                lt.tick_sum += d;
                lt.tick_last = d;
                if (d > lt.tick_max)
                    lt.tick_max = d;
            }
            lt.tick_pending = false;
        }
        uint16_t sp = read_sp();
        if (sp < sp_min && sp > 0x200)
            sp_min = sp;
        if (avr->pc == 0) {
            if (!at_reset)
                resets++;
            at_reset = true;
        } else {
            at_reset = false;
        }
        if (st == cpu_Done || st == cpu_Crashed)
            return st;
    }
    return avr->state;
}

static const char *state_name(int st)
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
static long stack_paint_used(void)
{
    const sym_t *hs = find_sym("__heap_start");
    if (!hs)
        return -1;
    uint32_t a = hs->value - SRAM_BASE;
    while (a <= RAMEND && avr->data[a] == STACK_PAINT)
        a++;
    return (long)(RAMEND + 1 - a);
}

/* ---- protocol --------------------------------------------------------------------------------- */
static void reply(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vfprintf(stdout, fmt, ap);
    va_end(ap);
    fputc('\n', stdout);
    fflush(stdout);
}

static double us(uint64_t cycles)
{
    return (double)cycles / CYCLES_PER_US;
}

static int hexval(int c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* parses hex ("a1b2..", "-" = empty) into out; returns the byte count or -1 */
static long parse_hex(const char *s, uint8_t *out, size_t max)
{
    size_t n = 0;
    if (!s || strcmp(s, "-") == 0)
        return 0;
    while (s[0] && s[1] && n < max) {
        int h = hexval(s[0]), l = hexval(s[1]);
        if (h < 0 || l < 0)
            return -1;
        out[n++] = (uint8_t)(h << 4 | l);
        s += 2;
    }
    return *s ? -1 : (long)n;
}

static void reply_hex(const uint8_t *b, size_t n)
{
    fputs("ok ", stdout);
    if (n == 0)
        fputc('-', stdout);
    for (size_t i = 0; i < n; i++)
        fprintf(stdout, "%02x", b[i]);
    fputc('\n', stdout);
    fflush(stdout);
}

static void cmd_stats(void)
{
    long paint = stack_paint_used();
    reply("ok cycle=%llu instr=%llu state=%s pc=0x%x resets=%llu sp_min=0x%x stack_sp=%u "
          "stack_paint=%ld ticks=%llu tick_max=%llu tick_mean=%.1f tick_last=%llu overruns=%llu "
          "frames=%llu awake_max=%llu awake_mean=%.1f budget=%u uart_tx=%llu twi_bytes=%llu",
          (unsigned long long)avr->cycle, (unsigned long long)instr, state_name(avr->state),
          avr->pc, (unsigned long long)resets, sp_min, (unsigned)(RAMEND - sp_min), paint,
          (unsigned long long)lt.ticks, (unsigned long long)lt.tick_max,
          lt.ticks ? (double)lt.tick_sum / (double)lt.ticks : 0.0,
          (unsigned long long)lt.tick_last, (unsigned long long)lt.overruns,
          (unsigned long long)lt.frames, (unsigned long long)lt.awake_max,
          lt.frames ? (double)lt.awake_sum / (double)lt.frames : 0.0, FRAME_CYCLES,
          (unsigned long long)tx_total, (unsigned long long)twi_bytes);
}

static int handle(char *line)
{
    char *argv[16];
    int argc = 0;
    for (char *t = strtok(line, " \t\r\n"); t && argc < 16; t = strtok(NULL, " \t\r\n"))
        argv[argc++] = t;
    if (argc == 0 || argv[0][0] == '#')
        return 1;
    const char *c = argv[0];

    if (!strcmp(c, "run") || !strcmp(c, "run_us")) {
        if (argc < 2)
            return reply("err usage: %s N", c), 1;
        uint64_t n = strtoull(argv[1], NULL, 0);
        if (!strcmp(c, "run_us"))
            n *= CYCLES_PER_US;
        int st = run_cycles(n);
        reply("ok %llu %s", (unsigned long long)avr->cycle, state_name(st));
    } else if (!strcmp(c, "cycle")) {
        reply("ok %llu", (unsigned long long)avr->cycle);
    } else if (!strcmp(c, "rc")) {
        for (int i = 0; i < NRC && i + 1 < argc; i++)
            rc.width_us[i] = (uint32_t)strtoul(argv[i + 1], NULL, 0);
        reply("ok");
    } else if (!strcmp(c, "rc_period")) {
        if (argc < 2 || strtoul(argv[1], NULL, 0) < NRC * RC_SLOT_US)
            return reply("err period must be >= %u us", NRC * RC_SLOT_US), 1;
        rc.period_us = (uint32_t)strtoul(argv[1], NULL, 0);
        reply("ok");
    } else if (!strcmp(c, "adc")) {
        if (argc < 2)
            return reply("err usage: adc mV"), 1;
        avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0),
                      (uint32_t)strtoul(argv[1], NULL, 0));
        reply("ok");
    } else if (!strcmp(c, "esc")) {
        reply("ok %.4f %.4f %.4f %.4f %.4f %.4f %.4f %.4f", us(esc[0].width), us(esc[1].width),
              us(esc[2].width), us(esc[3].width), us(esc[0].period), us(esc[1].period),
              us(esc[2].period), us(esc[3].period));
    } else if (!strcmp(c, "esc_stats")) {
        char out[512];
        int k = snprintf(out, sizeof out, "ok");
        for (int i = 0; i < NESC; i++) {
            esc_t *e = &esc[i];
            bool p = e->n > 1 && e->pmin != UINT64_MAX;
            k += snprintf(out + k, sizeof out - (size_t)k, " %u %.4f %.4f %.4f %.4f", e->n,
                          e->n ? us(e->wmin) : 0.0, e->n ? us(e->wmax) : 0.0,
                          p ? us(e->pmin) : 0.0, p ? us(e->pmax) : 0.0);
            e->n = 0;
        }
        reply("%s", out);
    } else if (!strcmp(c, "uart_rx")) {
        static uint8_t b[8192];
        long n = parse_hex(argc > 1 ? argv[1] : NULL, b, sizeof b);
        if (n < 0)
            return reply("err bad hex"), 1;
        for (long i = 0; i < n; i++) {
            size_t next = (rx_head + 1) % sizeof rx_q;
            if (next == rx_tail)
                return reply("err host->firmware queue full"), 1;
            rx_q[rx_head] = b[i];
            rx_head = next;
        }
        if (n > 0 && !rx_timer_on) {
            rx_timer_on = true;
            avr_cycle_timer_register(avr, UART_BYTE_CYCLES, uart_rx_timer, NULL);
        }
        reply("ok %zu", (rx_head + sizeof rx_q - rx_tail) % sizeof rx_q);
    } else if (!strcmp(c, "uart_tx")) {
        reply_hex(tx_buf, tx_len);
        tx_len = 0;
    } else if (!strcmp(c, "sym")) {
        const sym_t *s = argc > 1 ? find_sym(argv[1]) : NULL;
        if (!s)
            return reply("err no symbol"), 1;
        uint32_t a = s->value >= SRAM_BASE ? s->value - SRAM_BASE : s->value;
        reply("ok %u %u %s", a, s->size, s->value >= SRAM_BASE ? "data" : "flash");
    } else if (!strcmp(c, "peek")) {
        long a = argc > 2 ? resolve_addr(argv[1]) : -1;
        long n = argc > 2 ? strtol(argv[2], NULL, 0) : 0;
        if (a < 0 || n < 0 || a + n > RAMEND + 1)
            return reply("err bad address or length"), 1;
        reply_hex(avr->data + a, (size_t)n);
    } else if (!strcmp(c, "poke")) {
        uint8_t b[256];
        long a = argc > 2 ? resolve_addr(argv[1]) : -1;
        long n = argc > 2 ? parse_hex(argv[2], b, sizeof b) : -1;
        if (a < 0 || n < 0 || a + n > RAMEND + 1)
            return reply("err bad address or data"), 1;
        memcpy(avr->data + a, b, (size_t)n);
        reply("ok");
    } else if (!strcmp(c, "eeprom_get") || !strcmp(c, "eeprom_set")) {
        /* The image's EEPROM, to carry it across a "firmware update" (a new harness with
         * another ELF): eeprom_get OFF LEN -> hex; eeprom_set OFF HEX. */
        static uint8_t b[4096];
        bool set = c[7] == 's';
        long off = argc > 2 ? strtol(argv[1], NULL, 0) : -1;
        long n = argc > 2 ? (set ? parse_hex(argv[2], b, sizeof b) : strtol(argv[2], NULL, 0)) : -1;
        if (off < 0 || n <= 0 || off + n > (long)sizeof b)
            return reply("err usage: eeprom_get OFF LEN | eeprom_set OFF HEX"), 1;
        avr_eeprom_desc_t d = {.ee = b, .offset = (uint16_t)off, .size = (uint32_t)n};
        /* simavr 1.6 answers -1 even when it did the copy: the result is not checked (the
         * client reads back what it set). */
        (void)avr_ioctl(avr, set ? AVR_IOCTL_EEPROM_SET : AVR_IOCTL_EEPROM_GET, &d);
        if (set)
            reply("ok");
        else
            reply_hex(b, (size_t)n);
    } else if (!strcmp(c, "i2c_dev")) {
        if (argc < 3)
            return reply("err usage: i2c_dev addr7 0|1"), 1;
        vbus_device_t *d = vbus_device((uint8_t)strtoul(argv[1], NULL, 0));
        if (!d)
            return reply("err bus full"), 1;
        d->present = strtoul(argv[2], NULL, 0) != 0;
        reply("ok");
    } else if (!strcmp(c, "i2c_wire")) {
        /* gating and clear-on-read, as vbus.h describes them (the AK8963 behind the MPU9250) */
        if (argc < 8)
            return reply("err usage: i2c_wire addr7 gate_addr gate_reg gate_mask clr_trigger "
                         "clr_reg clr_mask"), 1;
        vbus_device_t *d = vbus_device((uint8_t)strtoul(argv[1], NULL, 0));
        if (!d)
            return reply("err bus full"), 1;
        d->gate_addr = (uint8_t)strtoul(argv[2], NULL, 0);
        d->gate_reg = (uint8_t)strtoul(argv[3], NULL, 0);
        d->gate_mask = (uint8_t)strtoul(argv[4], NULL, 0);
        d->clear_trigger = (uint8_t)strtoul(argv[5], NULL, 0);
        d->clear_reg = (uint8_t)strtoul(argv[6], NULL, 0);
        d->clear_mask = (uint8_t)strtoul(argv[7], NULL, 0);
        reply("ok");
    } else if (!strcmp(c, "i2c_noise")) {
        /* a register whose bit 0 flips after each read: a still sensor still has noise */
        if (argc < 3)
            return reply("err usage: i2c_noise addr7 reg (0 = off)"), 1;
        vbus_device_t *d = vbus_device((uint8_t)strtoul(argv[1], NULL, 0));
        if (!d)
            return reply("err bus full"), 1;
        d->noise_reg = (uint8_t)strtoul(argv[2], NULL, 0);
        reply("ok");
    } else if (!strcmp(c, "i2c_set") || !strcmp(c, "i2c_get")) {
        if (argc < 4)
            return reply("err usage: %s addr7 reg hex|len", c), 1;
        vbus_device_t *d = vbus_device((uint8_t)strtoul(argv[1], NULL, 0));
        unsigned reg = (unsigned)strtoul(argv[2], NULL, 0);
        if (!d || reg > 255)
            return reply("err bad device or register"), 1;
        if (!strcmp(c, "i2c_set")) {
            uint8_t b[256];
            long n = parse_hex(argv[3], b, sizeof b);
            if (n < 0 || reg + (unsigned long)n > 256)
                return reply("err bad data"), 1;
            memcpy(d->regs + reg, b, (size_t)n);
            reply("ok");
        } else {
            unsigned long n = strtoul(argv[3], NULL, 0);
            if (reg + n > 256)
                return reply("err bad length"), 1;
            reply_hex(d->regs + reg, n);
        }
    } else if (!strcmp(c, "profile")) {
        if (argc < 2)
            return reply("err usage: profile on|off|clear|top N"), 1;
        if (!prof)
            prof = calloc(avr->flashend / 2 + 1, sizeof *prof);
        if (!strcmp(argv[1], "on") || !strcmp(argv[1], "off")) {
            prof_on = argv[1][1] == 'n';
        } else if (!strcmp(argv[1], "clear")) {
            memset(prof, 0, (avr->flashend / 2 + 1) * sizeof *prof);
        } else if (!strcmp(argv[1], "top")) {
            /* cycles per function symbol (flash symbols with a size), largest first */
            size_t n = argc > 2 ? strtoul(argv[2], NULL, 0) : 10;
            uint64_t *acc = calloc(nsyms ? nsyms : 1, sizeof *acc);
            uint64_t total = 0;
            for (uint32_t w = 0; w <= avr->flashend / 2; w++) {
                if (!prof[w])
                    continue;
                total += prof[w];
                for (size_t i = 0; i < nsyms; i++)
                    if (syms[i].size && syms[i].value < SRAM_BASE && 2 * w >= syms[i].value &&
                        2 * w < syms[i].value + syms[i].size) {
                        acc[i] += prof[w];
                        break;
                    }
            }
            char out[4096];
            int k = snprintf(out, sizeof out, "ok total=%llu", (unsigned long long)total);
            for (size_t r = 0; r < n; r++) {
                size_t best = nsyms;
                for (size_t i = 0; i < nsyms; i++)
                    if (acc[i] && (best == nsyms || acc[i] > acc[best]))
                        best = i;
                if (best == nsyms || k > (int)sizeof out - 100)
                    break;
                k += snprintf(out + k, sizeof out - (size_t)k, " %s=%llu", syms[best].name,
                              (unsigned long long)acc[best]);
                acc[best] = 0;
            }
            free(acc);
            reply("%s", out);
            return 1;
        } else {
            return reply("err usage: profile on|off|clear|top N"), 1;
        }
        reply("ok");
    } else if (!strcmp(c, "stats")) {
        cmd_stats();
    } else if (!strcmp(c, "stats_reset")) {
        timing_reset();
        reply("ok");
    } else if (!strcmp(c, "quit")) {
        reply("ok bye");
        return 0;
    } else {
        reply("err unknown command %s", c);
    }
    return 1;
}

static void log_stderr(avr_t *a, const int level, const char *fmt, va_list ap)
{
    (void)a;
    if (level <= LOG_WARNING)
        vfprintf(stderr, fmt, ap);
}

int main(int argc, char **argv)
{
    const char *elf = NULL;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--twi-fast"))
            twi_fast = true;
        else if (argv[i][0] != '-' && !elf)
            elf = argv[i];
        else
            elf = NULL, i = argc;
    }
    if (!elf) {
        fprintf(stderr, "usage: %s [--twi-fast] firmware.elf < commands\n"
                        "(protocol: sim_hil/README.md)\n", argv[0]);
        return 2;
    }
    avr_global_logger_set(log_stderr);

    static elf_firmware_t fw; /* must start zeroed */
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(elf, &fw) != 0) {
        fprintf(stderr, "megafc_hil: cannot read %s\n", elf);
        return 1;
    }
    if (load_symbols(elf) != 0)
        fprintf(stderr, "megafc_hil: no symbols in %s\n", elf);
    if (!fw.mmcu[0])
        snprintf(fw.mmcu, sizeof fw.mmcu, "atmega2560");
    if (!fw.frequency)
        fw.frequency = F_CPU_HZ;
    if (!fw.vcc)
        fw.vcc = fw.avcc = fw.aref = 5000;
    avr = avr_make_mcu_by_name(fw.mmcu);
    if (!avr) {
        fprintf(stderr, "megafc_hil: unknown mcu %s\n", fw.mmcu);
        return 1;
    }
    avr_init(avr);
    avr_load_firmware(avr, &fw);
    avr->log = LOG_WARNING;
    avr->sleep = sleep_noop;

    uint32_t flags = 0;
    avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~(uint32_t)(AVR_UART_FLAG_POLL_SLEEP | AVR_UART_FLAG_STDIO);
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                            uart_out, NULL);
    uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);

    static const char esc_port[NESC] = { 'E', 'E', 'E', 'H' };
    static const int esc_pin[NESC] = { 3, 4, 5, 3 };
    for (intptr_t i = 0; i < NESC; i++)
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(esc_port[i]),
                                              esc_pin[i]),
                                esc_notify, (void *)i);

    for (intptr_t i = 0; i < NRC; i++) {
        rc.pin[i] = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), (int)i);
        avr_raise_irq(rc.pin[i], 0);
        /* channel i owns the 2.5 ms slot i of each frame; start after 1 ms of boot */
        avr_cycle_timer_register(avr, (uint64_t)(1000 + RC_SLOT_US * i) * CYCLES_PER_US,
                                 rc_timer, (void *)i);
    }

    vbus_reset();
    twi_in = avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_INPUT);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_OUTPUT), twi_out,
                            NULL);

    twi_trace = getenv("MEGAFC_HIL_TRACE_TWI") != NULL;
    twi_mod = find_twi();
    if (!twi_mod)
        fprintf(stderr, "megafc_hil: no TWI module found, bus timing is simavr's own\n");
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_STATUS),
                            twi_status, NULL);

    /* a battery that reads plausibly by default: 11.1 V through the 10k/4.3k divider */
    avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0), 3340);

    reply("ready %s %u", fw.mmcu, fw.frequency);
    char line[1 << 15];
    while (fgets(line, sizeof line, stdin)) {
        if (!handle(line))
            break;
    }
    return 0;
}
