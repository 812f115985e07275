/* uart_pace.h - simavr's UART0 for a host program: bytes from the host fed to the firmware one
 * per byte time of the line (as a USB serial chip delivers them), bytes from the firmware to a
 * callback. One implementation for the HIL harness (hil_periph.c) and the emulated board
 * (mega_board.c). */
#ifndef UART_PACE_H
#define UART_PACE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "sim_avr.h"
#include "sim_irq.h"

typedef struct {
    avr_t *avr;
    avr_irq_t *in;        /* the UART's receive side */
    uint32_t byte_cycles; /* fixed byte time; 0: from the UART's baud registers, per byte */
    uint8_t *q;           /* host -> firmware ring of `size` bytes */
    size_t size, head, tail;
    bool timer_on;
} uart_pace_t;

/* Takes UART0 of avr out of simavr's stdio and sleep polling (faster than real time needs
 * both off) and sends every byte the firmware writes to out(param). */
void uart_pace_init(uart_pace_t *p, avr_t *avr, uint8_t *ring, size_t size, uint32_t byte_cycles,
                    avr_irq_notify_t out, void *param);
/* Queues n bytes; -1 when the ring filled (the bytes that fitted stay queued), else the number
 * queued now. */
long uart_pace_push(uart_pace_t *p, const uint8_t *b, size_t n);
size_t uart_pace_room(const uart_pace_t *p);
/* Empties the ring after avr_reset() (which cancels the cycle timers). */
void uart_pace_reset(uart_pace_t *p);

#endif
