/* board.c - hal_init, EEPROM, LED, watchdog, and the stack paint for the high-water mark. */
#include <avr/eeprom.h>
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/wdt.h>

#include "hal/hal.h"
#include "hal/avr/hal_avr.h"

/* ---- stack paint ---------------------------------------------------------------------------
 * Runs from .init3: after SP and r1 are set up (.init2), before .data/.bss are initialised
 * (.init4) and before main. Everything between the end of .bss (__heap_start; there is no heap)
 * and the current stack pointer is filled with 0xC5; the bench (sim_hil) later finds the lowest
 * overwritten byte. Pure asm: a naked C body may not rely on a frame. It also clears the watchdog
 * reset flag and stops the watchdog, which stays armed across a watchdog reset. */
#define STACK_PAINT 0xC5
void hal_avr_boot(void) __attribute__((naked, used, section(".init3")));
void hal_avr_boot(void)
{
    MCUSR = 0;
    wdt_disable();
    __asm__ volatile(
        "    ldi r30, lo8(__heap_start)\n"
        "    ldi r31, hi8(__heap_start)\n"
        "    ldi r24, %0\n"
        "    in  r26, __SP_L__\n"
        "    in  r27, __SP_H__\n"
        "1:  cp  r30, r26\n"
        "    cpc r31, r27\n"
        "    brsh 2f\n"
        "    st  Z+, r24\n"
        "    rjmp 1b\n"
        "2:\n"
        :
        : "M"(STACK_PAINT)
        : "r24", "r26", "r27", "r30", "r31", "memory");
}

void hal_init(void)
{
    cli();
    DDRB |= _BV(PB7); /* LED */
    PORTB &= (uint8_t)~_BV(PB7);
    hal_avr_timers_init(); /* ESC outputs at 1000 us from here on */
    hal_avr_rc_init();
    hal_avr_i2c_init();
    hal_avr_uart_init();
    hal_avr_adc_init();
    sei();
    /* ~250 ms: longer than any bounded wait (I2C ~1 ms/step), far shorter than a crash is
     * allowed to keep the motors at a stale command. hal_delay_us and hal_eeprom_write kick it. */
    wdt_enable(WDTO_250MS);
}

void hal_watchdog_kick(void)
{
    wdt_reset();
}

/* The shortest watchdog period, interrupts off, wait: a full reset, the bootloader included.
 * The ESC timer keeps its last pulses until the reset: the caller has them at 1000 us. */
void hal_reboot(void)
{
    cli();
    wdt_enable(WDTO_15MS);
    for (;;) {
    }
}

void hal_led_set(bool on)
{
    if (on)
        PORTB |= _BV(PB7);
    else
        PORTB &= (uint8_t)~_BV(PB7);
}

void hal_eeprom_read(uint16_t addr, uint8_t *buf, uint16_t len)
{
    if (addr >= HAL_EEPROM_SIZE)
        return;
    if (len > HAL_EEPROM_SIZE - addr)
        len = HAL_EEPROM_SIZE - addr;
    eeprom_read_block(buf, (const void *)addr, len);
}

/* Each byte that changes costs one erase+write (~3.4 ms) with a busy wait inside
 * eeprom_update_byte (eeprom_busy_wait). That is acceptable only because the firmware writes the
 * EEPROM on an explicit parameter save, which is refused while armed: the ESCs stay at 1000 us in
 * hardware and some loop frames are skipped (counted as overruns). The watchdog is kicked per
 * byte so a long save cannot reset the board. */
void hal_eeprom_write(uint16_t addr, const uint8_t *buf, uint16_t len)
{
    if (addr >= HAL_EEPROM_SIZE)
        return;
    if (len > HAL_EEPROM_SIZE - addr)
        len = HAL_EEPROM_SIZE - addr;
    for (uint16_t i = 0; i < len; i++) {
        eeprom_update_byte((uint8_t *)(addr + i), buf[i]);
        wdt_reset();
    }
}

/* The same write as eeprom_update_byte, but the wait for the previous byte becomes a "busy"
 * answer: the loop never stalls for the 3.4 ms a byte takes. */
bool hal_eeprom_try_write(uint16_t addr, uint8_t value)
{
    if (addr >= HAL_EEPROM_SIZE)
        return true;
    if (EECR & _BV(EEPE))
        return false;
    if (eeprom_read_byte((const uint8_t *)addr) == value)
        return true;
    eeprom_write_byte((uint8_t *)addr, value); /* EEPE was clear: this starts it and returns */
    return true;
}
