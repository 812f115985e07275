/* hil_periph.c - the board around the chip: ESC capture, receiver pulses, UART0, ADC0 and the
 * TWI slave glue onto the virtual register-file bus (vbus, the model the SIL uses too).
 *
 *   ESC     edges on PE3/PE4/PE5/PH3 (M1..M4), stamped with avr->cycle -> widths and periods;
 *           OCR3A/B/C and OCR4A double-buffered in mode 14 as on the chip (simavr 1.6 is not)
 *   RC      PWM pulses on PB0..PB4, one 2.5 ms slot per channel inside a 50 Hz frame
 *   UART0   bytes both ways, the host->firmware side paced at the line's byte time
 *   ADC0    battery divider input in millivolts
 *   TWI     vbus devices, answers held back to real 400 kHz bus timing
 */
#include <stdio.h>
#include <string.h>

#include "avr_adc.h"
#include "avr_ioport.h"
#include "avr_twi.h"
#include "avr_uart.h"
#include "sim_irq.h"

#include "sim/vbus.h"
#include "hil.h"
#include "uart_pace.h"

/* ---- ESC compare registers -------------------------------------------------------------------
 * In mode 14 (fast PWM, TOP = ICRn) the ATmega2560 takes a written OCRnx at the next BOTTOM, so a
 * pulse in flight keeps its width. simavr 1.6 applies the write at once and re-evaluates the
 * output: a write after a pulse ended but before the new width raised a second, short pulse in
 * the same frame (seen once the loop's ESC write moved to ~1.5 ms into the frame, inside the
 * pulse range). The harness holds a written value and hands it to simavr's own handler one cycle
 * after the next frame start (outside the timer's callback: the handler reschedules it). */
enum { HIL_NOCR = 4 };
static const avr_io_addr_t ocr_lo[HIL_NOCR] = { 0x98, 0x9A, 0x9C, 0xA8 }; /* OCR3A/B/C, OCR4A */
static const avr_io_addr_t ocr_tccra[HIL_NOCR] = { 0x90, 0x90, 0x90, 0xA0 };
static avr_io_write_t ocr_orig[HIL_NOCR];
static void *ocr_orig_param[HIL_NOCR];
static uint8_t ocr_pending;
static uint8_t ocr_low[HIL_NOCR]; /* the written low bytes, held */

static bool ocr_mode14(int i)
{
    uint8_t a = hil_avr->data[ocr_tccra[i]], b = hil_avr->data[ocr_tccra[i] + 1];
    return ((a & 3u) | (((b >> 3) & 3u) << 2)) == 14u; /* WGMn1:0 in TCCRnA, WGMn3:2 in B */
}

static void ocr_write(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
    int i = (int)(intptr_t)param;
    if (!ocr_mode14(i)) {
        ocr_orig[i](avr, addr, v, ocr_orig_param[i]);
        return;
    }
    /* The high byte is already in data[] (written first, it has no handler); the low byte waits
     * here: simavr's handler compares the register's old value with the written one. */
    (void)addr;
    (void)avr;
    ocr_low[i] = v;
    ocr_pending |= (uint8_t)(1u << i);
}

static avr_cycle_count_t ocr_apply(avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)when;
    (void)param;
    uint8_t p = ocr_pending;
    ocr_pending = 0;
    for (int i = 0; i < HIL_NOCR; i++)
        if (p & (1u << i))
            ocr_orig[i](a, ocr_lo[i], ocr_low[i], ocr_orig_param[i]);
    return 0;
}

static void ocr_hook(avr_t *avr)
{
    for (intptr_t i = 0; i < HIL_NOCR; i++) {
        int io = AVR_DATA_TO_IO(ocr_lo[i]);
        ocr_orig[i] = avr->io[io].w.c;
        ocr_orig_param[i] = avr->io[io].w.param;
        if (ocr_orig[i]) {
            avr->io[io].w.c = ocr_write;
            avr->io[io].w.param = (void *)i;
        }
    }
}

/* ---- ESC capture ------------------------------------------------------------------------------ */
hil_esc_t hil_esc[HIL_NESC];

void hil_esc_stats_reset(void)
{
    for (int i = 0; i < HIL_NESC; i++) {
        hil_esc[i].dev_max = 0;
        hil_esc[i].periods = 0;
    }
}

static void esc_notify(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    hil_esc_t *e = &hil_esc[(intptr_t)param];
    int v = value ? 1 : 0;
    if (v == e->level)
        return;
    e->level = v;
    uint64_t now = hil_avr->cycle;
    if (v) {
        if (e->rise) {
            e->period = now - e->rise;
            uint64_t dev = e->period > HIL_FRAME_CYCLES ? e->period - HIL_FRAME_CYCLES
                                                        : HIL_FRAME_CYCLES - e->period;
            if (dev > e->dev_max)
                e->dev_max = dev;
            e->periods++;
            if (e->n) {
                if (e->period < e->pmin)
                    e->pmin = e->period;
                if (e->period > e->pmax)
                    e->pmax = e->period;
            }
        }
        e->rise = now;
        if ((intptr_t)param == 0) {
            hil_frame_edge(now);
            if (ocr_pending)
                avr_cycle_timer_register(hil_avr, 1, ocr_apply, NULL);
        }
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
    uint32_t width_us[HIL_NRC]; /* 0 = channel silent (held low) */
    uint32_t period_us;
    int level[HIL_NRC];
    avr_irq_t *pin[HIL_NRC];
} rc = { { 0, 0, 0, 0, 0 }, 20000, { 0 }, { 0 } }; /* silent until "rc" */

enum { RC_SLOT_US = 2500 };

static avr_cycle_count_t rc_timer(avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)a;
    int ch = (int)(intptr_t)param;
    uint64_t period = (uint64_t)rc.period_us * HIL_CYCLES_PER_US;
    if (rc.level[ch]) {
        /* fall, then wait for this channel's slot in the next frame */
        uint64_t w = (uint64_t)rc.width_us[ch] * HIL_CYCLES_PER_US;
        rc.level[ch] = 0;
        avr_raise_irq(rc.pin[ch], 0);
        return when + (period > w ? period - w : 1);
    }
    if (rc.width_us[ch] == 0)
        return when + period; /* silent: look again next frame */
    rc.level[ch] = 1;
    avr_raise_irq(rc.pin[ch], 1);
    return when + (uint64_t)rc.width_us[ch] * HIL_CYCLES_PER_US;
}

void hil_rc_set(unsigned ch, uint32_t width_us)
{
    if (ch < HIL_NRC)
        rc.width_us[ch] = width_us;
}

int hil_rc_period(uint32_t us)
{
    if (us < HIL_NRC * RC_SLOT_US)
        return -1;
    rc.period_us = us;
    return 0;
}

/* ---- ADC0 ------------------------------------------------------------------------------------- */
void hil_adc_set(uint32_t millivolts)
{
    avr_raise_irq(avr_io_getirq(hil_avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0), millivolts);
}

/* ---- UART0 bridge ----------------------------------------------------------------------------- */
static uint8_t tx_buf[1 << 16]; /* firmware -> host, until taken */
static size_t tx_len;
static uint64_t tx_total, tx_lost;
static uint8_t rx_q[1 << 16]; /* host -> firmware, paced */
static uart_pace_t rx;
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

long hil_uart_rx(const uint8_t *b, size_t n)
{
    return uart_pace_push(&rx, b, n);
}

size_t hil_uart_tx_take(uint8_t *out, size_t max)
{
    size_t n = tx_len < max ? tx_len : max;
    memcpy(out, tx_buf, n);
    memmove(tx_buf, tx_buf + n, tx_len - n);
    tx_len -= n;
    return n;
}

uint64_t hil_uart_tx_total(void)
{
    return tx_total;
}

/* ---- TWI slave glue onto vbus ----------------------------------------------------------------- */
static avr_irq_t *twi_in;
static uint64_t twi_step_start; /* cycle of the last byte/address put on the bus */
static bool twi_trace;
static uint8_t twi_addr; /* 7-bit address of the selected device, 0 = none */
static bool twi_first;
static uint64_t twi_bytes;

uint64_t hil_twi_bytes(void)
{
    return twi_bytes;
}

static void twi_out(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    avr_twi_msg_irq_t v;
    v.u.v = value;
    if (twi_trace)
        fprintf(stderr, "twi %llu msg %02x addr %02x data %02x\n",
                (unsigned long long)hil_avr->cycle, v.u.twi.msg, v.u.twi.addr, v.u.twi.data);
    twi_step_start = hil_avr->cycle;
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
#define TWI_BYTE_CYCLES (9u * 40u) /* 9 SCL periods at 400 kHz: 16 MHz / (16 + 2 * 12) = 40 */
#define TWI_START_CYCLES 40u

static avr_cycle_count_t twi_release(avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)when;
    (void)param;
    avr_regbit_set(a, twi_mod->twi.enable);
    avr_raise_interrupt(a, &twi_mod->twi);
    return 0;
}

static void twi_status(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    if (twi_trace)
        fprintf(stderr, "twi %llu status %02x\n", (unsigned long long)hil_avr->cycle, value);
    if (twi_fast || !twi_mod || value == 0xF8 || !avr_regbit_get(hil_avr, twi_mod->twi.enable))
        return;
    bool start = value == 0x08 || value == 0x10;
    uint64_t now = hil_avr->cycle;
    uint64_t due = start ? now + TWI_START_CYCLES : twi_step_start + TWI_BYTE_CYCLES;
    if (due <= now)
        return;
    avr_regbit_clear(hil_avr, twi_mod->twi.enable);
    avr_cycle_timer_register(hil_avr, due - now, twi_release, NULL);
}

static avr_twi_t *find_twi(void)
{
    for (avr_io_t *io = hil_avr->io_port; io; io = io->next)
        if (io->kind && strcmp(io->kind, "twi") == 0)
            return (avr_twi_t *)io; /* avr_io_t is the first member of avr_twi_t */
    return NULL;
}

/* ---- wiring ----------------------------------------------------------------------------------- */
void hil_periph_init(bool fast, bool trace)
{
    avr_t *avr = hil_avr;
    twi_fast = fast;
    twi_trace = trace;

    uart_pace_init(&rx, avr, rx_q, sizeof rx_q, UART_BYTE_CYCLES, uart_out, NULL);

    ocr_hook(avr);
    static const char esc_port[HIL_NESC] = { 'E', 'E', 'E', 'H' };
    static const int esc_pin[HIL_NESC] = { 3, 4, 5, 3 };
    for (intptr_t i = 0; i < HIL_NESC; i++)
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(esc_port[i]),
                                              esc_pin[i]),
                                esc_notify, (void *)i);

    for (intptr_t i = 0; i < HIL_NRC; i++) {
        rc.pin[i] = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), (int)i);
        avr_raise_irq(rc.pin[i], 0);
        /* channel i owns the 2.5 ms slot i of each frame; start after 1 ms of boot */
        avr_cycle_timer_register(avr, (uint64_t)(1000 + RC_SLOT_US * i) * HIL_CYCLES_PER_US,
                                 rc_timer, (void *)i);
    }

    vbus_reset();
    twi_in = avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_INPUT);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_OUTPUT), twi_out,
                            NULL);
    twi_mod = find_twi();
    if (!twi_mod)
        fprintf(stderr, "megafc_hil: no TWI module found, bus timing is simavr's own\n");
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_STATUS),
                            twi_status, NULL);

    /* a battery that reads plausibly by default: 11.1 V through the 10k/4.3k divider */
    hil_adc_set(3340);
}
