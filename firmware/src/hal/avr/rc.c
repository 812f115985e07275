/* rc.c - receiver edges: PCINT0..4 (PB0..PB4 = D53, D52, D51, D50, D10) stamped with Timer5.
 * The ISR only records (levels, stamp); the rx/ decoder turns edges into widths. */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#include "hal/hal.h"
#include "hal/avr/hal_avr.h"

#define RC_MASK 0x1Fu
#define RING 16u /* power of two; at 5 channels x 50 Hz x 2 edges = 500 edges/s, a 4 ms loop
                    sees about 2 and at most 10 (all channels moving at once) */

static volatile hal_rc_edge_t s_ring[RING];
static volatile uint8_t s_head; /* written by the ISR */
static volatile uint8_t s_tail; /* written by the loop */
static volatile uint16_t s_dropped;

ISR(PCINT0_vect)
{
    /* Timer first: the stamp is the part that must not jitter. Reading TCNT5 inside an ISR is
     * safe, interrupts are off. */
    uint16_t stamp = TCNT5;
    uint8_t levels = PINB & RC_MASK;
    uint8_t head = s_head;
    uint8_t next = (uint8_t)((head + 1u) & (RING - 1u));
    if (next == s_tail) {
        if (s_dropped != 0xFFFFu)
            s_dropped++;
        return;
    }
    s_ring[head].levels = levels;
    s_ring[head].stamp = stamp;
    s_head = next;
}

void hal_avr_rc_init(void)
{
    DDRB &= (uint8_t)~RC_MASK;
    /* No internal pull-ups: receivers drive push-pull, and a lost or unplugged receiver is caught
     * by the decoder's range check and freshness timeout. (Also, simavr 1.6 treats a set PORT bit
     * on an input as a pull-up that overrides the external level on every PORTB write, and the
     * LED lives on PORTB: pull-ups here would corrupt the simulated receiver.) */
    PORTB &= (uint8_t)~RC_MASK;
    s_head = s_tail = 0;
    s_dropped = 0;
    PCMSK0 = RC_MASK;
    PCIFR = _BV(PCIF0);
    PCICR |= _BV(PCIE0);
}

uint8_t hal_rc_read_edges(hal_rc_edge_t *out, uint8_t max)
{
    /* Single producer (ISR), single consumer (loop): the ISR fills an entry before it moves
     * s_head, and 8-bit index reads are atomic, so no interrupt lock is needed here. */
    uint8_t n = 0;
    uint8_t tail = s_tail;
    uint8_t head = s_head;
    while (tail != head && n < max) {
        out[n].levels = s_ring[tail].levels;
        out[n].stamp = s_ring[tail].stamp;
        n++;
        tail = (uint8_t)((tail + 1u) & (RING - 1u));
    }
    s_tail = tail;
    return n;
}

uint16_t hal_rc_dropped(void)
{
    uint16_t d;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { d = s_dropped; }
    return d;
}
