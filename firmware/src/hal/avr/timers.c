/* timers.c - ESC pulses (Timer3/Timer4 hardware PWM), the 4 ms loop tick, hal_micros(),
 * the free-running 0.5 us timer (Timer5) and bounded delays. */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/pgmspace.h>
#include <avr/sleep.h>
#include <avr/wdt.h>
#include <util/atomic.h>

#include "hal/hal.h"
#include "hal/avr/hal_avr.h"

#define FRAME_TOP 7999u /* 8000 ticks of 0.5 us = 4 ms */
#define ESC_MIN_US 1000u
#define ESC_MAX_US 2000u

/* Fast PWM sets the pin at BOTTOM and clears it on the compare match *after* OCR, so the
 * pulse lasts OCR + 1 timer ticks: OCR = 2 * us - 1. */
#define ESC_OCR(us) ((uint16_t)((us) * 2u - 1u))

static volatile uint32_t s_base_us; /* hal_micros() at the start of the current frame */
static volatile uint8_t s_frames;   /* frames started since boot (wraps) */
static uint8_t s_frames_seen;       /* s_frames at the last hal_tick_wait() return */
static uint8_t s_tick_started;
static uint16_t s_tick_t5;          /* Timer5 when hal_tick_wait last returned */

/* Interrupts stay enabled inside (ISR_NOBLOCK): the receiver's pin-change ISR stamps its edges
 * with Timer5 on entry, and this ISR (~120 cycles: a 32-bit add, a counter, the ADC start) would
 * otherwise delay a stamp by up to 7.5 us whenever a receiver edge falls on a frame start
 * (measured in simavr: a 1400 us pulse read as 1392). TOV3 is cleared on entry, so it cannot
 * nest with itself; hal_micros reads s_base_us with interrupts off. */
ISR(TIMER3_OVF_vect, ISR_NOBLOCK)
{
    /* TOV3 is set at TOP in mode 14: the counter is about to wrap to 0, i.e. a new frame (and
     * the rising edge of every ESC pulse) begins now. */
    s_base_us += HAL_TICK_US;
    s_frames++;
    hal_avr_adc_start();
}

/* The timers' initialisation as (register, value) writes, in this order: a table and one loop
 * instead of a load and a store each. A 16-bit register is its high byte, then its low one
 * (the order the hardware's TEMP register needs). */
typedef struct {
    uint16_t addr; /* data-space address */
    uint8_t val;
} timers_reg_t;
#define TIMERS_W(reg, v) {_SFR_MEM_ADDR(reg), (uint8_t)(v)}
#define TIMERS_W16(reg, v) TIMERS_W(reg##H, (v) >> 8), TIMERS_W(reg##L, (v) & 0xFFu)
static const timers_reg_t timers_init_writes[] PROGMEM = {
    /* Compare values first, in normal mode (WGM = 0), where OCRnx is written directly: in
     * mode 14 it is double-buffered until the next BOTTOM, so the very first frame would run
     * with OCR = 0 (a 0.5 us runt pulse). */
    TIMERS_W(TCCR3A, 0), TIMERS_W(TCCR3B, 0), TIMERS_W(TCCR4A, 0), TIMERS_W(TCCR4B, 0),
    TIMERS_W16(OCR3A, ESC_OCR(ESC_MIN_US)), TIMERS_W16(OCR3B, ESC_OCR(ESC_MIN_US)),
    TIMERS_W16(OCR3C, ESC_OCR(ESC_MIN_US)), TIMERS_W16(OCR4A, ESC_OCR(ESC_MIN_US)),
    TIMERS_W16(ICR3, FRAME_TOP), TIMERS_W16(ICR4, FRAME_TOP),
    TIMERS_W16(TCNT3, 0u), TIMERS_W16(TCNT4, 0u),
    /* Timer3: mode 14 (WGM33:0 = 1110), non-inverting on A/B/C; Timer4 the same on OC4A. */
    TIMERS_W(TCCR3A, _BV(COM3A1) | _BV(COM3B1) | _BV(COM3C1) | _BV(WGM31)),
    TIMERS_W(TCCR3B, _BV(WGM33) | _BV(WGM32)),
    TIMERS_W(TCCR4A, _BV(COM4A1) | _BV(WGM41)),
    TIMERS_W(TCCR4B, _BV(WGM43) | _BV(WGM42)),
    TIMERS_W(TIFR3, 0xFF), TIMERS_W(TIMSK3, _BV(TOIE3)), TIMERS_W(TIMSK4, 0),
    /* Timer5: normal mode, free running. */
    TIMERS_W(TCCR5A, 0), TIMERS_W(TCCR5B, 0), TIMERS_W16(TCNT5, 0u), TIMERS_W(TIMSK5, 0),
    /* Clocks on (the /8 prescaler is shared by timers 0,1,3,4,5 and is still halted): the
     * mode bits written above and CS31 / CS41 / CS51. */
    TIMERS_W(TCCR3B, _BV(WGM33) | _BV(WGM32) | _BV(CS31)),
    TIMERS_W(TCCR4B, _BV(WGM43) | _BV(WGM42) | _BV(CS41)),
    TIMERS_W(TCCR5B, _BV(CS51)),
    TIMERS_W(GTCCR, 0), /* release: all three count from 0 on the same prescaler edge */
};
#undef TIMERS_W16
#undef TIMERS_W

void hal_avr_timers_init(void)
{
    /* Halt the prescalers so Timer3 and Timer4 start in step (TSM + PSRSYNC). */
    GTCCR = _BV(TSM) | _BV(PSRSYNC);

    /* ESC pins low and outputs before the compare units take them over. */
    PORTE &= (uint8_t)~(_BV(PE3) | _BV(PE4) | _BV(PE5));
    DDRE |= _BV(PE3) | _BV(PE4) | _BV(PE5);
    PORTH &= (uint8_t)~_BV(PH3);
    DDRH |= _BV(PH3);

    for (uint8_t i = 0; i < sizeof(timers_init_writes) / sizeof(timers_init_writes[0]); i++) {
        *(volatile uint8_t *)pgm_read_word(&timers_init_writes[i].addr) =
            pgm_read_byte(&timers_init_writes[i].val);
    }

    s_base_us = 0;
    s_frames = 0;
    s_frames_seen = 0;
    s_tick_started = 0;
}

uint16_t hal_avr_t5(void)
{
    uint16_t t;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { t = TCNT5; }
    return t;
}

uint16_t hal_timer_now(void)
{
    return hal_avr_t5();
}

uint32_t hal_micros(void)
{
    uint32_t base;
    uint16_t t;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        base = s_base_us;
        t = TCNT3;
        /* The frame wrapped but its ISR has not run yet (we hold interrupts off): a small count
         * with TOV3 pending belongs to the new frame. A count near TOP was read before the wrap. */
        if ((TIFR3 & _BV(TOV3)) && t < (FRAME_TOP / 2u))
            base += HAL_TICK_US;
    }
    return base + (t >> 1);
}

/* Timer5 rather than TCNT3: simavr 1.6 returns a wrong TCNT3 in mode 14 (measured: 259 us
 * read at 1,600 us into the frame), and the tick starts when hal_tick_wait returns anyway. */
uint16_t hal_frame_elapsed_us(void)
{
    if (s_frames != s_frames_seen)
        return HAL_TICK_US; /* the tick already runs into the next frame */
    uint16_t d = (uint16_t)(hal_avr_t5() - s_tick_t5);
    return (d >= 2u * HAL_TICK_US) ? HAL_TICK_US : (uint16_t)(d >> 1);
}

uint8_t hal_tick_wait(void)
{
    if (!s_tick_started) {
        /* First call: whatever start-up took is not an overrun. */
        s_tick_started = 1;
        s_frames_seen = s_frames;
    }
    /* Always wait for a frame to *start* after entry, never return mid-frame: ticks stay aligned
     * to the ESC frame, and a tick that ran past the next frame start shows up as frames > 1
     * (returning at once would hide it, the late tick would then look on time). */
    uint8_t entry = s_frames;
    uint8_t now;
    set_sleep_mode(SLEEP_MODE_IDLE); /* timers and UART keep running in idle */
    for (;;) {
        cli();
        now = s_frames;
        if (now != entry) {
            sei();
            break;
        }
        /* sei; sleep is atomic: the instruction after sei runs before any interrupt, so an
         * interrupt cannot slip in between the check and the sleep. Any interrupt wakes us; the
         * Timer3 frame interrupt comes within 4 ms, so this loop is bounded. */
        sleep_enable();
        sei();
        sleep_cpu();
        sleep_disable();
    }
    uint8_t frames = (uint8_t)(now - s_frames_seen);
    s_frames_seen = now;
    s_tick_t5 = hal_avr_t5();
    return frames;
}

void hal_delay_us(uint16_t us)
{
    uint32_t left = (uint32_t)us * HAL_TIMER_TICKS_PER_US;
    uint16_t last = hal_avr_t5();
    while (left > 0) {
        uint16_t now = hal_avr_t5();
        uint16_t step = (uint16_t)(now - last);
        last = now;
        left = step >= left ? 0 : left - step;
        /* Delays belong to driver start-up (e.g. sensor reset waits of 100 ms); keep the
         * watchdog quiet through them, they are bounded anyway. */
        wdt_reset();
    }
}

/* Last line of defence: whatever the flight code computed, the pin never leaves the ESC's
 * range. */
static inline __attribute__((always_inline)) uint16_t hal_esc_ocr(uint16_t v)
{
    if (v < ESC_MIN_US)
        v = ESC_MIN_US;
    if (v > ESC_MAX_US)
        v = ESC_MAX_US;
    return ESC_OCR(v);
}

void hal_esc_write(const uint16_t us[HAL_ESC_COUNT])
{
    /* four values in registers (an array here lived in a stack frame) */
    uint16_t a = hal_esc_ocr(us[0]), b = hal_esc_ocr(us[1]), c = hal_esc_ocr(us[2]),
             d = hal_esc_ocr(us[3]);
    /* Mode 14 double-buffers OCRnx: the values take effect at the next BOTTOM, so a pulse in
     * flight is never cut short or stretched. Writes are atomic because 16-bit register
     * access shares the TEMP latch with ISRs. */
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        OCR3A = a;
        OCR3B = b;
        OCR3C = c;
        OCR4A = d;
    }
}
