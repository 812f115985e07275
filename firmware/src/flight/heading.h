/* heading.h - magnetic heading fused into the gyro-integrated yaw (complementary filter).
 *
 * The calibrated field in body FRD axes is rotated into the horizontal plane with the attitude's
 * roll and pitch (tilt compensation), its direction gives the magnetic heading, the declination
 * makes it true heading, and yaw is pulled towards it with time constant tau. The first accepted
 * sample after a reset sets yaw outright, so the heading is right from the start rather than
 * converging from 0. A sample is rejected (yaw stays gyro-only for it) while the field strength
 * is outside the window around the calibrated strength (a motor current, a steel table) or the
 * horizontal part of the field is too small for a direction (nose near vertical).
 *
 * In integers (the attitude's Q15 sin/cos, the field in mG Q4, flight/fxq_trig.c's atan2, the
 * yaw in rad Q26): in float one update cost 6,300 AVR cycles, 2,950 of them avr-libc's atan2f.
 * No square root: the field window compares squared norms. The flight core runs it on a tick
 * that carries no other slow work.
 */
#ifndef HEADING_H
#define HEADING_H

#include <stdbool.h>
#include <stdint.h>

#include "flight/attitude.h"

typedef struct {
    bool aligned;       /* yaw was set from the magnetometer since the last reset */
    bool used;          /* the last sample corrected yaw */
    uint32_t accepted;  /* samples that corrected yaw */
    uint16_t rejected;  /* samples refused (field strength or geometry; tests) */
} hdg_t;

typedef struct {
    /* the accepted |m|^2 range and the smallest usable horizontal |m|^2, squared norms of
     * mG Q4; the fraction of the error removed per sample (period / (tau + period)) Q30; the
     * declination (east positive), rad Q26 */
    uint32_t lo2_q, hi2_q, horiz2_min_q;
    int32_t gain_q, decl_q;
} hdg_config_t;

void hdg_reset(hdg_t *h);
/* Builds the configuration from the parameters' values: calibrated field strength [mG], window
 * (fraction), time constant [s], declination [deg], and the magnetometer's sample period [s].
 * Called only when a parameter changed (it divides). False when the magnetometer is not to be
 * used (uncalibrated: field 0, or tau 0). */
bool hdg_configure(hdg_config_t *c, float field_mg, float window, float tau_s, float decl_deg,
                   float period_s);
/* One calibrated sample m [mG, body FRD]: corrects a->yaw; true when it was used. */
bool hdg_update(hdg_t *h, att_t *a, const float m[3], const hdg_config_t *c);
/* The same with m in mG Q13 (sensors/compass.c's integers). */
bool hdg_update_q(hdg_t *h, att_t *a, const int32_t m[3], const hdg_config_t *c);

#endif
