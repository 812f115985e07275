/* hil_cmd.c - the protocol (sim_hil/README.md): a table of text commands, one reply line each,
 * and the binary framing a lockstep driver switches to with `binary`: then one request frame
 * and one reply frame per loop tick carry the sensor registers, the receiver widths, the
 * battery input, serial bytes both ways, the ESC pulses and a fixed set of SRAM bytes. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "avr_eeprom.h"

#include "sim/vbus.h"
#include "hil.h"

#define OUT_CAP (1u << 17)
static char out[OUT_CAP]; /* the reply being built */
static int out_len;
static bool binary_mode;

static int reply(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(out + out_len, OUT_CAP - (size_t)out_len, fmt, ap);
    va_end(ap);
    if (n > 0)
        out_len += n < (int)(OUT_CAP - (size_t)out_len) ? n : (int)(OUT_CAP - (size_t)out_len) - 1;
    return 1;
}

static int hexval(int c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* parses hex ("a1b2..", "-" = empty) into out; returns the byte count or -1 */
static long parse_hex(const char *s, uint8_t *o, size_t max)
{
    size_t n = 0;
    if (!s || strcmp(s, "-") == 0)
        return 0;
    while (s[0] && s[1] && n < max) {
        int h = hexval(s[0]), l = hexval(s[1]);
        if (h < 0 || l < 0)
            return -1;
        o[n++] = (uint8_t)(h << 4 | l);
        s += 2;
    }
    return *s ? -1 : (long)n;
}

static int reply_hex(const uint8_t *b, size_t n)
{
    reply("ok ");
    if (n == 0)
        reply("-");
    for (size_t i = 0; i < n && out_len + 3 < (int)OUT_CAP; i++)
        out_len += snprintf(out + out_len, 3, "%02x", b[i]);
    return 1;
}

static double us(uint64_t cycles)
{
    return (double)cycles / HIL_CYCLES_PER_US;
}

static unsigned long num(const char *s)
{
    return strtoul(s, NULL, 0);
}

/* ---- watch list: SRAM bytes returned with every binary tick ---------------------------------- */
enum { WATCH_MAX = 32 };
static struct {
    uint16_t addr, len;
} watch[WATCH_MAX];
static int nwatch;

/* ---- commands --------------------------------------------------------------------------------- */
typedef int (*cmd_fn)(int argc, char **argv);

static int c_run(int argc, char **argv)
{
    if (argc < 2)
        return reply("err usage: %s N", argv[0]);
    uint64_t n = strtoull(argv[1], NULL, 0);
    if (!strcmp(argv[0], "run_us"))
        n *= HIL_CYCLES_PER_US;
    int st = hil_run_cycles(n);
    return reply("ok %llu %s", (unsigned long long)hil_avr->cycle, hil_state_name(st));
}

static int c_cycle(int argc, char **argv)
{
    (void)argc, (void)argv;
    return reply("ok %llu", (unsigned long long)hil_avr->cycle);
}

static int c_rc(int argc, char **argv)
{
    for (int i = 0; i < HIL_NRC && i + 1 < argc; i++)
        hil_rc_set((unsigned)i, (uint32_t)num(argv[i + 1]));
    return reply("ok");
}

static int c_rc_period(int argc, char **argv)
{
    if (argc < 2 || hil_rc_period((uint32_t)num(argv[1])) != 0)
        return reply("err period must be >= %u us", HIL_NRC * 2500u);
    return reply("ok");
}

static int c_adc(int argc, char **argv)
{
    if (argc < 2)
        return reply("err usage: adc mV");
    hil_adc_set((uint32_t)num(argv[1]));
    return reply("ok");
}

static int c_esc(int argc, char **argv)
{
    (void)argc, (void)argv;
    const hil_esc_t *e = hil_esc;
    return reply("ok %.4f %.4f %.4f %.4f %.4f %.4f %.4f %.4f", us(e[0].width), us(e[1].width),
                 us(e[2].width), us(e[3].width), us(e[0].period), us(e[1].period),
                 us(e[2].period), us(e[3].period));
}

static int c_esc_stats(int argc, char **argv)
{
    (void)argc, (void)argv;
    reply("ok");
    for (int i = 0; i < HIL_NESC; i++) {
        hil_esc_t *e = &hil_esc[i];
        bool p = e->n > 1 && e->pmin != UINT64_MAX;
        reply(" %u %.4f %.4f %.4f %.4f", e->n, e->n ? us(e->wmin) : 0.0, e->n ? us(e->wmax) : 0.0,
              p ? us(e->pmin) : 0.0, p ? us(e->pmax) : 0.0);
        e->n = 0;
    }
    return 1;
}

static int c_uart_rx(int argc, char **argv)
{
    static uint8_t b[1 << 15];
    long n = parse_hex(argc > 1 ? argv[1] : NULL, b, sizeof b);
    if (n < 0)
        return reply("err bad hex");
    long q = hil_uart_rx(b, (size_t)n);
    if (q < 0)
        return reply("err host->firmware queue full");
    return reply("ok %ld", q);
}

static int c_uart_tx(int argc, char **argv)
{
    (void)argc, (void)argv;
    static uint8_t b[1 << 15];
    return reply_hex(b, hil_uart_tx_take(b, sizeof b));
}

static int c_sym(int argc, char **argv)
{
    const hil_sym_t *s = argc > 1 ? hil_sym_find(argv[1]) : NULL;
    if (!s)
        return reply("err no symbol");
    uint32_t a = s->value >= HIL_SRAM_BASE ? s->value - HIL_SRAM_BASE : s->value;
    return reply("ok %u %u %s", a, s->size, s->value >= HIL_SRAM_BASE ? "data" : "flash");
}

static int c_peek(int argc, char **argv)
{
    long a = argc > 2 ? hil_resolve_addr(argv[1]) : -1;
    long n = argc > 2 ? strtol(argv[2], NULL, 0) : 0;
    if (a < 0 || n < 0 || a + n > (long)HIL_RAMEND + 1)
        return reply("err bad address or length");
    return reply_hex(hil_avr->data + a, (size_t)n);
}

static int c_poke(int argc, char **argv)
{
    uint8_t b[256];
    long a = argc > 2 ? hil_resolve_addr(argv[1]) : -1;
    long n = argc > 2 ? parse_hex(argv[2], b, sizeof b) : -1;
    if (a < 0 || n < 0 || a + n > (long)HIL_RAMEND + 1)
        return reply("err bad address or data");
    memcpy(hil_avr->data + a, b, (size_t)n);
    return reply("ok");
}

static int c_eeprom(int argc, char **argv)
{
    /* The image's EEPROM, to carry it across a "firmware update" (a new harness with another
     * ELF): eeprom_get OFF LEN -> hex; eeprom_set OFF HEX. */
    static uint8_t b[4096];
    bool set = argv[0][7] == 's';
    long off = argc > 2 ? strtol(argv[1], NULL, 0) : -1;
    long n = argc > 2 ? (set ? parse_hex(argv[2], b, sizeof b) : strtol(argv[2], NULL, 0)) : -1;
    if (off < 0 || n <= 0 || off + n > (long)sizeof b)
        return reply("err usage: eeprom_get OFF LEN | eeprom_set OFF HEX");
    avr_eeprom_desc_t d = { .ee = b, .offset = (uint16_t)off, .size = (uint32_t)n };
    /* simavr 1.6 answers -1 even when it did the copy: the result is not checked (the client
     * reads back what it set). */
    (void)avr_ioctl(hil_avr, set ? AVR_IOCTL_EEPROM_SET : AVR_IOCTL_EEPROM_GET, &d);
    if (set)
        return reply("ok");
    return reply_hex(b, (size_t)n);
}

static int c_i2c_dev(int argc, char **argv)
{
    if (argc < 3)
        return reply("err usage: i2c_dev addr7 0|1");
    vbus_device_t *d = vbus_device((uint8_t)num(argv[1]));
    if (!d)
        return reply("err bus full");
    d->present = num(argv[2]) != 0;
    return reply("ok");
}

static int c_i2c_wire(int argc, char **argv)
{
    /* gating and clear-on-read, as vbus.h describes them (the AK8963 behind the MPU9250) */
    if (argc < 8)
        return reply("err usage: i2c_wire addr7 gate_addr gate_reg gate_mask clr_trigger "
                     "clr_reg clr_mask");
    vbus_device_t *d = vbus_device((uint8_t)num(argv[1]));
    if (!d)
        return reply("err bus full");
    d->gate_addr = (uint8_t)num(argv[2]);
    d->gate_reg = (uint8_t)num(argv[3]);
    d->gate_mask = (uint8_t)num(argv[4]);
    d->clear_trigger = (uint8_t)num(argv[5]);
    d->clear_reg = (uint8_t)num(argv[6]);
    d->clear_mask = (uint8_t)num(argv[7]);
    return reply("ok");
}

static int c_i2c_noise(int argc, char **argv)
{
    /* a register whose bit 0 flips after each read: a still sensor still has noise */
    if (argc < 3)
        return reply("err usage: i2c_noise addr7 reg (0 = off)");
    vbus_device_t *d = vbus_device((uint8_t)num(argv[1]));
    if (!d)
        return reply("err bus full");
    d->noise_reg = (uint8_t)num(argv[2]);
    return reply("ok");
}

static int c_i2c_reg(int argc, char **argv)
{
    if (argc < 4)
        return reply("err usage: %s addr7 reg hex|len", argv[0]);
    vbus_device_t *d = vbus_device((uint8_t)num(argv[1]));
    unsigned reg = (unsigned)num(argv[2]);
    if (!d || reg > 255)
        return reply("err bad device or register");
    if (!strcmp(argv[0], "i2c_set")) {
        uint8_t b[256];
        long n = parse_hex(argv[3], b, sizeof b);
        if (n < 0 || reg + (unsigned long)n > 256)
            return reply("err bad data");
        memcpy(d->regs + reg, b, (size_t)n);
        return reply("ok");
    }
    unsigned long n = num(argv[3]);
    if (reg + n > 256)
        return reply("err bad length");
    return reply_hex(d->regs + reg, n);
}

static int c_profile(int argc, char **argv)
{
    const char *usage = "err usage: profile on|off|clear|funcs [N]|stages|dump PATH";
    if (argc < 2)
        return reply("%s", usage);
    const char *a = argv[1];
    if (!strcmp(a, "on") || !strcmp(a, "off")) {
        hil_prof_on = a[1] == 'n';
    } else if (!strcmp(a, "clear")) {
        hil_prof_clear();
    } else if (!strcmp(a, "funcs") || !strcmp(a, "top")) {
        out_len = hil_prof_funcs(out, OUT_CAP, argc > 2 ? num(argv[2]) : 0);
        return 1;
    } else if (!strcmp(a, "stages")) {
        out_len = hil_prof_stages(out, OUT_CAP);
        return 1;
    } else if (!strcmp(a, "dump") && argc > 2) {
        /* byte address and cycles of every instruction that ran: hot spots inside a function */
        return hil_prof_dump(argv[2]) ? reply("ok") : reply("err cannot write %s", argv[2]);
    } else {
        return reply("%s", usage);
    }
    return reply("ok");
}

static int c_stats(int argc, char **argv)
{
    (void)argc, (void)argv;
    const hil_timing_t *lt = &hil_lt;
    uint64_t dev = 0, periods = 0;
    for (int i = 0; i < HIL_NESC; i++) {
        if (hil_esc[i].dev_max > dev)
            dev = hil_esc[i].dev_max;
        periods += hil_esc[i].periods;
    }
    return reply("ok cycle=%llu instr=%llu state=%s pc=0x%x resets=%llu sp_min=0x%x stack_sp=%u "
                 "stack_paint=%ld ticks=%llu tick_max=%llu tick_mean=%.1f tick_last=%llu "
                 "overruns=%llu frames=%llu awake_max=%llu awake_mean=%.1f budget=%u uart_tx=%llu "
                 "twi_bytes=%llu esc_periods=%llu esc_dev_max=%llu",
                 (unsigned long long)hil_avr->cycle, (unsigned long long)hil_instr,
                 hil_state_name(hil_avr->state), hil_avr->pc, (unsigned long long)hil_resets,
                 hil_sp_min, (unsigned)(HIL_RAMEND - hil_sp_min), hil_stack_paint_used(),
                 (unsigned long long)lt->ticks, (unsigned long long)lt->tick_max,
                 lt->ticks ? (double)lt->tick_sum / (double)lt->ticks : 0.0,
                 (unsigned long long)lt->tick_last, (unsigned long long)lt->overruns,
                 (unsigned long long)lt->frames, (unsigned long long)lt->awake_max,
                 lt->frames ? (double)lt->awake_sum / (double)lt->frames : 0.0, HIL_FRAME_CYCLES,
                 (unsigned long long)hil_uart_tx_total(), (unsigned long long)hil_twi_bytes(),
                 (unsigned long long)periods, (unsigned long long)dev);
}

static int c_stats_reset(int argc, char **argv)
{
    (void)argc, (void)argv;
    hil_timing_reset();
    return reply("ok");
}

static int c_watch(int argc, char **argv)
{
    if (argc == 2 && !strcmp(argv[1], "clear")) {
        nwatch = 0;
        return reply("ok");
    }
    long a = argc > 2 ? hil_resolve_addr(argv[1]) : -1;
    long n = argc > 2 ? strtol(argv[2], NULL, 0) : 0;
    if (a < 0 || n <= 0 || a + n > (long)HIL_RAMEND + 1 || nwatch >= WATCH_MAX)
        return reply("err usage: watch ADDR LEN | watch clear (at most %d)", WATCH_MAX);
    watch[nwatch].addr = (uint16_t)a;
    watch[nwatch].len = (uint16_t)n;
    nwatch++;
    return reply("ok %d", nwatch);
}

static int c_binary(int argc, char **argv)
{
    (void)argc, (void)argv;
    binary_mode = true;
    return reply("ok binary");
}

static int c_quit(int argc, char **argv)
{
    (void)argc, (void)argv;
    reply("ok bye");
    return 0;
}

static const struct {
    const char *name;
    cmd_fn fn;
} commands[] = {
    { "run", c_run },           { "run_us", c_run },         { "cycle", c_cycle },
    { "rc", c_rc },             { "rc_period", c_rc_period }, { "adc", c_adc },
    { "esc", c_esc },           { "esc_stats", c_esc_stats }, { "uart_rx", c_uart_rx },
    { "uart_tx", c_uart_tx },   { "sym", c_sym },             { "peek", c_peek },
    { "poke", c_poke },         { "i2c_dev", c_i2c_dev },     { "i2c_wire", c_i2c_wire },
    { "eeprom_get", c_eeprom }, { "eeprom_set", c_eeprom },
    { "i2c_set", c_i2c_reg },   { "i2c_get", c_i2c_reg },     { "i2c_noise", c_i2c_noise },
    { "profile", c_profile },
    { "stats", c_stats },       { "stats_reset", c_stats_reset }, { "watch", c_watch },
    { "binary", c_binary },     { "quit", c_quit },
};

/* One text command into `out`; 0 ends the session. */
static int handle_line(char *line)
{
    char *argv[16];
    int argc = 0;
    out_len = 0;
    for (char *t = strtok(line, " \t\r\n"); t && argc < 16; t = strtok(NULL, " \t\r\n"))
        argv[argc++] = t;
    if (argc == 0 || argv[0][0] == '#')
        return -1; /* no reply */
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (!strcmp(argv[0], commands[i].name))
            return commands[i].fn(argc, argv);
    return reply("err unknown command %s", argv[0]);
}

/* ---- binary framing --------------------------------------------------------------------------- */
static uint8_t rx_frame[1 << 16];
static uint8_t tx_frame[1 << 17];

static bool read_full(void *buf, size_t n)
{
    return fread(buf, 1, n, stdin) == n;
}

static void put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}

static void put_u32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        p[i] = (uint8_t)(v >> (8 * i));
}

static void send_frame(uint8_t op, const uint8_t *payload, uint32_t len)
{
    uint8_t hdr[5] = { op };
    put_u32(hdr + 1, len);
    fwrite(hdr, 1, sizeof hdr, stdout);
    fwrite(payload, 1, len, stdout);
    fflush(stdout);
}

static uint16_t get_u16(const uint8_t *p)
{
    return (uint16_t)(p[0] | p[1] << 8);
}

/* Tick request: u32 cycles, u16 adc mV (0xFFFF: unchanged), u8 n + n x u16 receiver widths,
 * u8 m + m x (u8 addr7, u8 reg, u8 len, bytes) device register writes, u16 k + k serial bytes.
 * Reply: u64 cycle, u8 state, 4 x u32 ESC width, 4 x u32 ESC period (cycles), u32 last tick
 * (cycles), u32 harness overruns, u16 + watched SRAM bytes, u16 + serial bytes from the
 * firmware. Returns false for a malformed request. */
static bool tick(const uint8_t *p, uint32_t len)
{
    const uint8_t *end = p + len;
#define NEED(n)                                                                                \
    do {                                                                                       \
        if ((size_t)(end - p) < (size_t)(n))                                                   \
            return false;                                                                      \
    } while (0)
    NEED(7);
    uint32_t cycles = (uint32_t)(p[0] | p[1] << 8 | p[2] << 16 | (uint32_t)p[3] << 24);
    uint16_t mv = get_u16(p + 4);
    uint8_t nrc = p[6];
    p += 7;
    NEED(2u * nrc + 1u);
    for (unsigned i = 0; i < nrc; i++)
        hil_rc_set(i, get_u16(p + 2 * i));
    p += 2u * nrc;
    uint8_t nw = *p++;
    for (unsigned i = 0; i < nw; i++) {
        NEED(3);
        uint8_t addr = p[0], reg = p[1], n = p[2];
        p += 3;
        NEED(n);
        vbus_device_t *d = vbus_device(addr);
        if (!d || reg + (unsigned)n > 256)
            return false;
        memcpy(d->regs + reg, p, n);
        p += n;
    }
    NEED(2);
    uint16_t nu = get_u16(p);
    p += 2;
    NEED(nu);
    if (mv != 0xFFFF)
        hil_adc_set(mv);
    if (nu && hil_uart_rx(p, nu) < 0)
        return false;
    int st = hil_run_cycles(cycles);

    uint8_t *o = tx_frame;
    uint64_t c = hil_avr->cycle;
    for (int i = 0; i < 8; i++)
        *o++ = (uint8_t)(c >> (8 * i));
    *o++ = (uint8_t)st;
    for (int i = 0; i < HIL_NESC; i++, o += 4)
        put_u32(o, (uint32_t)hil_esc[i].width);
    for (int i = 0; i < HIL_NESC; i++, o += 4)
        put_u32(o, (uint32_t)hil_esc[i].period);
    put_u32(o, (uint32_t)hil_lt.tick_last);
    put_u32(o + 4, (uint32_t)hil_lt.overruns);
    o += 8;
    uint8_t *wlen = o;
    o += 2;
    for (int i = 0; i < nwatch; i++) {
        memcpy(o, hil_avr->data + watch[i].addr, watch[i].len);
        o += watch[i].len;
    }
    put_u16(wlen, (uint16_t)(o - wlen - 2));
    size_t room = sizeof tx_frame - (size_t)(o - tx_frame) - 2;
    size_t n = hil_uart_tx_take(o + 2, room < 0xFFFF ? room : 0xFFFF);
    put_u16(o, (uint16_t)n);
    o += 2 + n;
    send_frame('T', tx_frame, (uint32_t)(o - tx_frame));
    return true;
#undef NEED
}

static int serve_binary(void)
{
    for (;;) {
        uint8_t hdr[5];
        if (!read_full(hdr, sizeof hdr))
            return 0;
        uint32_t len = (uint32_t)(hdr[1] | hdr[2] << 8 | hdr[3] << 16 | (uint32_t)hdr[4] << 24);
        if (len >= sizeof rx_frame || !read_full(rx_frame, len))
            return 1;
        if (hdr[0] == 'T') {
            if (!tick(rx_frame, len)) {
                static const char bad[] = "err bad tick frame";
                send_frame('E', (const uint8_t *)bad, sizeof bad - 1);
            }
        } else if (hdr[0] == 'C') {
            rx_frame[len] = 0;
            int r = handle_line((char *)rx_frame);
            if (r < 0)
                reply("ok");
            send_frame('C', (const uint8_t *)out, (uint32_t)out_len);
            if (r == 0)
                return 0;
        } else {
            static const char bad[] = "err unknown frame";
            send_frame('E', (const uint8_t *)bad, sizeof bad - 1);
        }
    }
}

int hil_serve(void)
{
    static char line[1 << 16];
    while (!binary_mode && fgets(line, sizeof line, stdin)) {
        int r = handle_line(line);
        if (r < 0)
            continue;
        fwrite(out, 1, (size_t)out_len, stdout);
        fputc('\n', stdout);
        fflush(stdout);
        if (r == 0)
            return 0;
    }
    return binary_mode ? serve_binary() : 0;
}
