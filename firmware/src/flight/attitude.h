/* attitude.h - complementary filter for roll and pitch, gyro-integrated yaw, in fixed point:
 * rad Q26 angles, Q15 sin/cos, rates rad/s Q20, the accelerometer in g Q26. */
#ifndef ATTITUDE_H
#define ATTITUDE_H

#include <stdbool.h>
#include <stdint.h>

typedef struct {
    /* float copies of the state below, for telemetry, the simulators and the slow work; the
     * angles are refreshed by every update, cos_tilt by att_float_trig() */
    float roll, pitch, yaw; /* rad, ZYX Euler angles */
    float cos_tilt;         /* cos(roll) cos(pitch) at the last propagation */
    /* the filter's state */
    int32_t roll_q, pitch_q, yaw_q; /* rad Q26 (ATT_ANG_Q) */
    int16_t sr_q, cr_q, sp_q, cp_q; /* sin/cos of roll and pitch at the last propagation, Q15
                                     * (32767 = 1; the heading reuses them) */
    int16_t inv_cp_q;               /* 1/cp Q14, the last one (0 = none yet) */
    bool acc_used;          /* the last update applied the accelerometer correction */
    uint16_t acc_rejected; /* updates where |a| was outside the 1 g window (tests) */
} att_t;

enum {
    ATT_ANG_Q = 26,  /* angles: rad * 2^26 */
    ATT_RATE_Q = 20, /* body rates in: rad/s * 2^20 (sensors/imu_scale.h) */
    ATT_TRIG_Q = 15
};

void att_init(att_t *a);
/* Sets the angles (rad; roll and yaw are wrapped into [-pi, pi]). */
void att_set(att_t *a, float roll, float pitch, float yaw);
void att_set_yaw(att_t *a, float yaw);
/* Refreshes cos_tilt from the last propagation (the safety checks read it at 50 Hz: a
 * conversion there instead of every tick). */
void att_float_trig(att_t *a);
/* Sets roll and pitch from the accelerometer alone (at rest, m/s^2) and zeroes yaw. */
void att_reset_from_accel(att_t *a, const float acc[3]);
typedef struct {
    float tau;          /* s, time constant of the accelerometer correction */
    float acc_window;   /* allowed | |a|/g - 1 | for a correction */
    float cos_tilt_max; /* corrections only while cos(roll)cos(pitch) >= this */
} att_config_t;

enum { ATT_ACC_Q = 26 }; /* specific force: g * 2^26 (flight/accel_cal.h, acal_apply_q) */

/* gyro in rad/s Q20 body FRD, acc = specific force in g Q26 body FRD, dt in us (> 0).
 * att_update = att_propagate + att_correct over the same dt. */
void att_update(att_t *a, const int32_t gyro[3], const int32_t acc[3], uint32_t dt_us,
                const att_config_t *cfg);
/* Integrates the body rates through the Euler kinematics (every tick). |gyro| < 2^29. */
void att_propagate(att_t *a, const int32_t gyro[3], uint32_t dt_us);
/* Pulls roll and pitch towards the accelerometer; dt is the time since the last correction, so
 * the correction may run slower than the loop (it is a 10 s loop: 50 Hz loses nothing). */
void att_correct(att_t *a, const int32_t acc[3], uint32_t dt_us, const att_config_t *cfg);

#endif
