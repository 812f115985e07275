/* sim.h - what the SIL drives: the native HAL's injection and observation points.
 *
 * Exported names start with fc_ (a bare `step` in a cffi module has crashed: glibc exports a
 * weak one). Everything here is host-only.
 */
#ifndef SIM_H
#define SIM_H

#include <stdbool.h>
#include <stdint.h>

#include "sim/vbus.h"

enum { FC_SIM_RC_RING = 64, FC_SIM_UART_RING = 4096 };

typedef struct {
    uint32_t now_us;
    uint16_t esc_us[4];
    uint32_t esc_writes;
    uint16_t adc;
    bool led;
    uint32_t watchdog_kicks;
    uint32_t delay_us_total;    /* time drivers asked to wait (not slept on the host) */
    uint16_t rc_dropped;
    uint16_t uart_tx_capacity;  /* like the board's TX ring: the link can back up */
    uint32_t uart_rx_dropped;
    uint32_t eeprom_writes;     /* bytes actually changed */
    uint32_t i2c_recoveries;    /* hal_i2c_recover() calls (IMU re-initialisation) */
    uint32_t reboots;           /* hal_reboot() requests: the SIL re-initialises on a change */
} fc_sim_hal_t;

/* Clears HAL state and the virtual bus; the EEPROM keeps its content (it is non-volatile). */
void fc_sim_reset(void);
fc_sim_hal_t *fc_sim_hal(void);
void fc_sim_set_time(uint32_t now_us);
/* Queue a receiver edge as the pin-change ISR would capture it. False if the ring is full. */
bool fc_sim_rc_edge(uint8_t levels, uint16_t stamp);
uint16_t fc_sim_uart_rx_push(const uint8_t *data, uint16_t len);
uint16_t fc_sim_uart_tx_pop(uint8_t *out, uint16_t max);
uint8_t *fc_sim_eeprom(void);
void fc_sim_eeprom_erase(void);

#endif
