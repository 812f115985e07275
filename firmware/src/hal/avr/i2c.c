/* i2c.c - TWI master, 400 kHz, polled, every wait bounded by the 0.5 us timer. */
#include <avr/io.h>
#include <util/twi.h>

#include "hal/hal.h"
#include "hal/avr/hal_avr.h"

/* SCL = F_CPU / (16 + 2 * TWBR * prescaler) = 16 MHz / (16 + 24) = 400 kHz. */
#define TWBR_400K 12u
/* One byte at 400 kHz takes 22.5 us; allow ~1 ms per step (clock stretching, slow parts). */
#define STEP_TIMEOUT_TICKS (1000u * HAL_TIMER_TICKS_PER_US)

void hal_avr_i2c_init(void)
{
    PORTD |= _BV(PD0) | _BV(PD1); /* weak internal pull-ups on SCL/SDA (boards add 4.7k) */
    TWSR = 0;                     /* prescaler 1 */
    TWBR = TWBR_400K;
    TWCR = _BV(TWEN);
}

/* Peripheral reset after a hung transfer: disabling TWEN releases SDA/SCL and clears the
 * state machine. */
static void twi_reset(void)
{
    TWCR = 0;
    TWCR = _BV(TWEN);
}

/* Waits for TWINT; false on timeout. */
static bool twi_wait(void)
{
    uint16_t start = hal_avr_t5();
    while (!(TWCR & _BV(TWINT))) {
        if ((uint16_t)(hal_avr_t5() - start) > STEP_TIMEOUT_TICKS)
            return false;
    }
    return true;
}

/* Issues a STOP and waits (bounded) for the bus to finish it. */
static void twi_stop(void)
{
    TWCR = _BV(TWINT) | _BV(TWEN) | _BV(TWSTO);
    uint16_t start = hal_avr_t5();
    while (TWCR & _BV(TWSTO)) {
        if ((uint16_t)(hal_avr_t5() - start) > STEP_TIMEOUT_TICKS) {
            twi_reset();
            return;
        }
    }
}

/* Ends a transfer with status st: timeouts and bus errors reset the peripheral, the rest
 * release the bus with a STOP. */
static hal_i2c_status_t twi_end(hal_i2c_status_t st)
{
    if (st == HAL_I2C_TIMEOUT || st == HAL_I2C_BUS_ERROR)
        twi_reset();
    else
        twi_stop();
    return st;
}

/* START or repeated START, then SLA+R/W. */
static hal_i2c_status_t twi_start(uint8_t sla)
{
    TWCR = _BV(TWINT) | _BV(TWEN) | _BV(TWSTA);
    if (!twi_wait())
        return HAL_I2C_TIMEOUT;
    uint8_t st = TW_STATUS;
    if (st != TW_START && st != TW_REP_START)
        return HAL_I2C_BUS_ERROR;
    TWDR = sla;
    TWCR = _BV(TWINT) | _BV(TWEN);
    if (!twi_wait())
        return HAL_I2C_TIMEOUT;
    st = TW_STATUS;
    if (st == TW_MT_SLA_ACK || st == TW_MR_SLA_ACK)
        return HAL_I2C_OK;
    if (st == TW_MT_SLA_NACK || st == TW_MR_SLA_NACK)
        return HAL_I2C_NACK_ADDR;
    return HAL_I2C_BUS_ERROR; /* arbitration lost or bus error */
}

static hal_i2c_status_t twi_send(uint8_t b)
{
    TWDR = b;
    TWCR = _BV(TWINT) | _BV(TWEN);
    if (!twi_wait())
        return HAL_I2C_TIMEOUT;
    uint8_t st = TW_STATUS;
    if (st == TW_MT_DATA_ACK)
        return HAL_I2C_OK;
    if (st == TW_MT_DATA_NACK)
        return HAL_I2C_NACK_DATA;
    return HAL_I2C_BUS_ERROR;
}

hal_i2c_status_t hal_i2c_write(uint8_t addr, const uint8_t *data, uint8_t len)
{
    hal_i2c_status_t st = twi_start((uint8_t)(addr << 1) | TW_WRITE);
    for (uint8_t i = 0; st == HAL_I2C_OK && i < len; i++)
        st = twi_send(data[i]);
    return twi_end(st);
}

hal_i2c_status_t hal_i2c_read(uint8_t addr, uint8_t reg, uint8_t *buf, uint8_t len)
{
    hal_i2c_status_t st = twi_start((uint8_t)(addr << 1) | TW_WRITE);
    if (st == HAL_I2C_OK)
        st = twi_send(reg);
    if (st == HAL_I2C_OK && len > 0)
        st = twi_start((uint8_t)(addr << 1) | TW_READ);
    for (uint8_t i = 0; st == HAL_I2C_OK && i < len; i++) {
        bool last = (uint8_t)(i + 1u) == len;
        /* ACK every byte but the last, which is NACKed to end the read. */
        TWCR = last ? (uint8_t)(_BV(TWINT) | _BV(TWEN))
                    : (uint8_t)(_BV(TWINT) | _BV(TWEN) | _BV(TWEA));
        if (!twi_wait()) {
            st = HAL_I2C_TIMEOUT;
            break;
        }
        uint8_t s = TW_STATUS;
        if (s != (last ? TW_MR_DATA_NACK : TW_MR_DATA_ACK)) {
            st = HAL_I2C_BUS_ERROR;
            break;
        }
        buf[i] = TWDR;
    }
    return twi_end(st);
}
