/* uart.c - UART0 (USB) 115200 8N1, interrupt-driven RX and TX rings, never blocking. */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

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
static volatile uint8_t s_tx[HAL_UART_TX_SIZE];
static volatile idx_t s_rx_head, s_rx_tail, s_tx_head, s_tx_tail;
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

ISR(USART0_UDRE_vect)
{
    /* One interrupt per byte sent: the tail (written only here) is read once, not three times
     * through its volatile (measured: 1,275 cycles a tick in these interrupts before). */
    idx_t tail = s_tx_tail;
    if (tail == s_tx_head) {
        UCSR0B &= (uint8_t)~_BV(UDRIE0);
        return;
    }
    UDR0 = s_tx[tail];
    s_tx_tail = (idx_t)((tail + 1u) & TX_MASK);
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

uint16_t hal_uart_write(const uint8_t *buf, uint16_t len)
{
    uint16_t free = hal_uart_tx_free();
    uint16_t n = len < free ? len : free;
    idx_t head = s_tx_head;
    for (uint16_t i = 0; i < n; i++) {
        s_tx[head] = buf[i];
        head = (idx_t)((head + 1u) & TX_MASK);
    }
    if (n > 0) {
        ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
            s_tx_head = head;
            UCSR0B |= _BV(UDRIE0); /* the UDRE ISR drains the ring and turns itself off */
        }
    }
    return n;
}
