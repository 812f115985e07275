/* i2c.c - TWI master, 400 kHz. The byte sequencing runs in the TWI interrupt (like Arduino's
 * Wire); the caller waits for completion, or starts a read and polls, bounded by a per-byte
 * progress timeout on Timer5.
 *
 * Why interrupt-driven: besides freeing the CPU per byte, it is what simavr 1.6 models
 * correctly. Its TWCR write handler leaves TWINT reading 1 after software writes 1 to clear it,
 * so a polled master sees every step "complete" at once and races ahead of the bus; the TWI
 * interrupt, in contrast, is raised when the simulated bus step really ends. */
#include <stddef.h>

#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>
#include <util/twi.h>

#include "hal/hal.h"
#include "hal/avr/hal_avr.h"

/* SCL = F_CPU / (16 + 2 * TWBR * prescaler) = 16 MHz / (16 + 24) = 400 kHz. */
#define TWBR_400K 12u
/* One byte at 400 kHz takes 22.5 us; a step that makes no progress for ~1 ms has failed. */
#define STEP_TIMEOUT_TICKS (1000u * HAL_TIMER_TICKS_PER_US)

#define CR_GO (_BV(TWINT) | _BV(TWEN) | _BV(TWIE))

/* The sequencer's state; the interrupt (assembly, below) reads and writes it by name, so
 * every field is volatile and kept. */
#define TWI_VAR static volatile __attribute__((used))
TWI_VAR bool s_busy;
TWI_VAR uint8_t s_progress;   /* bumped by every interrupt: the watchdog of a transfer */
TWI_VAR uint8_t s_result;     /* hal_i2c_status_t */
TWI_VAR bool s_addr_phase;    /* the last byte sent was SLA+W/R */
TWI_VAR uint8_t s_sla;        /* 7-bit address << 1 */
TWI_VAR const uint8_t *s_wptr; /* next byte to send, and how many are left */
TWI_VAR uint8_t s_wleft;
TWI_VAR uint8_t *s_rptr;       /* where the next byte read goes, and how many are to come */
TWI_VAR uint8_t s_rleft;
TWI_VAR uint8_t s_reg;         /* register address for reads (s_wptr points here) */

/* The TWI interrupt, one per bus step (~20 per IMU sample), in assembly: gcc's version saved
 * r0, r1, RAMPZ and six registers and walked a binary search of the status codes (~100 cycles
 * a byte); this one saves four registers, tests the read steps first and keeps pointers
 * instead of base + index (~60). It uses no r1 (a multiplication may have been interrupted
 * with r1 non-zero) and no RAMPZ (no ELPM). The same steps as Arduino's Wire master:
 *   START / repeated START -> SLA+W / SLA+R;  SLA+W or data ACKed -> next byte, or a repeated
 *   START for the read, or STOP;  SLA+R ACKed -> ACK all but the last byte;  data in -> store,
 *   ACK or NACK the next;  last byte (NACKed) in -> STOP, OK;  NACKs -> STOP with the cause;
 *   anything else (arbitration lost, bus error) -> STOP, BUS_ERROR.
 * A read that arrives with no room left in the caller's buffer ends as a bus error. */
ISR(TWI_vect, ISR_NAKED)
{
    __asm__ volatile(
        HAL_AVR_ISR_SAVE4
        "lds r24, s_progress\n\t"
        "subi r24, 0xFF\n\t"
        "sts s_progress, r24\n\t"
        "lds r24, %[twsr]\n\t"
        "andi r24, 0xF8\n\t"
        "cpi r24, %[mr_data_ack]\n\t" /* the bytes of a read first: most of the steps */
        "breq .Ltwi_rd\n\t"
        "cpi r24, %[mr_data_nack]\n\t"
        "brne .Ltwi_not_rd\n"
        ".Ltwi_rd:\n\t" /* a byte in: store it, count it */
        "lds r25, s_rleft\n\t"
        "tst r25\n\t"
        "brne 1f\n\t"
        "rjmp .Ltwi_bus\n"
        "1:\tdec r25\n\t"
        "sts s_rleft, r25\n\t"
        "lds r30, s_rptr\n\t"
        "lds r31, s_rptr+1\n\t"
        "lds r25, %[twdr]\n\t"
        "st Z+, r25\n\t"
        "sts s_rptr, r30\n\t"
        "sts s_rptr+1, r31\n\t"
        "cpi r24, %[mr_data_nack]\n\t"
        "brne 2f\n\t"
        "rjmp .Ltwi_ok\n"
        "2:\tlds r25, s_rleft\n"
        ".Ltwi_ack:\n\t" /* ACK the next byte unless it is the last */
        "ldi r24, %[go]\n\t"
        "cpi r25, 2\n\t"
        "brlo .Ltwi_go\n\t"
        "ldi r24, %[go_ack]\n"
        ".Ltwi_go:\n\t"
        "sts %[twcr], r24\n"
        ".Ltwi_out:\n\t"
        HAL_AVR_ISR_RESTORE4_RETI
        ".Ltwi_not_rd:\n\t"
        "cpi r24, %[mt_data_ack]\n\t" /* simavr 1.6 also reports an ACKed SLA+W with 0x28 */
        "breq .Ltwi_wr\n\t"
        "cpi r24, %[mt_sla_ack]\n\t"
        "breq .Ltwi_wr\n\t"
        "cpi r24, %[start]\n\t"
        "breq .Ltwi_start\n\t"
        "cpi r24, %[rep_start]\n\t"
        "breq .Ltwi_rstart\n\t"
        "cpi r24, %[mr_sla_ack]\n\t"
        "breq .Ltwi_sla_r\n\t"
        "ldi r25, %[nack_addr]\n\t"
        "cpi r24, %[mt_sla_nack]\n\t"
        "breq .Ltwi_done\n\t"
        "cpi r24, %[mr_sla_nack]\n\t"
        "breq .Ltwi_done\n\t"
        "cpi r24, %[mt_data_nack]\n\t" /* simavr 1.6 also reports a NACKed SLA+W with 0x30 */
        "brne .Ltwi_bus\n\t"
        "lds r24, s_addr_phase\n\t"
        "tst r24\n\t"
        "brne .Ltwi_done\n\t"
        "ldi r25, %[nack_data]\n\t"
        "rjmp .Ltwi_done\n"
        ".Ltwi_bus:\n\t"
        "ldi r25, %[bus_error]\n\t"
        "rjmp .Ltwi_done\n"
        ".Ltwi_ok:\n\t"
        "clr r25\n"
        ".Ltwi_done:\n\t" /* r25 = result: STOP, interrupt off, not busy */
        "sts s_result, r25\n\t"
        "ldi r24, %[stop]\n\t"
        "sts %[twcr], r24\n\t"
        "clr r24\n\t"
        "sts s_busy, r24\n\t"
        "rjmp .Ltwi_out\n"
        ".Ltwi_sla_r:\n\t" /* SLA+R ACKed: ACK every byte but the last */
        "clr r25\n\t"
        "sts s_addr_phase, r25\n\t"
        "lds r25, s_rleft\n\t"
        "rjmp .Ltwi_ack\n"
        ".Ltwi_start:\n\t" /* the first START carries SLA+W, the repeated one SLA+R */
        "lds r25, s_sla\n\t"
        "rjmp .Ltwi_sla\n"
        ".Ltwi_rstart:\n\t"
        "lds r25, s_sla\n\t"
        "ori r25, 1\n"
        ".Ltwi_sla:\n\t"
        "sts %[twdr], r25\n\t"
        "ldi r25, 1\n\t"
        "sts s_addr_phase, r25\n\t"
        "ldi r24, %[go]\n\t"
        "rjmp .Ltwi_go\n"
        ".Ltwi_wr:\n\t" /* SLA+W or a byte ACKed: the next byte, the read, or the end */
        "clr r25\n\t"
        "sts s_addr_phase, r25\n\t"
        "lds r25, s_wleft\n\t"
        "tst r25\n\t"
        "breq .Ltwi_wr_end\n\t"
        "dec r25\n\t"
        "sts s_wleft, r25\n\t"
        "lds r30, s_wptr\n\t"
        "lds r31, s_wptr+1\n\t"
        "ld r25, Z+\n\t"
        "sts %[twdr], r25\n\t"
        "sts s_wptr, r30\n\t"
        "sts s_wptr+1, r31\n\t"
        "ldi r24, %[go]\n\t"
        "rjmp .Ltwi_go\n"
        ".Ltwi_wr_end:\n\t"
        "lds r25, s_rleft\n\t"
        "tst r25\n\t"
        "breq .Ltwi_ok\n\t"
        "ldi r24, %[go_sta]\n\t" /* repeated START for the read */
        "rjmp .Ltwi_go\n"
        :
        : [twsr] "n"(_SFR_MEM_ADDR(TWSR)), [twdr] "n"(_SFR_MEM_ADDR(TWDR)),
          [twcr] "n"(_SFR_MEM_ADDR(TWCR)), [start] "M"(TW_START), [rep_start] "M"(TW_REP_START),
          [mt_sla_ack] "M"(TW_MT_SLA_ACK), [mt_sla_nack] "M"(TW_MT_SLA_NACK),
          [mt_data_ack] "M"(TW_MT_DATA_ACK), [mt_data_nack] "M"(TW_MT_DATA_NACK),
          [mr_sla_ack] "M"(TW_MR_SLA_ACK), [mr_sla_nack] "M"(TW_MR_SLA_NACK),
          [mr_data_ack] "M"(TW_MR_DATA_ACK), [mr_data_nack] "M"(TW_MR_DATA_NACK),
          [nack_addr] "M"(HAL_I2C_NACK_ADDR), [nack_data] "M"(HAL_I2C_NACK_DATA),
          [bus_error] "M"(HAL_I2C_BUS_ERROR), [go] "M"(CR_GO), [go_ack] "M"(CR_GO | _BV(TWEA)),
          [go_sta] "M"(CR_GO | _BV(TWSTA)), [stop] "M"(_BV(TWINT) | _BV(TWEN) | _BV(TWSTO)));
}

void hal_avr_i2c_init(void)
{
    PORTD |= _BV(PD0) | _BV(PD1); /* weak internal pull-ups on SCL/SDA (boards add 4.7k) */
    TWSR = 0;                     /* prescaler 1 */
    TWBR = TWBR_400K;
    TWCR = _BV(TWEN);
    s_busy = false;
}

/* Peripheral reset after a hung transfer: dropping TWEN releases SDA/SCL and clears the state
 * machine (and the interrupt enable). */
static void twi_reset(void)
{
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        TWCR = 0;
        TWCR = _BV(TWEN);
        s_busy = false;
    }
}

static uint8_t s_seen;       /* s_progress when the last progress was noticed */
static uint16_t s_seen_at;   /* Timer5 at that moment */

static hal_i2c_status_t twi_start(void)
{
    if (s_busy) {
        return HAL_I2C_BUSY;
    }
    /* The previous STOP must be on the bus before a new START (a few us; bounded). */
    uint16_t start = hal_avr_t5();
    while (TWCR & _BV(TWSTO)) {
        if ((uint16_t)(hal_avr_t5() - start) > STEP_TIMEOUT_TICKS) {
            twi_reset();
            return HAL_I2C_TIMEOUT;
        }
    }
    s_addr_phase = false;
    s_result = HAL_I2C_OK;
    s_busy = true;
    s_seen = s_progress;
    s_seen_at = hal_avr_t5();
    TWCR = CR_GO | _BV(TWSTA);
    return HAL_I2C_OK;
}

/* Non-blocking: BUSY while the interrupt sequencer runs; a step with no progress for the
 * timeout ends the transfer. */
hal_i2c_status_t hal_i2c_poll(void)
{
    if (!s_busy) {
        return (hal_i2c_status_t)s_result;
    }
    uint8_t p = s_progress;
    if (p != s_seen) {
        s_seen = p;
        s_seen_at = hal_avr_t5();
    } else if ((uint16_t)(hal_avr_t5() - s_seen_at) > STEP_TIMEOUT_TICKS) {
        twi_reset();
        s_result = HAL_I2C_TIMEOUT;
        return HAL_I2C_TIMEOUT;
    }
    return HAL_I2C_BUSY;
}

static hal_i2c_status_t twi_run(void)
{
    hal_i2c_status_t st = twi_start();
    if (st != HAL_I2C_OK) {
        return st;
    }
    while ((st = hal_i2c_poll()) == HAL_I2C_BUSY) {
        /* bounded: hal_i2c_poll gives up after STEP_TIMEOUT_TICKS without progress */
    }
    return st;
}

/* len 0 is an address probe: START, SLA+W, STOP. */
hal_i2c_status_t hal_i2c_write(uint8_t addr, const uint8_t *data, uint8_t len)
{
    if (s_busy) {
        return HAL_I2C_BUSY;
    }
    s_sla = (uint8_t)(addr << 1);
    s_wptr = data;
    s_wleft = len;
    s_rleft = 0;
    return twi_run();
}

static void twi_setup_read(uint8_t addr, uint8_t reg, uint8_t *buf, uint8_t len)
{
    s_sla = (uint8_t)(addr << 1);
    s_reg = reg;
    s_wptr = &s_reg;
    s_wleft = 1;
    s_rptr = buf;
    s_rleft = len;
}

/* Writes the register address, repeated START, reads len bytes (len 0: just sets the pointer). */
hal_i2c_status_t hal_i2c_read(uint8_t addr, uint8_t reg, uint8_t *buf, uint8_t len)
{
    if (s_busy) {
        return HAL_I2C_BUSY;
    }
    twi_setup_read(addr, reg, buf, len);
    return twi_run();
}

hal_i2c_status_t hal_i2c_read_start(uint8_t addr, uint8_t reg, uint8_t *buf, uint8_t len)
{
    if (s_busy) {
        return HAL_I2C_BUSY;
    }
    twi_setup_read(addr, reg, buf, len);
    return twi_start();
}

/* Nine SCL pulses with SDA released finish whatever byte a slave was sending when it lost
 * sync; then a STOP (SDA rising while SCL is high) and the TWI restarts. The pins are driven
 * open-drain style: output low, or input with the pull-up. */
void hal_i2c_recover(void)
{
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        TWCR = 0; /* the TWI lets go of SDA/SCL: the port pins take over */
        s_busy = false;
    }
    DDRD &= (uint8_t)~_BV(PD1); /* SDA released (pull-up) */
    for (uint8_t i = 0; i < 9; i++) {
        DDRD |= _BV(PD0); /* SCL low */
        hal_delay_us(3);
        DDRD &= (uint8_t)~_BV(PD0); /* SCL high */
        hal_delay_us(3);
    }
    DDRD |= _BV(PD1); /* SDA low while SCL is high ... */
    hal_delay_us(3);
    DDRD &= (uint8_t)~_BV(PD1); /* ... then released: STOP */
    hal_delay_us(3);
    hal_avr_i2c_init();
}
