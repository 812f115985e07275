/* uart_pace.c - host bytes into simavr's UART0 at the line's byte time (uart_pace.h). */
#include "uart_pace.h"

#include "avr_uart.h"

/* UART0 registers (data-space addresses) the byte time is derived from. */
#define REG_UCSR0A 0xC0u
#define REG_UBRR0L 0xC4u
#define REG_UBRR0H 0xC5u
#define BIT_U2X0 1u

static uint32_t uart_pace_cycles(const uart_pace_t *p)
{
    if (p->byte_cycles) {
        return p->byte_cycles;
    }
    const uint8_t *d = p->avr->data;
    uint32_t ubrr = ((uint32_t)(d[REG_UBRR0H] & 0x0Fu) << 8) | d[REG_UBRR0L];
    uint32_t div = (d[REG_UCSR0A] & (1u << BIT_U2X0)) ? 8u : 16u;
    return div * (ubrr + 1u) * 10u; /* start + 8 data + stop bits */
}

static avr_cycle_count_t uart_pace_feed(avr_t *avr, avr_cycle_count_t when, void *param)
{
    (void)avr;
    uart_pace_t *p = param;
    if (p->tail == p->head) {
        p->timer_on = false;
        return 0;
    }
    avr_raise_irq(p->in, p->q[p->tail]);
    p->tail = (p->tail + 1u) % p->size;
    return when + uart_pace_cycles(p);
}

void uart_pace_init(uart_pace_t *p, avr_t *avr, uint8_t *ring, size_t size, uint32_t byte_cycles,
                    avr_irq_notify_t out, void *param)
{
    p->avr = avr;
    p->q = ring;
    p->size = size;
    p->byte_cycles = byte_cycles;
    p->head = p->tail = 0;
    p->timer_on = false;
    uint32_t flags = 0;
    avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~(uint32_t)(AVR_UART_FLAG_POLL_SLEEP | AVR_UART_FLAG_STDIO);
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), out,
                            param);
    p->in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
}

long uart_pace_push(uart_pace_t *p, const uint8_t *b, size_t n)
{
    long r = 0;
    for (size_t i = 0; i < n; i++) {
        size_t next = (p->head + 1u) % p->size;
        if (next == p->tail) {
            r = -1;
            break;
        }
        p->q[p->head] = b[i];
        p->head = next;
    }
    if (p->head != p->tail && !p->timer_on) {
        p->timer_on = true;
        avr_cycle_timer_register(p->avr, uart_pace_cycles(p), uart_pace_feed, p);
    }
    return r < 0 ? r : (long)((p->head + p->size - p->tail) % p->size);
}

size_t uart_pace_room(const uart_pace_t *p)
{
    return (p->tail + p->size - p->head - 1u) % p->size;
}

void uart_pace_reset(uart_pace_t *p)
{
    p->head = p->tail = 0;
    p->timer_on = false;
}
