/* pid.c - PID controller, parallel form, output in actuator units, in fixed point.
 *
 * Three rate PIDs run every tick; in float they cost ~12 soft-float operations each (~1,500 AVR
 * cycles). Here every product is one fxq_mul16 (an int32 signal times an int16 coefficient, two
 * 16-bit multiplications) and the rest is int32 additions and comparisons. Resolution: rates
 * 1e-6 rad/s, the integrator 1.5e-5 us, the output 1/256 us (the ESC pulse is rounded to 1 us);
 * gains 1/16 us per rad/s (kp), 1/1024 us per rad (ki * dt), 1/4 (kd / dt).
 */
#include "flight/pid.h"

#include <math.h>

#include "flight/fxq.h"
#include "flight/units.h"

void pid_reset(pid_state_t *s)
{
    /* field by field, not memset: a disarmed tick resets the three PIDs */
    s->integ = 0;
    s->prev_meas = 0;
    s->d_filt = 0;
    s->has_prev = false;
    s->out = 0;
}

/* v in Q(q - sh) as an int16, sh the fewest bits (up to 12) to drop for it to fit: a large
 * gain keeps its value and loses resolution instead of saturating. */
static int16_t pid_coef_sh(float v, int q, uint8_t *sh)
{
    float m = fabsf(v);
    uint8_t n = 0;
    while (n < 12u && ldexpf(m, q - n) >= 32767.0f) {
        n++;
    }
    *sh = n;
    return fxq_coef(v, q - n);
}

bool pid_coeffs(pid_coeffs_t *c, const pid_gains_t *g, float dt, float d_lpf_hz)
{
    if (!(dt > 0.0f)) {
        return false;
    }
    c->kp = fxq_coef(g->kp, PID_KP_Q);
    c->ki_dt = pid_coef_sh(g->ki * dt, PID_KI_Q, &c->ki_sh);
    c->kd_inv_dt = pid_coef_sh(g->kd / dt, PID_KD_Q, &c->kd_sh);
    c->d_alpha = 0;
    if (d_lpf_hz > 0.0f) {
        float w = 2.0f * UNITS_PI * d_lpf_hz * dt;
        c->d_alpha = fxq_coef(w / (1.0f + w), PID_ALPHA_Q); /* exact first-order step */
    }
    c->i_limit = fxq_from_f_r(g->i_limit, PID_INT_Q);
    c->out_limit = fxq_from_f_r(g->out_limit, PID_OUT_Q);
    return true;
}

bool pid_rate_q(float v, int32_t *out)
{
    if (!units_finite(v) || units_abs_above(v, 511.0f)) {
        return false;
    }
    *out = fxq_from_f(v, PID_RATE_Q);
    return true;
}

static inline __attribute__((always_inline)) int32_t pid_step(pid_state_t *s,
                                                              const pid_coeffs_t *c,
                                                              int32_t setpoint,
                                                              int32_t measurement)
{
    int32_t err = setpoint - measurement;
    int32_t p = fxq_mul16(err, c->kp); /* Q20 * Q4 / 2^16 = Q8 */

    /* Derivative on the measurement: a setpoint step gives no kick. Without a D gain (yaw's
     * default) its filter is skipped and starts from zero when a gain is set. */
    int32_t d = 0;
    if (c->kd_inv_dt != 0) {
        /* |change| below 32 rad/s per update (the gyro ends at 8.7 rad/s): Q24 fits */
        int32_t delta = s->has_prev ? fxq_clamp(s->prev_meas - measurement, (int32_t)1 << 25) : 0;
        delta *= 16; /* Q24 */
        if (c->d_alpha == 0) {
            s->d_filt = delta;
        } else {
            s->d_filt += fxq_mul16(delta - s->d_filt, c->d_alpha) * 2; /* Q24 * Q15 / 2^16 */
        }
        d = fxq_mul16(s->d_filt, c->kd_inv_dt); /* Q24 * Q2 / 2^16 = Q10 */
        d = (c->kd_sh >= 2u) ? d << (c->kd_sh - 2u) : d >> (2u - c->kd_sh);
    } else {
        s->d_filt = 0;
    }
    s->prev_meas = measurement;
    s->has_prev = true;

    int32_t di = fxq_mul16(err, c->ki_dt) * 4; /* Q20 * Q10 / 2^16 = Q14 -> Q16 */
    if (c->ki_sh != 0u) {
        di <<= c->ki_sh;
    }
    s->integ = fxq_clamp(s->integ + di, c->i_limit);

    int32_t out = p + (s->integ >> (PID_INT_Q - PID_OUT_Q)) + d;
    bool saturated = out > c->out_limit || out < -c->out_limit;
    int32_t limited = fxq_clamp(out, c->out_limit);
    /* Anti-windup: when the output saturates, do not keep integrating into the limit. (With
     * err == 0 there is nothing to undo.) */
    if (saturated && ((out < 0) == (err < 0))) {
        s->integ = fxq_clamp(s->integ - di, c->i_limit);
    }
    s->out = limited;
    return limited;
}

int32_t pid_update(pid_state_t *s, const pid_coeffs_t *c, int32_t setpoint, int32_t measurement)
{
    return pid_step(s, c, setpoint, measurement);
}

/* Built at -O2 on the AVR: measured ~160 cycles a tick less than at -Os in the armed hover, and
 * 12 bytes smaller (the same loop, fewer frame spills). */
#if defined(__AVR__)
#define PID_UNROLLED __attribute__((optimize("O2")))
#else
#define PID_UNROLLED
#endif

PID_UNROLLED void pid_update3(pid_state_t s[3], const pid_coeffs_t c[3], const int32_t sp[3],
                              const int32_t meas[3], int32_t out[3])
{
    for (uint8_t i = 0; i < 3; i++) {
        out[i] = pid_step(&s[i], &c[i], sp[i], meas[i]);
    }
}
