/* hal.h - the only door to hardware.
 *
 * One implementation per target: hal/avr (ATmega2560 registers) and hal/native (host, driven by
 * the SIL). Flight code includes this header and nothing below it. The header is kept free of
 * macros in declarations so the cffi build can read it after stripping preprocessor lines.
 */
#ifndef HAL_H
#define HAL_H

#include <stdbool.h>
#include <stdint.h>

enum {
    HAL_ESC_COUNT = 4,
    HAL_RC_PINS = 5,          /* PB0..PB4 */
    HAL_TIMER_TICKS_PER_US = 2, /* free-running timer: 0.5 us per tick */
    HAL_TICK_US = 4000,       /* 250 Hz loop */
    HAL_EEPROM_SIZE = 4096
};

typedef enum {
    HAL_I2C_OK = 0,
    HAL_I2C_NACK_ADDR = 1,   /* nobody answered the address: device absent */
    HAL_I2C_NACK_DATA = 2,   /* device stopped acknowledging mid-transfer */
    HAL_I2C_TIMEOUT = 3,     /* bus did not complete within the bounded wait */
    HAL_I2C_BUS_ERROR = 4,
    HAL_I2C_BUSY = 5         /* a started read is still on the bus (hal_i2c_poll) */
} hal_i2c_status_t;

/* One receiver edge as stamped by the pin-change ISR. */
typedef struct {
    uint8_t levels;  /* PINB & 0x1F after the change */
    uint16_t stamp;  /* free-running timer, 0.5 us ticks */
} hal_rc_edge_t;

void hal_init(void);

/* Time. hal_micros() is monotonic (wraps after 71 min); hal_timer_now() is the 0.5 us timer. */
uint32_t hal_micros(void);
uint16_t hal_timer_now(void);
/* Blocks until the next 4 ms frame starts; returns the frames elapsed since the last call
 * (1 = on time, >1 = overrun). Only the entry point calls it. */
uint8_t hal_tick_wait(void);
/* Microseconds since the current 4 ms frame started (HAL_TICK_US once the next frame has begun):
 * lets optional work (signature hashing) use only what the tick leaves over. The native build
 * answers 0: the host has no frame to run out of. */
uint16_t hal_frame_elapsed_us(void);
/* Bounded busy delay, for driver start-up sequences only. */
void hal_delay_us(uint16_t us);

/* ESC pulses in microseconds, latched at the next PWM frame (glitch-free). */
void hal_esc_write(const uint16_t us[HAL_ESC_COUNT]);

/* Receiver edges captured since the last call (oldest first); returns how many were copied. */
uint8_t hal_rc_read_edges(hal_rc_edge_t *out, uint8_t max);
/* Edges lost because the capture ring was full. */
uint16_t hal_rc_dropped(void);

/* I2C master, 7-bit addresses. Every call returns within a bounded time. */
hal_i2c_status_t hal_i2c_write(uint8_t addr, const uint8_t *data, uint8_t len);
hal_i2c_status_t hal_i2c_read(uint8_t addr, uint8_t reg, uint8_t *buf, uint8_t len);
/* The same read without waiting: the loop computes while the bus works (a 14-byte IMU read is
 * 0.4 ms, a tenth of the tick). buf must stay valid until hal_i2c_poll() stops saying BUSY; the
 * transfer is bounded by the same per-byte timeout as the blocking calls. */
hal_i2c_status_t hal_i2c_read_start(uint8_t addr, uint8_t reg, uint8_t *buf, uint8_t len);
hal_i2c_status_t hal_i2c_poll(void);
/* Bus recovery for a slave that holds SDA low (reset mid-byte): the controller lets go of the
 * bus, clocks SCL nine times with SDA released, sends a STOP and starts again. About 50 us. */
void hal_i2c_recover(void);

/* UART0 (USB), interrupt-driven rings. Neither call blocks. */
uint16_t hal_uart_read(uint8_t *buf, uint16_t max);
uint16_t hal_uart_write(const uint8_t *buf, uint16_t len); /* returns bytes accepted */
uint16_t hal_uart_tx_free(void);

/* Battery divider on A0, raw 10-bit counts of the latest conversion (never waits). */
uint16_t hal_adc_battery(void);

/* EEPROM. Writes skip bytes that already hold the value (wear, time). */
void hal_eeprom_read(uint16_t addr, uint8_t *buf, uint16_t len);
void hal_eeprom_write(uint16_t addr, const uint8_t *buf, uint16_t len);
/* One byte without waiting: false while the EEPROM is still busy with the previous byte (the
 * caller tries again next tick); true once the byte holds the value or its write has started. */
bool hal_eeprom_try_write(uint16_t addr, uint8_t value);

void hal_led_set(bool on);
void hal_watchdog_kick(void);
/* Restarts the board (the AVR through the watchdog; it does not return there). The native HAL
 * counts the request and returns: the SIL then boots the flight core again. */
void hal_reboot(void);

#endif
