/* pid.c - PID controller, parallel form, output in actuator units. */
#include "flight/pid.h"

#include <math.h>

#include "flight/units.h"

static float pid_clamp(float v, float lim)
{
    if (v > lim) {
        return lim;
    }
    if (v < -lim) {
        return -lim;
    }
    return v;
}

void pid_reset(pid_state_t *s)
{
    s->integ = 0.0f;
    s->prev_meas = 0.0f;
    s->d_filt = 0.0f;
    s->has_prev = false;
    s->p = s->i = s->d = s->out = 0.0f;
}

float pid_update(pid_state_t *s, const pid_gains_t *g, float setpoint, float measurement,
                 float dt)
{
    if (!(dt > 0.0f) || !isfinite(setpoint) || !isfinite(measurement)) {
        return s->out; /* hold: a bad sample must not poison the integrator */
    }
    float err = setpoint - measurement;
    s->p = g->kp * err;

    /* Derivative on the measurement: a setpoint step gives no kick. */
    float d_raw = 0.0f;
    if (s->has_prev) {
        d_raw = -(measurement - s->prev_meas) / dt;
    }
    s->prev_meas = measurement;
    s->has_prev = true;
    if (g->d_lpf_hz > 0.0f) {
        float rc = 1.0f / (2.0f * UNITS_PI * g->d_lpf_hz);
        s->d_filt += (dt / (rc + dt)) * (d_raw - s->d_filt);
    } else {
        s->d_filt = d_raw;
    }
    s->d = g->kd * s->d_filt;

    s->integ = pid_clamp(s->integ + g->ki * err * dt, g->i_limit);
    s->i = s->integ;

    float out = s->p + s->i + s->d;
    float limited = pid_clamp(out, g->out_limit);
    /* Anti-windup: when the output saturates, do not keep integrating into the limit. */
    if (limited != out && ((out > 0.0f) == (err > 0.0f))) {
        s->integ = pid_clamp(s->integ - g->ki * err * dt, g->i_limit);
        s->i = s->integ;
    }
    s->out = limited;
    return limited;
}
