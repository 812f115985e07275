/* adc.c - battery divider on A0: one conversion per 4 ms frame, result kept by the ISR. */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#include "hal/hal.h"
#include "hal/avr/hal_avr.h"

static volatile uint16_t s_adc;

ISR(ADC_vect)
{
    s_adc = ADC;
}

void hal_avr_adc_init(void)
{
    s_adc = 0;
    DIDR0 = _BV(ADC0D);   /* A0 is analogue only */
    ADMUX = _BV(REFS0);   /* AVCC reference, right adjusted, channel ADC0 */
    ADCSRB = 0;           /* MUX5 = 0, no auto trigger source */
    /* Prescaler 128: 125 kHz ADC clock, 13 cycles = 104 us per conversion. */
    ADCSRA = _BV(ADEN) | _BV(ADIE) | _BV(ADPS2) | _BV(ADPS1) | _BV(ADPS0);
    ADCSRA |= _BV(ADSC);
}

void hal_avr_adc_start(void)
{
    if (!(ADCSRA & _BV(ADSC)))
        ADCSRA |= _BV(ADSC);
}

uint16_t hal_adc_battery(void)
{
    uint16_t v;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { v = s_adc; }
    return v;
}
