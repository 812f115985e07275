/* hal_avr.h - private glue between the hal/avr files (not part of the HAL contract).
 *
 * Timer use on the ATmega2560 (16 MHz):
 *   Timer3  fast PWM mode 14, TOP = ICR3 = 7999, /8 -> 0.5 us ticks, 4 ms frame.
 *           OC3A/B/C = PE3/PE4/PE5 = D5/D2/D3 = M1/M2/M3. Its overflow (at TOP) is the loop tick.
 *   Timer4  same mode and frame, started in step with Timer3. OC4A = PH3 = D6 = M4.
 *   Timer5  normal mode, /8, free-running 0.5 us time base for RC edges, busy time and bounded
 *           waits (I2C, delays).
 * Timer0/1/2 are left alone.
 */
#ifndef HAL_AVR_H
#define HAL_AVR_H

#include <stdint.h>

/* Atomic read of TCNT5 (16-bit reads share the TEMP latch with every ISR reading a 16-bit
 * timer register, so they are done with interrupts off). */
uint16_t hal_avr_t5(void);

void hal_avr_timers_init(void);
void hal_avr_rc_init(void);
void hal_avr_i2c_init(void);
void hal_avr_uart_init(void);
void hal_avr_adc_init(void);
/* Starts one battery conversion if none is running (called from the frame ISR). */
void hal_avr_adc_start(void);

/* Entry and exit of the naked assembly ISRs (TWI, USART0 UDRE): SREG and the four registers
 * they use (r24, r25, Z), nothing else (no r0/r1/RAMPZ: their code uses neither). */
#define HAL_AVR_ISR_SAVE4 \
    "push r24\n\t" \
    "in r24, __SREG__\n\t" \
    "push r24\n\t" \
    "push r25\n\t" \
    "push r30\n\t" \
    "push r31\n\t"
#define HAL_AVR_ISR_RESTORE4_RETI \
    "pop r31\n\t" \
    "pop r30\n\t" \
    "pop r25\n\t" \
    "pop r24\n\t" \
    "out __SREG__, r24\n\t" \
    "pop r24\n\t" \
    "reti\n"

#endif
