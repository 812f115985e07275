/* fc_cache.h - the flight core's parameter-cache check, inline (fc.c, fc_imu.c, fc_safety.c
 * only: an internal header, not part of the SIL's cdef). */
#ifndef FC_CACHE_H
#define FC_CACHE_H

#include <stdbool.h>
#include <stdint.h>

#include "config/param.h"

/* param_generation() as the core's present entry (a tick part, a command) found it
 * (fc_param_sync): the core's caches compare it inline and call param_cache_stale only when it
 * moved (a call per cache and tick otherwise). A change inside the same entry is seen at the
 * next one: what the core sets itself (the level trims, fc_calibration_step) feeds only the
 * accelerometer's coefficients, which a tick takes before the calibration step. */
extern uint16_t fc_param_gen;
/* The caches that are never held share that generation: one bit each, all cleared when it moves
 * (a cache of its own costs 3 bytes and a 16-bit compare). */
extern uint8_t fc_param_built;
enum {
    FC_PC_ACC_TILT = 0x01,
    FC_PC_STICK_SCALE = 0x02,
    FC_PC_STICKS = 0x04,
    FC_PC_CTRL = 0x08,
    FC_PC_MIX = 0x10,
    FC_PC_RX_TIMEOUT = 0x20,
    FC_PC_IMU = 0x40,
    FC_PC_COMPASS = 0x80 /* status: compass_refresh once per generation */
};

static inline __attribute__((always_inline)) void fc_param_sync(void)
{
    uint16_t g = param_generation();
    if (g != fc_param_gen) {
        fc_param_gen = g;
        fc_param_built = 0u;
    }
}

/* True once per generation for the cache `bit` (FC_PC_*): rebuild it then. */
static inline __attribute__((always_inline)) bool fc_param_stale_bit(uint8_t bit)
{
    if (fc_param_built & bit) {
        return false;
    }
    fc_param_built |= bit;
    return true;
}

/* A cache that may be held (param_cache_stale's hold): its own generation. */
static inline __attribute__((always_inline)) bool fc_param_stale(param_cache_t *c, bool hold)
{
    if (c->built && (c->gen == fc_param_gen || hold)) {
        return false;
    }
    return param_cache_stale(c, hold);
}

/* A switch parameter (0 or 1) is on: its value >= 0.5 (fc.c; one copy of the float compare's
 * call; the values are finite, param_check sees to it). */
bool fc_param_on(param_id_t id);

#endif
