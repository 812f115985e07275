/* pid.h - PID with integrator and output clamps, derivative on measurement (no kick on setpoint
 * steps) through a first-order low-pass. */
#ifndef PID_H
#define PID_H

#include <stdbool.h>

typedef struct {
    float kp, ki, kd;
    float i_limit;   /* |integral term| <= i_limit (output units) */
    float out_limit; /* |output| <= out_limit */
} pid_gains_t;

/* What pid_update multiplies by, for one dt: built once when the gains or dt change, so the
 * loop does four multiplications per controller instead of nine (~150 AVR cycles each). */
typedef struct {
    float kp;
    float ki_dt;     /* ki * dt */
    float kd_inv_dt; /* kd / dt */
    float d_alpha;   /* derivative low-pass coefficient for this dt; 1 = unfiltered */
    float i_limit, out_limit;
} pid_coeffs_t;

typedef struct {
    float integ;     /* integral term, output units */
    float prev_meas;
    float d_filt;    /* low-passed change of the measurement per update */
    bool has_prev;
    float p, i, d, out; /* last terms, for telemetry and tests */
} pid_state_t;

void pid_reset(pid_state_t *s);
/* d_lpf_hz <= 0 disables the derivative filter. False (c untouched) when dt is not positive. */
bool pid_coeffs(pid_coeffs_t *c, const pid_gains_t *g, float dt, float d_lpf_hz);
float pid_update(pid_state_t *s, const pid_coeffs_t *c, float setpoint, float measurement);

#endif
