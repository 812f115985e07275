/* attitude.c - complementary filter (thesis ch. 4) done on the full Euler kinematics.
 *
 * Gyro rates are integrated through the ZYX Euler-rate relation, which carries the yaw coupling
 * the thesis's sketch approximates with sin(yaw rate * dt) terms. The accelerometer pulls roll
 * and pitch towards its gravity direction with time constant tau, but only while the measured
 * specific force is close to 1 g, and only while the vehicle is nearly level: a multirotor holding
 * a tilt accelerates sideways, and its accelerometer then reads the thrust axis ("level") instead
 * of gravity, which would drag the estimate back towards zero during every manoeuvre.
 */
#include "flight/attitude.h"

#include <math.h>

#include "flight/units.h"

void att_init(att_t *a)
{
    a->roll = a->pitch = a->yaw = 0.0f;
    a->cos_tilt = 1.0f;
    a->sr = a->sp = 0.0f;
    a->cr = a->cp = 1.0f;
    a->acc_used = false;
    a->acc_rejected = 0;
}

void att_reset_from_accel(att_t *a, const float acc[3])
{
    a->roll = atan2f(-acc[1], -acc[2]);
    a->pitch = atan2f(acc[0], sqrtf(acc[1] * acc[1] + acc[2] * acc[2]));
    a->yaw = 0.0f;
}

void att_propagate(att_t *a, const float gyro[3], float dt)
{
    if (!(dt > 0.0f) || !units_finite(gyro[0]) || !units_finite(gyro[1]) ||
        !units_finite(gyro[2])) {
        return;
    }
    float sr, cr, sp, cp;
    units_sincos(a->roll, &sr, &cr);
    units_sincos(a->pitch, &sp, &cp);
    if (fabsf(cp) < 1e-3f) {
        cp = (cp < 0.0f) ? -1e-3f : 1e-3f; /* at +-90 deg pitch the Euler rates are singular */
    }
    float inv_cp = 1.0f / cp;
    float qr = gyro[1] * sr + gyro[2] * cr;
    a->roll = units_wrap_pi(a->roll + (gyro[0] + qr * sp * inv_cp) * dt);
    a->pitch += (gyro[1] * cr - gyro[2] * sr) * dt;
    a->yaw = units_wrap_pi(a->yaw + qr * inv_cp * dt);
    a->cos_tilt = cr * cp;
    a->sr = sr;
    a->cr = cr;
    a->sp = sp;
    a->cp = cp;
}

void att_correct(att_t *a, const float acc[3], float dt, const att_config_t *cfg)
{
    a->acc_used = false;
    if (!(dt > 0.0f)) {
        return;
    }
    float n2 = acc[0] * acc[0] + acc[1] * acc[1] + acc[2] * acc[2];
    if (!isfinite(n2)) {
        a->acc_rejected++;
        return;
    }
    float norm_g = sqrtf(n2) * (1.0f / UNITS_G);
    if (fabsf(norm_g - 1.0f) > cfg->acc_window || a->cos_tilt < cfg->cos_tilt_max) {
        a->acc_rejected++;
        return;
    }
    float roll_acc = atan2f(-acc[1], -acc[2]);
    float pitch_acc = atan2f(acc[0], sqrtf(acc[1] * acc[1] + acc[2] * acc[2]));
    float k = dt / (cfg->tau + dt);
    a->roll = units_wrap_pi(a->roll + k * units_wrap_pi(roll_acc - a->roll));
    a->pitch += k * (pitch_acc - a->pitch);
    a->acc_used = true;
}

void att_update(att_t *a, const float gyro[3], const float acc[3], float dt,
                const att_config_t *cfg)
{
    if (!(dt > 0.0f) || !isfinite(gyro[0]) || !isfinite(gyro[1]) || !isfinite(gyro[2])) {
        return;
    }
    att_propagate(a, gyro, dt);
    att_correct(a, acc, dt, cfg);
}
