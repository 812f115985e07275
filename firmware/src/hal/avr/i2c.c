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

static volatile bool s_busy;
static volatile uint8_t s_progress; /* bumped by every interrupt: the watchdog of a transfer */
static volatile uint8_t s_result;   /* hal_i2c_status_t */
static volatile bool s_addr_phase;  /* the last byte sent was SLA+W/R */
static uint8_t s_sla;               /* 7-bit address << 1 */
static const uint8_t *s_wbuf;
static uint8_t s_wlen, s_widx;
static uint8_t *s_rbuf;
static uint8_t s_rlen, s_ridx;
static uint8_t s_reg; /* register address for reads */

static void twi_done(uint8_t result)
{
    s_result = result;
    TWCR = _BV(TWINT) | _BV(TWEN) | _BV(TWSTO); /* STOP, interrupt off */
    s_busy = false;
}

ISR(TWI_vect)
{
    uint8_t st = TW_STATUS;
    s_progress++;
    switch (st) {
    case TW_START:
    case TW_REP_START:
        /* the first START carries SLA+W (register or data), the repeated one SLA+R */
        TWDR = (st == TW_START) ? (uint8_t)(s_sla | TW_WRITE) : (uint8_t)(s_sla | TW_READ);
        s_addr_phase = true;
        TWCR = CR_GO;
        break;
    case TW_MT_SLA_ACK:
    case TW_MT_DATA_ACK: /* simavr 1.6 also reports an ACKed SLA+W with 0x28 */
        s_addr_phase = false;
        if (s_widx < s_wlen) {
            TWDR = s_wbuf ? s_wbuf[s_widx] : s_reg;
            s_widx++;
            TWCR = CR_GO;
        } else if (s_rlen) {
            TWCR = CR_GO | _BV(TWSTA); /* repeated START for the read */
        } else {
            twi_done(HAL_I2C_OK);
        }
        break;
    case TW_MT_SLA_NACK:
        twi_done(HAL_I2C_NACK_ADDR);
        break;
    case TW_MT_DATA_NACK: /* simavr 1.6 also reports a NACKed SLA+W with 0x30 */
        twi_done(s_addr_phase ? HAL_I2C_NACK_ADDR : HAL_I2C_NACK_DATA);
        break;
    case TW_MR_SLA_ACK:
        s_addr_phase = false;
        /* ACK every byte but the last, which is NACKed to end the read */
        TWCR = (s_rlen > 1) ? (uint8_t)(CR_GO | _BV(TWEA)) : (uint8_t)CR_GO;
        break;
    case TW_MR_DATA_ACK:
        s_rbuf[s_ridx++] = TWDR;
        TWCR = ((uint8_t)(s_ridx + 1u) < s_rlen) ? (uint8_t)(CR_GO | _BV(TWEA)) : (uint8_t)CR_GO;
        break;
    case TW_MR_DATA_NACK:
        s_rbuf[s_ridx++] = TWDR;
        twi_done(HAL_I2C_OK);
        break;
    case TW_MR_SLA_NACK:
        twi_done(HAL_I2C_NACK_ADDR);
        break;
    default: /* arbitration lost (0x38), bus error (0x00), anything unexpected */
        twi_done(HAL_I2C_BUS_ERROR);
        break;
    }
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
    s_widx = 0;
    s_ridx = 0;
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
    s_wbuf = data;
    s_wlen = len;
    s_rlen = 0;
    return twi_run();
}

static void twi_setup_read(uint8_t addr, uint8_t reg, uint8_t *buf, uint8_t len)
{
    s_sla = (uint8_t)(addr << 1);
    s_reg = reg;
    s_wbuf = NULL; /* send s_reg */
    s_wlen = 1;
    s_rbuf = buf;
    s_rlen = len;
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
