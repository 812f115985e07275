/* hal_native.c - the HAL on the host: every input is injected by the SIL, every output kept. */
#include <string.h>

#include "hal/hal.h"
#include "hal/native/sim.h"
#include "sim/vbus.h"

static fc_sim_hal_t sim;
static hal_rc_edge_t rc_ring[FC_SIM_RC_RING];
static uint8_t rc_head, rc_count;
static uint8_t uart_rx[FC_SIM_UART_RING];
static uint16_t uart_rx_head, uart_rx_count;
static uint8_t uart_tx[FC_SIM_UART_RING];
static uint16_t uart_tx_head, uart_tx_count;
static uint8_t eeprom[HAL_EEPROM_SIZE];
static bool eeprom_ready;

enum { FC_SIM_UART_TX_DEFAULT = 256 }; /* the AVR build's TX ring */

void fc_sim_reset(void)
{
    memset(&sim, 0, sizeof(sim));
    for (int i = 0; i < HAL_ESC_COUNT; i++) {
        sim.esc_us[i] = 1000;
    }
    sim.uart_tx_capacity = FC_SIM_UART_TX_DEFAULT;
    rc_head = rc_count = 0;
    uart_rx_head = uart_rx_count = 0;
    uart_tx_head = uart_tx_count = 0;
    vbus_reset();
    if (!eeprom_ready) {
        fc_sim_eeprom_erase();
    }
}

fc_sim_hal_t *fc_sim_hal(void)
{
    return &sim;
}

void fc_sim_set_time(uint32_t now_us)
{
    sim.now_us = now_us;
}

bool fc_sim_rc_edge(uint8_t levels, uint16_t stamp)
{
    if (rc_count >= FC_SIM_RC_RING) {
        sim.rc_dropped++;
        return false;
    }
    uint8_t slot = (uint8_t)((rc_head + rc_count) % FC_SIM_RC_RING);
    rc_ring[slot].levels = levels;
    rc_ring[slot].stamp = stamp;
    rc_count++;
    return true;
}

uint16_t fc_sim_uart_rx_push(const uint8_t *data, uint16_t len)
{
    uint16_t n = 0;
    while (n < len && uart_rx_count < FC_SIM_UART_RING) {
        uart_rx[(uart_rx_head + uart_rx_count) % FC_SIM_UART_RING] = data[n++];
        uart_rx_count++;
    }
    sim.uart_rx_dropped += (uint32_t)(len - n);
    return n;
}

uint16_t fc_sim_uart_tx_pop(uint8_t *out, uint16_t max)
{
    uint16_t n = 0;
    while (n < max && uart_tx_count > 0) {
        out[n++] = uart_tx[uart_tx_head];
        uart_tx_head = (uint16_t)((uart_tx_head + 1) % FC_SIM_UART_RING);
        uart_tx_count--;
    }
    return n;
}

uint8_t *fc_sim_eeprom(void)
{
    return eeprom;
}

void fc_sim_eeprom_erase(void)
{
    memset(eeprom, 0xFF, sizeof(eeprom)); /* an erased AVR EEPROM reads 0xFF */
    eeprom_ready = true;
}

/* ---- hal.h ---- */

void hal_init(void)
{
}

uint32_t hal_micros(void)
{
    return sim.now_us;
}

uint16_t hal_timer_now(void)
{
    return (uint16_t)(sim.now_us * HAL_TIMER_TICKS_PER_US);
}

uint16_t hal_frame_elapsed_us(void)
{
    return 0;
}

uint8_t hal_tick_wait(void)
{
    return 1; /* the SIL calls loop_tick itself, in lockstep */
}

void hal_delay_us(uint16_t us)
{
    sim.delay_us_total += us;
}

void hal_esc_write(const uint16_t us[HAL_ESC_COUNT])
{
    for (int i = 0; i < HAL_ESC_COUNT; i++) {
        uint16_t v = us[i];
        sim.esc_us[i] = (v < 1000) ? 1000 : ((v > 2000) ? 2000 : v);
    }
    sim.esc_writes++;
}

uint8_t hal_rc_read_edges(hal_rc_edge_t *out, uint8_t max)
{
    uint8_t n = 0;
    while (n < max && rc_count > 0) {
        out[n++] = rc_ring[rc_head];
        rc_head = (uint8_t)((rc_head + 1) % FC_SIM_RC_RING);
        rc_count--;
    }
    return n;
}

uint16_t hal_rc_dropped(void)
{
    return sim.rc_dropped;
}

hal_i2c_status_t hal_i2c_write(uint8_t addr, const uint8_t *data, uint8_t len)
{
    return (hal_i2c_status_t)vbus_write(addr, data, len);
}

hal_i2c_status_t hal_i2c_read(uint8_t addr, uint8_t reg, uint8_t *buf, uint8_t len)
{
    return (hal_i2c_status_t)vbus_read(addr, reg, buf, len);
}

/* The host bus completes at once: the started read is done before the first poll. */
static hal_i2c_status_t i2c_last = HAL_I2C_OK;

hal_i2c_status_t hal_i2c_read_start(uint8_t addr, uint8_t reg, uint8_t *buf, uint8_t len)
{
    i2c_last = (hal_i2c_status_t)vbus_read(addr, reg, buf, len);
    return HAL_I2C_OK;
}

hal_i2c_status_t hal_i2c_poll(void)
{
    return i2c_last;
}

/* The virtual bus cannot hang: counting the recoveries is what tests look at. */
void hal_i2c_recover(void)
{
    sim.i2c_recoveries++;
    i2c_last = HAL_I2C_OK;
}

uint16_t hal_uart_read(uint8_t *buf, uint16_t max)
{
    uint16_t n = 0;
    while (n < max && uart_rx_count > 0) {
        buf[n++] = uart_rx[uart_rx_head];
        uart_rx_head = (uint16_t)((uart_rx_head + 1) % FC_SIM_UART_RING);
        uart_rx_count--;
    }
    return n;
}

uint16_t hal_uart_tx_free(void)
{
    uint16_t cap = sim.uart_tx_capacity;
    if (cap > FC_SIM_UART_RING) {
        cap = FC_SIM_UART_RING;
    }
    return (uart_tx_count >= cap) ? 0 : (uint16_t)(cap - uart_tx_count);
}

uint16_t hal_uart_write(const uint8_t *buf, uint16_t len)
{
    uint16_t free_bytes = hal_uart_tx_free();
    uint16_t n = (len < free_bytes) ? len : free_bytes;
    for (uint16_t i = 0; i < n; i++) {
        uart_tx[(uart_tx_head + uart_tx_count) % FC_SIM_UART_RING] = buf[i];
        uart_tx_count++;
    }
    return n;
}

uint16_t hal_adc_battery(void)
{
    return sim.adc;
}

void hal_eeprom_read(uint16_t addr, uint8_t *buf, uint16_t len)
{
    for (uint16_t i = 0; i < len; i++) {
        uint32_t a = (uint32_t)addr + i;
        buf[i] = (a < HAL_EEPROM_SIZE) ? eeprom[a] : 0xFF;
    }
}

void hal_eeprom_write(uint16_t addr, const uint8_t *buf, uint16_t len)
{
    for (uint16_t i = 0; i < len; i++) {
        uint32_t a = (uint32_t)addr + i;
        if (a < HAL_EEPROM_SIZE && eeprom[a] != buf[i]) {
            eeprom[a] = buf[i];
            sim.eeprom_writes++;
        }
    }
}

bool hal_eeprom_try_write(uint16_t addr, uint8_t value)
{
    hal_eeprom_write(addr, &value, 1);
    return true;
}

void hal_led_set(bool on)
{
    sim.led = on;
}

void hal_watchdog_kick(void)
{
    sim.watchdog_kicks++;
}

void hal_reboot(void)
{
    sim.reboots++;
}
