/* crash.h - crash check: the vehicle is not flying any more, stop the motors.
 *
 * Trips when the attitude error (setpoint minus estimate, the larger of roll and pitch) stays
 * beyond `angle` for `time_s` (ArduPilot: 30 deg for 2 s), or when the vehicle is inverted
 * (cos(roll) cos(pitch) < 0) for `inv_time_s`. Only while armed and not landed.
 */
#ifndef CRASH_H
#define CRASH_H

#include <stdbool.h>

typedef enum { CRASH_NONE = 0, CRASH_ATTITUDE = 1, CRASH_INVERTED = 2 } crash_kind_t;

typedef struct {
    float angle;      /* rad */
    float time_s;     /* s */
    float inv_time_s; /* s */
} crash_config_t;

typedef struct {
    float timer, inv_timer; /* s the conditions have held */
} crash_t;

void crash_init(crash_t *c);
/* active: armed, not landed, check enabled. err_roll/err_pitch: setpoint - estimate, rad.
 * cos_tilt: att_t's (inverted below 0; never -0 or NaN, the sign bit is what is tested). */
crash_kind_t crash_update(crash_t *c, bool active, float err_roll, float err_pitch,
                          float cos_tilt, const crash_config_t *cfg, float dt);

#endif
