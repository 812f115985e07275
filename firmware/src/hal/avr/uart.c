/* uart.c - UART0 (USB) 115200 8N1, interrupt-driven RX and TX rings, never blocking. */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#include <string.h>

#include "hal/hal.h"
#include "hal/avr/hal_avr.h"

/* Ring sizes are powers of two up to 256 (8-bit indices); one slot stays empty, so capacity is
 * size - 1. RX 128 B holds 11 ms of a saturated 115200 line (the loop drains it every 4 ms;
 * measured in simavr under a flood of parameter reads: no byte lost, 64 B lost 867).
 * TX 256 B: mav.c tops the ring up only on ticks without slow work (three in five hold the
 * streams, mav_hold_streams), so it must carry ~4 ticks of the ~47 B a tick the line drains:
 * measured, 128 B let the line idle a third of a parameter download (7.5 against 10.7 kB/s). */
#ifndef HAL_UART_RX_SIZE
#define HAL_UART_RX_SIZE 128u
#endif
#ifndef HAL_UART_TX_SIZE
#define HAL_UART_TX_SIZE 256u
#endif
#define RX_MASK (HAL_UART_RX_SIZE - 1u)
#define TX_MASK (HAL_UART_TX_SIZE - 1u)

typedef uint8_t idx_t; /* one byte: read and written atomically by the AVR */
typedef char uart_size_check[(HAL_UART_RX_SIZE <= 256u && HAL_UART_TX_SIZE <= 256u) ? 1 : -1];

static volatile uint8_t s_rx[HAL_UART_RX_SIZE];
/* the UDRE interrupt (assembly) reads s_tx, s_tx_head and s_tx_tail by name */
static volatile __attribute__((used)) uint8_t s_tx[HAL_UART_TX_SIZE];
static volatile idx_t s_rx_head, s_rx_tail;
static volatile __attribute__((used)) idx_t s_tx_head, s_tx_tail;
static volatile uint16_t s_rx_overruns;

ISR(USART0_RX_vect)
{
    uint8_t c = UDR0;
    idx_t head = s_rx_head; /* written only here */
    idx_t next = (idx_t)((head + 1u) & RX_MASK);
    if (next == s_rx_tail) {
        s_rx_overruns++;
        return;
    }
    s_rx[head] = c;
    s_rx_head = next;
}

/* One interrupt per byte sent, in assembly: gcc's saved r0, r1 and RAMPZ besides the four
 * registers it used (~68 cycles a byte; this is ~56). The tail is written only here. */
ISR(USART0_UDRE_vect, ISR_NAKED)
{
    __asm__ volatile(
        HAL_AVR_ISR_SAVE4
        "lds r24, s_tx_tail\n\t"
        "lds r25, s_tx_head\n\t"
        "cp r24, r25\n\t"
        "breq 1f\n\t"
        "mov r30, r24\n\t"
        "ldi r31, 0\n\t"
        "subi r30, lo8(-(s_tx))\n\t"
        "sbci r31, hi8(-(s_tx))\n\t"
        "ld r25, Z\n\t"
        "sts %[udr], r25\n\t"
        "inc r24\n\t"
        ".if %[mask] - 255\n\t" /* a 256-byte ring wraps with the 8-bit index itself */
        "andi r24, %[mask]\n\t"
        ".endif\n\t"
        "sts s_tx_tail, r24\n\t"
        "rjmp 2f\n"
        "1:\tlds r24, %[ucsrb]\n\t" /* ring empty: the interrupt turns itself off */
        "andi r24, %[no_udrie]\n\t"
        "sts %[ucsrb], r24\n"
        "2:\t"
        HAL_AVR_ISR_RESTORE4_RETI
        :
        : [udr] "n"(_SFR_MEM_ADDR(UDR0)), [ucsrb] "n"(_SFR_MEM_ADDR(UCSR0B)),
          [mask] "M"(TX_MASK), [no_udrie] "n"(0xFF & ~_BV(UDRIE0)));
}

void hal_avr_uart_init(void)
{
    s_rx_head = s_rx_tail = s_tx_head = s_tx_tail = 0;
    s_rx_overruns = 0;
    /* U2X: 16 MHz / (8 * (16 + 1)) = 117.6 kbaud, +2.1 %, the Arduino setting for 115200. */
    UCSR0A = _BV(U2X0);
    UBRR0 = 16;
    UCSR0C = _BV(UCSZ01) | _BV(UCSZ00); /* 8N1 */
    UCSR0B = _BV(RXCIE0) | _BV(RXEN0) | _BV(TXEN0);
}

uint16_t hal_uart_read(uint8_t *buf, uint16_t max)
{
    idx_t head = s_rx_head; /* written by the ISR: read once */
    idx_t tail = s_rx_tail;
    uint16_t n = 0;
    while (tail != head && n < max) {
        buf[n++] = s_rx[tail];
        tail = (idx_t)((tail + 1u) & RX_MASK);
    }
    s_rx_tail = tail;
    return n;
}

uint16_t hal_uart_tx_free(void)
{
    idx_t tail = s_tx_tail;
    return (uint16_t)(TX_MASK - ((s_tx_head - tail) & TX_MASK));
}

/* The bytes go into the ring as at most two block copies (up to the end of the ring, then from
 * its start) and the head moves once: a frame is one call (a loop with a masked index per byte
 * was ~10 cycles a byte). The slots written are beyond the head, which the interrupt does not
 * read until the head is published below (the atomic block is a compiler barrier). */
uint16_t hal_uart_write(const uint8_t *buf, uint16_t len)
{
    uint16_t free = hal_uart_tx_free();
    uint16_t n = len < free ? len : free;
    if (n == 0u) {
        return 0;
    }
    idx_t head = s_tx_head;
    uint16_t first = HAL_UART_TX_SIZE - head; /* slots up to the end of the ring */
    if (first > n) {
        first = n;
    }
    uint8_t *ring = (uint8_t *)s_tx; /* not volatile while the slots are unpublished */
    memcpy(ring + head, buf, first);
    memcpy(ring, buf + first, n - first);
    head = (idx_t)((head + n) & TX_MASK);
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        s_tx_head = head;
        UCSR0B |= _BV(UDRIE0); /* the UDRE ISR drains the ring and turns itself off */
    }
    return n;
}
