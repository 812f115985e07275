/* pid.h - PID with integrator and output clamps, derivative on measurement (no kick on setpoint
 * steps) through a first-order low-pass; fixed point (flight/fxq.h): rates in rad/s Q20 in, a
 * pulse in us Q8 out. */
#ifndef PID_H
#define PID_H

#include <stdbool.h>
#include <stdint.h>

/* The gains as the parameters give them (float, per radian), turned into the integer
 * coefficients below once per parameter change. */
typedef struct {
    float kp, ki, kd;
    float i_limit;   /* |integral term| <= i_limit (output units) */
    float out_limit; /* |output| <= out_limit */
} pid_gains_t;

enum {
    PID_RATE_Q = 20, /* setpoint and measurement: rad/s * 2^20 */
    PID_OUT_Q = 8,   /* p, d, out: us * 2^8 */
    PID_INT_Q = 16,  /* integrator: us * 2^16 */
    /* the coefficients' formats (int16: the ranges in brackets); ki*dt and kd/dt beyond them
     * drop bits of resolution (ki_sh, kd_sh) instead of saturating */
    PID_KP_Q = 4,    /* us per rad/s [2047; RATE_*_P <= 20 us per deg/s is 1146] */
    PID_KI_Q = 10,   /* ki * dt, us per rad [32: RATE_*_I up to 140 us per deg at 4 ms] */
    PID_KD_Q = 2,    /* kd / dt, us per rad/s per update [8191: RATE_*_D up to 0.57 at 4 ms] */
    PID_ALPHA_Q = 15 /* derivative filter coefficient [< 1] */
};

/* What pid_update multiplies by, for one dt, built when the gains or dt change: each an int16
 * factor of one fxq_mul16. */
typedef struct {
    int16_t kp;
    int16_t ki_dt;
    int16_t kd_inv_dt; /* 0 = no derivative */
    int16_t d_alpha;   /* 0 = unfiltered */
    uint8_t ki_sh, kd_sh; /* ki_dt is in Q(PID_KI_Q - ki_sh), kd_inv_dt in Q(PID_KD_Q - kd_sh) */
    int32_t i_limit;   /* us Q16 */
    int32_t out_limit; /* us Q8 */
} pid_coeffs_t;

typedef struct {
    int32_t integ;     /* integral term, us Q16 */
    int32_t prev_meas; /* Q20 */
    int32_t d_filt;    /* low-passed change of the measurement per update, rad/s Q24 */
    bool has_prev;
    int32_t out;       /* last output, us Q8 (the loop holds it over a bad sample) */
} pid_state_t;

void pid_reset(pid_state_t *s);
/* d_lpf_hz <= 0 disables the derivative filter. False (c untouched) when dt is not positive. */
bool pid_coeffs(pid_coeffs_t *c, const pid_gains_t *g, float dt, float d_lpf_hz);
/* setpoint and measurement in rad/s Q20 (|v| < 2^29); returns the output in us Q8. */
int32_t pid_update(pid_state_t *s, const pid_coeffs_t *c, int32_t setpoint, int32_t measurement);
/* The three rate PIDs of one tick (roll, pitch, yaw) in one call: the same steps as three
 * pid_update calls, out[i] = pid_update(&s[i], &c[i], sp[i], meas[i]), with one function entry
 * (on the AVR each entry saves and restores eighteen registers, ~100 cycles). */
void pid_update3(pid_state_t s[3], const pid_coeffs_t c[3], const int32_t sp[3],
                 const int32_t meas[3], int32_t out[3]);
/* A float rate (rad/s) in the PID's format; false for NaN, infinity or |v| >= 511 rad/s (the
 * caller then holds the controller: a bad sample must not poison the integrator). */
bool pid_rate_q(float v, int32_t *out);

#endif
