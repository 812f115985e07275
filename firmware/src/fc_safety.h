/* fc_safety.h - the flight core's failsafes and guards, around the flight/ modules.
 *
 * Runs at the slow rate (a free tick out of five): vertical estimate, hover learning, land
 * detector, crash check, failsafe landing collective, battery states. The loop calls it with
 * the core state; everything here is a decision on fc_t the loop then applies.
 */
#ifndef FC_SAFETY_H
#define FC_SAFETY_H

#include <stdbool.h>
#include <stdint.h>

#include "fc.h"

/* Configurations derived from the parameters, rebuilt when a parameter changes. */
typedef struct {
    vert_config_t vert;
    land_config_t land;
    crash_config_t crash;
    fs_config_t fs;
    uint32_t arm_hold_us;
    float acc_offset[3]; /* m/s^2, the accelerometer trims as vert_update subtracts them */
    bool crash_check;    /* CRASH_CHECK on */
} fc_safety_cfg_t;

const fc_safety_cfg_t *fc_safety_config(void);
void fc_safety_init(fc_t *f);
/* The slow step (dt: time since the last one). */
void fc_safety_step(fc_t *f, float dt);
/* The battery step (dt: time since the last one, which is f->bat_dt_us; the filter and the
 * states take that integer): filter, low/crit/implausible, gain. */
void fc_safety_battery(fc_t *f, float dt);
/* The descent floor of the land detector: learned hover minus LAND_FLOOR. */
float fc_safety_floor_us(const fc_t *f);

#endif
