/* heading.c - tilt-compensated magnetic heading, complementary with the gyro yaw. */
#include "flight/heading.h"

#include <math.h>

#include "flight/units.h"

void hdg_reset(hdg_t *h)
{
    h->aligned = false;
    h->used = false;
    h->heading = 0.0f;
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
    c->decl = decl_deg * UNITS_DEG2RAD;
    return field_mg > 0.0f && tau_s > 0.0f;
}

bool hdg_update(hdg_t *h, att_t *a, const float m[3], const hdg_config_t *c)
{
    h->used = false;
    float n2 = m[0] * m[0] + m[1] * m[1] + m[2] * m[2];
    if (!(n2 >= c->field2_lo && n2 <= c->field2_hi)) {
        h->rejected++; /* also NaN */
        return false;
    }
    /* Body -> level frame by pitch and roll (yaw left out): the horizontal field components. */
    float t = m[1] * a->sr + m[2] * a->cr;
    float xh = m[0] * a->cp + t * a->sp;
    float yh = m[1] * a->cr - m[2] * a->sr;
    if (xh * xh + yh * yh < c->horiz2_min) {
        h->rejected++;
        return false;
    }
    /* The field points north: in a vehicle yawed by psi it reads (cos psi, -sin psi). */
    float psi = units_wrap_pi(atan2f(-yh, xh) + c->decl);
    h->heading = psi;
    if (!h->aligned) {
        att_set_yaw(a, psi);
        h->aligned = true;
    } else {
        att_set_yaw(a, a->yaw + c->gain * units_wrap_pi(psi - a->yaw));
    }
    h->used = true;
    h->accepted++;
    return true;
}
