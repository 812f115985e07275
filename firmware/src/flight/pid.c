/* pid.c - PID controller, parallel form, output in actuator units. */
#include "flight/pid.h"

#include <math.h>

#include "flight/units.h"

/* Limits are parameters >= 0 and v is finite here, so the bit tests of units.h apply. */
static float pid_clamp(float v, float lim)
{
    if (!units_abs_above(v, lim)) {
        return v;
    }
    return (units_bits(v) >> 31) ? -lim : lim;
}

void pid_reset(pid_state_t *s)
{
    s->integ = 0.0f;
    s->prev_meas = 0.0f;
    s->d_filt = 0.0f;
    s->has_prev = false;
    s->p = s->i = s->d = s->out = 0.0f;
}

bool pid_coeffs(pid_coeffs_t *c, const pid_gains_t *g, float dt, float d_lpf_hz)
{
    if (!(dt > 0.0f)) {
        return false;
    }
    c->kp = g->kp;
    c->ki_dt = g->ki * dt;
    c->kd_inv_dt = g->kd / dt;
    if (d_lpf_hz > 0.0f) {
        float w = 2.0f * UNITS_PI * d_lpf_hz * dt;
        c->d_alpha = w / (1.0f + w); /* exact first-order step: dt / (RC + dt) */
    } else {
        c->d_alpha = 1.0f;
    }
    c->i_limit = g->i_limit;
    c->out_limit = g->out_limit;
    return true;
}

float pid_update(pid_state_t *s, const pid_coeffs_t *c, float setpoint, float measurement)
{
    if (!units_finite(setpoint) || !units_finite(measurement)) {
        return s->out; /* hold: a bad sample must not poison the integrator */
    }
    float err = setpoint - measurement;
    s->p = c->kp * err;

    /* Derivative on the measurement: a setpoint step gives no kick. Without a D gain (yaw's
     * default) its filter is skipped (five float operations) and starts from zero when a gain
     * is set. */
    if (units_bits(c->kd_inv_dt) << 1) { /* kd != +-0 */
        float delta = s->has_prev ? s->prev_meas - measurement : 0.0f;
        s->d_filt += c->d_alpha * (delta - s->d_filt);
        s->d = c->kd_inv_dt * s->d_filt;
    } else {
        s->d_filt = 0.0f;
        s->d = 0.0f;
    }
    s->prev_meas = measurement;
    s->has_prev = true;

    float di = c->ki_dt * err;
    s->integ = pid_clamp(s->integ + di, c->i_limit);
    s->i = s->integ;

    float out = s->p + s->i + s->d;
    bool saturated = units_abs_above(out, c->out_limit);
    float limited = pid_clamp(out, c->out_limit);
    /* Anti-windup: when the output saturates, do not keep integrating into the limit. (Signs by
     * bit: a saturated output is not zero, and with err == 0 there is nothing to undo.) */
    if (saturated && (units_bits(out) >> 31) == (units_bits(err) >> 31)) {
        s->integ = pid_clamp(s->integ - di, c->i_limit);
        s->i = s->integ;
    }
    s->out = limited;
    return limited;
}
