/* offboard.c - validation, clamping and the watchdog of host attitude setpoints. */
/* AVR: the Chaitin-Briggs register allocator gives this file smaller code (measured: 28 B, no
 * cycles lost in the hover). */
#if defined(__AVR__)
#pragma GCC optimize("ira-algorithm=CB")
#endif
#include "flight/offboard.h"

#include <math.h>
#include <string.h>

#include "flight/units.h"


void offb_init(offb_t *o)
{
    memset(o, 0, sizeof(*o));
}

void offb_enter(offb_t *o, uint8_t owner, bool aux_seen, uint16_t aux_us, uint32_t now_us)
{
    o->have = false;
    o->last_us = now_us;
    o->owner = owner;
    o->hb_seen = false;
    o->aux_known = aux_seen;
    o->aux_ref_us = aux_us;
}

void offb_heartbeat(offb_t *o, uint8_t sysid, uint32_t now_us)
{
    if (sysid == o->owner) {
        o->hb_seen = true;
        o->hb_us = now_us;
    }
}

/* |width - 1500 us| > band, compared on the bits (band >= 0: OFFB_STICK_BAND's range) */
static __attribute__((noinline)) bool offb_beyond(uint16_t width_us, float band_us)
{
    return units_abs_above((float)width_us - 1500.0f, band_us);
}

offb_exit_t offb_check(offb_t *o, const offb_watch_t *w, uint32_t now_us)
{
    if (!w->armed) {
        return OFFB_EXIT_DISARMED;
    }
    if (w->rc_ok) {
        if (offb_beyond(w->roll_us, w->stick_band_us) ||
            offb_beyond(w->pitch_us, w->stick_band_us) ||
            offb_beyond(w->yaw_us, w->stick_band_us)) {
            return OFFB_EXIT_STICKS;
        }
        if (w->aux_seen) {
            if (!o->aux_known) {
                o->aux_known = true; /* fitted after entry: this is where it stands */
                o->aux_ref_us = w->aux_us;
            }
            int32_t moved = (int32_t)w->aux_us - (int32_t)o->aux_ref_us;
            if (moved > OFFB_AUX_MOVE_US || moved < -OFFB_AUX_MOVE_US) {
                return OFFB_EXIT_AUX;
            }
        }
    } else if (!w->keep_on_rc_loss) {
        return OFFB_EXIT_RC_LOST;
    }
    if (o->hb_seen && (float)(uint32_t)(now_us - o->hb_us) * 1e-6f >= w->gcs_timeout_s) {
        return OFFB_EXIT_GCS_LOST;
    }
    if (!offb_fresh(o, now_us, w->setpoint_timeout_s)) {
        return OFFB_EXIT_TIMEOUT;
    }
    return OFFB_STAY;
}

/* asin or acos of u clamped to [-1, 1], through atan2 with the other side sqrt(1 - u^2): one
 * library inverse for the three (the library's asin and acos are ~130 B more). */
static __attribute__((noinline)) float offb_asin_acos(float u, bool acos_of)
{
    u = units_clampf(u, -1.0f, 1.0f);
    float other = sqrtf(1.0f - u * u);
    return acos_of ? atan2f(other, u) : atan2f(u, other);
}

offb_result_t offb_accept(offb_t *o, const float q[4], const float rates[3], float thrust,
                          uint8_t type_mask, bool armed, bool offboard, float max_tilt_rad,
                          uint8_t sysid, uint32_t now_us)
{
    offb_result_t r = OFFB_OK;
    const uint8_t need_set = OFFB_MASK_ROLL_RATE_IGNORE | OFFB_MASK_PITCH_RATE_IGNORE;
    const uint8_t need_clear =
        OFFB_MASK_THRUST_BODY_SET | OFFB_MASK_THROTTLE_IGNORE | OFFB_MASK_ATTITUDE_IGNORE;
    bool track_yaw = (type_mask & OFFB_MASK_YAW_RATE_IGNORE) != 0;
    if (!armed) {
        r = OFFB_ERR_NOT_ARMED;
    } else if (!offboard) {
        r = OFFB_ERR_NOT_OFFBOARD;
    } else if (sysid != o->owner) {
        r = OFFB_ERR_NOT_OWNER;
    } else if ((type_mask & need_set) != need_set || (type_mask & need_clear) != 0) {
        r = OFFB_ERR_TYPE_MASK;
    } else if (!units_finite(thrust) || (!track_yaw && !units_finite(rates[2]))) {
        r = OFFB_ERR_NOT_FINITE;
    } else {
        float n2 = 0.0f;
        for (uint8_t i = 0; i < 4; i++) {
            if (!units_finite(q[i])) {
                return OFFB_ERR_NOT_FINITE;
            }
            n2 += q[i] * q[i];
        }
        if (fabsf(sqrtf(n2) - 1.0f) > OFFB_QUAT_TOL) {
            r = OFFB_ERR_QUATERNION;
        }
    }
    if (r != OFFB_OK) {
        return r;
    }
    float w = q[0], x = q[1], y = q[2], z = q[3];
    float roll = atan2f(2.0f * (w * x + y * z), 1.0f - 2.0f * (x * x + y * y));
    float pitch = offb_asin_acos(2.0f * (w * y - z * x), false);
    float yaw = atan2f(2.0f * (w * z + x * y), 1.0f - 2.0f * (y * y + z * z));
    /* Tilt of the body z axis from vertical, cos(roll) cos(pitch) = 1 - 2 (x^2 + y^2) straight
     * from the quaternion; scale roll and pitch together so the direction of the lean is kept
     * when the magnitude is clamped. */
    float tilt = offb_asin_acos(1.0f - 2.0f * (x * x + y * y), true);
    memcpy(o->q, q, sizeof(o->q));
    if (tilt > max_tilt_rad && tilt > 0.0f) {
        float s = max_tilt_rad / tilt;
        roll *= s;
        pitch *= s;
        offb_euler_to_quat(roll, pitch, yaw, o->q);
    }
    o->roll = roll;
    o->pitch = pitch;
    o->yaw = yaw;
    o->yaw_rate = track_yaw ? 0.0f : rates[2];
    o->thrust = units_clampf(thrust, 0.0f, 1.0f);
    o->track_yaw = track_yaw;
    o->type_mask = type_mask;
    o->have = true;
    o->last_us = now_us;
    o->accepted++;
    return OFFB_OK;
}

/* (u cos + v sin, u sin - v cos) of the half yaw: the yaw rotation's share of two components */
static __attribute__((noinline)) void offb_yaw_pair(float u, float v, const float cs[2],
                                                    float *first, float *second)
{
    *first = u * cs[0] + v * cs[1];
    *second = u * cs[1] - v * cs[0];
}

void offb_euler_to_quat(float roll, float pitch, float yaw, float q[4])
{
    /* cos and sin of the half angles, roll, pitch, yaw */
    float ang[3] = {roll, pitch, yaw}, cs[3][2];
    for (uint8_t i = 0; i < 3; i++) {
        float h = ang[i] * 0.5f;
        cs[i][0] = cosf(h);
        cs[i][1] = sinf(h);
    }
    float cr = cs[0][0], sr = cs[0][1], cp = cs[1][0], sp = cs[1][1];
    /* qz(yaw) * qy(pitch) * qx(roll): w, z from (cr cp, sr sp), y, -x from (cr sp, sr cp) */
    float mx;
    offb_yaw_pair(cr * cp, sr * sp, cs[2], &q[0], &q[3]);
    offb_yaw_pair(cr * sp, sr * cp, cs[2], &q[2], &mx);
    q[1] = -mx;
}

bool offb_fresh(const offb_t *o, uint32_t now_us, float timeout_s)
{
    uint32_t age = now_us - o->last_us;
    return (float)age * 1e-6f < timeout_s;
}

bool offb_setpoint(const offb_t *o, float yaw_now, float angle_p, float yaw_rate_max,
                   float *roll, float *pitch, float *yaw_rate, float *throttle)
{
    if (!o->have) {
        return false;
    }
    *roll = o->roll;
    *pitch = o->pitch;
    float yr = o->track_yaw ? angle_p * units_wrap_pi(o->yaw - yaw_now) : o->yaw_rate;
    *yaw_rate = units_clampf(yr, -yaw_rate_max, yaw_rate_max);
    *throttle = 1000.0f + 1000.0f * o->thrust;
    return true;
}
