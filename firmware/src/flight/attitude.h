/* attitude.h - complementary filter for roll and pitch, gyro-integrated yaw. */
#ifndef ATTITUDE_H
#define ATTITUDE_H

#include <stdbool.h>
#include <stdint.h>

typedef struct {
    float roll, pitch, yaw; /* rad, ZYX Euler angles */
    float cos_tilt;         /* cos(roll) cos(pitch) at the last propagation */
    float sr, cr, sp, cp;   /* sin/cos of roll and pitch at the last propagation (the heading
                             * reuses them: no trigonometry of its own) */
    bool acc_used;          /* the last update applied the accelerometer correction */
    uint32_t acc_rejected; /* updates where |a| was outside the 1 g window */
} att_t;

void att_init(att_t *a);
/* Sets roll and pitch from the accelerometer alone (at rest) and zeroes yaw. */
void att_reset_from_accel(att_t *a, const float acc[3]);
typedef struct {
    float tau;          /* s, time constant of the accelerometer correction */
    float acc_window;   /* allowed | |a|/g - 1 | for a correction */
    float cos_tilt_max; /* corrections only while cos(roll)cos(pitch) >= this */
} att_config_t;

/* gyro in rad/s body FRD, acc = specific force in m/s^2 body FRD, dt in s.
 * att_update = att_propagate + att_correct over the same dt. */
void att_update(att_t *a, const float gyro[3], const float acc[3], float dt,
                const att_config_t *cfg);
/* Integrates the body rates through the Euler kinematics (every tick). */
void att_propagate(att_t *a, const float gyro[3], float dt);
/* Pulls roll and pitch towards the accelerometer; dt is the time since the last correction, so
 * the correction may run slower than the loop (it is a 10 s loop: 50 Hz loses nothing). */
void att_correct(att_t *a, const float acc[3], float dt, const att_config_t *cfg);

#endif
