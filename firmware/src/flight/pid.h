/* pid.h - PID with integrator and output clamps, derivative on measurement (no kick on setpoint
 * steps) through a first-order low-pass. */
#ifndef PID_H
#define PID_H

#include <stdbool.h>

typedef struct {
    float kp, ki, kd;
    float i_limit;   /* |integral term| <= i_limit (output units) */
    float out_limit; /* |output| <= out_limit */
    float d_lpf_hz;  /* derivative low-pass cut-off; <= 0 disables the filter */
} pid_gains_t;

typedef struct {
    float integ;     /* integral term, output units */
    float prev_meas;
    float d_filt;
    bool has_prev;
    float p, i, d, out; /* last terms, for telemetry and tests */
} pid_state_t;

void pid_reset(pid_state_t *s);
float pid_update(pid_state_t *s, const pid_gains_t *g, float setpoint, float measurement,
                 float dt);

#endif
