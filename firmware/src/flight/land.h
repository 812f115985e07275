/* land.h - land detector: is the vehicle sitting on the ground?
 *
 * Landed when, for `time_s` without a break: the collective is at or below the descent floor
 * (hover minus LAND_FLOOR: in the air that collective would make it sink, so an unaccelerated
 * vehicle at it is carried by the ground), the vertical acceleration is near zero (the
 * accelerometer reads 1 g) and the body rates are small. A collective above the floor ends
 * "landed" at once (taking off). Disarmed counts as landed. Used by the failsafe landing
 * (touchdown), the disarm guards, and the crash check (not on the ground).
 */
#ifndef LAND_H
#define LAND_H

#include <stdbool.h>

typedef struct {
    float acc_max;  /* m/s^2: |vertical acceleration| counted as at rest */
    float rate_max; /* rad/s: largest body rate counted as still */
    float time_s;   /* s the conditions must hold */
} land_config_t;

typedef struct {
    bool landed;
    float timer; /* s the conditions have held */
} land_t;

void land_init(land_t *l, bool landed);
/* collective_us: the collective flown (before battery compensation); floor_us: the descent
 * floor; acc_up: vertical acceleration, m/s^2; rate: largest |body rate|, rad/s. */
bool land_update(land_t *l, float collective_us, float floor_us, float acc_up, float rate,
                 const land_config_t *cfg, float dt);

#endif
