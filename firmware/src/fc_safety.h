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

/* The failsafe phases' step (fs_update) with its configuration from the parameters, and the
 * arming hold time. */
fs_phase_t fc_safety_fs_update(fs_t *fs, const fs_input_t *in, uint32_t now_us);
uint32_t fc_safety_arm_hold_us(void);
void fc_safety_init(fc_t *f);
/* The slow step (dt: time since the last one). */
void fc_safety_step(fc_t *f, float dt);
/* The battery step (dt: time since the last one, which is f->bat_dt_us; the filter and the
 * states take that integer): filter, low/crit/implausible, gain. */
void fc_safety_battery(fc_t *f, float dt);
/* The descent floor of the land detector: learned hover minus LAND_FLOOR. */
float fc_safety_floor_us(const fc_t *f);

#endif
