/* fc_cache.h - the flight core's parameter-cache check, inline (fc.c, fc_imu.c only: an
 * internal header, not part of the SIL's cdef). */
#ifndef FC_CACHE_H
#define FC_CACHE_H

#include <stdbool.h>
#include <stdint.h>

#include "config/param.h"

/* param_generation() as the core's present entry (a tick part, a command) found it: the core's
 * caches compare it inline and call param_cache_stale only when it moved (a call per cache and
 * tick otherwise). A change inside the same entry is seen at the next one: what the core sets
 * itself (the level trims, fc_calibration_step) feeds only the accelerometer's coefficients,
 * which a tick takes before the calibration step. */
extern uint16_t fc_param_gen;
static inline __attribute__((always_inline)) bool fc_param_stale(param_cache_t *c, bool hold)
{
    if (c->built && (c->gen == fc_param_gen || hold)) {
        return false;
    }
    return param_cache_stale(c, hold);
}

#endif
