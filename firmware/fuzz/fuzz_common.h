/* fuzz_common.h - shared set-up of the libFuzzer targets (host only, clang -fsanitize=fuzzer).
 *
 * Each target boots the real native firmware (the sources of the SIL build, hal/native under
 * it) into a known state per input, so an input replays the same way every time, and checks the
 * invariants that must hold whatever arrives. A broken invariant aborts: libFuzzer keeps the
 * input as a crash.
 */
#ifndef FUZZ_COMMON_H
#define FUZZ_COMMON_H

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fc.h"
#include "hal/hal.h"
#include "hal/native/sim.h"
#include "sim/vbus.h"
#include "loop.h"
#include "telemetry/mav.h"
#include "telemetry/mav_auth.h"

#define FUZZ_CHECK(cond)                                                                 \
    do {                                                                                 \
        if (!(cond)) {                                                                   \
            fprintf(stderr, "invariant broken: %s (%s:%d)\n", #cond, __FILE__, __LINE__); \
            abort();                                                                     \
        }                                                                                \
    } while (0)

/* The key of the signed seed frames (tools/fuzz_seeds.py uses the same). */
static const uint8_t fuzz_key[MAV_AUTH_KEY_LEN] = {
    0x6d, 0x65, 0x67, 0x61, 0x66, 0x63, 0x2d, 0x66, 0x75, 0x7a, 0x7a, 0x2d, 0x6b, 0x65, 0x79, 0x21,
    0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08, 0x09, 0x0a, 0x0b, 0x0c, 0x0d, 0x0e, 0x0f};

static uint32_t fuzz_now;

/* A level, still MPU6050 on the bus, erased EEPROM (unless keep_eeprom), booted at t = 0. */
static inline void fuzz_boot(int keep_eeprom)
{
    fc_sim_reset();
    if (!keep_eeprom) {
        fc_sim_eeprom_erase();
    }
    vbus_device_t *d = vbus_device(0x68);
    d->present = true;
    d->regs[0x75] = 0x68; /* WHO_AM_I */
    d->regs[0x3F] = 0x10; /* +1 g on z (4096 counts) */
    fuzz_now = 0;
    fc_sim_set_time(0);
    loop_init(0);
}

static inline int fuzz_is_armed(void)
{
    return arm_is_armed(&fc_state()->arm);
}

/* Every parameter inside its own range: nothing can put a value there that param_set refuses. */
static inline void fuzz_check_params(void)
{
    for (uint16_t i = 0; i < PARAM_COUNT; i++) {
        param_result_t r = param_check(i, param_values[i]);
        FUZZ_CHECK(r == PARAM_OK || r == PARAM_ERR_ARMED);
    }
}

/* One loop tick; disarmed, the ESCs get the stop pulse whatever arrived. */
static inline void fuzz_tick(void)
{
    fuzz_now += HAL_TICK_US;
    fc_sim_set_time(fuzz_now);
    loop_tick(fuzz_now);
    if (!fuzz_is_armed()) {
        const fc_sim_hal_t *h = fc_sim_hal();
        for (int i = 0; i < HAL_ESC_COUNT; i++) {
            FUZZ_CHECK(h->esc_us[i] == 1000u);
        }
    }
    uint8_t sink[512];
    while (fc_sim_uart_tx_pop(sink, sizeof(sink)) > 0) {
    }
}

#endif
