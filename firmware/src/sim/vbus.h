/* vbus.h - a virtual I2C bus of register-file devices (host only).
 *
 * Devices behave like the real chips at the register level: a write sets the register pointer
 * and stores the following bytes with auto-increment; a read returns bytes from the pointer on.
 * The SIL's native HAL and the simavr TWI slave of sim_hil both serve the firmware from it, so
 * the real driver code runs unchanged against simulated sensors.
 */
#ifndef VBUS_H
#define VBUS_H

#include <stdbool.h>
#include <stdint.h>

enum {
    VBUS_MAX_DEVICES = 4,
    VBUS_REGS = 256,
    VBUS_FAULT_NONE = 0,
    VBUS_FAULT_NACK_DATA = 1, /* NACK after `after` bytes, for `count` transactions */
    VBUS_FAULT_TIMEOUT = 2    /* the transfer never completes, for `count` transactions */
};

typedef struct {
    uint8_t addr;
    bool present;
    uint8_t regs[VBUS_REGS];
    /* visible only while gate_addr's register gate_reg has gate_mask set (AK8963 behind the
     * MPU9250 bypass switch); gate_mask 0 = always visible */
    uint8_t gate_addr, gate_reg, gate_mask;
    /* reading register clear_trigger clears clear_mask in clear_reg (AK8963: ST2 ends DRDY) */
    uint8_t clear_trigger, clear_reg, clear_mask;
    /* nonzero: bit 0 of this register flips after each read of it -- the count of ADC noise a
     * real sensor's reading never lacks, for a bench board whose registers are set once */
    uint8_t noise_reg;
    uint8_t fault, fault_after;
    uint16_t fault_count;
    uint8_t ptr;
    uint32_t reads, writes;
} vbus_device_t;

/* Result codes match hal_i2c_status_t. */
typedef enum {
    VBUS_OK = 0,
    VBUS_NACK_ADDR = 1,
    VBUS_NACK_DATA = 2,
    VBUS_TIMEOUT = 3
} vbus_status_t;

void vbus_reset(void);
/* Adds (or returns the existing) device at a 7-bit address; NULL when the bus is full. */
vbus_device_t *vbus_device(uint8_t addr);
vbus_status_t vbus_write(uint8_t addr, const uint8_t *data, uint8_t len);
vbus_status_t vbus_read(uint8_t addr, uint8_t reg, uint8_t *buf, uint8_t len);

/* Byte-level access for a bus emulated one byte at a time (the simavr TWI slave). */
bool vbus_start(uint8_t addr); /* address phase: true = ACK */
bool vbus_byte_write(uint8_t addr, uint8_t byte, bool first);
uint8_t vbus_byte_read(uint8_t addr);

#endif
