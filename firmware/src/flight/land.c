/* land.c - land detector (collective low, 1 g, still, for a while). */
#include "flight/land.h"

#include <math.h>

void land_init(land_t *l, bool landed)
{
    l->landed = landed;
    l->timer = 0.0f;
}

bool land_update(land_t *l, float collective_us, float floor_us, float acc_up, float rate,
                 const land_config_t *cfg, float dt)
{
    if (!(collective_us <= floor_us)) {
        l->landed = false; /* throttle above the floor: flying or taking off */
        l->timer = 0.0f;
        return false;
    }
    if (fabsf(acc_up) <= cfg->acc_max && rate <= cfg->rate_max) {
        l->timer += dt;
        if (l->timer >= cfg->time_s) {
            l->landed = true;
        }
    } else {
        l->timer = 0.0f;
        l->landed = false;
    }
    return l->landed;
}
