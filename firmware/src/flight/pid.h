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

/* Per-tick timing shared by every controller of the loop: the divisions are done once here,
 * not in each controller (a float division costs ~500 cycles on the AVR). */
typedef struct {
    float dt;      /* s */
    float inv_dt;  /* 1/s */
    float d_alpha; /* derivative low-pass coefficient for this dt; 1 = unfiltered */
} pid_timing_t;

typedef struct {
    float integ;     /* integral term, output units */
    float prev_meas;
    float d_filt;
    bool has_prev;
    float p, i, d, out; /* last terms, for telemetry and tests */
} pid_state_t;

void pid_reset(pid_state_t *s);
/* d_lpf_hz <= 0 disables the derivative filter. False (t untouched) when dt is not positive. */
bool pid_timing(pid_timing_t *t, float dt, float d_lpf_hz);
float pid_update(pid_state_t *s, const pid_gains_t *g, const pid_timing_t *t, float setpoint,
                 float measurement);

#endif
