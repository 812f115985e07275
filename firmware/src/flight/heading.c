/* heading.c - tilt-compensated magnetic heading, complementary with the gyro yaw. */
#include "flight/heading.h"

#include <math.h>

#include "flight/fxq.h"
#include "flight/fxq_trig.h"
#include "flight/units.h"

void hdg_reset(hdg_t *h)
{
    h->aligned = false;
    h->used = false;
    h->heading = 0.0f;
}

static uint32_t hdg_sq_q(float v2)
{
    float s = v2 * 256.0f; /* (mG Q4)^2 */
    return (s >= 4.2e9f) ? 0xFFFFFFFFu : (uint32_t)(s + 0.5f);
}

bool hdg_configure(hdg_config_t *c, float field_mg, float window, float tau_s, float decl_deg,
                   float period_s)
{
    float lo = field_mg * (1.0f - window);
    float hi = field_mg * (1.0f + window);
    c->field2_lo = (lo > 0.0f) ? lo * lo : 0.0f;
    c->field2_hi = hi * hi;
    /* Below ~15 % of the field horizontal (pitch beyond ~80 deg at mid latitudes) the direction
     * is mostly noise. */
    c->horiz2_min = 0.0225f * field_mg * field_mg;
    c->gain = (tau_s > 0.0f) ? period_s / (tau_s + period_s) : 0.0f;
    c->decl = units_wrap_pi(decl_deg * UNITS_DEG2RAD);
    c->lo2_q = hdg_sq_q(c->field2_lo);
    c->hi2_q = hdg_sq_q(c->field2_hi);
    c->horiz2_min_q = hdg_sq_q(c->horiz2_min);
    c->gain_q = fxq_from_f_r(c->gain, 30);
    c->decl_q = fxq_from_f_r(c->decl, ATT_ANG_Q);
    return field_mg > 0.0f && tau_s > 0.0f;
}

#define HDG_PI_Q ((int32_t)210828714) /* pi * 2^26 */

static int32_t hdg_wrap_q(int32_t v)
{
    if (v > HDG_PI_Q) {
        v -= 2 * HDG_PI_Q;
    } else if (v < -HDG_PI_Q) {
        v += 2 * HDG_PI_Q;
    }
    return v;
}

/* mG -> mG Q16; false for what is not finite or beyond 2,000 mG (the field window rejects
 * that anyway). */
static bool hdg_q16(float v, int32_t *out)
{
    if (!units_finite(v) || units_abs_above(v, 2000.0f)) {
        return false;
    }
    *out = fxq_from_f(v, 16);
    return true;
}

/* (v / 2^12)^2: mG Q4 squared, for the windows (|v| < 2^27: the Q4 value fits an int16) */
static uint32_t hdg_sq(int32_t v)
{
    int16_t q = (int16_t)(v >> 12);
    return (uint32_t)((int32_t)q * q);
}

bool hdg_update(hdg_t *h, att_t *a, const float m[3], const hdg_config_t *c)
{
    h->used = false;
    int32_t mx, my, mz;
    if (!hdg_q16(m[0], &mx) || !hdg_q16(m[1], &my) || !hdg_q16(m[2], &mz)) {
        h->rejected++;
        return false;
    }
    uint32_t n2 = hdg_sq(mx) + hdg_sq(my) + hdg_sq(mz);
    if (n2 < c->lo2_q || n2 > c->hi2_q) {
        h->rejected++;
        return false;
    }
    /* Body -> level frame by pitch and roll (yaw left out): the horizontal field components,
     * mG Q16 times Q15 / 2^16 = mG Q15. */
    int32_t t = fxq_mul16(my, a->sr_q) + fxq_mul16(mz, a->cr_q);
    int32_t xh = fxq_mul16(mx, a->cp_q) + fxq_mul16(t * 2, a->sp_q);
    int32_t yh = fxq_mul16(my, a->cr_q) - fxq_mul16(mz, a->sr_q);
    if (hdg_sq(xh * 2) + hdg_sq(yh * 2) < c->horiz2_min_q) {
        h->rejected++;
        return false;
    }
    /* The field points north: in a vehicle yawed by psi it reads (cos psi, -sin psi). */
    int32_t psi = hdg_wrap_q(fxq_atan2(-yh, xh) + c->decl_q);
    h->heading = fxq_to_f(psi, ATT_ANG_Q);
    if (!h->aligned) {
        a->yaw_q = psi;
        h->aligned = true;
    } else {
        a->yaw_q = hdg_wrap_q(a->yaw_q + fxq_mulhi_r(hdg_wrap_q(psi - a->yaw_q), c->gain_q) * 4);
    }
    a->yaw = fxq_to_f(a->yaw_q, ATT_ANG_Q);
    h->used = true;
    h->accepted++;
    return true;
}
