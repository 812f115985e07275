/* vertical.h - vertical acceleration and speed from the accelerometer, hover-throttle learning.
 *
 * There is no barometer: the vertical speed is the accelerometer's specific force along the
 * estimated vertical, bias removed, integrated with a leak (time constant tau) so a bias error
 * can only offset it, never make it run away. The hover collective is learned in flight the way
 * ArduPilot's MOT_THST_HOVER is: a slow filter of the collective while level and unaccelerated,
 * clamped to a band.
 *
 * The raw accelerometer counts are summed every loop tick (three integer additions); the rest
 * runs at the slow rate (about 50 Hz), where the vertical moves slowly enough.
 */
#ifndef VERTICAL_H
#define VERTICAL_H

#include <stdbool.h>
#include <stdint.h>

typedef struct {
    float inv_tau;      /* 1/s, leak of the speed estimate (1 / VZ_TAU) */
    float inv_hover_tc; /* 1/s, hover learning rate (1 / HOVER_TC), 0: learning off */
    float hover_min_us, hover_max_us; /* band the learned hover stays in */
    float cos_level;    /* learning only while cos(roll) cos(pitch) is above this (> 0) */
} vert_config_t;

typedef struct {
    int32_t raw_sum[3]; /* raw accelerometer counts summed since the last update */
    uint8_t n;          /* samples in raw_sum */
    float acc_up;       /* m/s^2 up, bias removed, mean of the last slow period */
    float acc_up_lpf;   /* m/s^2, acc_up low-passed (~40 ms) for the land detector */
    float vz;           /* m/s up, leaky integral of acc_up */
    float bias;         /* m/s^2, what acc_up reads at rest (accelerometer z bias) */
    float hover_us;     /* learned hover collective, us */
} vert_t;

void vert_init(vert_t *v, float hover_seed_us);
/* Every tick: one raw accelerometer sample (sensor counts). */
void vert_accumulate(vert_t *v, const int16_t raw[3]);
/* Slow step: the mean raw sample becomes the body specific force (m/s^2, FRD) as
 * raw * scale[i] - offset[i] per axis, is projected on the vertical of the attitude (roll,
 * pitch, cos_tilt = cos(roll) cos(pitch)), and updates acc_up and vz. at_rest: the vehicle sits
 * still on
 * the ground (disarmed): the bias is learned quickly then and the speed is zero. bias_learn: in
 * flight, the long-run mean vertical acceleration is zero: the bias follows it slowly. */
void vert_update(vert_t *v, const float scale[3], const float offset[3], float roll,
                 float pitch, float cos_tilt, bool at_rest, bool bias_learn,
                 const vert_config_t *cfg, float dt);
/* Slow step of the hover learning: collective_us is the throttle the pilot flies; learn says
 * the vehicle is airborne, not in a failsafe. Returns true when it learned this step. */
bool vert_learn_hover(vert_t *v, float collective_us, float cos_tilt, bool learn,
                      const vert_config_t *cfg, float dt);

#endif
