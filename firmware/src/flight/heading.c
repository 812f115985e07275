/* heading.c - tilt-compensated magnetic heading, complementary with the gyro yaw. */
/* AVR: no temporary-expression replacement and the Chaitin-Briggs register allocator give this
 * file smaller code (measured: 42 B, no cycles lost in the hover). */
#if defined(__AVR__)
#pragma GCC optimize("no-tree-ter", "ira-algorithm=CB")
#endif
#include "flight/heading.h"

#include <math.h>

#include "flight/fxq.h"
#include "flight/fxq_trig.h"
#include "flight/units.h"

void hdg_reset(hdg_t *h)
{
    h->aligned = false;
    h->used = false;
}

/* v^2 (mG^2) as a squared norm of mG Q4 */
static __attribute__((noinline)) uint32_t hdg_sq_q(float v, float w)
{
    float s = v * w * 256.0f; /* (mG Q4)^2 */
    return (s >= 4.2e9f) ? 0xFFFFFFFFu : (uint32_t)(s + 0.5f);
}

bool hdg_configure(hdg_config_t *c, float field_mg, float window, float tau_s, float decl_deg,
                   float period_s)
{
    float lo = field_mg * (1.0f - window);
    float hi = field_mg * (1.0f + window);
    if (!(lo > 0.0f)) {
        lo = 0.0f;
    }
    c->lo2_q = hdg_sq_q(lo, lo);
    c->hi2_q = hdg_sq_q(hi, hi);
    /* Below ~15 % of the field horizontal (pitch beyond ~80 deg at mid latitudes) the direction
     * is mostly noise. */
    c->horiz2_min_q = hdg_sq_q(0.0225f * field_mg, field_mg);
    c->gain_q = fxq_from_f_r((tau_s > 0.0f) ? period_s / (tau_s + period_s) : 0.0f, 30);
    c->decl_q = fxq_from_f_r(units_wrap_pi(decl_deg * UNITS_DEG2RAD), ATT_ANG_Q);
    return field_mg > 0.0f && tau_s > 0.0f;
}

/* (v / 2^9)^2: mG Q13 -> Q4, squared, for the windows; saturated at 2,048 mG (beyond every
 * window) */
static __attribute__((noinline)) uint32_t hdg_sq(int32_t v)
{
    int32_t w = v >> 9;
    int16_t q = (int16_t)((w > 32767) ? 32767 : ((w < -32767) ? -32767 : w));
    return (uint32_t)((int32_t)q * q);
}

bool hdg_update(hdg_t *h, att_t *a, const float m[3], const hdg_config_t *c)
{
    int32_t q[3];
    for (uint8_t i = 0; i < 3; i++) {
        /* what is not finite or beyond 2,000 mG the window rejects: 2,047 mG stands for it */
        q[i] = (units_finite(m[i]) && !units_abs_above(m[i], 2000.0f)) ? fxq_from_f(m[i], 13)
                                                                       : (int32_t)2047 << 13;
    }
    return hdg_update_q(h, a, q, c);
}

bool hdg_update_q(hdg_t *h, att_t *a, const int32_t m[3], const hdg_config_t *c)
{
    h->used = false;
    uint32_t n2 = 0;
    for (uint8_t i = 0; i < 3; i++) {
        n2 += hdg_sq(m[i]);
    }
    int32_t mx = m[0], my = m[1], mz = m[2];
    if (n2 < c->lo2_q || n2 > c->hi2_q) {
        h->rejected++;
        return false;
    }
    /* Body -> level frame by pitch and roll (yaw left out): the horizontal field components,
     * mG Q13 times Q15 / 2^16 = mG Q12. */
    int32_t t = fxq_mul16(my, a->sr_q) + fxq_mul16(mz, a->cr_q);
    int32_t xh = fxq_mul16(mx, a->cp_q) + fxq_mul16(t * 2, a->sp_q);
    int32_t yh = fxq_mul16(my, a->cr_q) - fxq_mul16(mz, a->sr_q);
    if (hdg_sq(xh * 2) + hdg_sq(yh * 2) < c->horiz2_min_q) {
        h->rejected++;
        return false;
    }
    /* The field points north: in a vehicle yawed by psi it reads (cos psi, -sin psi). */
    int32_t psi = fxq_wrap_pi_q(fxq_atan2(-yh, xh) + c->decl_q);
    if (!h->aligned) {
        a->yaw_q = psi;
        h->aligned = true;
    } else {
        a->yaw_q = fxq_wrap_pi_q(a->yaw_q + fxq_mulhi_r_out(fxq_wrap_pi_q(psi - a->yaw_q), c->gain_q) * 4);
    }
    a->yaw = fxq_to_f(a->yaw_q, ATT_ANG_Q);
    h->used = true;
    h->accepted++;
    return true;
}
