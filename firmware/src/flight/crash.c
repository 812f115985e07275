/* crash.c - crash check on the attitude error and on inversion. */
#include "flight/crash.h"

#include <math.h>

#include "flight/units.h"

void crash_init(crash_t *c)
{
    c->timer = c->inv_timer = 0.0f;
}

crash_kind_t crash_update(crash_t *c, bool active, float err_roll, float err_pitch,
                          float cos_tilt, const crash_config_t *cfg, float dt)
{
    if (!active) {
        crash_init(c);
        return CRASH_NONE;
    }
    /* the larger |error| beyond the angle, on the bits: both errors are finite (differences
     * of finite angles), the angle a positive parameter */
    uint32_t er = units_bits(err_roll) & 0x7FFFFFFFu, ep = units_bits(err_pitch) & 0x7FFFFFFFu;
    c->timer = (er > units_bits(cfg->angle) || ep > units_bits(cfg->angle)) ? c->timer + dt : 0.0f;
    /* upside down: cos_tilt < 0, on its sign bit (att_t's cos_tilt is a converted integer
     * product, never -0 or NaN) */
    bool inverted = (int32_t)units_bits(cos_tilt) < 0;
    c->inv_timer = inverted ? c->inv_timer + dt : 0.0f;
    if (inverted && c->inv_timer >= cfg->inv_time_s) {
        return CRASH_INVERTED;
    }
    if (c->timer >= cfg->time_s) {
        return CRASH_ATTITUDE;
    }
    return CRASH_NONE;
}
